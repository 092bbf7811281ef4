//! The one status code every C function returns: the FFI layer's own argument checks, then
//! one code per [`ModelError`] variant, then one per [`PlanError`] variant, with a static
//! message string each (`svin_error_message`).

use core::ffi::{c_char, CStr};

use svin_core::{ModelError, PlanError, Stage};

/// Result of every `svin_*` call: `SVIN_STATUS_OK` (0) or why the call did nothing useful.
/// Codes 1..=19 are argument errors of the C layer, 20..=59 mirror `ModelError`, 60.. mirror
/// `PlanError` (`PlanError::Model(e)` gets the code of `e`). Values are stable.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SvinStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is NULL.
    NullPointer = 1,
    /// A model or workspace pointer is not aligned to `SVIN_ALIGN`.
    Misaligned = 2,
    /// The workspace buffer is shorter than its kind needs (`svin_workspace_layout`).
    BufferTooSmall = 3,
    /// The model storage holds no parsed model (never parsed, parse failed, or garbage).
    BadModel = 4,
    /// The workspace buffer was not set up by `svin_workspace_init` (or is garbage).
    BadWorkspace = 5,
    /// The workspace kind value is not one of `svin_workspace_kind`.
    BadKind = 6,
    /// The call needs the other backend (an `_f32` call on a Q16.16 workspace or back).
    WrongKind = 7,
    /// A length argument is too large for any object (over `PTRDIFF_MAX` bytes).
    BadLength = 8,
    /// Model file shorter than magic, version and CRC trailer.
    ModelTooShort = 20,
    /// Model file does not start with "SVIN".
    ModelBadMagic = 21,
    /// Model format version not supported by this build.
    ModelUnsupportedVersion = 22,
    /// Model file CRC-32 trailer does not match: corrupted.
    ModelBadCrc = 23,
    /// Model body does not decode (incompatible writer or limits exceeded).
    ModelDecode = 24,
    /// Bytes left between the model body and its CRC trailer.
    ModelTrailingBytes = 25,
    /// Model grid size is zero.
    ModelEmptyGrid = 26,
    /// Model gamma not in (0, 1].
    ModelBadGamma = 27,
    /// Model iteration count not in 1..=1024.
    ModelBadIterations = 28,
    /// Model beta not finite and > 0.
    ModelBadBeta = 29,
    /// A model step weight is not finite and >= 0.
    ModelBadStepWeight = 30,
    /// Model has no layers.
    ModelNoLayers = 31,
    /// A layer has 0 or too many channels.
    ModelBadChannelCount = 32,
    /// First layer inputs are not map channels + goal.
    ModelFirstLayerInputs = 33,
    /// A layer's inputs differ from the previous layer's outputs.
    ModelLayerChain = 34,
    /// A kernel is even, 0 or too large.
    ModelBadKernel = 35,
    /// The last layer does not have exactly one output channel.
    ModelLastLayerOutputs = 36,
    /// A layer's weight count does not match its shape.
    ModelWeightCount = 37,
    /// A layer's scale count does not match its outputs.
    ModelScaleCount = 38,
    /// A layer's bias count does not match its outputs.
    ModelBiasCount = 39,
    /// A scale is NaN or infinite.
    ModelNonFiniteScale = 40,
    /// A scale is <= 0.
    ModelNonPositiveScale = 41,
    /// A bias is NaN or infinite.
    ModelNonFiniteBias = 42,
    /// The model grid exceeds the workspace capacity.
    ModelGridTooLarge = 43,
    /// The model needs more line-buffer rows than the workspace has.
    ModelLineBuffersTooSmall = 44,
    /// The model's cell size is not finite and >= 0 (or 0 with image or elevation layers).
    ModelBadCellSize = 45,
    /// The model's elevation unit is not finite and >= 0 (or 0 with an elevation layer).
    ModelBadElevationUnit = 46,
    /// Map height or width is 0.
    EmptyGrid = 60,
    /// The map grid exceeds the workspace capacity.
    GridTooLarge = 61,
    /// The map layers length is not map_channels * height * width.
    MapSize = 62,
    /// A map value is NaN or infinite.
    NonFiniteInput = 63,
    /// The goal cell is outside the map.
    GoalOutOfBounds = 64,
    /// The start or queried cell is outside the planned map.
    CellOutOfBounds = 65,
    /// The early-stop tolerance is NaN, infinite or negative.
    BadTolerance = 66,
    /// f32 backend: the reward map overflowed to inf/NaN.
    NonFiniteReward = 67,
    /// f32 backend: value iteration overflowed to inf/NaN.
    NonFiniteValue = 68,
    /// f32 backend: the final Q values overflowed to inf/NaN.
    NonFinitePolicy = 69,
    /// The workspace holds no successful plan (none yet, or the last one failed).
    NotPlanned = 70,
    /// The output buffer length is not height * width of the plan.
    OutputSize = 71,
    /// Internal invariant failed (unreachable; please report).
    Internal = 72,
    /// The border values are not 2 * (height + width) + 4.
    BorderSize = 73,
    /// A border value is NaN or infinite.
    NonFiniteBorder = 74,
    /// A goal beyond the grid needs border values.
    MissingBorder = 75,
    /// The plan's goal lies beyond the grid: it has no goal cell.
    GoalBeyondGrid = 76,
    /// `svin_plan_advance` without a plan begun by `svin_plan_begin` (or after it failed).
    NotBegun = 77,
    /// `svin_plan_advance` with another model or map than `svin_plan_begin` had.
    InputsChanged = 78,
}

