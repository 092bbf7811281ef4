//! Golden vectors (DESIGN.md section 5) of a shipped model, computed by the
//! independent [`crate`] implementation and written in the golden format by svin-golden's
//! writer ([`GoldenFile::to_vec`]).
//!
//! Cases (every one on a held-out map, each for both backends):
//! - `demo-0`, `demo-1`, `demo-2`: held-out demonstrations as they are (goal and start).
//! - `corner-goal-tl`, `corner-goal-br`: goal in the grid corner (0, 0) / (H-1, W-1).
//! - `corner-free-goal`: goal on the passable cell nearest to corner (0, W-1).
//! - `edge-goal-top`, `edge-goal-left`: goal on the middle of the top / left edge.
//! - `crop-HxW`: the runtime grid smaller than the trained one and not square (a crop).
//! - `q16-saturation`: a map scaled by 1e5, which drives Q16.16 into saturation (the
//!   inputs no longer fit); the f32 case of the same input checks large-range f32.
//! - `border-beyond`, `border-goal`: border values (a tile of a long traverse, svin-core's
//!   "Border values"): a value ramp falling away from a virtual goal beyond the top-right
//!   corner, with the goal beyond the grid / on the demo's own goal ([`border_cases`]).
//!
//! Starts are the held-out demo's start (clamped into the grid for the crop).

use crate as reference;
use crate::{RefInput, RefModel};
use anyhow::{ensure, Context, Result};
use svin_golden::PlanRecord;
use svin_golden::{
    self as golden, Backend, GoldenCase, GoldenFile, GOLDEN_FORMAT_VERSION, GOLDEN_MAGIC,
    MAX_GOLDEN_CASES,
};
use svin_worlds::{Dataset, Demo};

/// Largest rollout length the golden format allows (`svin_golden` runner capacity).
pub const MAX_GOLDEN_ROLLOUT: usize = 512;

/// One golden input.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseInput {
    /// Label.
    pub name: String,
    /// Grid rows.
    pub height: usize,
    /// Grid columns.
    pub width: usize,
    /// Map layers.
    pub maps: Vec<f32>,
    /// Border values (svin-core `MapInput::with_border` order), if any.
    pub border: Option<Vec<f32>>,
    /// Goal; `None`: beyond the grid.
    pub goal: Option<(usize, usize)>,
    /// Rollout start.
    pub start: (usize, usize),
    /// Rollout limit.
    pub max_rollout: usize,
}

impl CaseInput {
    /// The inputs of a stored golden case.
    pub fn of_case(c: &GoldenCase<'_>) -> CaseInput {
        CaseInput {
            name: c.name.to_string(),
            height: usize::from(c.height),
            width: usize::from(c.width),
            maps: (0..c.maps.len() / 4).map(|j| c.map_value(j)).collect(),
            border: (!c.border.is_empty())
                .then(|| (0..c.border_len()).map(|j| c.border_value(j)).collect()),
            goal: c.goal.map(|(r, c)| (usize::from(r), usize::from(c))),
            start: (usize::from(c.start.0), usize::from(c.start.1)),
            max_rollout: usize::from(c.max_rollout),
        }
    }

    /// As a reference input.
    pub fn as_ref_input(&self) -> RefInput<'_> {
        RefInput {
            height: self.height,
            width: self.width,
            maps: &self.maps,
            border: self.border.as_deref(),
            goal: self.goal,
            start: self.start,
            max_rollout: self.max_rollout,
        }
    }
}

fn demo_at(data: &Dataset, frac_num: usize, frac_den: usize) -> &Demo {
    let n = data.test.len();
    &data.test[(n * frac_num / frac_den).min(n - 1)]
}

