//! The one CDR codec of the crate: ROS 2 payloads as rosbag2 stores them and DDS carries them.
//!
//! A ROS 2 serialized message is a 4-byte encapsulation header followed by the plain CDR body
//! (OMG CDR, DDS-XTypes 1.3 section 7.4.3 "XCDR1"; method.md §5): `00 01 00 00` for little
//! endian (what every ROS 2 middleware writes), `00 00 00 00` for big endian. Bytes 2-3 are
//! options and are ignored on decode. Alignment is relative to the start of the body. The body
//! is encoded by `cdr-encoding`, the serializer rustdds uses, so bag and live data take the
//! same code path (STYLE: "parse at the edge").

use byteorder::{BigEndian, LittleEndian};
use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

/// Length of the encapsulation header in front of every payload.
pub const HEADER_LEN: usize = 4;
/// Encapsulation header of a little-endian plain-CDR payload (CDR_LE).
pub const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation header of a big-endian plain-CDR payload (CDR_BE).
pub const HEADER_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];
/// Most trailing bytes accepted after the body: CDR pads a payload to a multiple of 4.
pub const MAX_TRAILING_PADDING: usize = 3;

/// Errors of CDR encoding and decoding.
#[derive(Debug, Error)]
pub enum CdrError {
    /// The payload is shorter than the encapsulation header.
    #[error("payload of {got} bytes is shorter than the {HEADER_LEN}-byte CDR header")]
    TooShort {
        /// Payload length.
        got: usize,
    },
    /// The encapsulation identifier is not plain CDR (for example XCDR2 or a parameter list).
    #[error("unsupported CDR encapsulation {found:02x?} (expected 00 01 or 00 00)")]
    UnsupportedEncapsulation {
        /// The first two bytes.
        found: [u8; 2],
    },
    /// The body does not decode as the requested type.
    #[error("cannot decode {type_name} at body byte {offset}: {source}")]
    Body {
        /// The Rust type being decoded.
        type_name: &'static str,
        /// Bytes of the body consumed when the error occurred (0 when unknown).
        offset: usize,
        /// The decoder's reason.
        source: cdr_encoding::Error,
    },
    /// The body decoded but more bytes follow than CDR padding allows (a wrong type, usually).
    #[error("{type_name} decoded from {used} of {available} body bytes; the rest is not padding")]
    TrailingBytes {
        /// The Rust type decoded.
        type_name: &'static str,
        /// Body bytes the type used.
        used: usize,
        /// Body bytes present.
        available: usize,
    },
    /// The value cannot be encoded (a sequence longer than `u32::MAX`, for example).
    #[error("cannot encode {type_name}: {source}")]
    Encode {
        /// The Rust type being encoded.
        type_name: &'static str,
        /// The encoder's reason.
        source: cdr_encoding::Error,
    },
}

/// Encodes `value` as a little-endian ROS 2 payload: header `00 01 00 00`, then the CDR body.
pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut payload = Vec::with_capacity(64);
    payload.extend_from_slice(&HEADER_LE);
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut payload, value).map_err(|source| {
        CdrError::Encode {
            type_name: std::any::type_name::<T>(),
            source,
        }
    })?;
    Ok(payload)
}

/// Decodes a ROS 2 payload (little or big endian) into `T`.
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let (header, body) = payload
        .split_first_chunk::<HEADER_LEN>()
        .ok_or(CdrError::TooShort { got: payload.len() })?;
    let type_name = std::any::type_name::<T>();
    let decoded = match [header[0], header[1]] {
        [0x00, 0x01] => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        [0x00, 0x00] => cdr_encoding::from_bytes::<T, BigEndian>(body),
        found => return Err(CdrError::UnsupportedEncapsulation { found }),
    };
    let (value, used) = decoded.map_err(|source| CdrError::Body {
        type_name,
        offset: 0,
        source,
    })?;
    if body.len().saturating_sub(used) > MAX_TRAILING_PADDING {
        return Err(CdrError::TrailingBytes {
            type_name,
            used,
            available: body.len(),
        });
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Sample {
        flag: bool,
        value: f64,
        name: String,
        items: Vec<u16>,
    }

    fn sample() -> Sample {
        Sample {
            flag: true,
            value: 1.5,
            name: "ab".into(),
            items: vec![7, 8],
        }
    }

    #[test]
    fn little_endian_layout_matches_ros2() {
        let bytes = encode(&sample()).unwrap();
        // header, bool, pad to 8, f64, u32 len 3, "ab\0", pad to 4, u32 count, u16 x2
        let mut expected = vec![0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0];
        expected.extend_from_slice(&1.5f64.to_le_bytes());
        expected.extend_from_slice(&[3, 0, 0, 0, b'a', b'b', 0, 0, 2, 0, 0, 0, 7, 0, 8, 0]);
        assert_eq!(bytes, expected);
        assert_eq!(decode::<Sample>(&bytes).unwrap(), sample());
    }

    #[test]
    fn big_endian_decodes() {
        let mut bytes = HEADER_BE.to_vec();
        bytes.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 0]);
        bytes.extend_from_slice(&(-2.0f64).to_be_bytes());
        bytes.extend_from_slice(&[0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 0, 9]);
        let value: Sample = decode(&bytes).unwrap();
        assert_eq!(
            value,
            Sample {
                flag: false,
                value: -2.0,
                name: String::new(),
                items: vec![9]
            }
        );
    }

    #[test]
    fn padding_is_accepted_and_extra_bytes_are_not() {
        let mut bytes = encode(&sample()).unwrap();
        bytes.extend_from_slice(&[0, 0]);
        assert!(decode::<Sample>(&bytes).is_ok());
        bytes.extend_from_slice(&[0, 0]);
        assert!(matches!(
            decode::<Sample>(&bytes),
            Err(CdrError::TrailingBytes { .. })
        ));
    }

    #[test]
    fn header_errors_are_typed() {
        assert!(matches!(
            decode::<Sample>(&[0, 1]),
            Err(CdrError::TooShort { got: 2 })
        ));
        assert!(matches!(
            decode::<Sample>(&[0, 7, 0, 0, 1]),
            Err(CdrError::UnsupportedEncapsulation { found: [0, 7] })
        ));
        let truncated = &encode(&sample()).unwrap()[..10];
        assert!(matches!(
            decode::<Sample>(truncated),
            Err(CdrError::Body { .. })
        ));
    }
}
