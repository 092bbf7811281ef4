//! Value-map sources for the loop: svin-core (Q16.16 or f32) on a shipped model file, or
//! svin-train's float model (reward net + value iteration in f32, as trained).

use anyhow::{bail, Context, Result};
use std::time::Instant;
use svin_core::model::{MapChannel, ModelFile, UpdateRule, MODEL_CRC};
use svin_core::{Cell, MapInput, Model, PlanOptions, Scalar, Workspace, BENCH_LINES, I16F16};
use svin_train::model::FloatModel;

/// Largest tile the svin-core backends accept (the workspace capacity).
pub const MAX_TILE: usize = 64;

/// svin-core workspace used by the simulator: 64x64 grids, line buffer of the benchmark net
/// (enough for any net of up to 224 line rows).
pub type SimWorkspace<S> = Workspace<S, MAX_TILE, MAX_TILE, BENCH_LINES>;

/// Which svin-core arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arith {
    /// Q16.16 fixed point.
    Q16,
    /// f32.
    F32,
}

/// Everything a replan's value computation reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlanStats {
    /// Value-iteration updates run.
    pub iterations: u32,
    /// Cell updates (`iterations * tile cells`).
    pub cell_updates: u64,
    /// Wall time of the reward net + value iteration (seconds).
    pub seconds: f64,
    /// Q16.16 saturations (0 for f32 and float).
    pub saturations: u32,
}

/// Model parameters the loop needs, whatever the source.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// Tile rows and columns (the grid the model was trained for).
    pub grid: (usize, usize),
    /// Map input channels in order.
    pub channels: Vec<MapChannel>,
    /// Value-iteration updates per plan.
    pub k: usize,
    /// Soft or hard update.
    pub update: UpdateRule,
    /// Step weights l_a.
    pub step_weights: [f32; 9],
}

/// A loaded, validated model.
pub enum Source {
    /// A model file run by svin-core.
    Core {
        /// The file's bytes (the parsed model borrows them on each use).
        bytes: Vec<u8>,
        /// Arithmetic.
        arith: Arith,
    },
    /// A float model run by svin-train's forward pass.
    Float(Box<FloatModel>),
}

/// Checks that a model's inputs are something the terrain world can provide.
fn check_channels(channels: &[MapChannel], what: &str) -> Result<()> {
    if channels.is_empty() {
        bail!("{what}: the model reads no map layers");
    }
    if let Some(c) = channels.iter().find(|c| **c == MapChannel::Obstacle) {
        bail!("{what}: the model reads a {c:?} layer (a grid-world model?); the terrain simulator provides OrbitalImage and Elevation");
    }
    Ok(())
}

impl Source {
    /// Parses and validates a model file for svin-core; `name` is used in errors.
    pub fn core(bytes: Vec<u8>, arith: Arith, name: &str) -> Result<Source> {
        {
            let m = Model::parse(&bytes)
                .map_err(|e| anyhow::anyhow!("{name}: not a valid model file: {e}"))?;
            m.check_capacity(SimWorkspace::<f32>::CAPACITY)
                .map_err(|e| anyhow::anyhow!("{name}: model does not fit the simulator: {e}"))?;
            check_channels(&m.config().map_channels, name)?;
        }
        Ok(Source::Core { bytes, arith })
    }

    /// Validates a float model; `name` is used in errors.
    pub fn float(m: FloatModel, name: &str) -> Result<Source> {
        check_channels(&m.map_channels, name)?;
        if m.grid_height > MAX_TILE || m.grid_width > MAX_TILE {
            bail!(
                "{name}: tile {}x{} larger than {MAX_TILE}x{MAX_TILE}",
                m.grid_height,
                m.grid_width
            );
        }
        Ok(Source::Float(Box::new(m)))
    }

    /// The model's parameters.
    pub fn info(&self) -> ModelInfo {
        match self {
            Source::Core { bytes, .. } => {
                let m = Model::parse(bytes).expect("validated at load");
                let c = m.config();
                ModelInfo {
                    grid: (c.grid_height as usize, c.grid_width as usize),
                    channels: c.map_channels.to_vec(),
                    k: c.iterations as usize,
                    update: c.update,
                    step_weights: c.step_weights,
                }
            }
            Source::Float(m) => ModelInfo {
                grid: (m.grid_height, m.grid_width),
                channels: m.map_channels.clone(),
                k: m.iterations,
                update: m.update,
                step_weights: m.step_weights,
            },
        }
    }
}

