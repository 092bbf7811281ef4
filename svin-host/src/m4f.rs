//! The worst case of a plan on the Cortex-M4F for every input: the per-trip costs
//! ([`StepCosts`]) that `firmware-sim -- qemu` fits under QEMU for each shipped model shape
//! and backend, and the instruction bounds they give with the exact trip counts of
//! [`Model::plan_bound`].
//!
//! The table is `m4f/costs.rs`, written by `firmware-sim -- qemu --write-costs` (the fitted
//! costs plus [`MARGIN_PERCENT`] for the build-to-build spread of the firmware's instruction
//! counts); the firmware-sim test `parity_qemu` fails when a plan or step it measures is
//! above the table's bound, or the table's whole-plan bound is more than 10% above the worst
//! plan measured (a stale table). The model cards, the C header and the docs state its
//! bounds.

use svin_core::model::{Activation, UpdateRule};
use svin_core::{Model, PlanBound, Scalar, StepCosts, I16F16};

#[rustfmt::skip]
mod costs;

/// The margin the table adds to the fitted costs, in percent: a build of other code moves
/// the firmware's Q16.16 instruction counts by up to about 4% (firmware-sim README,
/// "Reproducible images"), so the bound must hold on such builds too.
pub const MARGIN_PERCENT: u64 = 4;

/// The per-trip costs of one model shape and backend on the Cortex-M4F, in thousandths of
/// an instruction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Costs {
    /// The shape they were fitted on ([`shape`]).
    pub shape: &'static str,
    /// `f32` or `q16`.
    pub backend: &'static str,
    /// Costs of whole plans ([`PlanBound::plan_cost`]).
    pub plan: StepCosts,
    /// Costs of the slowest single steps ([`PlanBound::step_costs`]).
    pub step: StepCosts,
}

/// The table: every shipped model shape on both backends.
pub const COSTS: &[Costs] = costs::COSTS;

/// What a plan's cost depends on besides the grid: the update rule and the reward net's
/// layers (`soft conv5x5(3->16)+ReLU conv3x3(16->16)+ReLU ...`), never its weights' values
/// (the adversarial inputs drive each kernel down its slowest path whatever the weights).
pub fn shape(model: &Model<'_>) -> String {
    let update = match model.config().update {
        UpdateRule::Soft => "soft",
        UpdateRule::Hard => "hard",
    };
    let mut s = update.to_string();
    for l in model.layers() {
        let act = match l.activation {
            Activation::Relu => "+ReLU",
            Activation::Identity => "",
        };
        let k = l.kernel;
        s += &format!(" conv{k}x{k}({}->{}){act}", l.in_channels, l.out_channels);
    }
    s
}

/// The table's costs of `model`'s shape on `backend` (`f32` or `q16`), if it has them.
pub fn costs(model: &Model<'_>, backend: &str) -> Option<&'static Costs> {
    let s = shape(model);
    COSTS.iter().find(|c| c.shape == s && c.backend == backend)
}

/// The worst case of a plan on one grid and backend: trip counts, and with the table's costs
/// the Cortex-M4F instruction bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bound {
    /// `f32` or `q16`.
    pub backend: &'static str,
    /// Trip counts without border values.
    pub trips: PlanBound,
    /// Instructions: (plan, plan with border values, a one-step slice, each kind of step:
    /// begin, net row step, prepare, sweep, policy), `None` for a shape the table lacks.
    pub m4f: Option<(u64, u64, u64, [u64; 5])>,
}

/// The worst case of a plan of `model` on an `height x width` grid on both backends, f32
/// first.
pub fn bounds(model: &Model<'_>, height: usize, width: usize) -> [Bound; 2] {
    [
        bound::<f32>(model, "f32", (height, width)),
        bound::<I16F16>(model, "q16", (height, width)),
    ]
}

fn bound<S: Scalar>(model: &Model<'_>, backend: &'static str, (h, w): (usize, usize)) -> Bound {
    let trips = model.plan_bound::<S>(h, w, false);
    let bordered = model.plan_bound::<S>(h, w, true);
    let m4f = costs(model, backend).map(|c| {
        (
            trips.plan_cost(&c.plan),
            bordered.plan_cost(&c.plan),
            bordered.slice_cost(&c.step, 1),
            bordered.step_costs(&c.step),
        )
    });
    Bound {
        backend,
        trips,
        m4f,
    }
}

