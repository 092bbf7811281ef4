//! The one place that states what a model's input channels mean in physical
//! units: the cell size, which channel is the orbital image (0..1) and which
//! the elevation (metres relative to the window mean, divided by a scale),
//! and the body its maps are of. Every command that turns a DTM or an image
//! into model input reads these conventions instead of hard-wiring them.

use svin_core::model::{InputUnits, MapChannel};
use svin_nn::model::FloatModel;

/// A model's input conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct InputConventions {
    /// The cell size and elevation unit the model's file states.
    pub units: InputUnits,
    /// Index of the orbital-image channel (reflectance 0..1), if the model reads one.
    pub image_channel: Option<usize>,
    /// Index of the elevation channel, if any: the model reads
    /// `(metres - window mean) / units.elevation_unit_m`.
    pub elevation_channel: Option<usize>,
    /// The body the model's terrain is of.
    pub body: &'static str,
    /// That body's equatorial radius (metres), to recognise its maps' CRS.
    pub body_radius_m: f64,
}

/// The conventions of `model`: the cell size and elevation unit its file states
/// (`FloatModel::units`) and its layers' order ([`conventions_of`]).
pub fn input_conventions(model: &FloatModel) -> InputConventions {
    conventions_of(&model.map_channels, model.units())
}

/// The conventions of maps with `channels` in `units`, on the body of the terrain
/// generator every model was trained on (Mars-like terrain): what a command that
/// makes model inputs without a model (`svin-train gen drives`) reads.
pub fn conventions_of(channels: &[MapChannel], units: InputUnits) -> InputConventions {
    let find = |c: MapChannel| channels.iter().position(|&m| m == c);
    InputConventions {
        units,
        image_channel: find(MapChannel::OrbitalImage),
        elevation_channel: find(MapChannel::Elevation),
        body: "Mars",
        body_radius_m: 3_396_190.0,
    }
}
