//! The dataset file format (`.svds`).
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"SVINDSET"
//! 8       4     format version, u32 little-endian (currently 1)
//! 12      8     header length L, u64 little-endian
//! 20      L     header: postcard encoding of `FileHeader` (dataset meta,
//!               number of maps, one value encoding per map layer and one for
//!               the cost, train and test demonstrations)
//! 20+L    B     map data: for each map, each layer then the cost, H*W values
//!               in row-major order, each in its layer's encoding
//! 20+L+B  4     CRC-32 (ISO-HDLC, as zlib) of every byte before it, u32 LE
//! ```
//!
//! Value encodings are lossless by construction: the writer picks, per layer
//! (over all maps), the most compact encoding that reproduces every f32 bit
//! for bit, so what a trainer reads is exactly what the generator made.
//! - `F32`: 4 bytes, the f32 little-endian bits.
//! - `U8Unit`: 1 byte q, value `q as f32 / 255.0` (images and 0/1 masks; the
//!   terrain generator quantizes its image to this grid on purpose, with
//!   [`crate::quantize`]).
//! - `I16Milli`: 2 bytes LE signed q, value `q as f32 / 1000.0` (elevation in
//!   units of 10 m at 1 cm resolution).
//! - `U16Inf256`: 2 bytes LE q, value `q as f32 / 256.0`, `0xFFFF` = +inf
//!   (expert costs, with impassable cells).
//!
//! Reading checks magic, version, sizes and CRC, then every dataset
//! invariant ([`Dataset::validate`]); errors are one line naming the file.

use crate::{Dataset, DatasetMeta, Demo, Map};
use anyhow::{bail, Context};
use crc::{Crc, Table, CRC_32_ISO_HDLC};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// File magic.
pub const MAGIC: &[u8; 8] = b"SVINDSET";
/// Current format version.
pub const VERSION: u32 = 1;
const PREFIX: usize = 20;

static CRC32: Crc<u32, Table<16>> = Crc::<u32, Table<16>>::new(&CRC_32_ISO_HDLC);

/// How the f32 values of one layer are stored (see the module docs).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Raw f32 bits.
    F32,
    /// `q / 255`, q in 0..=255.
    U8Unit,
    /// `q / 1000`, q an i16.
    I16Milli,
    /// `q / 256`, q in 0..0xFFFF; 0xFFFF is +inf.
    U16Inf256,
}

impl Encoding {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            Encoding::F32 => 4,
            Encoding::U8Unit => 1,
            Encoding::I16Milli | Encoding::U16Inf256 => 2,
        }
    }

    fn encode_one(self, v: f32) -> Option<[u8; 4]> {
        let mut out = [0u8; 4];
        match self {
            Encoding::F32 => out = v.to_le_bytes(),
            Encoding::U8Unit => {
                let q = (v * 255.0).round();
                if !(0.0..=255.0).contains(&q) || (q as u8) as f32 / 255.0 != v {
                    return None;
                }
                out[0] = q as u8;
            }
            Encoding::I16Milli => {
                let q = (v * 1000.0).round();
                if !(-32768.0..=32767.0).contains(&q) || (q as i16) as f32 / 1000.0 != v {
                    return None;
                }
                out[..2].copy_from_slice(&(q as i16).to_le_bytes());
            }
            Encoding::U16Inf256 => {
                let q = if v == f32::INFINITY {
                    0xFFFF
                } else {
                    let q = (v * 256.0).round();
                    if !(0.0..65535.0).contains(&q) || (q as u16) as f32 / 256.0 != v {
                        return None;
                    }
                    q as u16
                };
                out[..2].copy_from_slice(&q.to_le_bytes());
            }
        }
        Some(out)
    }

    fn decode(self, bytes: &[u8], out: &mut [f32]) {
        match self {
            Encoding::F32 => {
                for (o, b) in out.iter_mut().zip(bytes.chunks_exact(4)) {
                    *o = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                }
            }
            Encoding::U8Unit => {
                for (o, &b) in out.iter_mut().zip(bytes) {
                    *o = b as f32 / 255.0;
                }
            }
            Encoding::I16Milli => {
                for (o, b) in out.iter_mut().zip(bytes.chunks_exact(2)) {
                    *o = i16::from_le_bytes([b[0], b[1]]) as f32 / 1000.0;
                }
            }
            Encoding::U16Inf256 => {
                for (o, b) in out.iter_mut().zip(bytes.chunks_exact(2)) {
                    let q = u16::from_le_bytes([b[0], b[1]]);
                    *o = if q == 0xFFFF {
                        f32::INFINITY
                    } else {
                        q as f32 / 256.0
                    };
                }
            }
        }
    }

    /// The most compact encoding that stores all of `values` losslessly.
    pub fn best_for<'a>(values: impl Iterator<Item = &'a [f32]> + Clone) -> Encoding {
        for e in [Encoding::U8Unit, Encoding::I16Milli, Encoding::U16Inf256] {
            let ok = values
                .clone()
                .all(|s| s.iter().all(|&v| e.encode_one(v).is_some()));
            if ok {
                return e;
            }
        }
        Encoding::F32
    }
}

