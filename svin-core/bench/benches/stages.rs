//! Per-stage host cost of one 64x64 plan with the shipped terrain models (the split that
//! `firmware-sim -- qemu` prints for the Cortex-M4F): wall time of the reward net, of value
//! iteration and of the rest, the median of several plans, per MAC and per cell-iteration.
//! Run: `cargo bench -p svin-core-bench --bench stages`.
use std::hint::black_box;
use std::time::{Duration, Instant};
use svin_core::{
    Cell, MapInput, Model, PlanOptions, PlanStage, Scalar, StageClock, Workspace, I16F16,
};

/// The shipped terrain configuration (svin-ffi's `TerrainF32` / `TerrainQ16`): 119 line rows.
type TerrainF32 = Workspace<f32, 64, 64, 119>;
type TerrainQ16 = Workspace<I16F16, 64, 64, 119>;

const H: usize = 64;
const W: usize = 64;
const RUNS: usize = 9;

/// Reads the time at each stage mark.
struct Wall([Instant; 4]);

impl StageClock for Wall {
    fn mark(&mut self, stage_done: PlanStage) {
        if let Some(t) = self.0.get_mut(stage_done as usize) {
            *t = Instant::now();
        }
    }
}

/// A smooth two-layer 64x64 map (orbital image, elevation), row-major per layer.
fn terrain_map() -> Vec<f32> {
    let image = (0..H * W).map(|i| {
        let (r, c) = ((i / W) as f32, (i % W) as f32);
        0.5 + 0.4 * ((r * 0.21).sin() * (c * 0.17).cos())
    });
    let elevation = (0..H * W).map(|i| {
        let (r, c) = ((i / W) as f32, (i % W) as f32);
        ((r - 32.0) * 0.05).powi(2) - ((c - 20.0) * 0.04).powi(2)
    });
    image.chain(elevation).collect()
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn stages<S: Scalar, const L: usize>(name: &str, bytes: &[u8], ws: &mut Workspace<S, H, W, L>) {
    let model = Model::parse_for(bytes, Workspace::<S, H, W, L>::CAPACITY).expect("shipped model");
    let map = terrain_map();
    let input = MapInput::new(H, W, &map);
    let (mut net, mut vi, mut rest) = (vec![], vec![], vec![]);
    for run in 0..=RUNS {
        let t0 = Instant::now();
        let mut clock = Wall([t0; 4]);
        let rep = ws.plan_timed(
            &model,
            &input,
            Cell::new(40, 50),
            &PlanOptions::default(),
            &mut clock,
        );
        let t1 = Instant::now();
        black_box(rep.expect("plan"));
        if run > 0 {
            let [checked, reward, value, _] = clock.0;
            net.push(reward - checked);
            vi.push(value - reward);
            rest.push((t1 - t0) - (value - checked));
        }
    }
    let cells = (H * W) as f64;
    let macs = cells * model.macs_per_cell() as f64;
    let cell_iterations = cells * f64::from(model.config().iterations);
    let (net, vi, rest) = (median(net), median(vi), median(rest));
    println!(
        "stages {name} {}: net {:.2} ms ({:.2} ns per MAC), vi {:.2} ms ({:.1} ns per cell-iteration), rest {:.2} ms",
        S::NAME,
        net.as_secs_f64() * 1e3,
        net.as_secs_f64() * 1e9 / macs,
        vi.as_secs_f64() * 1e3,
        vi.as_secs_f64() * 1e9 / cell_iterations,
        rest.as_secs_f64() * 1e3,
    );
}

fn main() {
    let mut f32_ws = Box::new(TerrainF32::new());
    let mut q16_ws = Box::new(TerrainQ16::new());
    for (name, bytes) in [
        (
            "terrain-svin",
            &include_bytes!("../../../weights/terrain-svin.svin")[..],
        ),
        (
            "terrain-vin",
            &include_bytes!("../../../weights/terrain-vin.svin")[..],
        ),
    ] {
        stages(name, bytes, &mut *f32_ws);
        stages(name, bytes, &mut *q16_ws);
    }
}
