//! The C plan arguments (model, map, border values, options) as svin-core inputs, checked
//! in one place for the one-shot and the sliced plan calls.

use svin_core::{MapInput, Model, PlanOptions};

use crate::memory::{self, SvinModel};
use crate::status::SvinStatus;
use crate::types::{SvinMap, SvinPlanOptions};

/// The model and the map (with its border values when `border` is not NULL) of a plan call.
/// A `layers_len` longer than the model reads is MAP_SIZE and a border length other than
/// `2 * (height + width) + 4` is BORDER_SIZE, both before any slice is made of the caller's
/// arrays (svin-core's checks, in its order, see the rest).
///
/// # Safety
/// `model`: NULL or readable `svin_model` storage (its file bytes still valid). `map`: NULL or
/// one readable `svin_map` whose `layers` is NULL or points to `layers_len` floats. `border`:
/// NULL or `border_len` readable floats. All of them unchanged for `'a`.
pub(crate) unsafe fn model_and_map<'a>(
    model: *const SvinModel,
    map: *const SvinMap,
    border: *const f32,
    border_len: usize,
) -> Result<(&'a Model<'a>, MapInput<'a>), SvinStatus> {
    // SAFETY: forwarded contract.
    let (model, map) = unsafe {
        let model = memory::model_ref(model)?;
        let map = *memory::slice_in(map, 1)?
            .first()
            .ok_or(SvinStatus::Internal)?;
        (model, map)
    };
    let needed = model
        .map_channels()
        .saturating_mul(map.height)
        .saturating_mul(map.width);
    if map.layers_len > needed {
        return Err(SvinStatus::MapSize);
    }
    // SAFETY: forwarded contract.
    let layers = unsafe { memory::slice_in(map.layers, map.layers_len)? };
    let mut input = MapInput::new(map.height, map.width, layers);
    if !border.is_null() {
        if border_len != svin_core::border_len(map.height, map.width) {
            return Err(SvinStatus::BorderSize);
        }
        // SAFETY: forwarded contract.
        input = input.with_border(unsafe { memory::slice_in(border, border_len)? });
    }
    Ok((model, input))
}

/// The plan options (`options` NULL: the defaults).
///
/// # Safety
/// `options`: NULL or one readable `svin_plan_options`.
pub(crate) unsafe fn options(options: *const SvinPlanOptions) -> Result<PlanOptions, SvinStatus> {
    if options.is_null() {
        return Ok(PlanOptions::default());
    }
    // SAFETY: non-null, so one readable `svin_plan_options` (caller contract).
    let o = unsafe {
        *memory::slice_in(options, 1)?
            .first()
            .ok_or(SvinStatus::Internal)?
    };
    Ok(PlanOptions {
        early_stop_tol: (o.early_stop != 0).then_some(o.early_stop_tol),
    })
}
