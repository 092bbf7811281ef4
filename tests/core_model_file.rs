//! Model-file hardening: every corruption of a model file gets its own error and
//! nothing panics. Uses realistic terrain and grid-world models built here, plus every shipped
//! `weights/*.svin` if present.
#![allow(clippy::too_many_arguments)]
use serde::Serialize;
use svin_core::model::*;
use svin_core::{Cell, MapInput, PlanError, PlanOptions, Workspace};
use svin_ffi::kinds::{GridWorldQ16, TerrainQ16, TERRAIN_LINES};
use svin_testkit::*;

fn terrain_model() -> Vec<u8> {
    let mut rng = Rng(1);
    let cfg = config(
        64,
        64,
        &[MapChannel::OrbitalImage, MapChannel::Elevation],
        1.0,
        150,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    );
    encode_layers(cfg, &terrain_layers(&mut rng))
}

fn grid_world_layers(rng: &mut Rng) -> Vec<OwnedLayer> {
    vec![
        random_layer(rng, 2, 16, 1, Activation::Relu, 0.01),
        random_layer(rng, 16, 1, 1, Activation::Identity, 0.01),
    ]
}

fn grid_world_cfg() -> ModelConfig {
    config(
        32,
        32,
        &[MapChannel::Obstacle],
        1.0,
        64,
        1.0,
        DEFAULT_STEP,
        UpdateRule::Soft,
    )
}

fn grid_world_model() -> Vec<u8> {
    encode_layers(grid_world_cfg(), &grid_world_layers(&mut Rng(2)))
}

fn models() -> Vec<(String, Vec<u8>)> {
    let mut v = vec![
        ("terrain".to_string(), terrain_model()),
        ("grid world".to_string(), grid_world_model()),
    ];
    if let Ok(dir) = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/weights")) {
        for e in dir.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "svin") {
                v.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    v
}

/// The nominal multiply-adds per cell that the instructions-per-MAC figures use.
#[test]
fn macs_per_cell_counts_every_tap() {
    let terrain = terrain_model();
    // 3*16*25 + 16*16*9 + 16*8*9 + 8*1*1
    assert_eq!(Model::parse(&terrain).unwrap().macs_per_cell(), 4664);
    let grid = grid_world_model();
    assert_eq!(Model::parse(&grid).unwrap().macs_per_cell(), 2 * 16 + 16);
}

