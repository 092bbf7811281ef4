//! `.npy` maps, rewards, values and policies, readable from numpy as is.

use anyhow::{bail, Context};
use ndarray::{Array2, ArrayD, IxDyn};
use ndarray_npy::{ReadNpyError, ReadNpyExt, WritableElement, WriteNpyExt};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Reads any real or integer `.npy` array (f32, f64, i8..i64, u8..u64, bool)
/// from a seekable reader, converted to f64.
pub fn read_any_f64<R: Read + Seek>(mut r: R) -> anyhow::Result<ArrayD<f64>> {
    macro_rules! try_as {
        ($($t:ty),*) => {
            $(
                r.seek(SeekFrom::Start(0))?;
                match ArrayD::<$t>::read_npy(&mut r) {
                    Ok(a) => return Ok(a.mapv(|v| v as f64)),
                    Err(ReadNpyError::WrongDescriptor(_)) => {}
                    Err(e) => return Err(e.into()),
                }
            )*
        };
    }
    try_as!(f32, f64, u8, i64, i32, i16, i8, u16, u32, u64);
    r.seek(SeekFrom::Start(0))?;
    match ArrayD::<bool>::read_npy(&mut r) {
        Ok(a) => Ok(a.mapv(|v| v as u8 as f64)),
        Err(ReadNpyError::WrongDescriptor(d)) => bail!("unsupported element type {d}"),
        Err(e) => Err(e.into()),
    }
}

/// Reads an H x W map (any real or integer dtype) as f32, row-major. Errors
/// name the file: not a 2-D array, or a non-finite value with its cell.
pub fn read_map(path: &Path) -> anyhow::Result<(usize, usize, Vec<f32>)> {
    let (h, w, v) = read_map_allow_nonfinite(path)?;
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        bail!(
            "{}: value {} at (row {}, col {}) is not finite",
            path.display(),
            v[k],
            k / w,
            k % w
        );
    }
    Ok((h, w, v))
}

/// Like [`read_map`] but accepts infinities and NaN (e.g. a cost map with
/// impassable cells).
pub fn read_map_allow_nonfinite(path: &Path) -> anyhow::Result<(usize, usize, Vec<f32>)> {
    let f = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let a = read_any_f64(std::io::BufReader::new(f))
        .with_context(|| format!("reading {}", path.display()))?;
    if a.ndim() != 2 || a.shape()[0] == 0 || a.shape()[1] == 0 {
        bail!(
            "{}: expected a non-empty 2-D (H x W) array, found shape {:?}",
            path.display(),
            a.shape()
        );
    }
    let (h, w) = (a.shape()[0], a.shape()[1]);
    Ok((h, w, a.iter().map(|&x| x as f32).collect()))
}

/// Reads a C x H x W (or H x W, as C = 1) stack of map layers as f32, layout
/// `(ch * H + row) * W + col`; all values must be finite.
pub fn read_layers(path: &Path) -> anyhow::Result<(usize, usize, usize, Vec<f32>)> {
    let f = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let a = read_any_f64(std::io::BufReader::new(f))
        .with_context(|| format!("reading {}", path.display()))?;
    let (c, h, w) = match a.shape() {
        &[h, w] => (1, h, w),
        &[c, h, w] => (c, h, w),
        s => bail!(
            "{}: expected an H x W or C x H x W array, found shape {s:?}",
            path.display()
        ),
    };
    if c * h * w == 0 {
        bail!("{}: empty array {:?}", path.display(), a.shape());
    }
    let v: Vec<f32> = a.iter().map(|&x| x as f32).collect();
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        bail!(
            "{}: layer {} (row {}, col {}) is not finite",
            path.display(),
            k / (h * w),
            k % (h * w) / w,
            k % w
        );
    }
    Ok((c, h, w, v))
}

/// Writes an H x W f32 map (row-major) as `.npy`, atomically.
pub fn write_map_f32(path: &Path, h: usize, w: usize, data: &[f32]) -> anyhow::Result<()> {
    write_map(path, h, w, data)
}

/// Writes an H x W u8 map (e.g. policy action indices) as `.npy`, atomically.
pub fn write_map_u8(path: &Path, h: usize, w: usize, data: &[u8]) -> anyhow::Result<()> {
    write_map(path, h, w, data)
}

/// Writes an H x W map (row-major) of any `.npy` element type, atomically.
fn write_map<T: WritableElement + Clone>(
    path: &Path,
    h: usize,
    w: usize,
    data: &[T],
) -> anyhow::Result<()> {
    let a = Array2::from_shape_vec((h, w), data.to_vec()).with_context(|| {
        format!(
            "writing {}: {} values for {h}x{w}",
            path.display(),
            data.len()
        )
    })?;
    crate::fs::atomic_write(path, |wr| Ok(a.write_npy(wr)?))
}

/// Writes a C x H x W f32 stack as `.npy`, atomically.
pub fn write_layers_f32(
    path: &Path,
    c: usize,
    h: usize,
    w: usize,
    data: &[f32],
) -> anyhow::Result<()> {
    let a = ArrayD::from_shape_vec(IxDyn(&[c, h, w]), data.to_vec()).with_context(|| {
        format!(
            "writing {}: {} values for {c}x{h}x{w}",
            path.display(),
            data.len()
        )
    })?;
    crate::fs::atomic_write(path, |wr| Ok(a.write_npy(wr)?))
}
