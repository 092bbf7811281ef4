//! svin-testkit: what the tests of Rover SVIN share, in one copy. Dev-only (never published,
//! never linked into a production binary).
//!
//! - [`Rng`]: SplitMix64, tiny and deterministic.
//! - [`cli`]: the one-line error rule of the command-line tools, as a test assertion.
//! - [`model`]: owned layers, model configurations and model-file encoding (through
//!   svin-core's encoder), plus the small hand-set models the tests plan with.
//! - [`maps`]: terrain-like input maps without libm (glibc's PowerPC `sin`/`cos` trap under
//!   qemu-ppc).
//! - [`fixture`]: the self-made fixture models and golden files (host-computed
//!   expectations), written to disk by the `write-fixture` binary.
//!
//! Small and portable: svin-core, svin-golden and heapless only, so the tests run
//! on big-endian PowerPC too.
#![forbid(unsafe_code)]

pub mod cli;
pub mod fixture;
pub mod maps;
pub mod model;
mod rng;

pub use maps::{terrain_map, wave};
pub use model::{
    config, direct_reward_model, encode, encode_layers, random_layer, synthetic_model,
    terrain_layers, OwnedLayer, DEFAULT_STEP, SQRT2,
};
pub use rng::Rng;
