//! The golden file writer, beside its reader ([`GoldenFile::parse`] in `format`): the one
//! encoder that svin-reference's golden generator and svin-testkit's fixture write with.
//!
//! [`GoldenFile::encode_to_slice`] is no_std and uses no heap; [`GoldenFile::to_vec`]
//! (feature `std`) returns an owned buffer. Both write the postcard encoding of the
//! [`GoldenFile`] followed by its CRC-32 trailer ([`svin_core::model::MODEL_CRC`]), byte for byte what
//! `postcard::to_slice_crc32` / `postcard::to_allocvec_crc32` write. Neither validates: a
//! writer that wants only files the checks accept parses its output back.

/// Why a golden file could not be encoded: svin-core's error of the postcard + CRC-32
/// framing the golden file shares with the model file.
pub use svin_core::model::EncodeError;
use svin_core::model::{encode_framed, framed_len};

use crate::format::GoldenFile;

impl GoldenFile<'_> {
    /// Bytes of the encoded file: the postcard body plus the 4-byte CRC-32 trailer.
    pub fn encoded_len(&self) -> usize {
        framed_len(self)
    }

    /// Encodes the file (postcard body, then the little-endian CRC-32 of every byte before
    /// it) into the start of `buf`; returns the number of bytes written. No heap.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] when `buf` is shorter than
    /// [`GoldenFile::encoded_len`]; `buf` may then hold a partial encoding.
    pub fn encode_to_slice(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        encode_framed(self, buf)
    }

    /// The encoded file as an owned buffer of [`GoldenFile::encoded_len`] bytes (feature
    /// `std`); the same bytes as [`GoldenFile::encode_to_slice`].
    #[cfg(feature = "std")]
    pub fn to_vec(&self) -> std::vec::Vec<u8> {
        let mut out = std::vec![0u8; self.encoded_len()];
        // A buffer of exactly encoded_len() bytes always fits.
        let written = self.encode_to_slice(&mut out).unwrap_or(0);
        out.truncate(written);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::EncodeError;
    use crate::{digest, Backend, GoldenCase, GoldenFile, GOLDEN_FORMAT_VERSION, GOLDEN_MAGIC};
    use svin_core::model::MODEL_CRC;
    use svin_core::RolloutOutcome;

    /// 2x2 grid, one map layer: f32 maps, a two-cell path.
    const MAPS: [u8; 16] = [0, 0, 128, 63, 0, 0, 0, 0, 0, 0, 0, 64, 0, 0, 128, 191];
    const REWARD: [u8; 16] = [1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 4, 0, 0, 0];
    const VALUE: [u8; 16] = [9, 0, 0, 0, 8, 0, 0, 0, 7, 0, 0, 0, 6, 0, 0, 0];
    const POLICY: [u8; 4] = [4, 3, 0, 8];
    const PATH: [u8; 8] = [0, 0, 0, 0, 1, 0, 1, 0];

    fn file() -> GoldenFile<'static> {
        let mut case = GoldenCase {
            name: "tiny",
            backend: Backend::F32,
            height: 2,
            width: 2,
            map_channels: 1,
            maps: &MAPS,
            border: &[],
            goal: Some((1, 1)),
            start: (0, 0),
            max_rollout: 8,
            reward: &REWARD,
            value: &VALUE,
            policy: &POLICY,
            path: &PATH,
            outcome: RolloutOutcome::Reached,
            saturations: 0,
            digest: 0,
        };
        case.digest = digest(&case);
        let mut q16 = case.clone();
        q16.backend = Backend::Q16;
        q16.saturations = 3;
        q16.outcome = RolloutOutcome::Loop;
        q16.digest = digest(&q16);
        GoldenFile {
            magic: GOLDEN_MAGIC,
            version: GOLDEN_FORMAT_VERSION,
            model: "tiny-model",
            model_crc: 0xDEAD_BEEF,
            cases: heapless::Vec::from_slice(&[case, q16]).unwrap(),
        }
    }

    #[test]
    fn encode_parse_round_trip() {
        let f = file();
        let mut buf = [0u8; 512];
        let n = f.encode_to_slice(&mut buf).unwrap();
        assert_eq!(n, f.encoded_len());
        assert_eq!(buf[0..4], GOLDEN_MAGIC);
        assert_eq!(buf[4], GOLDEN_FORMAT_VERSION);
        assert_eq!(GoldenFile::parse(&buf[..n]), Ok(f));
    }

    #[test]
    fn writer_writes_what_postcard_writes() {
        let f = file();
        let mut ours = [0u8; 512];
        let n = f.encode_to_slice(&mut ours).unwrap();
        let mut theirs = [0u8; 512];
        let old = postcard::to_slice_crc32(&f, &mut theirs, MODEL_CRC.digest()).unwrap();
        assert_eq!(&ours[..n], &*old);
    }

    #[cfg(feature = "std")]
    #[test]
    fn to_vec_equals_the_old_allocvec_output() {
        let f = file();
        let old = postcard::to_allocvec_crc32(&f, MODEL_CRC.digest()).unwrap();
        assert_eq!(f.to_vec(), old);
    }

    #[test]
    fn too_small_buffer_is_a_typed_error() {
        let f = file();
        let needed = f.encoded_len();
        for capacity in [0, 5, needed - 4, needed - 1] {
            let mut buf = [0u8; 512];
            assert_eq!(
                f.encode_to_slice(&mut buf[..capacity]),
                Err(EncodeError::BufferTooSmall { needed, capacity })
            );
        }
    }
}