#[derive(Serialize, Deserialize)]
struct FileHeader {
    meta: DatasetMeta,
    maps: u64,
    layer_encodings: Vec<Encoding>,
    cost_encoding: Encoding,
    train: Vec<Demo>,
    test: Vec<Demo>,
}

/// Serializes a dataset into the file format (the whole file, CRC included).
pub fn write_dataset_bytes(ds: &Dataset, out: &mut impl Write) -> anyhow::Result<()> {
    let (h, w, c) = (ds.meta.height, ds.meta.width, ds.channels());
    let n = h * w;
    for (i, m) in ds.maps.iter().enumerate() {
        if m.layers.len() != c * n || m.cost.len() != n {
            bail!("map {i} has the wrong number of values for {c}x{h}x{w}");
        }
    }
    let layer_encodings: Vec<Encoding> = (0..c)
        .map(|ch| Encoding::best_for(ds.maps.iter().map(move |m| &m.layers[ch * n..(ch + 1) * n])))
        .collect();
    let cost_encoding = Encoding::best_for(ds.maps.iter().map(|m| &m.cost[..]));
    let header = FileHeader {
        meta: ds.meta.clone(),
        maps: ds.maps.len() as u64,
        layer_encodings: layer_encodings.clone(),
        cost_encoding,
        train: ds.train.clone(),
        test: ds.test.clone(),
    };
    let hb = postcard::to_allocvec(&header).context("encoding the header")?;
    let mut digest = CRC32.digest();
    let mut put = |bytes: &[u8], out: &mut dyn Write| -> std::io::Result<()> {
        digest.update(bytes);
        out.write_all(bytes)
    };
    put(MAGIC, out)?;
    put(&VERSION.to_le_bytes(), out)?;
    put(&(hb.len() as u64).to_le_bytes(), out)?;
    put(&hb, out)?;
    // Encode maps in parallel, write them in order.
    let encs: Vec<Encoding> = layer_encodings
        .iter()
        .copied()
        .chain(std::iter::once(cost_encoding))
        .collect();
    let map_bytes: usize = encs.iter().map(|e| e.size() * n).sum();
    for chunk in ds.maps.chunks(256) {
        let blobs: Vec<Vec<u8>> = chunk
            .par_iter()
            .map(|m| {
                let mut b = Vec::with_capacity(map_bytes);
                for (k, e) in encs.iter().enumerate() {
                    let vals = if k < c {
                        &m.layers[k * n..(k + 1) * n]
                    } else {
                        &m.cost[..]
                    };
                    for &v in vals {
                        let q = e.encode_one(v).expect("encoding chosen to be lossless");
                        b.extend_from_slice(&q[..e.size()]);
                    }
                }
                b
            })
            .collect();
        for b in &blobs {
            put(b, out)?;
        }
    }
    let crc = digest.finalize();
    out.write_all(&crc.to_le_bytes())?;
    Ok(())
}

/// The header of a dataset file with its length, whether the CRC matches and the
/// stored CRC (the CRC is only an error once the sizes are known to be right).
fn read_header(bytes: &[u8]) -> anyhow::Result<(FileHeader, usize, bool, u32)> {
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        bail!("not a dataset file (bad magic; expected \"SVINDSET\")");
    }
    if bytes.len() < PREFIX + 4 {
        bail!("truncated: {} bytes, too short for the header", bytes.len());
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != VERSION {
        bail!("unsupported format version {version} (this build reads {VERSION})");
    }
    let hl = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    if hl > (bytes.len() - PREFIX - 4) as u64 {
        bail!(
            "truncated or corrupted: header length {hl} exceeds the {} bytes in the file",
            bytes.len()
        );
    }
    let hl = hl as usize;
    let body_end = bytes.len() - 4;
    let stored = u32::from_le_bytes(bytes[body_end..].try_into().unwrap());
    let crc_ok = CRC32.checksum(&bytes[..body_end]) == stored;
    let header: FileHeader = match postcard::from_bytes(&bytes[PREFIX..PREFIX + hl]) {
        Ok(h) => h,
        Err(e) if crc_ok => bail!("header does not decode: {e}"),
        Err(_) => bail!("corrupted or truncated: CRC mismatch and the header does not decode"),
    };
    Ok((header, hl, crc_ok, stored))
}

