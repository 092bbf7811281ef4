//! The firmware's sliced plans (`slices` and `adversarial` records): the per-step figures of
//! each model and backend, the worst-case bound derived from them ([`svin_core::PlanBound`]
//! trip counts times per-trip costs), and its check against every measured plan.
//!
//! Derivation, per model and backend ([`derive()`]), from the calibration plans
//! ([`CALIBRATION`]) and the 1x1 grids; every other plan (the other adversarial inputs and
//! the golden cases, sliced) only checks it.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use svin_core::{Model, PlanBound, StepCosts, I16F16};

use super::bound_table;

/// The adversarial inputs the plan costs are derived from: an ordinary map scaled by 1e5 (or
/// obstacles of 1e5: every Q16.16 net row sums in i64), a single saturated cell (every
/// Q16.16 sweep on the counting path for all k sweeps), a saturated column (both in one
/// plan, the slowest Q16.16 plan), with and without border values; the terrain-like map is
/// the ordinary f32 path, and border values with goals beyond the grid or in a corner keep
/// the bounds-checked edge paths busiest (the slowest f32 plans).
pub const CALIBRATION: [&str; 8] = [
    "scaled-1e5",
    "obstacles-1e5",
    "one-saturated-cell",
    "one-saturated-cell-border",
    "saturated-column",
    "terrain-like",
    "border-extreme-beyond",
    "border-equal-corner",
];

/// The step costs also see a saturated map: there each Q16.16 step is at its slowest (every
/// operation counted), though a plan of them ends early at the saturated fixpoint.
pub const STEP_CALIBRATION: [&str; 9] = [
    "scaled-1e5",
    "obstacles-1e5",
    "one-saturated-cell",
    "one-saturated-cell-border",
    "saturated-column",
    "terrain-like",
    "all-equal-high",
    "border-extreme-beyond",
    "border-equal-corner",
];

/// One sliced plan as the firmware printed it (ticks).
#[derive(Debug, Clone)]
pub struct SliceRecord {
    /// `golden <index>` or the adversarial case's name.
    pub case: String,
    /// A golden case (its `begin` includes decoding the case's maps).
    pub golden: bool,
    pub model: String,
    pub backend: String,
    pub grid: (usize, usize),
    pub border: bool,
    /// begin, net_max, net_sum, prepare, sweep_max, sweep_sum, sweeps, policy, steps, total.
    pub t: [u64; 10],
    /// Golden: the sliced outputs matched the golden vector bit for bit.
    pub ok: bool,
}

const FIELDS: [&str; 10] = [
    "begin",
    "net_max",
    "net_sum",
    "prepare",
    "sweep_max",
    "sweep_sum",
    "sweeps",
    "policy",
    "steps",
    "total",
];

/// Parses the `slices` and `adversarial` records (refused adversarial plans are skipped:
/// they end early).
pub fn parse(text: &str) -> Result<Vec<SliceRecord>, String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let golden = match w.first() {
            Some(&"slices") => true,
            Some(&"adversarial") if !w.contains(&"refused") => false,
            _ => continue,
        };
        let bad = || format!("bad firmware line: {line}");
        let num = |i: usize| {
            w.get(i)
                .and_then(|v| v.parse::<usize>().ok())
                .ok_or_else(bad)
        };
        let (model, backend, case) = if golden {
            (
                w[1],
                w.get(3).ok_or_else(bad)?,
                format!("golden {}", w.get(2).ok_or_else(bad)?),
            )
        } else {
            (
                w[1],
                w.get(2).ok_or_else(bad)?,
                w.get(3).ok_or_else(bad)?.to_string(),
            )
        };
        let mut t = [0u64; 10];
        for (v, key) in t.iter_mut().zip(FIELDS) {
            let at = w.iter().position(|x| *x == key).ok_or_else(bad)?;
            *v = w.get(at + 1).and_then(|x| x.parse().ok()).ok_or_else(bad)?;
        }
        out.push(SliceRecord {
            case,
            golden,
            model: model.to_string(),
            backend: backend.to_string(),
            grid: (num(4)?, num(5)?),
            border: num(6)? == 1,
            t,
            ok: !golden || w.last() == Some(&"ok"),
        });
    }
    Ok(out)
}

/// The trip counts of a plan of `model` on backend `backend` (`f32` or `q16`).
pub fn plan_bound(
    model: &Model<'_>,
    backend: &str,
    (h, w): (usize, usize),
    border: bool,
) -> PlanBound {
    match backend {
        "q16" => model.plan_bound::<I16F16>(h, w, border),
        _ => model.plan_bound::<f32>(h, w, border),
    }
}

