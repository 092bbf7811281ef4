//! The sizes and counts the docs state are the ones the code has: every
//! `SVIN_*_SIZE` byte figure a Markdown file gives equals the C header's `#define`, and
//! every "N/N golden cases" equals the number of cases in `weights/golden/`; the
//! README's results table equals the model cards' metrics. (The Cortex-M4F figures of
//! `weights/RESULTS.md` are checked against a QEMU run by `firmware-sim/tests/parity_qemu.rs`.)
//!
//! A doc that drifts from the code fails here, with the file, the line and both figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every Markdown file of the repository (build output and VCS folders left out).
fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if !name.starts_with('.') && name != "target" {
                    walk(&p, out);
                }
            } else if name.ends_with(".md") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&root(), &mut out);
    out.sort();
    out
}

/// `#define SVIN_X_SIZE N` of the C header.
fn header_sizes() -> BTreeMap<String, u64> {
    let h = std::fs::read_to_string(root().join("include/svin.h")).unwrap();
    h.lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            (it.next()? == "#define").then_some(())?;
            let name = it.next()?;
            let value = it.next()?.parse().ok()?;
            name.ends_with("_SIZE").then(|| (name.to_string(), value))
        })
        .collect()
}

/// The first number after `at` in `line`, with `,`, a space or a thin space as
/// thousands separators ("84,888", "84 888").
fn number_after(line: &str, at: usize) -> Option<u64> {
    let rest = &line[at..];
    let start = rest.find(|c: char| c.is_ascii_digit())?;
    let b = &rest.as_bytes()[start..];
    let mut digits = String::new();
    let mut i = 0;
    loop {
        while i < b.len() && b[i].is_ascii_digit() {
            digits.push(b[i] as char);
            i += 1;
        }
        // A separator continues the number only before exactly three digits.
        let sep = match rest[start + i..].chars().next() {
            Some(c @ (',' | ' ' | '\u{2009}')) => c.len_utf8(),
            _ => break,
        };
        let group = &b[i + sep..];
        let three = group.len() >= 3
            && group[..3].iter().all(u8::is_ascii_digit)
            && group.get(3).is_none_or(|d| !d.is_ascii_digit());
        if !three {
            break;
        }
        i += sep;
    }
    digits.parse().ok()
}

#[test]
fn c_sizes_in_docs_match_the_header() {
    let sizes = header_sizes();
    assert!(sizes.contains_key("SVIN_WS_TERRAIN_SIZE"), "header parse");
    let mut checked = 0;
    for md in markdown_files() {
        let text = std::fs::read_to_string(&md).unwrap();
        for (i, line) in text.lines().enumerate() {
            for (name, &value) in &sizes {
                // "`SVIN_WS_TERRAIN_SIZE` = 84,888 B": a figure stated for the constant.
                for pat in [format!("`{name}` = "), format!("{name} = ")] {
                    if let Some(at) = line.find(&pat) {
                        let stated = number_after(line, at + pat.len());
                        assert_eq!(
                            stated,
                            Some(value),
                            "{}:{}: {name} stated as {stated:?}, the header has {value}",
                            md.display(),
                            i + 1
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(
        checked > 0,
        "no doc states a C size: the pattern no longer matches"
    );
}

#[test]
fn golden_case_counts_in_docs_match_the_shipped_files() {
    let dir = root().join("weights/golden");
    let mut cases = 0;
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        if e.path().extension().is_some_and(|x| x == "golden") {
            let bytes = std::fs::read(e.path()).unwrap();
            cases += svin_golden::GoldenFile::parse(&bytes).unwrap().cases.len();
        }
    }
    assert!(cases > 0);
    let mut checked = 0;
    for md in markdown_files() {
        let text = std::fs::read_to_string(&md).unwrap();
        for (i, line) in text.lines().enumerate() {
            let mut from = 0;
            while let Some(k) = line[from..].find(" golden cases") {
                let end = from + k;
                // "96/96 golden cases": the word before is N/N.
                let word = line[..end].rsplit([' ', '*', '(']).next().unwrap_or("");
                if let Some((a, b)) = word.split_once('/') {
                    if let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) {
                        assert!(
                            a == cases && b == cases,
                            "{}:{}: states {a}/{b} golden cases, weights/golden/ holds {cases}",
                            md.display(),
                            i + 1
                        );
                        checked += 1;
                    }
                }
                from = end + 1;
            }
        }
    }
    assert!(checked > 0, "no doc states a golden case count");
}

/// `stated` (a figure as the doc prints it, e.g. "82.06" or "1.040") is `value` rounded to
/// the decimals the doc shows.
fn shows(stated: &str, value: f64) -> bool {
    let decimals = stated.split_once('.').map_or(0, |(_, d)| d.len());
    stated.parse::<f64>().is_ok_and(|s| {
        let scale = 10f64.powi(decimals as i32);
        ((value * scale).round() - s * scale).abs() < 0.5
    })
}

#[test]
fn readme_results_match_the_model_cards() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut checked = 0;
    for line in readme.lines() {
        let cells: Vec<&str> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect();
        let stem = match cells[0].split([' ', ',']).take(2).collect::<Vec<_>>()[..] {
            ["grid-world", kind] => format!("gridworld-{}", kind.to_lowercase()),
            ["terrain", kind] => format!("terrain-{}", kind.to_lowercase()),
            _ => continue,
        };
        let card = std::fs::read_to_string(root().join(format!("weights/{stem}.json"))).unwrap();
        let card: serde_json::Value = serde_json::from_str(&card).unwrap();
        let metric = |backend: &str, name: &str| card["metrics"][backend][name].as_f64().unwrap();
        let accuracies: Vec<&str> = cells[1].trim_end_matches('%').split(" / ").collect();
        let mut figures = vec![
            (
                "float accuracy",
                accuracies[0],
                100.0 * metric("float", "accuracy"),
            ),
            (
                "f32 accuracy",
                accuracies[1],
                100.0 * metric("f32", "accuracy"),
            ),
            (
                "Q16.16 accuracy",
                accuracies[2],
                100.0 * metric("q16", "accuracy"),
            ),
            (
                "rollout success",
                cells[3].trim_end_matches('%'),
                100.0 * metric("f32", "rollout_success"),
            ),
            ("cost ratio", cells[4], metric("f32", "cost_ratio")),
        ];
        if cells[2] != "same as accuracy" {
            let tie = 100.0 * metric("f32", "tie_aware_accuracy");
            figures.push(("tie-aware accuracy", cells[2].trim_end_matches('%'), tie));
        }
        for (what, stated, value) in figures {
            assert!(
                shows(stated, value),
                "README.md, {stem}: {what} stated as {stated}, the card has {value}"
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 20,
        "the README's results table no longer parses ({checked} figures)"
    );
}