/// Decodes `count` maps of `c` layers plus the cost, `n` cells each, from the blob.
fn decode_maps(blob: &[u8], encs: &[Encoding], c: usize, n: usize, count: usize) -> Vec<Map> {
    let map_bytes: usize = encs.iter().map(|e| e.size() * n).sum();
    blob.par_chunks_exact(map_bytes.max(1))
        .take(count)
        .map(|b| {
            let mut layers = vec![0f32; c * n];
            let mut cost = vec![0f32; n];
            let mut off = 0;
            for (k, e) in encs.iter().enumerate() {
                let len = e.size() * n;
                let dst = if k < c {
                    &mut layers[k * n..(k + 1) * n]
                } else {
                    &mut cost[..]
                };
                e.decode(&b[off..off + len], dst);
                off += len;
            }
            Map { layers, cost }
        })
        .collect()
}

/// Parses and validates a dataset file's bytes. Errors say what is wrong
/// (without the file name; [`load_dataset`] adds it).
pub fn read_dataset_bytes(bytes: &[u8]) -> anyhow::Result<Dataset> {
    let (header, hl, crc_ok, stored) = read_header(bytes)?;
    let body_end = bytes.len() - 4;
    let (h, w) = (header.meta.height, header.meta.width);
    let c = header.meta.map_channels.len();
    if !(1..=u16::MAX as usize).contains(&h) || !(1..=u16::MAX as usize).contains(&w) {
        bail!("bad grid size {h}x{w} in the header");
    }
    if !(1..=64).contains(&c) {
        bail!("bad number of map channels {c} in the header");
    }
    if header.layer_encodings.len() != c {
        bail!(
            "header lists {} layer encodings for {c} map channels",
            header.layer_encodings.len()
        );
    }
    let n = h
        .checked_mul(w)
        .filter(|&n| n > 0)
        .with_context(|| format!("bad grid size {h}x{w}"))?;
    let encs: Vec<Encoding> = header
        .layer_encodings
        .iter()
        .copied()
        .chain(std::iter::once(header.cost_encoding))
        .collect();
    let map_bytes: usize = encs.iter().map(|e| e.size() * n).sum();
    let expect = (header.maps as u128) * map_bytes as u128 + (PREFIX + hl + 4) as u128;
    if (bytes.len() as u128) < expect {
        bail!(
            "truncated: {} bytes, but the header describes {expect}",
            bytes.len()
        );
    }
    if (bytes.len() as u128) > expect {
        bail!(
            "{} trailing bytes after the data the header describes",
            bytes.len() as u128 - expect
        );
    }
    if !crc_ok {
        bail!("corrupted: CRC-32 mismatch (stored {stored:#010x})");
    }
    let blob = &bytes[PREFIX + hl..body_end];
    let maps = decode_maps(blob, &encs, c, n, header.maps as usize);
    let ds = Dataset {
        meta: header.meta,
        maps,
        train: header.train,
        test: header.test,
    };
    ds.validate().map_err(anyhow::Error::msg)?;
    Ok(ds)
}

/// Writes `ds` to `path` atomically (temporary file + rename).
pub fn save_dataset(ds: &Dataset, path: &Path) -> anyhow::Result<()> {
    ds.validate()
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("refusing to write {}: invalid dataset", path.display()))?;
    crate::fs::atomic_write(path, |w| write_dataset_bytes(ds, w))
}

/// Reads and validates a dataset file. A VIN `.npz` file (by extension) is
/// imported with [`super::vin::import_npz`] instead.
pub fn load_dataset(path: &Path) -> anyhow::Result<Dataset> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
    {
        return super::vin::import_npz(path);
    }
    let bytes = crate::fs::read_file(path)?;
    read_dataset_bytes(&bytes).with_context(|| format!("dataset {}", path.display()))
}
