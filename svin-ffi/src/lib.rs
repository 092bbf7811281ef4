//! svin-ffi: the C ABI of svin-core, as a static library (`libsvin_ffi.a`) with the header
//! `include/svin.h` (generated from this crate by cbindgen).
//!
//! Everything a call needs comes from the caller: the model file bytes (zero-copy, flash is
//! fine), a `svin_model` storage struct, one workspace buffer per planner, the map layers and
//! the output arrays. No allocation, no global mutable state: calls on separate workspaces
//! may run concurrently (a model may be shared by readers). Every pointer is checked (NULL,
//! alignment, length, the tag of a model or workspace) and every problem is a status code,
//! never undefined behaviour, as long as the caller keeps the documented memory contract
//! (pointers that are not NULL point to memory of the stated size that lives long enough).
//!
//! `#![no_std]`, no `alloc`. On hosted targets the static library links `std` only for its
//! panic runtime (a panic path is never reached: see the no-panic proof in
//! `firmware-sim/nopanic`); on bare metal the `panic-handler` feature supplies one.
#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

#[cfg(not(target_os = "none"))]
extern crate std;

pub mod kinds;
mod memory;
mod model_api;
mod plan_api;
mod plan_inputs;
mod slice_api;
mod status;
mod types;
mod version;
mod workspace;

pub use memory::{SvinModel, SVIN_ALIGN, SVIN_MODEL_SIZE, SVIN_MODEL_WORDS};
pub use model_api::{
    svin_model_check_kind, svin_model_info, svin_model_parse, SvinMapChannel, SvinModelConfig,
    SVIN_MAX_MAP_CHANNELS,
};
pub use plan_api::{
    svin_copy_policy_map, svin_copy_reward_map_f32, svin_copy_reward_map_q16,
    svin_copy_value_map_f32, svin_copy_value_map_q16, svin_greedy_action, svin_plan,
    svin_plan_border, svin_q_values_f32, svin_q_values_q16, svin_reward_f32, svin_reward_q16,
    svin_rollout, svin_value_f32, svin_value_q16,
};
pub use slice_api::{svin_plan_advance, svin_plan_begin, svin_plan_progress};
pub use status::{svin_error_message, SvinStatus};
pub use types::{
    SvinCell, SvinMap, SvinOutcome, SvinPlanOptions, SvinPlanProgress, SvinPlanReport, SvinQF32,
    SvinQQ16, SvinRolloutResult,
};
pub use version::{
    svin_version, SvinVersionInfo, SVIN_CONTRACT_VERSION, SVIN_MODEL_FORMAT_VERSION,
    SVIN_VERSION_MAJOR, SVIN_VERSION_MINOR, SVIN_VERSION_PATCH,
};
pub use workspace::{
    svin_workspace_init, svin_workspace_layout, SvinLayout, SvinWorkspaceKind, SVIN_MAX_PATH,
    SVIN_WS_GRID_WORLD_SIZE, SVIN_WS_TERRAIN_SIZE,
};

/// Bare-metal static library only: a panic is unreachable (the no-panic proof links every
/// C function with an undefined panic handler), so this only stops the core.
#[cfg(all(target_os = "none", feature = "panic-handler"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
