//! Serde adapters for the field shapes that serde's derive does not map onto CDR well.
//!
//! - `uint8[]` / `int8[]` (image, point cloud and map data): read and written as one byte
//!   block (`serialize_bytes` / `deserialize_byte_buf`) instead of one visit per element,
//!   which matters for megabyte images. On the wire this is the same CDR sequence
//!   (u32 count, then the bytes).
//! - `float64[36]` and other fixed arrays longer than serde's 32: a tuple of N elements, which
//!   CDR writes without a length, as a ROS fixed-size array.
//!
//! Both also accept a plain sequence of numbers, so human-readable formats (JSON) round-trip.

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// `uint8[]` as one byte block: `#[serde(with = "serde_fields::bytes")]`.
pub mod bytes {
    use super::*;

    /// Writes the bytes as one CDR sequence.
    pub fn serialize<S: Serializer>(value: &[u8], serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_bytes(value)
    }

    /// Reads one CDR sequence of bytes (or a sequence of numbers from a readable format).
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<u8>, D::Error> {
        deserializer.deserialize_byte_buf(ByteBufVisitor)
    }
}

/// `int8[]` as one byte block (two's complement), for `nav_msgs/OccupancyGrid` cells.
pub mod int8_bytes {
    use super::*;

    /// Writes the cells as one CDR sequence of octets (signed numbers in readable formats).
    pub fn serialize<S: Serializer>(value: &[i8], serializer: S) -> Result<S::Ok, S::Error> {
        if serializer.is_human_readable() {
            return value.serialize(serializer);
        }
        let raw: Vec<u8> = value.iter().map(|cell| cell.to_le_bytes()[0]).collect();
        serializer.serialize_bytes(&raw)
    }

    /// Reads one CDR sequence of octets as signed cells.
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<i8>, D::Error> {
        let raw = deserializer.deserialize_byte_buf(ByteBufVisitor)?;
        Ok(raw
            .into_iter()
            .map(|byte| i8::from_le_bytes([byte]))
            .collect())
    }
}

/// A fixed-size array of any length: `#[serde(with = "serde_fields::fixed_array")]`.
pub mod fixed_array {
    use super::*;

    /// Writes the N elements with no length (a CDR array).
    pub fn serialize<S, T, const N: usize>(value: &[T; N], serializer: S) -> Result<S::Ok, S::Error>
    where
        S: Serializer,
        T: Serialize,
    {
        let mut tuple = serializer.serialize_tuple(N)?;
        for element in value {
            tuple.serialize_element(element)?;
        }
        tuple.end()
    }

    /// Reads exactly N elements.
    pub fn deserialize<'de, D, T, const N: usize>(deserializer: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de> + Default + Copy,
    {
        deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(std::marker::PhantomData))
    }
}

struct ByteBufVisitor;

impl<'de> Visitor<'de> for ByteBufVisitor {
    type Value = Vec<u8>;

    fn expecting(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        formatter.write_str("a byte sequence")
    }

    fn visit_bytes<E: de::Error>(self, value: &[u8]) -> Result<Vec<u8>, E> {
        Ok(value.to_vec())
    }

    fn visit_byte_buf<E: de::Error>(self, value: Vec<u8>) -> Result<Vec<u8>, E> {
        Ok(value)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
        let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 20));
        while let Some(byte) = seq.next_element::<i16>()? {
            // Accept both 0..=255 and -128..=127 so int8 cells written as JSON numbers read back.
            if !(-128..=255).contains(&byte) {
                return Err(de::Error::custom(format!("byte value {byte} out of range")));
            }
            out.push(byte.to_le_bytes()[0]);
        }
        Ok(out)
    }
}

struct ArrayVisitor<T, const N: usize>(std::marker::PhantomData<T>);

impl<'de, T, const N: usize> Visitor<'de> for ArrayVisitor<T, N>
where
    T: Deserialize<'de> + Default + Copy,
{
    type Value = [T; N];

    fn expecting(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        write!(formatter, "an array of {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut out = [T::default(); N];
        for (index, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(index, &self))?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cdr;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Fields {
        #[serde(with = "bytes")]
        data: Vec<u8>,
        #[serde(with = "int8_bytes")]
        cells: Vec<i8>,
        #[serde(with = "fixed_array")]
        covariance: [f64; 36],
    }

    fn fields() -> Fields {
        let mut covariance = [0.0; 36];
        covariance[35] = 2.5;
        Fields {
            data: vec![1, 2, 255],
            cells: vec![-1, 0, 100],
            covariance,
        }
    }

    #[test]
    fn cdr_layout_is_a_sequence_then_a_bare_array() {
        let bytes = cdr::encode(&fields()).unwrap();
        assert_eq!(&bytes[4..11], &[3, 0, 0, 0, 1, 2, 255]);
        assert_eq!(&bytes[12..19], &[3, 0, 0, 0, 255, 0, 100]);
        // body offset 15 -> pad to 16 (8-aligned from the body start), then 36 f64, no count
        assert_eq!(bytes.len(), 4 + 16 + 36 * 8);
        assert_eq!(cdr::decode::<Fields>(&bytes).unwrap(), fields());
    }

    #[test]
    fn json_round_trip_uses_plain_numbers() {
        let json = serde_json::to_string(&fields()).unwrap();
        assert!(json.contains("\"cells\":[-1,0,100]"), "{json}");
        assert_eq!(serde_json::from_str::<Fields>(&json).unwrap(), fields());
        let short = json.replace(",2.5]", "]");
        assert!(serde_json::from_str::<Fields>(&short).is_err());
    }
}
