//! Adversarial plans for the worst-case bound: inputs made to drive each kernel down its
//! slowest path (Q16.16 saturation, all-equal and extreme rewards, goals in corners and on
//! borders, border values, a goal beyond the grid), on the model's largest grid and on small
//! ones, each planned one step per slice on both backends. Prints one `adversarial` record per
//! plan (the fields of [`StepTicks::print`]); a refused plan (f32 overflow) prints its error.

use svin_core::{Cell, Goal, MapInput, Model, PlanOptions, PlanProgress, Scalar, Workspace};
use svin_ffi::kinds::{TerrainF32, TerrainQ16};

use crate::steps::StepClock;
use crate::Out;

/// Map layers of the largest grid (4 layers of 64x64) and its border values.
static mut MAPS: [f32; 4 * 64 * 64] = [0.0; 4 * 64 * 64];
static mut BORDER: [f32; 2 * (64 + 64) + 4] = [0.0; 2 * (64 + 64) + 4];
static mut WS_F32: TerrainF32 = TerrainF32::new();
static mut WS_Q16: TerrainQ16 = TerrainQ16::new();

/// The largest finite value a map may hold: far beyond the Q16.16 range.
const HUGE: f32 = 3.0e38;

/// The inputs: (name, map value at (layer, row, col) of an h x w grid, border value at
/// index i or none, goal).
type MapFn = fn(usize, usize, usize, (usize, usize)) -> f32;
type BorderFn = Option<fn(usize) -> f32>;
type GoalFn = fn(usize, usize) -> Goal;

const CASES: [(&str, MapFn, BorderFn, GoalFn); 15] = [
    (
        "scaled-1e5",
        |l, r, c, g| wavy(l, r, c, g) * 1.0e5,
        None,
        center,
    ),
    (
        "obstacles-1e5",
        |l, r, c, g| if wavy(l, r, c, g) > 0.6 { 1.0e5 } else { 0.0 },
        None,
        top_left,
    ),
    ("one-saturated-cell", one_huge, None, bottom_right),
    ("saturated-column", huge_column, None, bottom_right),
    (
        "one-saturated-cell-border",
        one_huge,
        Some(|i| -(i as f32) * 0.5),
        top_edge,
    ),
    ("all-zero", |_, _, _, _| 0.0, None, center),
    ("all-equal-high", |_, _, _, _| 1.0e4, None, top_left),
    ("all-equal-low", |_, _, _, _| -1.0e4, None, bottom_right),
    (
        "saturating",
        |l, r, c, _| alt(l + r + c) * HUGE,
        None,
        top_left,
    ),
    (
        "q16-range-edge",
        |l, r, c, _| alt(l * 7 + r + c) * 32767.99,
        None,
        top_edge,
    ),
    ("sparse-extreme", sparse, None, left_edge),
    (
        "checker-1e3",
        |l, r, c, _| alt(l + r + c) * 1.0e3,
        None,
        bottom_right,
    ),
    ("terrain-like", wavy, None, center),
    (
        "border-extreme-beyond",
        wavy,
        Some(|i| alt(i) * 1.0e4),
        |_, _| Goal::Beyond,
    ),
    ("border-equal-corner", sparse, Some(|_| 0.0), top_left),
];

fn alt(i: usize) -> f32 {
    if i.is_multiple_of(2) {
        1.0
    } else {
        -1.0
    }
}

fn sparse(l: usize, r: usize, c: usize, _: (usize, usize)) -> f32 {
    if (r * 13 + c * 7 + l).is_multiple_of(17) {
        alt(r + c) * HUGE
    } else {
        wavy(l, r, c, (0, 0))
    }
}

/// One cell far beyond the Q16.16 range in an ordinary map: every Q16.16 sweep must count
/// saturations (no bound proves it cannot), yet the values keep changing for all k sweeps.
fn one_huge(l: usize, r: usize, c: usize, (h, w): (usize, usize)) -> f32 {
    if l == 0 && r == h / 3 && c == w / 3 {
        HUGE
    } else {
        wavy(l, r, c, (h, w))
    }
}

/// One cell of every row far beyond the Q16.16 range: every row of every Q16.16 net layer
/// then sums in i64 (its input rows are not proven small), as on a saturated map, yet the
/// values away from the column keep changing for all k sweeps, which take the counting
/// path: the slowest net and the slowest value iteration in one plan.
fn huge_column(l: usize, r: usize, c: usize, (h, w): (usize, usize)) -> f32 {
    if l == 0 && c == w / 3 {
        HUGE
    } else {
        wavy(l, r, c, (h, w))
    }
}