/// The golden inputs for a model trained on `data` (see the module docs).
pub fn select_cases(data: &Dataset) -> Result<Vec<CaseInput>> {
    ensure!(
        !data.test.is_empty(),
        "dataset has no held-out demonstrations"
    );
    let (h, w) = (data.meta.height, data.meta.width);
    let max_rollout = (4 * (h + w)).min(MAX_GOLDEN_ROLLOUT);
    let mk = |name: &str, d: &Demo, goal: (usize, usize)| CaseInput {
        name: name.to_string(),
        height: h,
        width: w,
        maps: data.maps[d.map].layers.clone(),
        border: None,
        goal: Some(goal),
        start: (d.path[0].0 as usize, d.path[0].1 as usize),
        max_rollout,
    };
    let goal_of = |d: &Demo| (d.goal.0 as usize, d.goal.1 as usize);
    let mut cases = Vec::new();
    for (i, (a, b)) in [(0, 3), (1, 3), (2, 3)].into_iter().enumerate() {
        let d = demo_at(data, a, b);
        cases.push(mk(&format!("demo-{i}"), d, goal_of(d)));
    }
    cases.push(mk("corner-goal-tl", demo_at(data, 1, 7), (0, 0)));
    cases.push(mk("corner-goal-br", demo_at(data, 2, 7), (h - 1, w - 1)));
    {
        let d = demo_at(data, 3, 7);
        let cost = &data.maps[d.map].cost;
        let mut best = (usize::MAX, (0, w - 1));
        for r in 0..h {
            for c in 0..w {
                let dist = r.max(w - 1 - c);
                if cost[r * w + c].is_finite() && dist < best.0 {
                    best = (dist, (r, c));
                }
            }
        }
        cases.push(mk("corner-free-goal", d, best.1));
    }
    cases.push(mk("edge-goal-top", demo_at(data, 4, 7), (0, w / 2)));
    cases.push(mk("edge-goal-left", demo_at(data, 5, 7), (h / 2, 0)));
    {
        let d = demo_at(data, 6, 7);
        let (ch, cw) = ((h * 5 / 8).max(1), (w * 7 / 8).max(1));
        let layers = &data.maps[d.map].layers;
        let nch = data.meta.map_channels.len();
        let mut maps = Vec::with_capacity(nch * ch * cw);
        for c in 0..nch {
            for r in 0..ch {
                let row = (c * h + r) * w;
                maps.extend_from_slice(&layers[row..row + cw]);
            }
        }
        let clamp = |(r, c): (u16, u16)| ((r as usize).min(ch - 1), (c as usize).min(cw - 1));
        cases.push(CaseInput {
            name: format!("crop-{ch}x{cw}"),
            height: ch,
            width: cw,
            maps,
            border: None,
            goal: Some(clamp(d.goal)),
            start: clamp(d.path[0]),
            max_rollout: (4 * (ch + cw)).min(MAX_GOLDEN_ROLLOUT),
        });
    }
    {
        let d = demo_at(data, 1, 2);
        let mut c = mk("q16-saturation", d, goal_of(d));
        for v in &mut c.maps {
            *v *= 1.0e5;
        }
        cases.push(c);
    }
    let base = cases[0].clone();
    cases.extend(border_cases(&base));
    Ok(cases)
}

/// The border values of the golden cases for an `h x w` grid: `-RAMP_PER_CELL * (octile
/// distance)` from each ring cell to a virtual goal at (-h, 2w) (beyond the top-right
/// corner), shifted so that the largest is 0, as a global plan's values look around one
/// tile.
pub fn ramp_border(h: usize, w: usize) -> Vec<f32> {
    let goal = (-(h as f64), 2.0 * w as f64);
    let octile = |r: f64, c: f64| {
        let (dr, dc) = ((r - goal.0).abs(), (c - goal.1).abs());
        dr.max(dc) + (std::f64::consts::SQRT_2 - 1.0) * dr.min(dc)
    };
    let d: Vec<f64> = svin_host::global::ring_cells(0, 0, h, w)
        .iter()
        .map(|&(r, c)| octile(r as f64, c as f64))
        .collect();
    let near = d.iter().copied().fold(f64::INFINITY, f64::min);
    d.iter()
        .map(|&x| (RAMP_PER_CELL * (near - x)) as f32)
        .collect()
}

/// Value lost per cell of distance in [`ramp_border`]: about twice the shipped terrain
/// models' typical |R| per step (3.9), so that the best route crosses the tile toward the
/// virtual goal instead of leaving it at the nearest edge.
pub const RAMP_PER_CELL: f64 = 8.0;