impl SvinStatus {
    /// Every status, for code lookup.
    pub const ALL: [SvinStatus; 55] = {
        use SvinStatus::*;
        [
            Ok,
            NullPointer,
            Misaligned,
            BufferTooSmall,
            BadModel,
            BadWorkspace,
            BadKind,
            WrongKind,
            BadLength,
            ModelTooShort,
            ModelBadMagic,
            ModelUnsupportedVersion,
            ModelBadCrc,
            ModelDecode,
            ModelTrailingBytes,
            ModelEmptyGrid,
            ModelBadGamma,
            ModelBadIterations,
            ModelBadBeta,
            ModelBadStepWeight,
            ModelNoLayers,
            ModelBadChannelCount,
            ModelFirstLayerInputs,
            ModelLayerChain,
            ModelBadKernel,
            ModelLastLayerOutputs,
            ModelWeightCount,
            ModelScaleCount,
            ModelBiasCount,
            ModelNonFiniteScale,
            ModelNonPositiveScale,
            ModelNonFiniteBias,
            ModelGridTooLarge,
            ModelLineBuffersTooSmall,
            ModelBadCellSize,
            ModelBadElevationUnit,
            EmptyGrid,
            GridTooLarge,
            MapSize,
            NonFiniteInput,
            GoalOutOfBounds,
            CellOutOfBounds,
            BadTolerance,
            NonFiniteReward,
            NonFiniteValue,
            NonFinitePolicy,
            NotPlanned,
            OutputSize,
            Internal,
            BorderSize,
            NonFiniteBorder,
            MissingBorder,
            GoalBeyondGrid,
            NotBegun,
            InputsChanged,
        ]
    };

    /// The status with C value `code`, if any.
    pub fn from_code(code: i32) -> Option<Self> {
        Self::ALL.iter().copied().find(|&s| s as i32 == code)
    }

