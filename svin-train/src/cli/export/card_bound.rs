//! The model card's worst case: the exact trip counts of a plan on the model's grid
//! ([`svin_core::Model::plan_bound`]) and the Cortex-M4F instruction bounds of a plan and of
//! each step from the per-trip costs fitted under QEMU ([`svin_host::m4f`]), per backend.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use svin_core::Model;
use svin_host::m4f::grouped;

/// Trip counts of one plan (see [`svin_core::PlanBound`]): the most work any input causes.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct Trips {
    /// Map values checked and converted by the begin.
    pub input_values: u64,
    /// Reward-net row steps.
    pub net_steps: u64,
    /// Reward-net taps over all rows.
    pub net_taps: u64,
    /// Reward-net multiply-adds.
    pub net_multiply_adds: u64,
    /// Of those, in rows computed column by column.
    pub net_column_multiply_adds: u64,
    /// Grid cells.
    pub cells: u64,
    /// Value-iteration sweeps (k).
    pub sweeps: u64,
    /// Steps of a sliced plan.
    pub steps: u64,
}

/// Cortex-M4F instructions, most over every input.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct M4fBound {
    /// A whole plan (begin included).
    pub plan: u64,
    /// A whole plan with border values.
    pub plan_border: u64,
    /// A `plan_advance` of one step.
    pub one_step_slice: u64,
    /// Each kind of step: begin, reward-net row step, prepare, sweep, policy map.
    pub begin: u64,
    pub net_row: u64,
    pub prepare: u64,
    pub sweep: u64,
    pub policy: u64,
    /// Margin on the fitted costs, percent.
    pub margin_percent: u64,
}

/// One backend's worst case.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct BackendBound {
    /// `f32` or `q16`.
    pub backend: String,
    /// Trip counts without border values.
    pub trips: Trips,
    /// None when no costs were fitted for the model's shape.
    pub m4f: Option<M4fBound>,
}

/// The card's worst case.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Eq)]
pub struct WorstCase {
    /// The grid the figures are for (the model's).
    pub grid: (usize, usize),
    /// f32, then Q16.16.
    pub backends: Vec<BackendBound>,
}

/// The worst case of the model in `bytes` on its own grid.
pub fn worst_case(bytes: &[u8]) -> Result<WorstCase> {
    let model = Model::parse(bytes)
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("the model file does not parse")?;
    let cfg = model.config();
    let grid = (usize::from(cfg.grid_height), usize::from(cfg.grid_width));
    let backends = svin_host::m4f::bounds(&model, grid.0, grid.1)
        .iter()
        .map(|b| {
            let t = &b.trips;
            BackendBound {
                backend: b.backend.to_string(),
                trips: Trips {
                    input_values: t.input_values,
                    net_steps: t.net_steps,
                    net_taps: t.net_taps,
                    net_multiply_adds: t.net_values,
                    net_column_multiply_adds: t.net_column_values,
                    cells: t.cells,
                    sweeps: t.sweeps,
                    steps: t.steps,
                },
                m4f: b.m4f.map(|(plan, plan_border, slice, s)| M4fBound {
                    plan,
                    plan_border,
                    one_step_slice: slice,
                    begin: s[0],
                    net_row: s[1],
                    prepare: s[2],
                    sweep: s[3],
                    policy: s[4],
                    margin_percent: svin_host::m4f::MARGIN_PERCENT,
                }),
            }
        })
        .collect();
    Ok(WorstCase { grid, backends })
}

/// The card's heading of the section.
const HEADING: &str = "## Worst case (every input)";

/// The section in Markdown.
pub fn markdown(w: &WorstCase) -> String {
    let (h, wd) = w.grid;
    let mut s = format!(
        "\n{HEADING}\n\nOne plan on {h}x{wd} (`Model::plan_bound`: exact loop trip counts, the \
         most work any input causes; value iteration may stop early, never later). \
         Cortex-M4F instructions: per-trip costs fitted under QEMU (`firmware-sim -- qemu`, \
         adversarial inputs on five grids) times the trip counts, plus a margin for the \
         build-to-build spread; checked on every golden and adversarial plan measured.\n\n\
         | backend | net row steps | net multiply-adds | sweeps | steps | plan (border values) | one step at most | net row | sweep | policy |\n\
         |---|---|---|---|---|---|---|---|---|---|\n"
    );
    for b in &w.backends {
        let t = &b.trips;
        let name = if b.backend == "q16" { "Q16.16" } else { "f32" };
        let m4f = match &b.m4f {
            Some(m) => format!(
                "{} ({}) | {} | {} | {} | {}",
                sci(m.plan),
                sci(m.plan_border),
                grouped(m.one_step_slice),
                grouped(m.net_row),
                grouped(m.sweep),
                grouped(m.policy)
            ),
            None => "not measured for this shape | - | - | - | -".to_string(),
        };
        s += &format!(
            "| {name} | {} | {} | {} | {} | {m4f} |\n",
            t.net_steps,
            grouped(t.net_multiply_adds),
            t.sweeps,
            t.steps
        );
    }
    if let Some(m) = w.backends.iter().find_map(|b| b.m4f.as_ref()) {
        s += &format!(
            "\nThe costs carry a {}% margin (`svin_host::m4f`); re-derive them for another \
             flight image with `firmware-sim -- qemu`.\n",
            m.margin_percent
        );
    }
    s
}

/// Instructions as `1.234e8`.
fn sci(v: u64) -> String {
    format!("{:.3e}", v as f64)
}

/// `md` with its worst-case section replaced by `section` (or, when it has none, put before
/// the golden cases, else at the end).
pub fn replace_section(md: &str, section: &str) -> String {
    let mut kept = String::new();
    let mut skipping = false;
    for line in md.split_inclusive('\n') {
        if line.starts_with(HEADING) {
            skipping = true;
            continue;
        }
        if skipping && line.starts_with("## ") {
            skipping = false;
        }
        if !skipping {
            kept += line;
        }
    }
    match kept.find("\n## Golden cases") {
        Some(at) => format!("{}{section}{}", &kept[..at], &kept[at..]),
        None => kept + section,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trip_counts_of_a_synthetic_model_and_no_costs_for_its_shape() {
        let w = worst_case(&svin_testkit::synthetic_model(8, 16)).unwrap();
        assert_eq!(w.grid, (8, 8));
        let f = &w.backends[0];
        assert_eq!(
            (f.backend.as_str(), f.trips.net_steps, f.trips.steps),
            ("f32", 16, 34)
        );
        assert!(f.m4f.is_none());
        assert!(markdown(&w).contains("not measured for this shape"));
        assert!(worst_case(b"not a model").is_err());
    }

    #[test]
    fn the_section_is_replaced_or_inserted_before_the_golden_cases() {
        let md = "# Model card: x\n\n- File: a\n\n## Golden cases (`golden/x.golden`)\n\n| t |\n";
        let once = replace_section(md, "\n## Worst case (every input)\n\nA\n");
        assert_eq!(
            once,
            "# Model card: x\n\n- File: a\n\n## Worst case (every input)\n\nA\n\n## Golden cases (`golden/x.golden`)\n\n| t |\n"
        );
        let twice = replace_section(&once, "\n## Worst case (every input)\n\nB\n");
        assert_eq!(twice, once.replace("\nA\n", "\nB\n"));
        assert_eq!(replace_section("# c\n", "\nS\n"), "# c\n\nS\n");
    }
}
