//! The output of `svin-lab drives-ceiling` ([`super::drives_ceiling`]): its rows, the
//! JSON object and the table.

use crate::bearing::TieRule;
use crate::slope_fit::{DtmCost, TieStructure};
use serde::Serialize;
use svin_metrics::bootstrap::{self, intervals, paired_difference, Intervals};
use svin_metrics::DemoScore;

/// The bars a row is paired against, by demo.
#[derive(Clone, Copy)]
pub struct Bars<'a> {
    /// The straight-line baseline's scores.
    pub line: &'a [DemoScore],
    /// The slope-cost baseline's scores.
    pub slope: &'a [DemoScore],
}

/// One planner's figures on the drives.
#[derive(Serialize, Debug, Clone)]
pub struct Row {
    /// What planner.
    pub label: String,
    /// Share of labels where its action is the drive's.
    pub accuracy: f64,
    /// Mean over drives of the mean distance from a drive cell to its route (m).
    pub mean_deviation_m: f64,
    /// Share of its greedy rollouts reaching the goal.
    pub rollout_success: f64,
    /// 95% bootstrap intervals over drives.
    pub ci95: Intervals,
    /// Paired 95% intervals of this minus the straight line (`None` for the bars).
    pub minus_straight_line_ci95: Option<Intervals>,
    /// Paired 95% intervals of this minus the slope-cost baseline.
    pub minus_slope_cost_ci95: Option<Intervals>,
    /// The exact planner's cost, for its rows.
    pub cost: Option<DtmCost>,
    /// The tie rule, for the exact planner's rows.
    pub tie_rule: Option<String>,
    #[serde(skip)]
    per_demo: Vec<DemoScore>,
}

impl Row {
    /// The row of `scores` (per drive), paired against `bars` when given.
    pub fn new(label: impl Into<String>, scores: &[DemoScore], bars: Option<Bars>) -> Self {
        let n = scores.len().max(1) as f64;
        Row {
            label: label.into(),
            accuracy: bootstrap::accuracy(scores.iter()),
            mean_deviation_m: bootstrap::mean_deviation(scores.iter()),
            rollout_success: scores.iter().filter(|d| d.success).count() as f64 / n,
            ci95: intervals(scores),
            minus_straight_line_ci95: bars.map(|b| paired_difference(scores, b.line)),
            minus_slope_cost_ci95: bars.map(|b| paired_difference(scores, b.slope)),
            cost: None,
            tie_rule: None,
            per_demo: scores.to_vec(),
        }
    }

    /// The row of an exact planner on `cost` under `rule`.
    pub fn with_cost(mut self, cost: DtmCost, rule: TieRule) -> Self {
        self.cost = Some(cost);
        self.tie_rule = Some(rule.label());
        self
    }

    /// Its per-drive scores.
    pub fn scores(&self) -> &[DemoScore] {
        &self.per_demo
    }
}

/// How a model's `eps` was chosen.
#[derive(Serialize, Debug, Clone)]
pub struct Synthetic {
    /// The synthetic tiles.
    pub dataset: String,
    /// Their test demos used.
    pub demos: usize,
    /// The model's accuracy there with its own argmax.
    pub own_accuracy: f64,
    /// `(eps, accuracy)` of the bearing readout there, in grid order.
    pub eps_accuracy: Vec<(f32, f64)>,
    /// The accuracy the readout may cost.
    pub max_drop: f64,
    /// The largest `eps` within `max_drop` (`None`: none is).
    pub chosen_eps: Option<f32>,
}

/// One learned planner.
#[derive(Serialize, Debug, Clone)]
pub struct ModelReport {
    /// The model file.
    pub model: String,
    /// How it ran.
    pub backend: &'static str,
    /// The choice of `eps`.
    pub synthetic: Synthetic,
    /// Its own argmax on the drives (as `svin-train eval` scores it).
    pub own: Row,
    /// The bearing readout at the chosen `eps` (`None` if none was chosen).
    pub bearing: Option<Row>,
    /// The bearing readout at every `eps` of the grid: chosen on the scored drives, so
    /// an optimistic bound, not a result.
    pub drives_every_eps: Vec<Row>,
}

/// The whole output.
#[derive(Serialize, Debug, Clone)]
pub struct Report {
    /// The drives dataset.
    pub drives: String,
    /// Drives scored.
    pub demos: usize,
    /// The straight-line baseline.
    pub straight_line: Row,
    /// The slope-cost baseline (exact planner, lowest index on ties).
    pub slope_cost: Row,
    /// The drives' moves among the uniform cost's optimal moves.
    pub ties_uniform: TieStructure,
    /// The same under the slope cost.
    pub ties_slope_cost: TieStructure,
    /// The exact planner on every cost of the grid under both tie rules.
    pub exact: Vec<Row>,
    /// The most accurate exact planner of the grid (then the least deviation), with
    /// lowest-index ties and with any bearing readout (fitted on the scored drives: an
    /// upper bound).
    pub best_fitted_accuracy: Vec<Row>,
    /// The same for the lowest mean deviation (then the highest accuracy).
    pub best_fitted_deviation: Vec<Row>,
    /// Exact planners of the grid ahead of both baselines on both figures (in-sample).
    pub fitted_beating_both: Vec<String>,
    /// The learned planners.
    pub models: Vec<ModelReport>,
}

