//! The worst case the shipped model cards and the docs state is the one the committed
//! Cortex-M4F cost table gives (`svin_host::m4f`, itself checked against QEMU measurements
//! by firmware-sim's `parity_qemu` test): each card's `worst_case` and its Markdown section
//! are what `svin-train export` / `upgrade` write now, and the C header, svin-core's README
//! and `weights/RESULTS.md` state each shipped model's one-line summary verbatim.

use std::path::{Path, PathBuf};

use svin_core::Model;
use svin_train::cli::export::card_bound;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("svin-train lies in the repository root")
        .to_path_buf()
}

/// The shipped models and the label the docs give each.
const SHIPPED: [(&str, &str); 4] = [
    ("terrain-svin", "terrain SVIN"),
    ("terrain-vin", "terrain VIN"),
    ("gridworld-svin", "grid world SVIN"),
    ("gridworld-vin", "grid world VIN"),
];

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn shipped_cards_state_the_current_worst_case() {
    let weights = root().join("weights");
    for (name, _) in SHIPPED {
        let bytes = std::fs::read(weights.join(format!("{name}.svin"))).unwrap();
        let expected = card_bound::worst_case(&bytes).unwrap();
        assert!(
            expected.backends.iter().all(|b| b.m4f.is_some()),
            "{name}: svin_host::m4f has no costs for its shape"
        );
        let card: serde_json::Value =
            serde_json::from_str(&read(&weights.join(format!("{name}.json")))).unwrap();
        let stated: card_bound::WorstCase = serde_json::from_value(card["worst_case"].clone())
            .unwrap_or_else(|e| {
                panic!("{name}.json: no worst_case ({e}); run `svin-train upgrade --force`")
            });
        assert_eq!(
            stated, expected,
            "{name}.json is stale: `svin-train upgrade --model weights/{name}.svin --force`"
        );
        let md = read(&weights.join(format!("{name}.md")));
        let section = card_bound::markdown(&expected);
        assert!(
            md.contains(&section) && card_bound::replace_section(&md, &section) == md,
            "{name}.md is stale: `svin-train upgrade --model weights/{name}.svin --force`"
        );
    }
}

#[test]
fn the_header_and_docs_state_each_shipped_models_bound() {
    let docs = [
        "include/svin.h",
        "svin-core/README.md",
        "weights/RESULTS.md",
    ];
    let texts: Vec<(&str, String)> = docs.iter().map(|d| (*d, read(&root().join(d)))).collect();
    let mut missing = Vec::new();
    for (name, label) in SHIPPED {
        let bytes = std::fs::read(root().join("weights").join(format!("{name}.svin"))).unwrap();
        let model = Model::parse(&bytes).unwrap();
        let cfg = model.config();
        let (h, w) = (usize::from(cfg.grid_height), usize::from(cfg.grid_width));
        let bounds = svin_host::m4f::bounds(&model, h, w);
        let line = svin_host::m4f::summary(&format!("{label} {h}x{w}"), &bounds)
            .unwrap_or_else(|| panic!("{name}: svin_host::m4f has no costs for its shape"));
        for (doc, text) in &texts {
            if !text.contains(&line) {
                missing.push(format!("{doc} lacks: {line}"));
            }
        }
    }
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}
