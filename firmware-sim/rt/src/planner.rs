//! The low-priority planner task's two jobs: every golden case (bit-identical outputs under
//! preemption) and replans of the rover's local map.
//!
//! A replan cuts a [`WINDOW`]x[`WINDOW`] local map out of one of the terrain model's 64x64
//! golden tiles (real terrain: the tiles come from the held-out data set), the window moving
//! a few cells per map like a rover's, and plans it with the one-shot [`Workspace::plan`]:
//! reward net, all k value-iteration sweeps, policy map, then a rollout. Replans alternate
//! the f32 and Q16.16 backends (the caller picks).

use svin_core::{Cell, MapInput, Model, PlanOptions, RolloutOutcome, Scalar, Workspace};
use svin_ffi::kinds::{TerrainF32, TerrainQ16, TERRAIN_LINES};
use svin_golden::{self as golden, GoldenFile, GoldenRunner};

use crate::control::Waypoint;
use crate::hw;
use crate::out::Out;
use crate::stack::{self, Painted};

/// Side of the local map a replan plans on (cells).
pub const WINDOW: usize = 32;

/// Largest number of map layers the replan buffer holds.
const MAX_LAYERS: usize = 4;

/// Cells of the rollout path kept.
const MAX_PATH: usize = 256;

/// Bytes painted below the planner's stack pointer before each job: far more than a plan
/// uses; [`stack::used_below`] says when it was not.
const PAINT: usize = 32 * 1024;

/// What one planner task run does.
#[derive(Clone, Copy, Debug)]
pub enum Job {
    /// Run every embedded golden case.
    Golden,
    /// Replan the map of this sequence number.
    Replan(u32),
}

/// Buffers of the planner task (static, owned by the task).
pub struct Planner {
    /// Workspaces of the replans.
    pub f32_ws: TerrainF32,
    /// Workspace of the Q16.16 replans.
    pub q16_ws: TerrainQ16,
    /// Golden-case runner (both backends' workspaces, map buffer, path).
    pub runner: GoldenRunner,
    /// The local map of the current replan.
    pub window: [f32; MAX_LAYERS * WINDOW * WINDOW],
    /// Rollout path of the current replan.
    pub path: heapless::Vec<Cell, MAX_PATH>,
    /// Deepest stack use of any job so far (bytes below the task's stack pointer).
    pub stack_high_water: usize,
    /// A job's stack went below its painted range (the high-water mark is then a floor).
    pub stack_overflowed_paint: bool,
}

impl Planner {
    /// Zeroed buffers.
    pub const fn new() -> Self {
        Self {
            f32_ws: Workspace::new(),
            q16_ws: Workspace::new(),
            runner: GoldenRunner::new(),
            window: [0.0; MAX_LAYERS * WINDOW * WINDOW],
            path: heapless::Vec::new(),
            stack_high_water: 0,
            stack_overflowed_paint: false,
        }
    }

    /// Paints the stack for one measured step; returns (base, painted).
    fn begin() -> (usize, Painted) {
        let painted = stack::paint(PAINT);
        (stack::sp(), painted)
    }

    /// Ends a measured step; returns its stack bytes.
    fn end(&mut self, (base, painted): (usize, Painted)) -> usize {
        match stack::used_below(base, painted) {
            Some(used) => {
                self.stack_high_water = self.stack_high_water.max(used);
                used
            }
            None => {
                self.stack_overflowed_paint = true;
                PAINT
            }
        }
    }
}

/// The terrain model and its 64x64 tiles (the maps of its golden cases).
pub struct Terrain {
    /// The model replans use.
    pub model: Model<'static>,
    /// Map layers of each tile, `C*64*64` f32 little-endian.
    pub tiles: heapless::Vec<&'static [u8], { svin_golden::MAX_GOLDEN_CASES }>,
}

/// Tile side.
const TILE: usize = 64;

impl Terrain {
    /// The model named `name` among `embedded` and its golden cases' 64x64 maps; `None` when
    /// it is missing or unreadable.
    pub fn load(
        embedded: &'static [(&'static str, &'static [u8], &'static [u8])],
        name: &str,
    ) -> Option<Self> {
        let &(_, model_bytes, golden_bytes) = embedded.iter().find(|e| e.0 == name)?;
        let model = Model::parse(model_bytes).ok()?;
        let file = GoldenFile::parse(golden_bytes).ok()?;
        let layers = model.map_channels();
        let mut tiles = heapless::Vec::new();
        for case in file.cases.iter() {
            let whole = usize::from(case.height) == TILE && usize::from(case.width) == TILE;
            if whole && case.maps.len() == layers * TILE * TILE * 4 && !tiles.contains(&case.maps) {
                tiles.push(case.maps).ok()?;
            }
        }
        (!tiles.is_empty() && layers <= MAX_LAYERS).then_some(Self { model, tiles })
    }
}

/// Result of one replan.
pub struct Replan {
    /// Tile the window was cut from.
    pub tile: usize,
    /// Window's top-left cell in the tile.
    pub origin: (usize, usize),
    /// Backend name.
    pub backend: &'static str,
    /// Plan + rollout time (TIMER0 ticks, preemption included).
    pub ticks: u32,
    /// Rollout outcome; `None` when the planner refused the input.
    pub outcome: Option<RolloutOutcome>,
    /// Cells of the rollout path.
    pub path: usize,
    /// Stack bytes of the plan and rollout.
    pub stack: usize,
    /// Where the route heads.
    pub waypoint: Waypoint,
}