/// Per kind of step (begin, net, prepare, sweep, policy): the plan's (steps, edge units,
/// bulk units, column units) and one step's (edge units, bulk units, column units), see
/// [`PlanBound`] (only net steps have column units: multiply-adds of rows computed column
/// by column).
type Units = ((u64, u64, u64, u64), (u64, u64, u64));

fn units(b: &PlanBound) -> [Units; 5] {
    // A plan's sweeps count as the k it may run: value iteration that ends early (a
    // saturated fixpoint, with slower sweeps) is charged over all k.
    let (e, n, k) = (b.edge, b.cells, b.sweeps);
    [
        ((1, 1, b.input_values, 0), (1, b.input_values, 0)),
        (
            (b.net_steps, b.net_taps, b.net_values, b.net_column_values),
            (b.net_step_taps, b.net_step_values, b.net_step_column_values),
        ),
        ((1, e, n, 0), (e, n, 0)),
        ((k, k * e, k * n, 0), (e, n, 0)),
        ((1, e, n, 0), (e, n, 0)),
    ]
}

/// (largest step, sum) of each kind in a record: begin, net, prepare, sweep, policy.
fn measured(r: &SliceRecord) -> [(u64, u64); 5] {
    let t = &r.t;
    [
        (t[0], t[0]),
        (t[1], t[2]),
        (t[3], t[3]),
        (t[4], t[5]),
        (t[7], t[7]),
    ]
}

/// Least per-step cost in ticks: the timer's resolution on both sides of a measured step.
const TICK_MARGIN: f64 = 2.0;

/// One calibration sample of one kind of step: (kind, steps, edge units, bulk units,
/// column units, measured ticks).
type Sample = (usize, u64, u64, u64, u64, f64);

/// The step costs of one model and backend from its adversarial records (`f`: instructions
/// per tick), in thousandths of an instruction, for `full` the model's grid: per edge and
/// per bulk unit the pair that covers every calibration plan with no column units on every
/// grid but 1x1 with the least bound on the full grid (a two-unknown linear program), per
/// column unit what the other grids but 1x1 need on top, per step what the 1x1 grids need on
/// top (plus one tick of timer resolution), and at least two ticks per step: a step is timed
/// in whole ticks, so another input's step of the same size may read one tick more.
///
/// `steps` false: the plan costs (from each calibration plan's sums, [`CALIBRATION`]);
/// true: the step costs (from its largest steps, [`STEP_CALIBRATION`]).
pub fn derive(
    records: &[&SliceRecord],
    model: &Model<'_>,
    (full, steps): ((usize, usize), bool),
    f: f64,
) -> StepCosts {
    let adv: Vec<&SliceRecord> = records.iter().copied().filter(|r| !r.golden).collect();
    let set: &[&str] = if steps {
        &STEP_CALIBRATION
    } else {
        &CALIBRATION
    };
    let calib = |r: &&&SliceRecord| set.contains(&r.case.as_str());
    let samples = |r: &SliceRecord| -> Vec<Sample> {
        let b = plan_bound(model, &r.backend, r.grid, r.border);
        let u = units(&b);
        let m = measured(r);
        (0..5)
            .map(|k| {
                let ((n, e, x, z), (es, xs, zs)) = u[k];
                if steps {
                    (k, 1, es, xs, zs, m[k].0 as f64)
                } else {
                    (k, n, e, x, z, m[k].1 as f64)
                }
            })
            .collect()
    };
    let (mut a, mut e, mut y, mut z) = ([0f64; 5], [0f64; 5], [0f64; 5], [0f64; 5]);
    // Per kind: the constraints `edge * E + bulk * Y >= ticks` of the calibration plans
    // without column units on every grid but 1x1, and the objective, the bound on the full
    // grid.
    let mut rows: [Vec<(f64, f64, f64)>; 5] = Default::default();
    let mut columns: [Vec<Sample>; 5] = Default::default();
    let mut goal = [(0f64, 0f64); 5];
    for r in adv.iter().filter(calib).filter(|r| r.grid != (1, 1)) {
        for sample @ (k, _, ed, x, col, t) in samples(r) {
            if col > 0 {
                columns[k].push(sample);
                continue;
            }
            rows[k].push((ed as f64, x as f64, t));
            if r.grid == full {
                goal[k] = (goal[k].0.max(ed as f64), goal[k].1.max(x as f64));
            }
        }
    }
    for k in 0..5 {
        (e[k], y[k]) = tightest(&rows[k], goal[k]);
        for &(_, _, ed, x, col, t) in &columns[k] {
            let rest = t - y[k] * x as f64 - e[k] * ed as f64;
            z[k] = z[k].max(rest / col as f64);
        }
    }
    for r in adv.iter().filter(|r| r.grid == (1, 1)) {
        for (k, n, ed, x, col, t) in samples(r) {
            if n > 0 {
                let rest = t - y[k] * x as f64 - e[k] * ed as f64 - z[k] * col as f64;
                a[k] = a[k].max(rest / n as f64 + 1.0);
            }
        }
    }
    for ak in a.iter_mut() {
        *ak = ak.max(TICK_MARGIN);
    }
    let milli = |ticks: f64| (ticks.max(0.0) * f * 1000.0).ceil() as u64;
    let c = |k: usize| (milli(a[k]), milli(e[k]), milli(y[k]));
    StepCosts {
        begin: c(0),
        net: c(1),
        net_column: milli(z[1]),
        prepare: c(2),
        sweep: c(3),
        policy: c(4),
    }
}