/// Re-encodes a model file with the hard (VIN) update instead of its own: the same reward
/// net, value iteration by max instead of softmax expectation.
pub fn with_hard_update(bytes: &[u8], name: &str) -> Result<Vec<u8>> {
    let body = &bytes[..bytes.len().saturating_sub(4)];
    let mut file: ModelFile =
        postcard::from_bytes(body).map_err(|e| anyhow::anyhow!("{name}: cannot decode: {e}"))?;
    file.config.update = UpdateRule::Hard;
    postcard::to_allocvec_crc32(&file, MODEL_CRC.digest())
        .with_context(|| format!("{name}: re-encoding with the hard update"))
}

/// Per-thread planner state: svin-core workspaces (boxed: ~100 KiB each) and buffers.
pub struct Planner {
    ws_q16: Box<SimWorkspace<I16F16>>,
    ws_f32: Box<SimWorkspace<f32>>,
    q16_out: Vec<I16F16>,
    f32_out: Vec<f32>,
    input: Vec<f32>,
}

impl Default for Planner {
    fn default() -> Self {
        Self::new()
    }
}

impl Planner {
    /// Fresh workspaces.
    pub fn new() -> Self {
        Planner {
            ws_q16: Box::new(SimWorkspace::new()),
            ws_f32: Box::new(SimWorkspace::new()),
            q16_out: Vec::new(),
            f32_out: Vec::new(),
            input: Vec::new(),
        }
    }

    /// Value map (`row * w + col`, as f32) of `layers` (the model's channels, tile-sized)
    /// for tile goal `goal`, plus what it cost.
    pub fn value_map(
        &mut self,
        src: &Source,
        layers: &[f32],
        h: usize,
        w: usize,
        goal: (usize, usize),
        out: &mut Vec<f32>,
    ) -> Result<PlanStats> {
        let t0 = Instant::now();
        out.clear();
        let mut stats = match src {
            Source::Core { bytes, arith } => {
                let model = Model::parse(bytes).map_err(|e| anyhow::anyhow!("model: {e}"))?;
                let map = MapInput::new(h, w, layers);
                let g = Cell::new(goal.0 as u16, goal.1 as u16);
                match arith {
                    Arith::Q16 => {
                        run_core(&mut self.ws_q16, &model, &map, g, &mut self.q16_out, out)?
                    }
                    Arith::F32 => {
                        run_core(&mut self.ws_f32, &model, &map, g, &mut self.f32_out, out)?
                    }
                }
            }
            Source::Float(m) => {
                svin_train::nn::make_input(layers, h, w, goal, &mut self.input);
                let r = svin_train::nn::reward_map(m, &self.input, h, w)?;
                let p = svin_train::train::vi_params(m, h, w);
                out.extend(svin_train::vi::value_iteration(&p, &r));
                PlanStats {
                    iterations: m.iterations as u32,
                    ..Default::default()
                }
            }
        };
        stats.cell_updates = stats.iterations as u64 * (h * w) as u64;
        stats.seconds = t0.elapsed().as_secs_f64();
        Ok(stats)
    }
}

fn run_core<S: Scalar>(
    ws: &mut SimWorkspace<S>,
    model: &Model<'_>,
    map: &MapInput<'_>,
    goal: Cell,
    buf: &mut Vec<S>,
    out: &mut Vec<f32>,
) -> Result<PlanStats> {
    let rep = ws
        .plan(model, map, goal, &PlanOptions::default())
        .map_err(|e| anyhow::anyhow!("svin-core plan ({}): {e}", S::NAME))?;
    buf.clear();
    buf.resize(map.height * map.width, S::ZERO);
    ws.copy_value_map(buf)
        .map_err(|e| anyhow::anyhow!("svin-core value map: {e}"))?;
    out.extend(buf.iter().map(|v| v.to_f32()));
    Ok(PlanStats {
        iterations: rep.iterations as u32,
        saturations: rep.saturations,
        ..Default::default()
    })
}
