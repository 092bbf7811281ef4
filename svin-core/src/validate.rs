//! The input checks of [`Workspace::plan`](crate::Workspace::plan), run before any work so a
//! refused plan touches nothing but the "planned" flag.

use crate::error::PlanError;
use crate::model::{Capacity, Model};
use crate::types::{border_len, Goal, MapInput, PlanOptions};

/// Checks, in order: model capacity, grid size, map length, finite map values, border
/// length and finite border values, goal in bounds (or a border for a goal beyond the grid),
/// tolerance. The first failing check is the error.
pub(crate) fn check_plan_inputs(
    model: &Model<'_>,
    map: &MapInput<'_>,
    goal: Goal,
    opts: &PlanOptions,
    cap: Capacity,
) -> Result<(), PlanError> {
    model.check_capacity(cap)?;
    check_grid(map, cap)?;
    check_map_values(model, map)?;
    check_border(map)?;
    match goal {
        Goal::Cell(g) if usize::from(g.row) >= map.height || usize::from(g.col) >= map.width => {
            return Err(PlanError::GoalOutOfBounds(g))
        }
        Goal::Beyond if map.border.is_none() => return Err(PlanError::MissingBorder),
        _ => {}
    }
    check_tolerance(opts)
}

/// The border, when given, holds exactly [`border_len`] values, all finite.
fn check_border(map: &MapInput<'_>) -> Result<(), PlanError> {
    let Some(b) = map.border else {
        return Ok(());
    };
    let expected = border_len(map.height, map.width);
    if b.len() != expected {
        return Err(PlanError::BorderSize {
            expected,
            found: b.len(),
        });
    }
    match b.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PlanError::NonFiniteBorder { index }),
        None => Ok(()),
    }
}

/// The grid is non-empty, within the workspace capacity and addressable by [`Cell`] (`u16`).
fn check_grid(map: &MapInput<'_>, cap: Capacity) -> Result<(), PlanError> {
    let (h, w) = (map.height, map.width);
    if h == 0 || w == 0 {
        return Err(PlanError::EmptyGrid);
    }
    if h > cap.height || w > cap.width || h > usize::from(u16::MAX) || w > usize::from(u16::MAX) {
        return Err(PlanError::GridTooLarge {
            height: h,
            width: w,
            cap_height: cap.height,
            cap_width: cap.width,
        });
    }
    Ok(())
}

/// The map holds exactly `map_channels * height * width` values, all finite.
fn check_map_values(model: &Model<'_>, map: &MapInput<'_>) -> Result<(), PlanError> {
    // h <= H, w <= W and channels <= 8: no overflow for any array that fits in memory.
    let expected = model
        .map_channels()
        .checked_mul(map.height)
        .and_then(|x| x.checked_mul(map.width))
        .ok_or(PlanError::Internal)?;
    if map.layers.len() != expected {
        return Err(PlanError::MapSize {
            expected,
            found: map.layers.len(),
        });
    }
    if let Some(index) = map.layers.iter().position(|x| !x.is_finite()) {
        return Err(PlanError::NonFiniteInput { index });
    }
    Ok(())
}

/// The early-stop tolerance, when given, is finite and >= 0.
fn check_tolerance(opts: &PlanOptions) -> Result<(), PlanError> {
    if let Some(t) = opts.early_stop_tol {
        if !(t.is_finite() && t >= 0.0) {
            return Err(PlanError::BadTolerance);
        }
    }
    Ok(())
}
