//! The Cortex-M4F figures the docs state are the ones the firmware measures: every row of the
//! flight-figures table in `weights/RESULTS.md` (instructions per plan + rollout, per MAC and
//! per cell-iteration) against the `cost` and `stages` lines of a QEMU run's report, and the
//! flight RAM figures (workspace and plan stack) against its `flight Q16.16 RAM` line, and the
//! worst plan measured as a share of the worst-case table's bound that svin-core's README and
//! `weights/RESULTS.md` state against its `table` lines.
//!
//! The tolerance is 5%: the firmware image's layout, and with it the Q16.16 kernels'
//! instruction counts, moves by up to about 4% between builds of other code or at other
//! checkout paths (firmware-sim/README.md, "Reproducible images"); a change that moves a
//! figure further fails here.

use std::collections::BTreeMap;

/// Relative difference a doc figure may have from the measured one.
pub const TOLERANCE: f64 = 0.05;

/// Measured figures of one (model, backend): instructions per plan + rollout (least and
/// most), net instructions per MAC, VI instructions per cell-iteration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Figures {
    pub least: f64,
    pub most: f64,
    pub per_mac: f64,
    pub per_cell_iteration: f64,
}

/// Figures by (model file stem, `f32` | `q16`), read from the report's lines
/// `cost M B: LO..HI instructions ...` and `stages M B: ... (X per MAC) ... (Y per
/// cell-iteration) ...`.
pub fn measured(report: &str) -> BTreeMap<(String, String), Figures> {
    let mut out: BTreeMap<(String, String), Figures> = BTreeMap::new();
    for line in report.lines() {
        let Some((kind, rest)) = line.split_once(' ') else {
            continue;
        };
        let Some((key, body)) = rest.split_once(": ") else {
            continue;
        };
        let Some((model, backend)) = key.split_once(' ') else {
            continue;
        };
        if kind != "cost" && kind != "stages" {
            continue;
        }
        let entry = out
            .entry((model.to_string(), backend.to_string()))
            .or_default();
        match kind {
            "cost" => {
                let range = body.split_whitespace().next().unwrap_or("");
                if let Some((lo, hi)) = range.split_once("..") {
                    entry.least = lo.parse().unwrap_or(f64::NAN);
                    entry.most = hi.parse().unwrap_or(f64::NAN);
                }
            }
            "stages" => {
                entry.per_mac = number_before(body, " per MAC)");
                entry.per_cell_iteration = number_before(body, " per cell-iteration)");
            }
            _ => {}
        }
    }
    out
}

/// The flight RAM figures, as (what the doc writes before the number, what the report writes
/// before it): the flight workspace's `size_of` and the plan's painted stack.
const RAM_FIGURES: [(&str, &str); 2] = [
    ("`TerrainQ16` workspace ", "TerrainQ16 workspace "),
    ("plan stack ", "plan stack "),
];

/// Bytes a SysTick exception adds to the painted plan stack when it lands at the plan's
/// deepest call (the exception frame and the handler's own): whether one does differs from
/// build to build, so the docs state the stack with it.
pub const EXCEPTION_STACK_B: f64 = 96.0;

/// The stated RAM figure agrees with the measured one: the workspace within [`TOLERANCE`];
/// the plan stack, stated with an exception at its deepest call, no more than the tolerance
/// above that and no more than one exception frame (and the tolerance) below it.
fn ram_figure_holds(in_report: &str, stated: f64, got: f64) -> bool {
    let slack = TOLERANCE * got.abs();
    if in_report.starts_with("plan stack") {
        got <= stated + slack && got >= stated - EXCEPTION_STACK_B - slack
    } else {
        (stated - got).abs() <= slack
    }
}

