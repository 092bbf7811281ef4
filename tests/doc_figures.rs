//! The sizes and counts the docs state are the ones the code has: every
//! `SVIN_*_SIZE` byte figure a Markdown file gives equals the C header's `#define`, and
//! every "N/N golden cases" equals the number of cases in `weights/golden/`.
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