impl Report {
    /// The report, with the best fitted rows picked from `exact`.
    pub fn new(
        drives: String,
        straight_line: Row,
        slope_cost: Row,
        ties: (TieStructure, TieStructure),
        exact: Vec<Row>,
        models: Vec<ModelReport>,
    ) -> Self {
        let family = |r: &Row, bearing: bool| {
            r.tie_rule
                .as_deref()
                .is_some_and(|t| t.starts_with("bearing") == bearing)
        };
        let pick = |what: &str, better: &dyn Fn(&Row, &Row) -> bool| -> Vec<Row> {
            [false, true]
                .iter()
                .filter_map(|&bearing| {
                    let best = exact.iter().filter(|r| family(r, bearing)).fold(
                        None,
                        |best: Option<&Row>, r| match best {
                            Some(b) if !better(r, b) => Some(b),
                            _ => Some(r),
                        },
                    )?;
                    let mut row = best.clone();
                    row.label = format!("{what}: {}", row.label);
                    Some(row)
                })
                .collect()
        };
        // Lexicographic: the other figure breaks ties (several costs reach one accuracy).
        let (acc, dev) = (|r: &Row| r.accuracy, |r: &Row| -r.mean_deviation_m);
        let before = |first: fn(&Row) -> f64, then: fn(&Row) -> f64| {
            move |a: &Row, b: &Row| (first(a), then(a)) > (first(b), then(b))
        };
        let best_fitted_accuracy = pick("most accurate", &before(acc, dev));
        let best_fitted_deviation = pick("least deviation", &before(dev, acc));
        let bars = [&straight_line, &slope_cost];
        let fitted_beating_both = exact
            .iter()
            .filter(|r| {
                bars.iter()
                    .all(|b| r.accuracy > b.accuracy && r.mean_deviation_m < b.mean_deviation_m)
            })
            .map(|r| r.label.clone())
            .collect();
        Report {
            drives,
            demos: straight_line.per_demo.len(),
            straight_line,
            slope_cost,
            ties_uniform: ties.0,
            ties_slope_cost: ties.1,
            exact,
            best_fitted_accuracy,
            best_fitted_deviation,
            fitted_beating_both,
            models,
        }
    }
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

/// One table line of `r`.
fn line(r: &Row) -> String {
    let paired = r.minus_straight_line_ci95.map_or("-".to_string(), |d| {
        format!(
            "[{:+.1}, {:+.1}] pts, [{:+.2}, {:+.2}] m",
            100.0 * d.accuracy[0],
            100.0 * d.accuracy[1],
            d.mean_deviation_m[0],
            d.mean_deviation_m[1]
        )
    });
    format!(
        "  {:<62} {:>5}% [{:>5}, {:>5}]  {:>5.2} m [{:.2}, {:.2}]  {paired}",
        r.label,
        pct(r.accuracy),
        pct(r.ci95.accuracy[0]),
        pct(r.ci95.accuracy[1]),
        r.mean_deviation_m,
        r.ci95.mean_deviation_m[0],
        r.ci95.mean_deviation_m[1]
    )
}

fn ties_line(name: &str, t: &TieStructure) -> String {
    format!(
        "  {name:<12} move optimal {:>5}%, ties {:>5}%, optimal moves per state {:.2}, optimal but not the lowest index {:>5}%",
        pct(t.label_optimal),
        pct(t.tie_share),
        t.mean_optimal_moves,
        pct(t.optimal_but_not_lowest)
    )
}

/// Prints the table of `rep` (plain lines).
pub fn print_table(rep: &Report) {
    let moves = rep.ties_uniform.moves;
    println!(
        "{}: {} drives, {moves} labelled moves",
        rep.drives, rep.demos
    );
    println!("tie structure of the drives' moves (goal \"stay\" left out):");
    println!("{}", ties_line("uniform", &rep.ties_uniform));
    println!("{}", ties_line("slope cost", &rep.ties_slope_cost));
    println!(
        "  {:<62} {:>22}  {:>22}  minus straight line (paired 95%)",
        "planner", "accuracy [95%]", "mean deviation [95%]"
    );
    println!("{}", line(&rep.straight_line));
    println!("{}", line(&rep.slope_cost));
    let uniform_rows = rep.exact.iter().filter(|r| {
        r.cost == Some(DtmCost::Uniform)
            && matches!(
                r.tie_rule.as_deref(),
                Some("lowest index" | "bearing, eps 0")
            )
    });
    for r in uniform_rows {
        println!("{}", line(r));
    }
    println!(
        "  best of {} exact planners on DTM costs (fitted on these drives: upper bounds):",
        rep.exact.len()
    );
    for r in rep
        .best_fitted_accuracy
        .iter()
        .chain(&rep.best_fitted_deviation)
    {
        println!("{}", line(r));
    }
    println!(
        "  of them ahead of both baselines on accuracy and deviation: {}",
        if rep.fitted_beating_both.is_empty() {
            "none".to_string()
        } else {
            rep.fitted_beating_both.join("; ")
        }
    );
    for m in &rep.models {
        let s = &m.synthetic;
        let curve: Vec<String> = s
            .eps_accuracy
            .iter()
            .map(|(e, a)| format!("{e}: {}", pct(*a)))
            .collect();
        let chosen = s.chosen_eps.map_or("none".into(), |e| e.to_string());
        println!(
            "  {} ({}): eps on {} ({} demos): own argmax {}%, bearing {}; chosen eps {chosen} (max drop {} pts)",
            m.model,
            m.backend,
            s.dataset,
            s.demos,
            pct(s.own_accuracy),
            curve.join(", "),
            pct(s.max_drop)
        );
        println!("{}", line(&m.own));
        match &m.bearing {
            Some(b) => println!("{}", line(b)),
            None => println!("  (no eps within the allowed drop)"),
        }
        if let Some(best) = m
            .drives_every_eps
            .iter()
            .fold(None, |b: Option<&Row>, r| match b {
                Some(b) if b.accuracy >= r.accuracy => Some(b),
                _ => Some(r),
            })
        {
            let mut r = best.clone();
            r.label = format!("{} (eps picked on the drives: bound)", r.label);
            println!("{}", line(&r));
        }
    }
}