/// The one line the docs (the C header, svin-core's README, `weights/RESULTS.md`) state for
/// a model, `label` its name: `terrain SVIN 64x64: plan <= 1.744e8 / 4.067e8, one step <=
/// 1 361 007 / 3 818 262 (net row .., sweep .., policy ..)`, f32 / Q16.16, a plan with
/// border values (the larger); `None` for a shape the table lacks.
pub fn summary(label: &str, [f, q]: &[Bound; 2]) -> Option<String> {
    let (f, q) = (f.m4f?, q.m4f?);
    let pair = |a: u64, b: u64| format!("{} / {}", grouped(a), grouped(b));
    Some(format!(
        "{label}: plan <= {:.3e} / {:.3e}, one step <= {} (net row {}, sweep {}, policy {})",
        f.1 as f64,
        q.1 as f64,
        pair(f.2, q.2),
        pair(f.3[1], q.3[1]),
        pair(f.3[3], q.3[3]),
        pair(f.3[4], q.3[4]),
    ))
}

/// `1361007` as `1 361 007`.
pub fn grouped(v: u64) -> String {
    let digits = v.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// `costs` plus [`MARGIN_PERCENT`], rounded up: what the table holds for fitted costs.
pub fn with_margin(c: &StepCosts) -> StepCosts {
    let m = |v: u64| (v * (100 + MARGIN_PERCENT)).div_ceil(100);
    let t = |(a, b, c): (u64, u64, u64)| (m(a), m(b), m(c));
    StepCosts {
        begin: t(c.begin),
        net: t(c.net),
        net_column: m(c.net_column),
        prepare: t(c.prepare),
        sweep: t(c.sweep),
        policy: t(c.policy),
    }
}

/// The source of `m4f/costs.rs` for `costs` (what `firmware-sim -- qemu --write-costs`
/// writes).
pub fn table_source(costs: &[(String, &str, StepCosts, StepCosts)]) -> String {
    let mut s = String::from(
        "//! Generated by `cargo run --release -p firmware-sim -- qemu --write-costs \
         svin-host/src/m4f/costs.rs`: the per-trip costs fitted on the Cortex-M4F under \
         QEMU, plus the margin (`super::MARGIN_PERCENT`). Do not edit.\n\n\
         use super::Costs;\nuse svin_core::StepCosts;\n\npub const COSTS: &[Costs] = &[\n",
    );
    for (shape, backend, plan, step) in costs {
        s += &format!(
            "    Costs {{\n        shape: {shape:?},\n        backend: {backend:?},\n        \
             plan: {plan:?},\n        step: {step:?},\n    }},\n"
        );
    }
    s += "];\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_rounds_up_and_table_source_lists_every_entry() {
        let c = StepCosts {
            begin: (100, 1, 0),
            net: (25, 50, 2160),
            net_column: 7000,
            prepare: (0, 0, 0),
            sweep: (1, 2, 3),
            policy: (4, 5, 6),
        };
        let m = with_margin(&c);
        assert_eq!(
            (m.begin, m.net, m.net_column),
            ((104, 2, 0), (26, 52, 2247), 7280)
        );
        let src = table_source(&[("soft conv1x1(2->1)".into(), "f32", c, m)]);
        assert!(src.contains("shape: \"soft conv1x1(2->1)\""), "{src}");
        assert!(src.contains("net_column: 7280"), "{src}");
        assert_eq!(
            (grouped(1361007), grouped(999), grouped(1000)),
            ("1 361 007".into(), "999".into(), "1 000".into())
        );
    }

    #[test]
    fn shapes_without_costs_have_trip_counts_only() {
        let bytes = svin_testkit::synthetic_model(8, 16);
        let model = Model::parse(&bytes).unwrap();
        assert_eq!(shape(&model), "soft conv1x1(2->1)");
        let [f, q] = bounds(&model, 8, 8);
        assert_eq!((f.backend, q.backend), ("f32", "q16"));
        assert_eq!((f.m4f, f.trips.net_steps), (None, 16));
        assert_eq!(summary("x", &[f, q]), None);
    }
}