fn wavy(l: usize, r: usize, c: usize, _: (usize, usize)) -> f32 {
    let x = ((r * 31 + c * 17 + l * 5) % 97) as f32 / 97.0;
    x * x
}

fn center(h: usize, w: usize) -> Goal {
    Goal::Cell(Cell::new((h / 2) as u16, (w / 2) as u16))
}
fn top_left(_: usize, _: usize) -> Goal {
    Goal::Cell(Cell::new(0, 0))
}
fn bottom_right(h: usize, w: usize) -> Goal {
    Goal::Cell(Cell::new((h - 1) as u16, (w - 1) as u16))
}
fn top_edge(_: usize, w: usize) -> Goal {
    Goal::Cell(Cell::new(0, (w / 2) as u16))
}
fn left_edge(h: usize, _: usize) -> Goal {
    Goal::Cell(Cell::new((h / 2) as u16, 0))
}

/// Plans every adversarial case of `model` on its own grid and on small grids, both
/// backends; prints the records.
pub fn run_model(out: &mut Out, name: &str, model: &Model<'_>) {
    let cfg = model.config();
    let (gh, gw) = (usize::from(cfg.grid_height), usize::from(cfg.grid_width));
    // SAFETY: single-threaded firmware; these statics are only used here, one borrow each.
    let (maps, border, f32_ws, q16_ws) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(MAPS),
            &mut *core::ptr::addr_of_mut!(BORDER),
            &mut *core::ptr::addr_of_mut!(WS_F32),
            &mut *core::ptr::addr_of_mut!(WS_Q16),
        )
    };
    for (h, w) in [(gh, gw), (1, 1), (2, 3), (8, 8), (gh / 2, gw)] {
        let (h, w) = (h.clamp(1, 64), w.clamp(1, 64));
        let n = model.map_channels() * h * w;
        for (case, map_fn, border_fn, goal_fn) in CASES {
            let Some(layers) = maps.get_mut(..n) else {
                return;
            };
            for (i, v) in layers.iter_mut().enumerate() {
                *v = map_fn(i / (h * w), i / w % h, i % w, (h, w));
            }
            let mut map = MapInput::new(h, w, layers);
            let blen = svin_core::border_len(h, w);
            if let (Some(f), Some(b)) = (border_fn, border.get_mut(..blen)) {
                for (i, v) in b.iter_mut().enumerate() {
                    *v = f(i);
                }
                map = map.with_border(b);
            }
            let goal = goal_fn(h, w);
            let key = (name, case, h, w);
            plan(out, key, "f32", model, &map, goal, f32_ws);
            plan(out, key, "q16", model, &map, goal, q16_ws);
        }
    }
}

/// One adversarial plan, one step per slice.
fn plan<S: Scalar, const H: usize, const W: usize, const L: usize>(
    out: &mut Out,
    (name, case, h, w): (&str, &str, usize, usize),
    backend: &str,
    model: &Model<'_>,
    map: &MapInput<'_>,
    goal: Goal,
    ws: &mut Workspace<S, H, W, L>,
) {
    let net_steps = (model.layers().len() * h + h) as u32;
    let border = u8::from(map.border.is_some());
    let mut clock = StepClock::start(net_steps);
    let result = (|| {
        let mut p = ws.plan_begin(model, map, goal, &PlanOptions::default())?;
        clock.slice(&p);
        while !p.is_done() {
            p = ws.plan_advance(model, map, 1)?;
            clock.slice(&p);
        }
        Ok::<PlanProgress, svin_core::PlanError>(p)
    })();
    match result {
        Ok(p) => {
            let sat = p.report.map_or(0, |r| r.saturations);
            let mut verdict = heapless::String::<24>::new();
            let _ = core::fmt::Write::write_fmt(&mut verdict, format_args!("saturations {sat}"));
            let key = format_args!("adversarial {name} {backend} {case} {h} {w} {border}");
            clock.t.print(out, key, &verdict);
        }
        Err(e) => out.line(format_args!(
            "adversarial {name} {backend} {case} {h} {w} {border} refused {e}"
        )),
    }
}