/// Cuts map `seq`'s window out of its tile into `buf`; returns (tile, origin).
fn cut_window(terrain: &Terrain, seq: u32, buf: &mut [f32]) -> (usize, (usize, usize)) {
    let tile = seq as usize % terrain.tiles.len();
    let span = TILE - WINDOW;
    // The window drifts diagonally by 5 and 3 cells per map, bouncing inside the tile.
    let bounce = |x: usize| {
        let x = x % (2 * span);
        if x > span {
            2 * span - x
        } else {
            x
        }
    };
    let origin = (bounce(seq as usize * 5), bounce(seq as usize * 3));
    let bytes = terrain.tiles[tile];
    let layers = terrain.model.map_channels();
    for ch in 0..layers {
        for r in 0..WINDOW {
            for c in 0..WINDOW {
                let at = ((ch * TILE + origin.0 + r) * TILE + origin.1 + c) * 4;
                let v = bytes
                    .get(at..at + 4)
                    .map_or(0.0, |b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                if let Some(d) = buf.get_mut((ch * WINDOW + r) * WINDOW + c) {
                    *d = v;
                }
            }
        }
    }
    (tile, origin)
}

/// Plans `map` to `goal` on `ws` and rolls out from `start`.
fn plan_on<S: Scalar, const H: usize, const W: usize>(
    ws: &mut Workspace<S, H, W, TERRAIN_LINES>,
    model: &Model<'_>,
    map: &MapInput<'_>,
    (start, goal): (Cell, Cell),
    path: &mut heapless::Vec<Cell, MAX_PATH>,
) -> Option<RolloutOutcome> {
    ws.plan(model, map, goal, &PlanOptions::default()).ok()?;
    ws.policy().rollout(start, MAX_PATH, path).ok()
}

/// Replans map `seq` on the f32 backend (`f32_backend`) or Q16.16: the rover sits at one
/// corner of its window and heads for the opposite one (the corner pair turns with each map).
pub fn replan(p: &mut Planner, terrain: &Terrain, seq: u32, f32_backend: bool) -> Replan {
    let layers = terrain.model.map_channels();
    let (tile, origin) = cut_window(terrain, seq, &mut p.window);
    let far = (WINDOW - 1) as u16;
    let corners = [(far, 0), (far, far), (0, far), (0, 0)];
    let (s, g) = (corners[seq as usize % 4], corners[(seq as usize + 2) % 4]);
    let (start, goal) = (Cell::new(s.0, s.1), Cell::new(g.0, g.1));
    let map = MapInput::new(WINDOW, WINDOW, &p.window[..layers * WINDOW * WINDOW]);
    let mark = Planner::begin();
    let t0 = hw::now();
    let outcome = if f32_backend {
        plan_on(
            &mut p.f32_ws,
            &terrain.model,
            &map,
            (start, goal),
            &mut p.path,
        )
    } else {
        plan_on(
            &mut p.q16_ws,
            &terrain.model,
            &map,
            (start, goal),
            &mut p.path,
        )
    };
    let ticks = hw::now().wrapping_sub(t0);
    let stack = p.end(mark);
    let ahead = p
        .path
        .get(4.min(p.path.len().saturating_sub(1)))
        .copied()
        .unwrap_or(start);
    Replan {
        tile,
        origin,
        backend: if f32_backend { "f32" } else { "q16" },
        ticks,
        outcome,
        path: p.path.len(),
        stack,
        waypoint: Waypoint {
            drow: f32::from(ahead.row) - f32::from(start.row),
            dcol: f32::from(ahead.col) - f32::from(start.col),
        },
    }
}

/// Runs every case of every embedded golden file with svin-golden's runner, as the parity
/// firmware does, printing its records; returns (cases, matched).
pub fn golden_cases(
    p: &mut Planner,
    out: &mut Out,
    embedded: &[(&str, &[u8], &[u8])],
) -> (usize, usize) {
    let (mut total, mut matched) = (0, 0);
    for &(name, model_bytes, golden_bytes) in embedded {
        out.line(format_args!(
            "model {name} model_bytes {} golden_bytes {}",
            model_bytes.len(),
            golden_bytes.len()
        ));
        let (file, model) = match (GoldenFile::parse(golden_bytes), Model::parse(model_bytes)) {
            (Ok(f), Ok(m)) if f.model == name && f.model_crc == golden::file_crc(model_bytes) => {
                (f, m)
            }
            _ => {
                out.line(format_args!(
                    "error {name}: unreadable, stale or another model's golden file"
                ));
                total += 1;
                continue;
            }
        };
        out.line(format_args!("cases {name} {}", file.cases.len()));
        for (i, case) in file.cases.iter().enumerate() {
            total += 1;
            let backend = case.backend.name();
            let mark = Planner::begin();
            let t0 = hw::now();
            let result = p.runner.run(&model, case);
            let ticks = hw::now().wrapping_sub(t0);
            let verdict = result.map(|o| (golden::digest(&o), golden::compare(case, &o)));
            let stack = p.end(mark);
            match verdict {
                Ok((digest, verdict)) => {
                    let ok = verdict.is_ok();
                    matched += usize::from(ok);
                    out.line(format_args!(
                        "case {i} {backend} digest {digest:016x} {}",
                        if ok { "ok" } else { "MISMATCH" }
                    ));
                    out.line(format_args!(
                        "measure {name} {i} {backend} ticks {ticks} stack_bytes {stack}"
                    ));
                }
                Err(e) => {
                    out.line(format_args!(
                        "case {i} {backend} digest 0000000000000000 MISMATCH"
                    ));
                    out.line(format_args!("error {name} case {i} ({}): {e}", case.name));
                }
            }
        }
    }
    (total, matched)
}
