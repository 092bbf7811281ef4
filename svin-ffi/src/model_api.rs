//! Model calls: parse a model file from caller bytes (zero-copy), read its configuration
//! and input conventions, check it against a workspace kind.

use svin_core::model::{MapChannel, MAX_MAP_CHANNELS};

use crate::memory::{self, SvinModel};
use crate::status::{status_of, SvinStatus};
use crate::workspace::SvinWorkspaceKind;

/// Most map layers a model reads (the length of `map_channel_kinds` in `svin_model_config`).
pub const SVIN_MAX_MAP_CHANNELS: usize = 8;
const _: () = assert!(SVIN_MAX_MAP_CHANNELS == MAX_MAP_CHANNELS);

/// What a map layer holds, in `map_channel_kinds` of `svin_model_config` (as `uint32_t`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SvinMapChannel {
    /// No layer (entries at and past `map_channels`).
    #[default]
    None = 0,
    /// Grid world: 1.0 where a cell is an obstacle, 0.0 where free.
    Obstacle = 1,
    /// Grayscale orbital image, 0.0 (black) ..= 1.0 (white), one value per cell.
    OrbitalImage = 2,
    /// Elevation relative to the mean of the planned tile, in units of `elevation_unit_m`:
    /// `(metres - tile mean) / elevation_unit_m`.
    Elevation = 3,
}

impl From<MapChannel> for SvinMapChannel {
    fn from(c: MapChannel) -> Self {
        match c {
            MapChannel::Obstacle => Self::Obstacle,
            MapChannel::OrbitalImage => Self::OrbitalImage,
            MapChannel::Elevation => Self::Elevation,
        }
    }
}

/// What a parsed model needs from its inputs and workspace, and how its map layers are
/// measured: resample a map to `cell_size_m` and fill layer `i` as `map_channel_kinds[i]` says.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SvinModelConfig {
    /// Grid rows the model was built for (most rows of a map it accepts on a workspace of
    /// that capacity).
    pub grid_height: u32,
    /// Grid columns the model was built for.
    pub grid_width: u32,
    /// Map layers a plan takes (the goal layer excluded).
    pub map_channels: u32,
    /// Value-iteration updates per plan (k).
    pub iterations: u32,
    /// Line-buffer rows the model needs in a workspace.
    pub line_rows: u32,
    /// Ground size of one grid cell, metres (0: an abstract grid, the grid world).
    pub cell_size_m: f32,
    /// Metres per unit of an elevation layer (0: the model reads no elevation).
    pub elevation_unit_m: f32,
    /// What each map layer holds, in input order (`svin_map_channel` values; `NONE` past
    /// `map_channels`).
    pub map_channel_kinds: [u32; SVIN_MAX_MAP_CHANNELS],
}

/// Parses and validates the model file `bytes[0..len]` into `model`, without copying the
/// weights. Lifetime rule: the parsed model keeps pointing into `bytes`, so those bytes (in
/// flash or RAM) must stay valid and unchanged for as long as `model` is used by any call.
/// On error `model` holds no model (other calls give BAD_MODEL) and the code says why
/// (one `SVIN_STATUS_MODEL_*` code per model-file defect, or NULL_POINTER, MISALIGNED,
/// BAD_LENGTH).
///
/// # Safety
/// `model` must be NULL or valid for writes of `sizeof(svin_model)` bytes; `bytes` must be
/// NULL or point to `len` readable bytes, kept valid and unchanged as said above.
#[no_mangle]
pub unsafe extern "C" fn svin_model_parse(
    model: *mut SvinModel,
    bytes: *const u8,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { memory::parse_into(model, bytes, len) })
}

/// Writes the configuration of a parsed model into `info`.
/// Errors: NULL_POINTER, MISALIGNED, BAD_MODEL.
///
/// # Safety
/// `model` must be NULL or readable for `sizeof(svin_model)` bytes, its file bytes still
/// valid; `info` must be NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn svin_model_info(
    model: *const SvinModel,
    info: *mut SvinModelConfig,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { model_info(model, info) })
}

/// # Safety
/// As [`svin_model_info`].
unsafe fn model_info(
    model: *const SvinModel,
    info: *mut SvinModelConfig,
) -> Result<(), SvinStatus> {
    // SAFETY: forwarded contract.
    let m = unsafe { memory::model_ref(model)? };
    let c = m.config();
    let to_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let value = SvinModelConfig {
        grid_height: u32::from(c.grid_height),
        grid_width: u32::from(c.grid_width),
        map_channels: to_u32(m.map_channels()),
        iterations: u32::from(c.iterations),
        line_rows: to_u32(m.line_rows()),
        cell_size_m: c.units.cell_size_m,
        elevation_unit_m: c.units.elevation_unit_m,
        map_channel_kinds: core::array::from_fn(|i| {
            let kind = c
                .map_channels
                .get(i)
                .map_or(SvinMapChannel::None, |&ch| ch.into());
            kind as u32
        }),
    };
    // SAFETY: forwarded contract.
    unsafe { memory::write_out(info, value) }
}

/// Checks that a parsed model fits a workspace of `kind` (grid and line buffers), as
/// `svin_plan` will: OK, MODEL_GRID_TOO_LARGE or MODEL_LINE_BUFFERS_TOO_SMALL (or
/// NULL_POINTER, MISALIGNED, BAD_MODEL, BAD_KIND). Lets flight software vet an uplinked model
/// before it replaces the old one.
///
/// # Safety
/// `model` must be NULL or readable for `sizeof(svin_model)` bytes, its file bytes still
/// valid.
#[no_mangle]
pub unsafe extern "C" fn svin_model_check_kind(model: *const SvinModel, kind: u32) -> SvinStatus {
    // SAFETY: forwarded contract.
    let m = match unsafe { memory::model_ref(model) } {
        Ok(m) => m,
        Err(e) => return e,
    };
    match SvinWorkspaceKind::from_u32(kind) {
        Some(k) => status_of(k.fits(m)),
        None => SvinStatus::BadKind,
    }
}