    /// Static, NUL-terminated English message.
    pub const fn message(self) -> &'static CStr {
        use SvinStatus::*;
        match self {
            Ok => c"ok",
            NullPointer => c"a required pointer argument is NULL",
            Misaligned => c"model or workspace pointer not aligned to SVIN_ALIGN",
            BufferTooSmall => c"workspace buffer shorter than its kind needs",
            BadModel => c"model storage holds no parsed model",
            BadWorkspace => c"workspace buffer not initialised by svin_workspace_init",
            BadKind => c"unknown workspace kind",
            WrongKind => c"call is for the other backend of this workspace",
            BadLength => c"length argument too large for any object",
            ModelTooShort => c"model file too short",
            ModelBadMagic => c"not a model file (bad magic)",
            ModelUnsupportedVersion => c"unsupported model format version",
            ModelBadCrc => c"model file corrupted (CRC-32 mismatch)",
            ModelDecode => c"model file body does not decode",
            ModelTrailingBytes => c"model file has bytes between body and CRC trailer",
            ModelEmptyGrid => c"model grid size is zero",
            ModelBadGamma => c"model gamma not in (0, 1]",
            ModelBadIterations => c"model iterations not in 1..=1024",
            ModelBadBeta => c"model beta not finite and > 0",
            ModelBadStepWeight => c"model step weight not finite and >= 0",
            ModelNoLayers => c"model has no layers",
            ModelBadChannelCount => c"model layer channel count out of range",
            ModelFirstLayerInputs => c"model first layer inputs are not map channels + goal",
            ModelLayerChain => c"model layer inputs differ from previous layer outputs",
            ModelBadKernel => c"model kernel not odd in 1..=7",
            ModelLastLayerOutputs => c"model last layer does not have one output channel",
            ModelWeightCount => c"model layer weight count does not match its shape",
            ModelScaleCount => c"model layer scale count does not match its outputs",
            ModelBiasCount => c"model layer bias count does not match its outputs",
            ModelNonFiniteScale => c"model scale is not finite",
            ModelNonPositiveScale => c"model scale is <= 0",
            ModelNonFiniteBias => c"model bias is not finite",
            ModelGridTooLarge => c"model grid exceeds the workspace capacity",
            ModelLineBuffersTooSmall => c"model needs more line-buffer rows than the workspace has",
            ModelBadCellSize => {
                c"model cell size not finite and >= 0 (> 0 for image or elevation layers)"
            }
            ModelBadElevationUnit => {
                c"model elevation unit not finite and >= 0 (> 0 for an elevation layer)"
            }
            EmptyGrid => c"map grid has zero rows or columns",
            GridTooLarge => c"map grid exceeds the workspace capacity",
            MapSize => c"map layers length is not map_channels * height * width",
            NonFiniteInput => c"map value is NaN or infinite",
            GoalOutOfBounds => c"goal cell is outside the map",
            CellOutOfBounds => c"cell is outside the planned map",
            BadTolerance => c"early-stop tolerance is not finite and >= 0",
            NonFiniteReward => c"f32 overflow to inf/NaN in the reward map",
            NonFiniteValue => c"f32 overflow to inf/NaN in value iteration",
            NonFinitePolicy => c"f32 overflow to inf/NaN in the final Q values",
            NotPlanned => c"no successful plan in this workspace",
            OutputSize => c"output buffer length is not height * width",
            Internal => c"internal invariant failed (please report)",
            BorderSize => c"border values are not 2 * (height + width) + 4",
            NonFiniteBorder => c"a border value is NaN or infinite",
            MissingBorder => c"a goal beyond the grid needs border values",
            GoalBeyondGrid => c"the plan's goal lies beyond the grid",
            NotBegun => c"no sliced plan in progress in this workspace",
            InputsChanged => c"plan advanced with another model or map than it began with",
        }
    }
}

