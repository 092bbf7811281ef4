//! The check of the committed worst-case table ([`svin_host::m4f`]) against a QEMU run: its
//! bound must hold on every plan and step the run measured, and its whole-plan bound on the
//! model's grid must be within [`WITHIN`] of the worst plan measured there (else the table is
//! stale: `firmware-sim -- qemu --write-costs svin-host/src/m4f/costs.rs` writes it again).

use std::fmt::Write as _;

use svin_core::Model;

use super::slices::{check_all, plan_bound, SliceRecord};

/// The most the table's whole-plan bound may exceed the worst plan measured: 10%.
pub const WITHIN: f64 = 0.10;

/// The table's check of one model and backend.
pub struct TableCheck {
    /// Its lines.
    pub text: String,
    /// Nothing above the bound, and the bound within [`WITHIN`] (true when the table lacks
    /// the shape).
    pub ok: bool,
    /// The table has no costs for the model's shape.
    pub missing: bool,
}

/// Checks the table's costs of `model`'s shape on `backend` against `recs`.
pub fn check(
    recs: &[&SliceRecord],
    model: &Model<'_>,
    (name, backend, full): (&str, &'static str, (usize, usize)),
    f: f64,
) -> TableCheck {
    let mut text = String::new();
    let Some(t) = svin_host::m4f::costs(model, backend) else {
        let _ = writeln!(
            text,
            "table {name} {backend}: no costs in svin_host::m4f for `{}`",
            svin_host::m4f::shape(model)
        );
        return TableCheck {
            text,
            ok: true,
            missing: true,
        };
    };
    let checked = check_all(recs, model, full, (&t.plan, &t.step), f);
    for line in &checked.above {
        let _ = writeln!(text, "ABOVE TABLE BOUND {name} {backend} {line}");
    }
    let bound = plan_bound(model, backend, full, false).plan_cost(&t.plan) as f64;
    let within = checked.worst * (1.0 + WITHIN) >= 1.0;
    let _ =
        writeln!(
        text,
        "table {name} {backend}: plan <= {bound:.4e} instr on {}x{} (svin_host::m4f, {}% margin); \
         worst measured {:.1}% of it{}; {} plans checked, {} above",
        full.0,
        full.1,
        svin_host::m4f::MARGIN_PERCENT,
        checked.worst * 100.0,
        if within { "" } else { ", MORE THAN 10% BELOW: stale table" },
        recs.len(),
        checked.above.len()
    );
    TableCheck {
        text,
        ok: checked.above.is_empty() && within,
        missing: false,
    }
}
