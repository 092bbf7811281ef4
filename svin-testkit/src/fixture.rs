//! Self-made fixture models and golden cases that exercise the parity machinery without
//! shipped weights (and, written by x86-64, the cross-target check on big-endian PowerPC).
//!
//! The model files are built here from a seed with svin-core's model types. Their "expected"
//! outputs are svin-core's own host run: they prove nothing about correctness against the
//! reference, only that every target (x86-64, Cortex-M4F under QEMU, big-endian PowerPC)
//! produces the same bits as the host that wrote them. Shipped golden files come from
//! svin-train's independent reference implementation instead.

use std::path::Path;

use svin_core::model::{Activation, MapChannel, UpdateRule};
use svin_core::RolloutOutcome;
use svin_golden::host::Entry;
use svin_golden::{
    digest, file_crc, Backend, GoldenCase, GoldenFile, GoldenRunner, PlanOutputs,
    GOLDEN_FORMAT_VERSION, GOLDEN_MAGIC, MAX_GOLDEN_CASES,
};

use crate::model::{config, encode_layers, OwnedLayer, DEFAULT_STEP};
use crate::Rng;

/// Seed of every fixture (same seed, same bytes).
pub const SEED: u64 = 0x5EED_F1C7;

/// One case's inputs.
pub struct CaseInput {
    /// Case label.
    pub name: String,
    /// Grid rows.
    pub height: u16,
    /// Grid columns.
    pub width: u16,
    /// Map layers, channel-major.
    pub maps: Vec<f32>,
    /// Goal (row, col).
    pub goal: (u16, u16),
    /// Rollout start (row, col).
    pub start: (u16, u16),
    /// Rollout limit.
    pub max_rollout: u16,
}

/// A fixture model: its file bytes and the inputs of its cases.
pub struct FixtureModel {
    /// Model name (file stem).
    pub name: &'static str,
    /// Model file bytes.
    pub file: Vec<u8>,
    /// Its cases' inputs.
    pub inputs: Vec<CaseInput>,
}

fn layer(rng: &mut Rng, cin: u8, cout: u8, kernel: u8, activation: Activation) -> OwnedLayer {
    let n = usize::from(cin) * usize::from(cout) * usize::from(kernel) * usize::from(kernel);
    OwnedLayer {
        in_channels: cin,
        out_channels: cout,
        kernel,
        activation,
        weights: (0..n)
            .map(|_| (rng.below(255) as i32 - 127) as i8 as u8)
            .collect(),
        scales: (0..cout).map(|_| 0.002 + 0.01 * rng.unit()).collect(),
        biases: (0..cout).map(|_| rng.unit() - 0.6).collect(),
    }
}

/// Makes a random net seek the goal, so rollouts reach it: the first layer
/// sees the goal layer (input channel `in - 1`) with +127 at its centre tap
/// and obstacles with non-positive weights, later layers have non-negative
/// weights, and the last layer's bias is a step cost in [-0.5, -0.1).
fn goal_seeking(rng: &mut Rng, layers: &mut [OwnedLayer], obstacle_channel: Option<usize>) {
    let n = layers.len();
    for (li, l) in layers.iter_mut().enumerate() {
        let (cin, k) = (usize::from(l.in_channels), usize::from(l.kernel));
        for (i, w) in l.weights.iter_mut().enumerate() {
            let ci = (i / (k * k)) % cin;
            let tap = i % (k * k);
            let v = *w as i8;
            *w = if li == 0 && ci == cin - 1 {
                if tap == k * k / 2 {
                    127
                } else {
                    v.unsigned_abs().min(127) / 4
                }
            } else if li == 0 && Some(ci) == obstacle_channel {
                (-(v.unsigned_abs().min(127) as i8)) as u8
            } else if li > 0 {
                v.unsigned_abs().min(127)
            } else {
                *w
            };
        }
        if li + 1 == n {
            for b in &mut l.biases {
                *b = -(0.1 + 0.4 * rng.unit());
            }
        }
    }
}