/// The `(E, Y) >= 0` that satisfy every `edge * E + bulk * Y >= t` of `rows` with the least
/// `goal.0 * E + goal.1 * Y`: a linear program in two unknowns, whose optimum is where two
/// constraints (or one and an axis) meet, so every such point is tried.
fn tightest(rows: &[(f64, f64, f64)], goal: (f64, f64)) -> (f64, f64) {
    let fits = |(ev, yv): (f64, f64)| {
        ev >= 0.0
            && yv >= 0.0
            && rows
                .iter()
                .all(|&(ed, x, t)| ed * ev + x * yv >= t * (1.0 - 1e-12) - 1e-9)
    };
    let mut candidates = Vec::new();
    for (i, &(e1, x1, t1)) in rows.iter().enumerate() {
        if x1 > 0.0 {
            candidates.push((0.0, t1 / x1));
        }
        if e1 > 0.0 {
            candidates.push((t1 / e1, 0.0));
        }
        for &(e2, x2, t2) in &rows[i + 1..] {
            let det = e1 * x2 - e2 * x1;
            if det.abs() > 1e-9 {
                candidates.push(((t1 * x2 - t2 * x1) / det, (e1 * t2 - e2 * t1) / det));
            }
        }
    }
    // Ties (grids of one shape) go to the bulk unit: work grows with the area.
    let cost = |(ev, yv): (f64, f64)| goal.0 * ev * (1.0 + 1e-9) + goal.1 * yv;
    let best = candidates
        .into_iter()
        .filter(|&c| fits(c))
        .min_by(|a, b| cost(*a).total_cmp(&cost(*b)));
    // No feasible point only without constraints: nothing to cover.
    best.unwrap_or((0.0, 0.0))
}

/// The bound's check of one record: (measured instructions, bound) of the whole plan, and
/// the kinds of step (begin, net, prepare, sweep, policy) whose largest step measured above
/// its step bound. A golden case's begin (which includes map decoding) is left out.
fn check(
    r: &SliceRecord,
    b: &PlanBound,
    (plan, step): (&StepCosts, &StepCosts),
    f: f64,
) -> (f64, f64, Vec<&'static str>) {
    let bounds = b.step_costs(step);
    let m = measured(r);
    let names = ["begin", "net", "prepare", "sweep", "policy"];
    let mut above = Vec::new();
    for (k, (s, _)) in m.iter().enumerate() {
        if !(r.golden && k == 0) && *s as f64 * f > bounds[k] as f64 {
            above.push(names[k]);
        }
    }
    let begin = if r.golden { m[0].1 as f64 * f } else { 0.0 };
    let begin_bound = if r.golden {
        b.step_costs(plan)[0] as f64
    } else {
        0.0
    };
    (
        r.t[9] as f64 * f - begin,
        b.plan_cost(plan) as f64 - begin_bound,
        above,
    )
}

/// How every plan of a group measured against one cost set's bound.
pub struct Checked {
    /// The largest (measured / bound) of a whole plan on the full grid (adversarial plans).
    pub worst: f64,
    /// That plan's case and instructions.
    pub worst_case: String,
    /// Plans with the plan or a step above the bound, one line each.
    pub above: Vec<String>,
}

/// Checks every record of a group against the costs `(plan, step)`.
pub fn check_all(
    recs: &[&SliceRecord],
    model: &Model<'_>,
    full: (usize, usize),
    costs: (&StepCosts, &StepCosts),
    f: f64,
) -> Checked {
    let mut c = Checked {
        worst: 0.0,
        worst_case: String::new(),
        above: Vec::new(),
    };
    for r in recs {
        let b = plan_bound(model, &r.backend, r.grid, r.border);
        let (m, bound, steps_above) = check(r, &b, costs, f);
        if m > bound || !steps_above.is_empty() {
            c.above.push(format!(
                "{} {}x{}: plan {m:.0} (bound {bound:.0}), steps above: {steps_above:?}",
                r.case, r.grid.0, r.grid.1
            ));
        }
        if r.grid == full && !r.golden && m / bound > c.worst {
            c.worst = m / bound;
            c.worst_case = format!("{} ({:.4e} instr)", r.case, m);
        }
    }
    c
}