#[test]
fn valid_models_parse() {
    for (name, bytes) in models() {
        let m = Model::parse(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(m.line_rows() <= TERRAIN_LINES, "{name}");
    }
}

/// svin-core's encoder writes every model back byte for byte (shipped files included):
/// decode, re-encode into a slice and into a Vec, compare; a buffer one byte short is refused
/// with the typed error.
#[test]
fn decode_then_encode_is_byte_identical() {
    for (name, bytes) in models() {
        let file = ModelFile::decode(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&file, Model::parse(&bytes).unwrap().file(), "{name}");
        assert_eq!(file.encoded_len(), bytes.len(), "{name}");
        let mut buf = vec![0u8; bytes.len()];
        assert_eq!(file.encode_to_slice(&mut buf), Ok(bytes.len()), "{name}");
        assert_eq!(buf, bytes, "{name}");
        assert_eq!(
            file.encode_to_slice(&mut buf[..bytes.len() - 1]),
            Err(EncodeError::BufferTooSmall {
                needed: bytes.len(),
                capacity: bytes.len() - 1
            }),
            "{name}"
        );
    }
}

#[test]
fn truncated_at_every_offset() {
    for (name, bytes) in models() {
        for len in 0..bytes.len() {
            let e = Model::parse(&bytes[..len]).unwrap_err();
            if len < MIN_FILE_LEN {
                assert_eq!(e, ModelError::TooShort { len }, "{name} len {len}");
            } else {
                assert!(
                    matches!(e, ModelError::BadCrc { .. }),
                    "{name} len {len}: {e:?}"
                );
            }
        }
    }
}

#[test]
fn every_single_bit_flip() {
    for (name, bytes) in models() {
        let mut b = bytes.clone();
        for i in 0..b.len() {
            for bit in 0..8 {
                b[i] ^= 1 << bit;
                let e = Model::parse(&b).unwrap_err();
                match i {
                    0..=3 => assert!(
                        matches!(e, ModelError::BadMagic { .. }),
                        "{name} byte {i}: {e:?}"
                    ),
                    4 => assert_eq!(
                        e,
                        ModelError::UnsupportedVersion {
                            found: MODEL_FORMAT_VERSION ^ (1 << bit)
                        }
                    ),
                    // CRC-32 detects every single-bit error, in the body and in the trailer.
                    _ => assert!(
                        matches!(e, ModelError::BadCrc { .. }),
                        "{name} byte {i} bit {bit}: {e:?}"
                    ),
                }
                b[i] ^= 1 << bit;
            }
        }
        assert!(Model::parse(&b).is_ok());
    }
}

/// Encodes any serializable value as a model file body with a correct CRC: for the wider
/// look-alike schemas below, which svin-core's encoder cannot express (that is their point).
fn with_crc<T: Serialize>(v: &T) -> Vec<u8> {
    let mut buf = vec![0u8; 1 << 16];
    let n = postcard::to_slice_crc32(v, &mut buf, MODEL_CRC.digest())
        .unwrap()
        .len();
    buf.truncate(n);
    buf
}

/// Raw bytes followed by their correct CRC-32.
fn raw_with_crc(body: &[u8]) -> Vec<u8> {
    let mut v = body.to_vec();
    v.extend_from_slice(&MODEL_CRC.checksum(body).to_le_bytes());
    v
}

/// Same wire format as [`ModelFile`] but with room for more layers than allowed.
#[derive(Serialize)]
struct WideFile<'a> {
    magic: [u8; 4],
    version: u8,
    config: ModelConfig,
    layers: Vec<LayerSpec<'a>>,
}

#[derive(Serialize)]
struct WideLayer<'a> {
    in_channels: u8,
    out_channels: u8,
    kernel: u8,
    activation: Activation,
    weights: &'a [u8],
    scales: Vec<f32>,
    biases: Vec<f32>,
}

#[derive(Serialize)]
struct WideFileLayers<'a> {
    magic: [u8; 4],
    version: u8,
    config: ModelConfig,
    layers: Vec<WideLayer<'a>>,
}

#[test]
fn header_crc_and_decode_errors() {
    let good = grid_world_model();
    // Wrong magic and version with a correct CRC still get their own variants.
    let mut b = good.clone();
    b[0] = b'X';
    let body_len = b.len() - 4;
    let b = raw_with_crc(&b[..body_len]);
    assert_eq!(
        Model::parse(&b),
        Err(ModelError::BadMagic { found: *b"XVIN" })
    );
    for version in [1, MODEL_FORMAT_VERSION + 1] {
        let mut b = good.clone();
        b[4] = version;
        let b = raw_with_crc(&b[..body_len]);
        assert_eq!(
            Model::parse(&b),
            Err(ModelError::UnsupportedVersion { found: version })
        );
    }
    // Bad CRC trailer.
    let mut b = good.clone();
    let n = b.len();
    b[n - 1] ^= 0x80;
    assert!(matches!(Model::parse(&b), Err(ModelError::BadCrc { .. })));
    // Correct CRC, garbage body: not a ModelFile.
    let b = raw_with_crc(b"SVIN\x02\xff\xff\xff\xff");
    assert_eq!(Model::parse(&b), Err(ModelError::Decode));
    let b = raw_with_crc(b"SVIN\x02");
    assert_eq!(Model::parse(&b), Err(ModelError::Decode));
    // Correct CRC, a valid body followed by an extra byte.
    let mut body = good[..body_len].to_vec();
    body.push(0);
    assert_eq!(
        Model::parse(&raw_with_crc(&body)),
        Err(ModelError::TrailingBytes)
    );
    // More than MAX_LAYERS layers, more than MAX_CHANNELS scales, more than MAX_MAP_CHANNELS
    // map layers: the bounded vectors refuse them while decoding.
    let mut rng = Rng(3);
    let one = random_layer(&mut rng, 2, 2, 1, Activation::Relu, 0.01);
    let layers: Vec<OwnedLayer> = (0..MAX_LAYERS + 1).map(|_| one.clone()).collect();
    let specs: Vec<LayerSpec<'_>> = layers.iter().map(|l| l.spec()).collect();
    let wide = WideFile {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: grid_world_cfg(),
        layers: specs,
    };
    assert_eq!(Model::parse(&with_crc(&wide)), Err(ModelError::Decode));
    let weights = vec![1u8; 2 * 33];
    let wl = WideLayer {
        in_channels: 2,
        out_channels: 33,
        kernel: 1,
        activation: Activation::Relu,
        weights: &weights,
        scales: vec![0.1; 33],
        biases: vec![0.0; 33],
    };
    let wide = WideFileLayers {
        magic: MODEL_MAGIC,
        version: MODEL_FORMAT_VERSION,
        config: grid_world_cfg(),
        layers: vec![wl],
    };
    assert_eq!(Model::parse(&with_crc(&wide)), Err(ModelError::Decode));
    // Map channels: encode a config by hand with 9 map layers (postcard: varint length, then
    // one varint per enum variant).
    let mut body = b"SVIN\x02".to_vec();
    body.extend_from_slice(&[32, 32, 9]);
    body.extend_from_slice(&[0; 9]);
    assert_eq!(Model::parse(&raw_with_crc(&body)), Err(ModelError::Decode));
}