fn maps(rng: &mut Rng, channels: &[MapChannel], h: u16, w: u16, scale: f32) -> Vec<f32> {
    let cells = usize::from(h) * usize::from(w);
    let mut out = Vec::with_capacity(channels.len() * cells);
    for ch in channels {
        for _ in 0..cells {
            out.push(
                match ch {
                    MapChannel::Obstacle => f32::from(u8::from(rng.unit() < 0.2)),
                    MapChannel::OrbitalImage => rng.unit(),
                    MapChannel::Elevation => (rng.unit() - 0.5) * 4.0,
                } * scale,
            );
        }
    }
    out
}

fn inputs(rng: &mut Rng, channels: &[MapChannel], h: u16, w: u16) -> Vec<CaseInput> {
    let mut v = Vec::new();
    let mut case = |rng: &mut Rng, name: &str, goal, start, scale| {
        v.push(CaseInput {
            name: name.to_string(),
            height: h,
            width: w,
            maps: maps(rng, channels, h, w, scale),
            goal,
            start,
            max_rollout: h + w,
        });
    };
    case(rng, "interior-goal", (h / 2, w / 2 + 1), (0, 0), 1.0);
    case(rng, "corner-goal", (0, 0), (h - 1, w - 1), 1.0);
    case(rng, "far-corner-goal", (h - 1, w - 1), (1, 2), 1.0);
    case(rng, "edge-goal", (h - 1, w / 3), (0, w - 1), 1.0);
    // Map values large enough to drive the Q16.16 reward past its range.
    case(rng, "q16-saturation", (2, 3), (h - 2, w - 2), 20000.0);
    v
}

/// The fixture models: a soft SVIN with a 3x3 + 1x1 net and two map layers,
/// and a hard VIN with a 5x5 + 1x1 net, on non-square grids (so H/W mix-ups
/// show); and a 64x64 soft SVIN with the terrain net's layer shapes.
pub fn models() -> Vec<FixtureModel> {
    fixture_models(false)
}

/// [`models`] plus the 64x64 terrain-shaped model (slow under emulation:
/// written to disk for the firmware and for the PowerPC run, not rebuilt
/// in-process by the tests).
pub fn all_models() -> Vec<FixtureModel> {
    fixture_models(true)
}

fn fixture_models(with_terrain: bool) -> Vec<FixtureModel> {
    let mut rng = Rng::new(SEED);
    let soft = soft_model(&mut rng);
    let hard = hard_model(&mut rng);
    if with_terrain {
        vec![soft, hard, terrain_model(&mut rng)]
    } else {
        vec![soft, hard]
    }
}

