//! The real-time app (`firmware-sim/rt`, run by `firmware-sim rt`): its semihosting output
//! parsed (format in the app's `src/main.rs`) and the one-line verdict.
//!
//! Times are ticks of the board's 25 MHz clocks; a "cycle" is one instruction, the unit of
//! QEMU's `-icount` virtual time ([`ICOUNT`]: 8 ns per instruction, a 125 MHz core that
//! retires one instruction per cycle). The calibration record gives instructions per tick.

/// QEMU `-icount` setting of the run: 2^3 ns per instruction (125 M instructions per
/// simulated second); `sleep=off` makes idle time (WFI) pass without host time.
pub const ICOUNT: &str = "shift=3,sleep=off";

/// Fewest replans the goal asks for.
pub const GOAL_REPLANS: u64 = 10;

/// The app's closing `rt` record.
#[derive(Debug, Clone, PartialEq)]
pub struct RtRecord {
    /// Control periods from the first served through the last.
    pub periods: u64,
    /// Periods whose run did not complete before the next fell due, or never ran.
    pub missed: u64,
    /// Worst ticks from a period's due time to the start of its run.
    pub worst_latency_ticks: u64,
    /// Worst ticks from a period's due time to the end of its run.
    pub worst_response_ticks: u64,
    /// Replans that produced a route.
    pub replans: u64,
    /// Maps handed out while the planner was still busy.
    pub maps_dropped: u64,
    /// Deepest planner stack (bytes below the task's stack pointer, preemption included).
    pub planner_stack: u64,
    /// A job's stack went below its painted range (the stack figure is then a floor).
    pub stack_exceeded_paint: bool,
    /// TIMER0 ticks at the end of the run (simulated time).
    pub sim_ticks: u64,
}

/// One `replan` record.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanRecord {
    /// `f32` or `q16`.
    pub backend: String,
    /// Plan + rollout ticks, preemption included.
    pub ticks: u64,
    /// Rollout outcome name.
    pub outcome: String,
}

/// What the app printed besides the golden cases.
#[derive(Debug, Default)]
pub struct RtReport {
    /// Instructions per tick, from the calibration loop.
    pub instructions_per_tick: Option<f64>,
    /// Ticks per control period.
    pub period_ticks: Option<u64>,
    /// Control periods between two maps.
    pub map_periods: Option<u64>,
    /// Side of the local map of a replan.
    pub window: Option<u64>,
    /// Every replan.
    pub replans: Vec<ReplanRecord>,
    /// The closing record.
    pub record: Option<RtRecord>,
}

fn kv(words: &[&str], key: &str) -> Result<u64, String> {
    words
        .windows(2)
        .find(|w| w[0] == key)
        .and_then(|w| w[1].parse().ok())
        .ok_or_else(|| format!("app record without a number for {key}: {}", words.join(" ")))
}

/// Parses the app's output.
pub fn parse(text: &str) -> Result<RtReport, String> {
    let mut r = RtReport::default();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first().copied() {
            Some("calibration") => {
                let (small, large) = (kv(&w, "ticks_small")?, kv(&w, "ticks_large")?);
                if large > small {
                    r.instructions_per_tick =
                        Some(kv(&w, "instructions")? as f64 / (large - small) as f64);
                }
            }
            Some("setup") => {
                r.period_ticks = Some(kv(&w, "period_ticks")?);
                r.map_periods = Some(kv(&w, "map_periods")?);
                r.window = Some(kv(&w, "window")?);
            }
            Some("replan") => r.replans.push(ReplanRecord {
                backend: w.get(2).ok_or("replan record without backend")?.to_string(),
                ticks: kv(&w, "ticks")?,
                outcome: w
                    .windows(2)
                    .find(|p| p[0] == "outcome")
                    .map(|p| p[1].to_string())
                    .ok_or("replan record without outcome")?,
            }),
            Some("rt") => {
                r.record = Some(RtRecord {
                    periods: kv(&w, "periods")?,
                    missed: kv(&w, "missed")?,
                    worst_latency_ticks: kv(&w, "worst_latency_ticks")?,
                    worst_response_ticks: kv(&w, "worst_response_ticks")?,
                    replans: kv(&w, "replans")?,
                    maps_dropped: kv(&w, "maps_dropped")?,
                    planner_stack: kv(&w, "planner_stack")?,
                    stack_exceeded_paint: kv(&w, "stack_exceeded_paint")? != 0,
                    sim_ticks: kv(&w, "sim_ticks")?,
                })
            }
            _ => {}
        }
    }
    Ok(r)
}