fn file_with(cfg: ModelConfig, layers: &[OwnedLayer]) -> Result<Model<'static>, ModelError> {
    let bytes: &'static [u8] = Box::leak(encode_layers(cfg, layers).into_boxed_slice());
    Model::parse(bytes)
}

#[test]
fn semantic_errors() {
    let mut rng = Rng(4);
    let base = grid_world_layers(&mut rng);
    let cfg = grid_world_cfg;
    assert!(file_with(cfg(), &base).is_ok());

    // Config ranges.
    let with = |f: &dyn Fn(&mut ModelConfig)| {
        let mut c = cfg();
        f(&mut c);
        file_with(c, &base)
    };
    assert_eq!(with(&|c| c.grid_height = 0), Err(ModelError::EmptyGrid));
    assert_eq!(with(&|c| c.grid_width = 0), Err(ModelError::EmptyGrid));
    for g in [0.0, -0.5, 1.0001, f32::NAN, f32::INFINITY] {
        assert!(
            matches!(with(&|c| c.gamma = g), Err(ModelError::BadGamma { .. })),
            "gamma {g}"
        );
    }
    assert!(with(&|c| c.gamma = 1.0).is_ok());
    assert!(with(&|c| c.gamma = 1e-30).is_ok());
    for k in [0, svin_core::MAX_ITERATIONS + 1, u16::MAX] {
        assert_eq!(
            with(&|c| c.iterations = k),
            Err(ModelError::BadIterations { iterations: k })
        );
    }
    assert!(with(&|c| c.iterations = svin_core::MAX_ITERATIONS).is_ok());
    for b in [0.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(
            matches!(with(&|c| c.beta = b), Err(ModelError::BadBeta { .. })),
            "beta {b}"
        );
    }
    for (a, v) in [
        (0u8, -1.0f32),
        (4, f32::NAN),
        (8, f32::INFINITY),
        (3, -1e-30),
    ] {
        let e = with(&|c| c.step_weights[a as usize] = v).unwrap_err();
        assert!(
            matches!(e, ModelError::BadStepWeight { action, .. } if action == a),
            "{e:?}"
        );
    }
    assert!(with(&|c| c.step_weights = [0.0; 9]).is_ok());

    // Input units: finite and >= 0, > 0 where a layer is physical.
    use svin_core::model::{InputUnits, MapChannel};
    let units = |cell: f32, unit: f32| InputUnits {
        cell_size_m: cell,
        elevation_unit_m: unit,
    };
    for v in [-1.0, f32::NAN, f32::INFINITY] {
        let e = with(&|c| c.units = units(v, 0.0)).unwrap_err();
        assert!(matches!(e, ModelError::BadCellSize { .. }), "{e:?}");
        let e = with(&|c| c.units = units(0.0, v)).unwrap_err();
        assert!(matches!(e, ModelError::BadElevationUnit { .. }), "{e:?}");
    }
    assert!(with(&|c| c.units = units(0.5, 0.0)).is_ok());
    let as_layer = |ch: MapChannel, u: InputUnits| {
        with(&move |c| {
            c.map_channels = heapless::Vec::from_slice(&[ch]).unwrap();
            c.units = u;
        })
    };
    assert_eq!(
        as_layer(MapChannel::OrbitalImage, InputUnits::ABSTRACT),
        Err(ModelError::BadCellSize { value: 0.0 })
    );
    assert!(as_layer(MapChannel::OrbitalImage, units(1.0, 0.0)).is_ok());
    assert_eq!(
        as_layer(MapChannel::Elevation, units(1.0, 0.0)),
        Err(ModelError::BadElevationUnit { value: 0.0 })
    );
    assert!(as_layer(MapChannel::Elevation, units(6.0, 10.0)).is_ok());

    // Layer shapes.
    assert_eq!(file_with(cfg(), &[]), Err(ModelError::NoLayers));
    let layer_with = |i: usize, f: &dyn Fn(&mut OwnedLayer)| {
        let mut ls = base.clone();
        f(&mut ls[i]);
        file_with(cfg(), &ls)
    };
    assert_eq!(
        layer_with(0, &|l| l.in_channels = 3),
        Err(ModelError::FirstLayerInputs {
            expected: 2,
            found: 3
        })
    );
    assert_eq!(
        layer_with(1, &|l| l.in_channels = 15),
        Err(ModelError::LayerChain {
            layer: 1,
            expected: 16,
            found: 15
        })
    );
    assert_eq!(
        layer_with(1, &|l| {
            l.out_channels = 2;
            l.weights = vec![0; 32];
            l.scales = vec![0.1; 2];
            l.biases = vec![0.0; 2]
        }),
        Err(ModelError::LastLayerOutputs { found: 2 })
    );
    for k in [0u8, 2, 4, 9, 255] {
        assert_eq!(
            layer_with(0, &|l| l.kernel = k),
            Err(ModelError::BadKernel {
                layer: 0,
                kernel: k
            })
        );
    }
    assert_eq!(
        layer_with(0, &|l| l.out_channels = 0),
        Err(ModelError::BadChannelCount {
            layer: 0,
            in_channels: 2,
            out_channels: 0
        })
    );
    assert_eq!(
        layer_with(1, &|l| l.in_channels = 33),
        Err(ModelError::BadChannelCount {
            layer: 1,
            in_channels: 33,
            out_channels: 1
        })
    );
    assert_eq!(
        layer_with(0, &|l| {
            l.weights.pop();
        }),
        Err(ModelError::WeightCount {
            layer: 0,
            expected: 32,
            found: 31
        })
    );
    assert_eq!(
        layer_with(1, &|l| l.weights.push(0)),
        Err(ModelError::WeightCount {
            layer: 1,
            expected: 16,
            found: 17
        })
    );
    assert_eq!(
        layer_with(0, &|l| {
            l.scales.pop();
        }),
        Err(ModelError::ScaleCount {
            layer: 0,
            expected: 16,
            found: 15
        })
    );
    assert_eq!(
        layer_with(1, &|l| l.biases.push(0.0)),
        Err(ModelError::BiasCount {
            layer: 1,
            expected: 1,
            found: 2
        })
    );
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            layer_with(0, &|l| l.scales[5] = v),
            Err(ModelError::NonFiniteScale {
                layer: 0,
                channel: 5
            })
        );
        assert_eq!(
            layer_with(1, &|l| l.biases[0] = v),
            Err(ModelError::NonFiniteBias {
                layer: 1,
                channel: 0
            })
        );
    }
    for v in [0.0, -0.0, -1.0] {
        assert_eq!(
            layer_with(0, &|l| l.scales[3] = v),
            Err(ModelError::NonPositiveScale {
                layer: 0,
                channel: 3
            })
        );
    }
}