/// `border-beyond` (goal beyond the grid) and `border-goal` (the base case's goal kept)
/// on the base case's map with [`ramp_border`]; the start is the base case's.
pub fn border_cases(base: &CaseInput) -> Vec<CaseInput> {
    let border = Some(ramp_border(base.height, base.width));
    let beyond = CaseInput {
        name: "border-beyond".into(),
        border: border.clone(),
        goal: None,
        ..base.clone()
    };
    let with_goal = CaseInput {
        name: "border-goal".into(),
        border,
        ..base.clone()
    };
    vec![beyond, with_goal]
}

fn le_words(v: impl IntoIterator<Item = u32>) -> Vec<u8> {
    v.into_iter().flat_map(|x| x.to_le_bytes()).collect()
}

struct Owned {
    name: String,
    backend: Backend,
    input: CaseInput,
    maps: Vec<u8>,
    border: Vec<u8>,
    reward: Vec<u8>,
    value: Vec<u8>,
    policy: Vec<u8>,
    path: Vec<u8>,
    out: PlanRecord,
}

/// The reference outputs of every case on both backends, in file order
/// (each input's f32 case, then its Q16.16 case).
pub fn reference_outputs(
    model: &RefModel,
    cases: &[CaseInput],
) -> Result<Vec<(CaseInput, PlanRecord)>> {
    let mut out = Vec::new();
    for c in cases {
        for backend in [Backend::F32, Backend::Q16] {
            let o = reference::run_backend(backend, model, &c.as_ref_input())
                .with_context(|| format!("golden case {}", c.name))?;
            out.push((c.clone(), o));
        }
    }
    Ok(out)
}

/// Encodes the golden file of model `name` (`model_bytes` = its `.svin` bytes) from the
/// reference outputs of `cases`. Refuses a set without a saturating Q16.16 case.
pub fn golden_file(name: &str, model_bytes: &[u8], cases: &[CaseInput]) -> Result<Vec<u8>> {
    let model = RefModel::from_bytes(model_bytes)?;
    let runs = reference_outputs(&model, cases)?;
    ensure!(
        runs.len() <= MAX_GOLDEN_CASES,
        "{} golden cases, the format holds {MAX_GOLDEN_CASES}",
        runs.len()
    );
    ensure!(
        runs.iter().any(|(c, o)| o.backend == Backend::Q16
            && o.saturations > 0
            && c.name == "q16-saturation")
            || !cases.iter().any(|c| c.name == "q16-saturation"),
        "the q16-saturation case did not saturate"
    );
    let owned: Vec<Owned> = runs
        .into_iter()
        .map(|(input, out)| Owned {
            name: input.name.clone(),
            backend: out.backend,
            maps: le_words(input.maps.iter().map(|v| v.to_bits())),
            border: le_words(input.border.iter().flatten().map(|v| v.to_bits())),
            reward: le_words(out.reward.iter().copied()),
            value: le_words(out.value.iter().copied()),
            policy: out.policy.clone(),
            path: le_words(
                out.path
                    .iter()
                    .map(|&(r, c)| u32::from(r) | u32::from(c) << 16),
            ),
            input,
            out,
        })
        .collect();
    let mut file_cases = heapless::Vec::<GoldenCase<'_>, MAX_GOLDEN_CASES>::new();
    for o in &owned {
        let case = GoldenCase {
            name: &o.name,
            backend: o.backend,
            height: o.input.height as u16,
            width: o.input.width as u16,
            map_channels: (o.input.maps.len() / (o.input.height * o.input.width)) as u8,
            maps: &o.maps,
            border: &o.border,
            goal: o.input.goal.map(|(r, c)| (r as u16, c as u16)),
            start: (o.input.start.0 as u16, o.input.start.1 as u16),
            max_rollout: o.input.max_rollout as u16,
            reward: &o.reward,
            value: &o.value,
            policy: &o.policy,
            path: &o.path,
            outcome: o.out.outcome,
            saturations: o.out.saturations,
            digest: golden::digest(&o.out),
        };
        file_cases
            .push(case)
            .map_err(|_| anyhow::anyhow!("too many cases"))?;
    }
    let file = GoldenFile {
        magic: GOLDEN_MAGIC,
        version: GOLDEN_FORMAT_VERSION,
        model: name,
        model_crc: golden::file_crc(model_bytes),
        cases: file_cases,
    };
    let bytes = file.to_vec();
    GoldenFile::parse(&bytes)
        .map_err(|e| anyhow::anyhow!("written golden file does not parse back: {e}"))?;
    Ok(bytes)
}