/// Ticks to cycles (instructions), rounded.
pub fn cycles(ticks: u64, instructions_per_tick: f64) -> u64 {
    (ticks as f64 * instructions_per_tick).round() as u64
}

/// The verdict line: `rt: N replans, control deadlines missed D of M, worst control latency L
/// cycles, planner stack S B, golden K/K`.
pub fn verdict_line(rec: &RtRecord, instructions_per_tick: f64, golden: (usize, usize)) -> String {
    format!(
        "rt: {} replans, control deadlines missed {} of {}, worst control latency {} cycles, \
         planner stack {} B, golden {}/{}",
        rec.replans,
        rec.missed,
        rec.periods,
        cycles(rec.worst_latency_ticks, instructions_per_tick),
        rec.planner_stack,
        golden.0,
        golden.1
    )
}

/// The goal: at least [`GOAL_REPLANS`] replans, no missed control deadline over a run that
/// had periods, the stack measured within its painted range, every golden case matched.
pub fn goal_met(rec: &RtRecord, golden: (usize, usize)) -> bool {
    rec.replans >= GOAL_REPLANS
        && rec.missed == 0
        && rec.periods > 0
        && !rec.stack_exceeded_paint
        && golden.1 > 0
        && golden.0 == golden.1
}

#[cfg(test)]
mod tests {
    use super::*;

    const OUT: &str = "calibration ticks_small 80001 ticks_large 480001 instructions 2000000
setup period_ticks 25000 map_periods 600 replans 12 window 32 tiles 9
replan 1 f32 tile 1 origin 5 3 ticks 8066526 outcome reached path 37 stack_bytes 1272
replan 2 q16 tile 2 origin 10 6 ticks 12749742 outcome blocked path 47 stack_bytes 1624
rt periods 64708 missed 0 worst_latency_ticks 1 worst_response_ticks 49 replans 12 maps_dropped 0 planner_stack 1640 stack_exceeded_paint 0 sim_ticks 1622561272
";

    #[test]
    fn parses_the_records_and_formats_the_verdict() {
        let r = parse(OUT).unwrap();
        assert_eq!(r.instructions_per_tick, Some(5.0));
        assert_eq!(
            (r.period_ticks, r.map_periods, r.window),
            (Some(25000), Some(600), Some(32))
        );
        assert_eq!(r.replans.len(), 2);
        assert_eq!(
            (r.replans[1].backend.as_str(), r.replans[1].ticks),
            ("q16", 12749742)
        );
        assert_eq!(r.replans[1].outcome, "blocked");
        let rec = r.record.unwrap();
        assert_eq!(
            verdict_line(&rec, 5.0, (96, 96)),
            "rt: 12 replans, control deadlines missed 0 of 64708, worst control latency 5 \
             cycles, planner stack 1640 B, golden 96/96"
        );
        assert!(goal_met(&rec, (96, 96)));
    }

    #[test]
    fn the_goal_fails_on_a_miss_few_replans_or_a_golden_mismatch() {
        let rec = parse(OUT).unwrap().record.unwrap();
        assert!(!goal_met(
            &RtRecord {
                missed: 1,
                ..rec.clone()
            },
            (96, 96)
        ));
        assert!(!goal_met(
            &RtRecord {
                replans: 9,
                ..rec.clone()
            },
            (96, 96)
        ));
        assert!(!goal_met(
            &RtRecord {
                stack_exceeded_paint: true,
                ..rec.clone()
            },
            (96, 96)
        ));
        assert!(!goal_met(&rec, (95, 96)));
        assert!(!goal_met(&rec, (0, 0)));
    }

    #[test]
    fn a_record_without_a_field_is_an_error() {
        let err = parse("rt periods 5 missed 0\n").unwrap_err();
        assert!(err.contains("worst_latency_ticks"), "{err}");
        assert!(parse("nothing here\n").unwrap().record.is_none());
    }
}
