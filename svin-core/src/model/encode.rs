//! The model file encoder, beside its decoder ([`ModelFile::decode`] in `parse.rs`): the one
//! writer of `weights/*.svin` that the exporter, the simulator, the tests and the fuzz seeds
//! share.
//!
//! [`ModelFile::encode_to_slice`] is no_std and uses no heap: a host caller hands it a
//! buffer of [`ModelFile::encoded_len`] bytes (svin-core never allocates). It writes the
//! postcard encoding of the [`ModelFile`] followed by its CRC-32 trailer, byte for byte what
//! `postcard::to_slice_crc32` with [`MODEL_CRC`] writes. It does not validate: a file the encoder writes is what its fields say, and
//! [`crate::Model::parse`] decides whether the planner accepts it. The flight parse and plan
//! path never calls the encoder.

use super::{ModelFile, MODEL_CRC};

/// Why a file in the postcard + CRC-32 framing (the model file, and the golden file that
/// shares it) could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum EncodeError {
    /// The output buffer is shorter than the encoded file.
    BufferTooSmall {
        /// Bytes the encoded file takes, CRC-32 trailer included ([`framed_len`]).
        needed: usize,
        /// Bytes the buffer has.
        capacity: usize,
    },
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            EncodeError::BufferTooSmall { needed, capacity } => write!(
                f,
                "the encoded file needs {needed} bytes, the buffer has {capacity}"
            ),
        }
    }
}

impl core::error::Error for EncodeError {}

/// Bytes of `value` in the framing: its postcard body plus the 4-byte CRC-32 trailer.
pub fn framed_len<T: serde::Serialize + ?Sized>(value: &T) -> usize {
    // Counting into postcard's size flavor cannot fail for the file schemas: every field is
    // a plain number, enum, string, byte slice or bounded vector.
    postcard::experimental::serialized_size(value).map_or(0, |n| n + 4)
}

/// Encodes `value` in the framing (postcard body, then the little-endian CRC-32
/// ([`MODEL_CRC`]) of every byte before it) into the start of `buf`; returns the number of
/// bytes written. No heap. The one writer of the framing, for the model file and for
/// svin-golden's golden file.
///
/// # Errors
/// [`EncodeError::BufferTooSmall`] when `buf` is shorter than [`framed_len`]; `buf` may
/// then hold a partial encoding.
pub fn encode_framed<T: serde::Serialize + ?Sized>(
    value: &T,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let capacity = buf.len();
    match postcard::to_slice_crc32(value, buf, MODEL_CRC.digest()) {
        Ok(written) => Ok(written.len()),
        Err(_) => Err(EncodeError::BufferTooSmall {
            needed: framed_len(value),
            capacity,
        }),
    }
}

impl ModelFile<'_> {
    /// Bytes of the encoded file: the postcard body plus the 4-byte CRC-32 trailer.
    pub fn encoded_len(&self) -> usize {
        framed_len(self)
    }

    /// Encodes the file (postcard body, then the little-endian CRC-32 of every byte before
    /// it) into the start of `buf`; returns the number of bytes written. No heap.
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] when `buf` is shorter than [`ModelFile::encoded_len`];
    /// `buf` may then hold a partial encoding.
    pub fn encode_to_slice(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        encode_framed(self, buf)
    }
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use super::EncodeError;

    const WEIGHTS: [u8; 8] = [1, 2, 3, 4, 250, 251, 252, 253];

    fn file() -> ModelFile<'static> {
        ModelFile {
            magic: MODEL_MAGIC,
            version: MODEL_FORMAT_VERSION,
            config: ModelConfig {
                grid_height: 12,
                grid_width: 9,
                map_channels: heapless::Vec::from_slice(&[MapChannel::Obstacle]).unwrap(),
                gamma: 0.97,
                iterations: 40,
                beta: 2.5,
                step_weights: [1.0, 1.0, 1.5, 1.0, 1.5, 1.0, 1.5, 1.0, 1.5],
                update: UpdateRule::Soft,
                action_model: ActionModel::KingWithStay,
                units: InputUnits::ABSTRACT,
            },
            layers: heapless::Vec::from_slice(&[
                LayerSpec {
                    in_channels: 2,
                    out_channels: 4,
                    kernel: 1,
                    activation: Activation::Relu,
                    weights: &WEIGHTS,
                    scales: heapless::Vec::from_slice(&[0.01, 0.02, 0.03, 0.04]).unwrap(),
                    biases: heapless::Vec::from_slice(&[0.1, -0.1, 0.0, 0.5]).unwrap(),
                },
                LayerSpec {
                    in_channels: 4,
                    out_channels: 1,
                    kernel: 1,
                    activation: Activation::Identity,
                    weights: &WEIGHTS[..4],
                    scales: heapless::Vec::from_slice(&[0.25]).unwrap(),
                    biases: heapless::Vec::from_slice(&[-1.5]).unwrap(),
                },
            ])
            .unwrap(),
        }
    }

    #[test]
    fn encode_decode_round_trip() {
        let f = file();
        let mut buf = [0u8; 256];
        let n = f.encode_to_slice(&mut buf).unwrap();
        assert_eq!(n, f.encoded_len());
        let bytes = &buf[..n];
        assert_eq!(bytes[0..4], MODEL_MAGIC);
        assert_eq!(bytes[4], MODEL_FORMAT_VERSION);
        assert_eq!(ModelFile::decode(bytes), Ok(f.clone()));
        let model = Model::parse(bytes).unwrap();
        assert_eq!(model.file(), &f);
    }

    #[test]
    fn encoder_writes_what_postcard_writes() {
        let f = file();
        let mut ours = [0u8; 256];
        let n = f.encode_to_slice(&mut ours).unwrap();
        let mut theirs = [0u8; 256];
        let old = postcard::to_slice_crc32(&f, &mut theirs, MODEL_CRC.digest()).unwrap();
        assert_eq!(&ours[..n], &*old);
    }

    #[test]
    fn too_small_buffer_is_a_typed_error() {
        let f = file();
        let needed = f.encoded_len();
        for capacity in [0, 4, needed - 4, needed - 1] {
            let mut buf = [0u8; 256];
            assert_eq!(
                f.encode_to_slice(&mut buf[..capacity]),
                Err(EncodeError::BufferTooSmall { needed, capacity }),
            );
        }
        let mut buf = [0u8; 256];
        assert_eq!(f.encode_to_slice(&mut buf[..needed]), Ok(needed));
    }

    #[test]
    fn decode_refuses_what_parse_refuses_before_validation() {
        let f = file();
        let mut buf = [0u8; 256];
        let n = f.encode_to_slice(&mut buf).unwrap();
        let bytes = &buf[..n];
        assert_eq!(
            ModelFile::decode(&bytes[..3]),
            Err(ModelError::TooShort { len: 3 })
        );
        let mut bad = [0u8; 256];
        bad[..n].copy_from_slice(bytes);
        bad[n - 1] ^= 1;
        assert!(matches!(
            ModelFile::decode(&bad[..n]),
            Err(ModelError::BadCrc { .. })
        ));
        // An unvalidated file decodes: decode checks the encoding only.
        let mut odd = f.clone();
        odd.config.gamma = 7.0;
        let mut buf = [0u8; 256];
        let n = odd.encode_to_slice(&mut buf).unwrap();
        assert_eq!(ModelFile::decode(&buf[..n]), Ok(odd));
        assert_eq!(
            Model::parse(&buf[..n]),
            Err(ModelError::BadGamma { gamma: 7.0 })
        );
    }
}