/// The sliced plans' report.
pub struct Report {
    /// Its lines.
    pub text: String,
    /// Every golden case sliced matched, no plan or step measured above the fitted bound,
    /// nor above the bound of [`svin_host::m4f`]'s table where it has the model's shape, and
    /// that bound is within [`bound_table::WITHIN`] of the worst plan measured.
    pub ok: bool,
    /// Models and backends whose shape the table lacks.
    pub missing: usize,
    /// The fitted costs plus the margin, per shape and backend, for the table.
    pub fitted: Vec<(String, &'static str, StepCosts, StepCosts)>,
}

/// The report: per model and backend, the per-step figures, the derived bound, and its check
/// over every sliced plan, then the same check of the table's bound ([`bound_table`]).
pub fn report(records: &[SliceRecord], data_dir: &Path, f: f64) -> Report {
    let mut out = String::new();
    let (mut ok, mut missing, mut fitted) = (true, 0, Vec::new());
    let mut groups: BTreeMap<(&str, &str), Vec<&SliceRecord>> = BTreeMap::new();
    for r in records {
        groups.entry((&r.model, &r.backend)).or_default().push(r);
    }
    for ((name, backend), recs) in groups {
        let path = data_dir.join(format!("{name}.svin"));
        let Ok(bytes) = std::fs::read(&path) else {
            let _ = writeln!(
                out,
                "bound {name} {backend}: cannot read {}",
                path.display()
            );
            ok = false;
            continue;
        };
        let Ok(model) = Model::parse(&bytes) else {
            let _ = writeln!(
                out,
                "bound {name} {backend}: {} does not parse",
                path.display()
            );
            ok = false;
            continue;
        };
        let cfg = model.config();
        let full = (usize::from(cfg.grid_height), usize::from(cfg.grid_width));
        let c = derive(&recs, &model, (full, false), f);
        let cs = derive(&recs, &model, (full, true), f);
        let golden: Vec<_> = recs.iter().filter(|r| r.golden).collect();
        let matched = golden.iter().filter(|r| r.ok).count();
        ok &= matched == golden.len();
        let on_full = recs.iter().filter(|r| r.grid == full);
        let max =
            |k: usize| on_full.clone().map(|r| measured(r)[k].0).max().unwrap_or(0) as f64 * f;
        let fb = plan_bound(&model, backend, full, true);
        let s = fb.step_costs(&cs);
        let _ = writeln!(
            out,
            "slices {name} {backend}: {matched}/{} golden cases sliced 1 step per slice bit-identical; \
             largest step on {}x{} (its bound): net row {:.0} instr ({}), prepare {:.0} ({}), sweep {:.0} ({}), policy {:.0} ({})",
            golden.len(), full.0, full.1, max(1), s[1], max(2), s[2], max(3), s[3], max(4), s[4]
        );
        let checked = check_all(&recs, &model, full, (&c, &cs), f);
        for line in &checked.above {
            let _ = writeln!(out, "ABOVE BOUND {name} {backend} {line}");
        }
        ok &= checked.above.is_empty();
        let nb = plan_bound(&model, backend, full, false);
        let _ =
            writeln!(
            out,
            "bound {name} {backend}: plan <= {:.4e} instr on {}x{} ({:.4e} with border values), \
             one-step slice <= {:.4e}; worst measured {:.1}% of it: {}; {} plans checked, {} above",
            nb.plan_cost(&c) as f64, full.0, full.1, fb.plan_cost(&c) as f64,
            fb.slice_cost(&cs, 1) as f64, checked.worst * 100.0, checked.worst_case, recs.len(),
            checked.above.len()
        );
        for (what, c) in [("plan", &c), ("step", &cs)] {
            let _ = writeln!(
                out,
                "costs {name} {backend} {what} (milli-instr per step, edge unit, bulk unit): begin {:?}, net {:?} (+{} per column unit), prepare {:?}, sweep {:?}, policy {:?}",
                c.begin, c.net, c.net_column, c.prepare, c.sweep, c.policy
            );
        }
        let backend: &'static str = if backend == "q16" { "q16" } else { "f32" };
        let t = bound_table::check(&recs, &model, (name, backend, full), f);
        out += &t.text;
        ok &= t.ok;
        missing += usize::from(t.missing);
        let (pm, sm) = (
            svin_host::m4f::with_margin(&c),
            svin_host::m4f::with_margin(&cs),
        );
        fitted.push((svin_host::m4f::shape(&model), backend, pm, sm));
    }
    Report {
        text: out,
        ok,
        missing,
        fitted,
    }
}
