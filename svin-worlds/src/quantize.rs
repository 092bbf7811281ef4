//! The value grids of the dataset file's compact encodings (`dataset_file`), as
//! quantizers: a generator that rounds its values with these stores them losslessly in one
//! or two bytes each (the terrain generator does, for its image, elevation and cost).

/// Quantizes `v` (clamped to 0..=1) to the `U8Unit` grid, steps of 1/255, so the stored
/// value is the generated one.
pub fn quantize_unit(v: f32) -> f32 {
    ((v.clamp(0.0, 1.0) * 255.0).round() as u8) as f32 / 255.0
}

/// Quantizes `v` to the `I16Milli` grid, steps of 1/1000 (saturating at the i16 range).
pub fn quantize_milli(v: f32) -> f32 {
    ((v * 1000.0).round().clamp(-32768.0, 32767.0) as i16) as f32 / 1000.0
}

/// Quantizes a positive cost to the `U16Inf256` grid, steps of 1/256 (+inf stays +inf;
/// finite costs are clamped to 1/256 ..= 65534/256).
pub fn quantize_cost(v: f32) -> f32 {
    if v == f32::INFINITY {
        v
    } else {
        ((v * 256.0).round().clamp(1.0, 65534.0) as u16) as f32 / 256.0
    }
}