#[test]
fn capacity_errors() {
    let bytes = terrain_model();
    let m = Model::parse(&bytes).unwrap();
    assert_eq!(m.line_rows(), TERRAIN_LINES);
    let cap = TerrainQ16::CAPACITY;
    assert!(Model::parse_for(&bytes, cap).is_ok());
    assert_eq!(
        Model::parse_for(
            &bytes,
            Capacity {
                height: 32,
                width: 64,
                lines: 200
            }
        ),
        Err(ModelError::GridTooLarge {
            height: 64,
            width: 64,
            cap_height: 32,
            cap_width: 64
        })
    );
    assert_eq!(
        Model::parse_for(
            &bytes,
            Capacity {
                height: 64,
                width: 64,
                lines: 118
            }
        ),
        Err(ModelError::LineBuffersTooSmall {
            needed: 119,
            capacity: 118
        })
    );
    // Planning with a workspace that is too small: the same errors, wrapped.
    let mut ws: Box<GridWorldQ16> = Box::new(Workspace::new());
    let map = vec![0.0f32; 2 * 32 * 32];
    let e = ws.plan(
        &m,
        &MapInput::new(32, 32, &map),
        Cell::new(0, 0),
        &PlanOptions::default(),
    );
    assert!(
        matches!(e, Err(PlanError::Model(ModelError::GridTooLarge { .. }))),
        "{e:?}"
    );
    let mut ws: Box<Workspace<svin_core::I16F16, 64, 64, 100>> = Box::new(Workspace::new());
    let map = vec![0.0f32; 2 * 64 * 64];
    let e = ws.plan(
        &m,
        &MapInput::new(64, 64, &map),
        Cell::new(0, 0),
        &PlanOptions::default(),
    );
    assert_eq!(
        e,
        Err(PlanError::Model(ModelError::LineBuffersTooSmall {
            needed: 119,
            capacity: 100
        }))
    );
    let _: Option<TerrainQ16> = None;
}