impl From<ModelError> for SvinStatus {
    // Not inlined: one copy serves every C function (flash of the C layer).
    #[inline(never)]
    fn from(e: ModelError) -> Self {
        use ModelError as E;
        match e {
            E::TooShort { .. } => Self::ModelTooShort,
            E::BadMagic { .. } => Self::ModelBadMagic,
            E::UnsupportedVersion { .. } => Self::ModelUnsupportedVersion,
            E::BadCrc { .. } => Self::ModelBadCrc,
            E::Decode => Self::ModelDecode,
            E::TrailingBytes => Self::ModelTrailingBytes,
            E::EmptyGrid => Self::ModelEmptyGrid,
            E::BadGamma { .. } => Self::ModelBadGamma,
            E::BadIterations { .. } => Self::ModelBadIterations,
            E::BadBeta { .. } => Self::ModelBadBeta,
            E::BadStepWeight { .. } => Self::ModelBadStepWeight,
            E::NoLayers => Self::ModelNoLayers,
            E::BadChannelCount { .. } => Self::ModelBadChannelCount,
            E::FirstLayerInputs { .. } => Self::ModelFirstLayerInputs,
            E::LayerChain { .. } => Self::ModelLayerChain,
            E::BadKernel { .. } => Self::ModelBadKernel,
            E::LastLayerOutputs { .. } => Self::ModelLastLayerOutputs,
            E::WeightCount { .. } => Self::ModelWeightCount,
            E::ScaleCount { .. } => Self::ModelScaleCount,
            E::BiasCount { .. } => Self::ModelBiasCount,
            E::NonFiniteScale { .. } => Self::ModelNonFiniteScale,
            E::NonPositiveScale { .. } => Self::ModelNonPositiveScale,
            E::NonFiniteBias { .. } => Self::ModelNonFiniteBias,
            E::GridTooLarge { .. } => Self::ModelGridTooLarge,
            E::LineBuffersTooSmall { .. } => Self::ModelLineBuffersTooSmall,
            E::BadCellSize { .. } => Self::ModelBadCellSize,
            E::BadElevationUnit { .. } => Self::ModelBadElevationUnit,
        }
    }
}

impl From<PlanError> for SvinStatus {
    // Not inlined: one copy serves every C function (flash of the C layer).
    #[inline(never)]
    fn from(e: PlanError) -> Self {
        use PlanError as E;
        match e {
            E::Model(m) => m.into(),
            E::EmptyGrid => Self::EmptyGrid,
            E::GridTooLarge { .. } => Self::GridTooLarge,
            E::MapSize { .. } => Self::MapSize,
            E::NonFiniteInput { .. } => Self::NonFiniteInput,
            E::GoalOutOfBounds(_) => Self::GoalOutOfBounds,
            E::CellOutOfBounds(_) => Self::CellOutOfBounds,
            E::BadTolerance => Self::BadTolerance,
            E::NonFinite { stage } => match stage {
                Stage::Reward => Self::NonFiniteReward,
                Stage::ValueIteration => Self::NonFiniteValue,
                Stage::Policy => Self::NonFinitePolicy,
            },
            E::NotPlanned => Self::NotPlanned,
            E::OutputSize { .. } => Self::OutputSize,
            E::Internal => Self::Internal,
            E::BorderSize { .. } => Self::BorderSize,
            E::NonFiniteBorder { .. } => Self::NonFiniteBorder,
            E::MissingBorder => Self::MissingBorder,
            E::GoalBeyondGrid => Self::GoalBeyondGrid,
            E::NotBegun => Self::NotBegun,
            E::InputsChanged => Self::InputsChanged,
        }
    }
}

/// `Ok(())` as `SVIN_STATUS_OK`, an error as its code.
pub(crate) fn status_of<E: Into<SvinStatus>>(r: Result<(), E>) -> SvinStatus {
    match r {
        Ok(()) => SvinStatus::Ok,
        Err(e) => e.into(),
    }
}

/// The static NUL-terminated message of a status code; codes that are no status give
/// "unknown status code". Never NULL; the string must not be freed or written.
#[no_mangle]
pub extern "C" fn svin_error_message(code: i32) -> *const c_char {
    match SvinStatus::from_code(code) {
        Some(s) => s.message().as_ptr(),
        None => c"unknown status code".as_ptr(),
    }
}
