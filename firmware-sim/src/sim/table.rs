//! What the command prints for a person (the `--json` run prints the summary instead): the
//! start notes on stderr, the fixed-width table and where the files went.

use super::batch::SimSetup;
use super::summary::MethodSummary;
use super::summary::Summary;
use std::collections::BTreeMap;
use std::path::Path;

/// The file name of a model path (the JSON summary has the whole path).
fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or_else(|| path.to_string(), |n| n.to_string_lossy().into_owned())
}

/// The model column: the file the value maps came from, and the ground model's after a
/// `+`; `-` for none.
fn model_cell(m: &MethodSummary) -> String {
    match (&m.model, &m.ground_model) {
        (Some(a), Some(g)) => format!("{} + {}", file_name(a), file_name(g)),
        (Some(a), None) => file_name(a),
        (None, _) => "-".to_string(),
    }
}

/// The summary as a fixed-width table; its last column names each row's model file.
pub fn table(s: &Summary) -> String {
    let mut out = format!(
        "{:<14} {:>8} {:>10} {:>8} {:>11} {:>12} {:>10} {:>9} {:>8}  {}\n",
        "method",
        "success",
        "cost ratio",
        "replans",
        "ms/replan",
        "cycle ms",
        "iters",
        "cell upd",
        "hazards",
        "model"
    );
    for name in &s.method_order {
        let m = &s.methods[name];
        out += &format!(
            "{:<14} {:>7.0}% {:>10} {:>8.1} {:>11.2} {:>12.2} {:>10.0} {:>9.0} {:>8}  {}\n",
            name,
            100.0 * m.success_rate,
            m.cost_ratio.map_or("-".to_string(), |c| format!("{c:.3}")),
            m.replans,
            m.timing.value_ms_per_replan,
            m.timing.cycle_ms_per_replan,
            m.iterations_per_replan,
            m.cell_updates_per_replan,
            m.hazard_entries,
            model_cell(m)
        );
    }
    out
}

/// The table, the batch's settings and where the summary (and the PNGs, in `png_dir`) went.
pub fn report(s: &Summary, summary_path: &Path, png_dir: Option<&Path>) -> String {
    let mut out = table(s);
    out += &format!(
        "{} scenarios x {} methods in {:.1} s; tile {:?}, k {:?}, sensor radius {}, {} cells per replan\n",
        s.scenarios,
        s.method_order.len(),
        s.wall_seconds,
        s.tile.unwrap_or((0, 0)),
        s.k.unwrap_or(0),
        s.sensor_radius,
        s.drive_steps
    );
    out += &format!("summary: {}\n", summary_path.display());
    if let Some(dir) = png_dir {
        out += &format!(
            "pictures: {}/scenario*_<method>.png (e.g. {})\n",
            dir.display(),
            dir.join(format!("scenario00_{}.png", s.method_order[0]))
                .display()
        );
    }
    out
}

/// On stderr: the skipped methods and what is about to run.
pub fn print_start(setup: &SimSetup, skipped: &BTreeMap<String, String>) {
    for (k, v) in skipped {
        eprintln!("note: {k} skipped: {v}");
    }
    eprintln!(
        "simulating {} scenarios ({}x{} worlds, seed {}) x {} methods",
        setup.scenarios,
        setup.size,
        setup.size,
        setup.seed,
        setup.methods.len()
    );
}