#[test]
fn every_error_has_a_message() {
    let errs = [
        ModelError::TooShort { len: 3 },
        ModelError::BadMagic { found: *b"ABCD" },
        ModelError::UnsupportedVersion { found: 9 },
        ModelError::BadCrc {
            stored: 1,
            computed: 2,
        },
        ModelError::Decode,
        ModelError::TrailingBytes,
        ModelError::EmptyGrid,
        ModelError::BadGamma { gamma: 2.0 },
        ModelError::BadIterations { iterations: 0 },
        ModelError::BadBeta { beta: 0.0 },
        ModelError::BadStepWeight {
            action: 2,
            value: -1.0,
        },
        ModelError::BadCellSize { value: -1.0 },
        ModelError::BadElevationUnit { value: f32::NAN },
        ModelError::NoLayers,
        ModelError::BadChannelCount {
            layer: 0,
            in_channels: 0,
            out_channels: 1,
        },
        ModelError::FirstLayerInputs {
            expected: 2,
            found: 3,
        },
        ModelError::LayerChain {
            layer: 1,
            expected: 2,
            found: 3,
        },
        ModelError::BadKernel {
            layer: 0,
            kernel: 4,
        },
        ModelError::LastLayerOutputs { found: 2 },
        ModelError::WeightCount {
            layer: 0,
            expected: 1,
            found: 2,
        },
        ModelError::ScaleCount {
            layer: 0,
            expected: 1,
            found: 2,
        },
        ModelError::BiasCount {
            layer: 0,
            expected: 1,
            found: 2,
        },
        ModelError::NonFiniteScale {
            layer: 0,
            channel: 1,
        },
        ModelError::NonPositiveScale {
            layer: 0,
            channel: 1,
        },
        ModelError::NonFiniteBias {
            layer: 0,
            channel: 1,
        },
        ModelError::GridTooLarge {
            height: 1,
            width: 2,
            cap_height: 0,
            cap_width: 0,
        },
        ModelError::LineBuffersTooSmall {
            needed: 2,
            capacity: 1,
        },
    ];
    let mut seen = std::collections::HashSet::new();
    for e in errs {
        let s = e.to_string();
        assert!(s.len() > 10 && seen.insert(s.clone()), "{s}");
        assert!(!PlanError::Model(e).to_string().is_empty());
    }
}