/// `fixture-soft`: 12x10, soft, conv3x3(3->4)+ReLU, conv1x1(4->1), k = 24.
fn soft_model(rng: &mut Rng) -> FixtureModel {
    let channels = [MapChannel::Obstacle, MapChannel::Elevation];
    let cfg = config(
        12,
        10,
        &channels,
        0.95,
        24,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    let mut layers = [
        layer(rng, 3, 4, 3, Activation::Relu),
        layer(rng, 4, 1, 1, Activation::Identity),
    ];
    goal_seeking(rng, &mut layers, Some(0));
    FixtureModel {
        name: "fixture-soft",
        file: encode_layers(cfg, &layers),
        inputs: inputs(rng, &channels, 12, 10),
    }
}

/// `fixture-hard`: 9x14, hard, conv5x5(2->3)+ReLU, conv1x1(3->1), k = 30.
fn hard_model(rng: &mut Rng) -> FixtureModel {
    let channels = [MapChannel::Obstacle];
    let cfg = config(9, 14, &channels, 1.0, 30, 1.0, [1.0; 9], UpdateRule::Hard);
    let mut layers = [
        layer(rng, 2, 3, 5, Activation::Relu),
        layer(rng, 3, 1, 1, Activation::Identity),
    ];
    goal_seeking(rng, &mut layers, Some(0));
    FixtureModel {
        name: "fixture-hard",
        file: encode_layers(cfg, &layers),
        inputs: inputs(rng, &channels, 9, 14),
    }
}

/// `fixture-terrain64`: the layout of the shipped terrain net (119 line rows) on
/// a 64x64 grid with k = 150, for representative flash, RAM, stack and cost figures. Weight
/// scales shrink with fan-in so the reward stays in a realistic range.
fn terrain_model(rng: &mut Rng) -> FixtureModel {
    let channels = [MapChannel::OrbitalImage, MapChannel::Elevation];
    let cfg = config(
        64,
        64,
        &channels,
        0.99,
        150,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    let mut layers = [
        layer(rng, 3, 16, 5, Activation::Relu),
        layer(rng, 16, 16, 3, Activation::Relu),
        layer(rng, 16, 8, 3, Activation::Relu),
        layer(rng, 8, 1, 1, Activation::Identity),
    ];
    goal_seeking(rng, &mut layers, None);
    for l in &mut layers {
        let fan_in = f32::from(l.in_channels) * f32::from(l.kernel) * f32::from(l.kernel);
        for s in &mut l.scales {
            *s = (0.5 + rng.unit()) / (127.0 * fan_in.sqrt());
        }
    }
    let mut inputs = inputs(rng, &channels, 64, 64);
    inputs.truncate(1);
    FixtureModel {
        name: "fixture-terrain64",
        file: encode_layers(cfg, &layers),
        inputs,
    }
}

/// Owned outputs of one run, in golden byte layout.
pub struct OwnedOutputs {
    /// Reward map, 32-bit little-endian per cell.
    pub reward: Vec<u8>,
    /// Value map, 32-bit little-endian per cell.
    pub value: Vec<u8>,
    /// Greedy action per cell.
    pub policy: Vec<u8>,
    /// Rollout path, `row: u16, col: u16` little-endian per cell.
    pub path: Vec<u8>,
    /// Rollout outcome.
    pub outcome: RolloutOutcome,
    /// Saturated operations.
    pub saturations: u32,
}

/// Copies any [`PlanOutputs`] into golden byte layout.
pub fn to_owned_outputs(out: &impl PlanOutputs) -> OwnedOutputs {
    let (h, w) = out.dims();
    let cells = usize::from(h) * usize::from(w);
    let mut path = Vec::new();
    for i in 0..out.path_len() {
        let (r, c) = out.path_cell(i);
        path.extend_from_slice(&r.to_le_bytes());
        path.extend_from_slice(&c.to_le_bytes());
    }
    OwnedOutputs {
        reward: (0..cells)
            .flat_map(|i| out.reward_bits(i).to_le_bytes())
            .collect(),
        value: (0..cells)
            .flat_map(|i| out.value_bits(i).to_le_bytes())
            .collect(),
        policy: (0..cells).map(|i| out.action(i)).collect(),
        path,
        outcome: out.outcome(),
        saturations: out.saturations(),
    }
}

/// Little-endian f32 bytes of a map.
pub fn le_f32(values: &[f32]) -> Vec<u8> {
    values
        .iter()
        .flat_map(|v| v.to_bits().to_le_bytes())
        .collect()
}

/// Encodes a golden file from inputs and the outputs of each (input, backend), with
/// svin-golden's writer ([`GoldenFile::to_vec`]).
pub fn encode_golden(
    model: &str,
    model_file: &[u8],
    cases: &[(&CaseInput, Backend, &OwnedOutputs)],
    map_channels: u8,
) -> Vec<u8> {
    let maps: Vec<Vec<u8>> = cases.iter().map(|(i, _, _)| le_f32(&i.maps)).collect();
    let mut golden_cases = heapless::Vec::new();
    for ((input, backend, out), maps) in cases.iter().zip(&maps) {
        let mut case = GoldenCase {
            name: &input.name,
            backend: *backend,
            height: input.height,
            width: input.width,
            map_channels,
            maps,
            border: &[],
            goal: Some(input.goal),
            start: input.start,
            max_rollout: input.max_rollout,
            reward: &out.reward,
            value: &out.value,
            policy: &out.policy,
            path: &out.path,
            outcome: out.outcome,
            saturations: out.saturations,
            digest: 0,
        };
        case.digest = digest(&case);
        if golden_cases.push(case).is_err() {
            panic!("more than {MAX_GOLDEN_CASES} golden cases");
        }
    }
    let file = GoldenFile {
        magic: GOLDEN_MAGIC,
        version: GOLDEN_FORMAT_VERSION,
        model,
        model_crc: file_crc(model_file),
        cases: golden_cases,
    };
    file.to_vec()
}

/// Runs the host svin-core on every (input, backend) of a fixture model and
/// encodes the golden file (host expectations: cross-target agreement only).
pub fn golden_for(m: &FixtureModel) -> Vec<u8> {
    let model = svin_core::Model::parse(&m.file).expect("fixture model parses");
    let mut runner = Box::new(GoldenRunner::new());
    let mut runs = Vec::new();
    for input in &m.inputs {
        let cells = usize::from(input.height) * usize::from(input.width);
        let map_channels = (input.maps.len() / cells) as u8;
        let maps = le_f32(&input.maps);
        for backend in [Backend::F32, Backend::Q16] {
            let case = GoldenCase {
                name: &input.name,
                backend,
                height: input.height,
                width: input.width,
                map_channels,
                maps: &maps,
                border: &[],
                goal: Some(input.goal),
                start: input.start,
                max_rollout: input.max_rollout,
                reward: &[],
                value: &[],
                policy: &[],
                path: &[],
                outcome: RolloutOutcome::MaxLength,
                saturations: 0,
                digest: 0,
            };
            let out = runner
                .run(&model, &case)
                .unwrap_or_else(|e| panic!("{} {}: {e}", m.name, input.name));
            runs.push((input, backend, to_owned_outputs(&out), map_channels));
        }
    }
    let map_channels = runs.first().map_or(0, |r| r.3);
    let cases: Vec<_> = runs.iter().map(|(i, b, o, _)| (*i, *b, o)).collect();
    encode_golden(m.name, &m.file, &cases, map_channels)
}

/// Builds the entries of `models` (runs the host planner on every case).
pub fn build_entries(models: Vec<FixtureModel>) -> Vec<Entry> {
    models
        .into_iter()
        .map(|m| Entry {
            name: m.name.to_string(),
            origin: format!("fixture {}", m.name),
            golden: golden_for(&m),
            model: m.file,
        })
        .collect()
}

/// The small fixture models as in-memory entries, built once per process.
pub fn entries() -> Vec<Entry> {
    static CACHE: std::sync::OnceLock<Vec<Entry>> = std::sync::OnceLock::new();
    CACHE.get_or_init(|| build_entries(models())).clone()
}

/// Writes the fixture as `<dir>/<model>.svin` and `<dir>/golden/<model>.golden`
/// (each through a temporary file and a rename). Files that already hold the
/// same bytes are left alone, so the firmware build that embeds them stays
/// cached.
pub fn write_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir.join("golden"))?;
    for e in build_entries(all_models()) {
        for (path, bytes) in [
            (dir.join(format!("{}.svin", e.name)), &e.model),
            (
                dir.join("golden").join(format!("{}.golden", e.name)),
                &e.golden,
            ),
        ] {
            if std::fs::read(&path).is_ok_and(|old| &old == bytes) {
                continue;
            }
            let tmp = path.with_extension("tmp");
            std::fs::write(&tmp, bytes)?;
            std::fs::rename(&tmp, &path)?;
        }
    }
    Ok(())
}
