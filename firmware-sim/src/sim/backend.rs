//! Value-map sources for the loop: svin-core (Q16.16 or f32) on a shipped model file, or
//! the float model (reward net + value iteration in f32, as trained).

use anyhow::{bail, Result};
use std::time::Instant;
use svin_core::model::{MapChannel, ModelFile, UpdateRule};
use svin_core::Model;
use svin_host::deployed::{self, Query, Workspaces};
use svin_nn::float_plan::{float_value_map, Setup};
use svin_nn::model::FloatModel;

/// The simulator's name for the host runtime's backend choice (one enum for both).
pub use svin_host::deployed::Arithmetic as Arith;

/// Largest tile the svin-core backends accept (the host workspace capacity).
pub const MAX_TILE: usize = deployed::CAP;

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

/// A loaded, validated model, parsed once at load.
pub enum Source {
    /// A model file run by svin-core.
    Core {
        /// The parsed model (boxed: its layer table is a few kilobytes). It borrows the
        /// file's bytes, which are kept for the whole run (a model file is a few
        /// kilobytes and is loaded once per method).
        model: Box<Model<'static>>,
        /// Its parameters, read once at load.
        info: ModelInfo,
        /// Arithmetic.
        arith: Arith,
    },
    /// A float model run by the float forward pass.
    Float {
        /// The model.
        model: Box<FloatModel>,
        /// Its parameters.
        info: ModelInfo,
    },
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
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        let model = Model::parse(bytes)
            .map_err(|e| anyhow::anyhow!("{name}: not a valid model file: {e}"))?;
        model
            .check_capacity(deployed::Ws::<f32>::CAPACITY)
            .map_err(|e| anyhow::anyhow!("{name}: model does not fit the simulator: {e}"))?;
        check_channels(&model.config().map_channels, name)?;
        let c = model.config();
        let info = ModelInfo {
            grid: (c.grid_height as usize, c.grid_width as usize),
            channels: c.map_channels.to_vec(),
            k: c.iterations as usize,
            update: c.update,
            step_weights: c.step_weights,
        };
        Ok(Source::Core {
            model: Box::new(model),
            info,
            arith,
        })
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
        let info = ModelInfo {
            grid: (m.grid_height, m.grid_width),
            channels: m.map_channels.clone(),
            k: m.iterations,
            update: m.update,
            step_weights: m.step_weights,
        };
        Ok(Source::Float {
            model: Box::new(m),
            info,
        })
    }

    /// The model's parameters.
    pub fn info(&self) -> &ModelInfo {
        match self {
            Source::Core { info, .. } | Source::Float { info, .. } => info,
        }
    }
}

/// Re-encodes a model file with the hard (VIN) update instead of its own: the same reward
/// net, value iteration by max instead of softmax expectation.
pub fn with_hard_update(bytes: &[u8], name: &str) -> Result<Vec<u8>> {
    let mut file =
        ModelFile::decode(bytes).map_err(|e| anyhow::anyhow!("{name}: cannot decode: {e}"))?;
    file.config.update = UpdateRule::Hard;
    let mut out = vec![0u8; file.encoded_len()];
    let n = file
        .encode_to_slice(&mut out)
        .map_err(|e| anyhow::anyhow!("{name}: re-encoding with the hard update: {e}"))?;
    out.truncate(n);
    Ok(out)
}

/// What a tile's value map pulls toward.
#[derive(Debug, Clone, Copy)]
pub enum TileTarget<'a> {
    /// The tile goal (tile-local).
    Goal((usize, usize)),
    /// The border values of the ring just outside the tile (svin-core's
    /// `MapInput::with_border` order); the goal lies beyond the tile.
    Border(&'a [f32]),
}

/// Per-thread planner state: svin-core workspaces of both arithmetics.
#[derive(Default)]
pub struct Planner {
    workspaces: Workspaces,
}

impl Planner {
    /// Fresh workspaces.
    pub fn new() -> Self {
        Self::default()
    }

    /// Value map (`row * w + col`, as f32) of `layers` (the model's channels, tile-sized)
    /// toward `target`, plus what it cost. Border values need a svin-core source.
    pub fn value_map(
        &mut self,
        src: &Source,
        layers: &[f32],
        h: usize,
        w: usize,
        target: TileTarget<'_>,
        out: &mut Vec<f32>,
    ) -> Result<PlanStats> {
        let t0 = Instant::now();
        out.clear();
        let mut stats = match (src, target) {
            (Source::Core { model, arith, .. }, target) => {
                let query = match target {
                    TileTarget::Goal(goal) => Query::new(model, h, w, layers, goal),
                    TileTarget::Border(b) => Query::new(model, h, w, layers, (0, 0))
                        .with_border(b)
                        .beyond(),
                };
                let rep = self.workspaces.value_map(*arith, &query, out)?;
                PlanStats {
                    iterations: rep.iterations as u32,
                    saturations: rep.saturations,
                    ..Default::default()
                }
            }
            (Source::Float { .. }, TileTarget::Border(_)) => {
                bail!("border values need a svin-core model file")
            }
            (Source::Float { model: m, .. }, TileTarget::Goal(goal)) => {
                let setup = Setup::from_model(m, h, w)?;
                let params = setup.net.params_of(m);
                out.extend(float_value_map(&setup, &params, layers, goal).value);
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