/// The first whole number after the first `prefix` in `text` ("84,812" reads 84812).
fn number_after(text: &str, prefix: &str) -> Option<f64> {
    let rest = &text[text.find(prefix)? + prefix.len()..];
    let digits: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == ',')
        .filter(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

/// The number just before `marker` in `text` (after the last `(` or space), NaN if none.
fn number_before(text: &str, marker: &str) -> f64 {
    let Some(end) = text.find(marker) else {
        return f64::NAN;
    };
    let head = &text[..end];
    let start = head.rfind(['(', ' ']).map_or(0, |i| i + 1);
    head[start..].parse().unwrap_or(f64::NAN)
}

/// One row of the doc's table: `| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | ... | 3.54 |
/// 270.8 |` becomes ("terrain-svin", "q16") and its figures.
fn doc_row(line: &str) -> Option<((String, String), Figures)> {
    let cells: Vec<&str> = line
        .trim()
        .trim_matches('|')
        .split('|')
        .map(str::trim)
        .collect();
    if cells.len() != 6 {
        return None;
    }
    let model = cells[0]
        .to_lowercase()
        .replace("grid-world", "gridworld")
        .replace(' ', "-");
    let backend = match cells[1] {
        "f32" => "f32",
        "Q16.16" => "q16",
        _ => return None,
    };
    let (lo, hi) = cells[2].split_once('-')?;
    let figures = Figures {
        least: lo.parse().ok()?,
        most: hi.parse().ok()?,
        per_mac: cells[4].parse().ok()?,
        per_cell_iteration: cells[5].parse().ok()?,
    };
    Some(((model, backend.to_string()), figures))
}

/// Every disagreement between the doc's flight-figures table and the report, one message
/// each (empty when they agree). A table with no rows, or a row the report does not
/// measure, is a disagreement too.
pub fn check(report: &str, doc: &str) -> Vec<String> {
    let measured = measured(report);
    let rows: Vec<_> = doc.lines().filter_map(doc_row).collect();
    let mut problems = Vec::new();
    if rows.is_empty() {
        problems.push("the doc has no flight-figures table rows".to_string());
    }
    for ((model, backend), doc) in rows {
        let Some(m) = measured.get(&(model.clone(), backend.clone())) else {
            problems.push(format!("{model} {backend}: in the doc, not in the report"));
            continue;
        };
        for (what, stated, got) in [
            ("least instructions", doc.least, m.least),
            ("most instructions", doc.most, m.most),
            ("net per MAC", doc.per_mac, m.per_mac),
            (
                "VI per cell-iteration",
                doc.per_cell_iteration,
                m.per_cell_iteration,
            ),
        ] {
            // A NaN (a figure the report lacks) is never within the tolerance.
            let within = (stated - got).abs() <= TOLERANCE * got.abs();
            if !within {
                problems.push(format!(
                    "{model} {backend} {what}: the doc says {stated}, measured {got}"
                ));
            }
        }
    }
    for (in_doc, in_report) in RAM_FIGURES {
        match (number_after(doc, in_doc), number_after(report, in_report)) {
            (Some(stated), Some(got)) if ram_figure_holds(in_report, stated, got) => {}
            (stated, got) => problems.push(format!(
                "{}: the doc says {stated:?} B, measured {got:?} B",
                in_report.trim()
            )),
        }
    }
    problems
}

/// The shipped models' labels in the docs' worst-case lines.
const LABELS: [(&str, &str); 4] = [
    ("terrain-svin", "terrain SVIN"),
    ("terrain-vin", "terrain VIN"),
    ("gridworld-svin", "grid world SVIN"),
    ("gridworld-vin", "grid world VIN"),
];

/// The worst plan measured as a share of the table's bound, in percent, by (model,
/// backend), from the report's `table M B: ... worst measured X% of it` lines.
fn worst_shares(report: &str) -> BTreeMap<(String, String), f64> {
    let mut out = BTreeMap::new();
    for line in report.lines() {
        let Some(rest) = line.strip_prefix("table ") else {
            continue;
        };
        let Some((key, body)) = rest.split_once(": ") else {
            continue;
        };
        let Some((model, backend)) = key.split_once(' ') else {
            continue;
        };
        let share = number_before(body, "% of it");
        if share.is_finite() {
            out.insert((model.to_string(), backend.to_string()), share);
        }
    }
    out
}

/// Every disagreement between the worst-case shares a doc states, `LABEL F% / Q%` (f32 /
/// Q16.16) for each shipped model, and those of the report's table check, one message each.
pub fn check_worst_shares(report: &str, doc: &str) -> Vec<String> {
    let measured = worst_shares(report);
    let mut problems = Vec::new();
    for (model, label) in LABELS {
        // The first mention of the label followed by `F% / Q%`.
        let stated = doc.match_indices(&format!("{label} ")).find_map(|(at, _)| {
            let rest = &doc[at + label.len() + 1..];
            let (f, rest) = rest.split_once("% / ")?;
            let q = rest.split('%').next()?;
            Some((f.parse::<f64>().ok()?, q.parse::<f64>().ok()?))
        });
        let Some((f, q)) = stated else {
            problems.push(format!("{label}: no \"{label} F% / Q%\" worst-case share"));
            continue;
        };
        for (backend, share) in [("f32", f), ("q16", q)] {
            match measured.get(&(model.to_string(), backend.to_string())) {
                Some(&got) if (share - got).abs() <= TOLERANCE * got => {}
                got => problems.push(format!(
                    "{label} {backend} worst plan: the doc says {share}% of the bound, measured {got:?}"
                )),
            }
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPORT: &str = "\
flight Q16.16 RAM: TerrainQ16 workspace 84812 B + plan stack 1760 B = 86572 B
cost terrain-svin q16: 9.673e7..2.360e8 instructions per plan+rollout (12 cases)
stages terrain-svin q16: net 67702800 instr (3.54 per MAC), vi 166362720 instr (270.8 per cell-iteration), rest 1968720 instr
";

    #[test]
    fn agreeing_table_passes() {
        let doc = "| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | `x` | 3.54 | 270.8 |\n\
                   `TerrainQ16` workspace 84,812 B + plan stack 1,760 B";
        assert_eq!(check(REPORT, doc), Vec::<String>::new());
        // Within the tolerance.
        let doc = "| terrain SVIN | Q16.16 | 9.7e7-2.37e8 | | 3.56 | 272 |\n\
                   `TerrainQ16` workspace 84,812 B, plan stack 1,770 B";
        assert_eq!(check(REPORT, doc), Vec::<String>::new());
    }

    #[test]
    fn drifted_missing_or_absent_figures_fail() {
        let ram = "`TerrainQ16` workspace 84,812 B + plan stack 1,760 B";
        let doc = format!("| terrain SVIN | Q16.16 | 9.673e7-2.6e8 | | 3.54 | 270.8 |\n{ram}");
        let p = check(REPORT, &doc);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].contains("most instructions"), "{p:?}");
        let doc = format!("| terrain VIN | f32 | 4.389e7-7.559e7 | | 2.03 | 57.3 |\n{ram}");
        assert!(check(REPORT, &doc)[0].contains("not in the report"));
        assert_eq!(check(REPORT, ram).len(), 1);
        let p = check(
            REPORT,
            "| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | | 3.54 | 270.8 |",
        );
        assert_eq!(p.len(), 2, "no RAM figures in the doc: {p:?}");
        // The stack may read one exception frame below the stated figure, not more, and
        // never above it beyond the tolerance.
        let frame_below = "`TerrainQ16` workspace 84,812 B + plan stack 1,856 B";
        let doc =
            format!("| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | | 3.54 | 270.8 |\n{frame_below}");
        assert_eq!(check(REPORT, &doc), Vec::<String>::new());
        let too_low = ram.replace("1,760", "1,640");
        let doc =
            format!("| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | | 3.54 | 270.8 |\n{too_low}");
        assert!(check(REPORT, &doc)[0].contains("plan stack"));
        let drifted = ram.replace("1,760", "2,000");
        let doc =
            format!("| terrain SVIN | Q16.16 | 9.673e7-2.360e8 | | 3.54 | 270.8 |\n{drifted}");
        assert!(check(REPORT, &doc)[0].contains("plan stack"));
    }

    #[test]
    fn worst_shares_are_read_and_checked() {
        let mut report = String::new();
        for m in [
            "terrain-svin",
            "terrain-vin",
            "gridworld-svin",
            "gridworld-vin",
        ] {
            for (b, x) in [("f32", 96.4), ("q16", 95.0)] {
                report += &format!(
                    "table {m} {b}: plan <= 1e8 instr; worst measured {x}% of it; 3 plans\n"
                );
            }
        }
        let doc = "terrain SVIN 64x64: plan <= 1e8; terrain SVIN 96.4% / 95.0%, terrain VIN 96% / 95%, grid world SVIN 96.4% / \
                   95.0%, grid world VIN 96.4% / 95.0%.";
        assert_eq!(check_worst_shares(&report, doc), Vec::<String>::new());
        let p = check_worst_shares(&report, &doc.replace("VIN 96% / 95%", "VIN 80% / 95%"));
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(check_worst_shares(&report, "").len(), 4);
    }

    #[test]
    fn header_and_rule_rows_are_not_figures() {
        assert!(doc_row("| model | backend | a | b | c | d |").is_none());
        assert!(doc_row("|---|---|---|---|---|---|").is_none());
    }
}
