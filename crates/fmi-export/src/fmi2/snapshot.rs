//! FMU states: what fmi2GetFMUstate captures, and its byte format for
//! fmi2SerializeFMUstate.
//!
//! The bytes are never a memory image: the snapshot goes through serde into postcard's
//! documented wire format (floats as their exact 8 bytes, so round trips are bit-identical),
//! framed by a header that names the format, the model GUID and the model's state version,
//! and closed by a CRC-32 of all of it. A truncated, corrupted or foreign buffer is refused
//! with a message that says which check failed.

use super::state::InstanceState;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// Everything an FMU state restores: the model and the instance's place in the simulation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot<M> {
    pub model: M,
    pub state: InstanceState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
}

const MAGIC: &[u8; 8] = b"FMI2STAT";
const FORMAT_VERSION: u16 = 2;

/// The standard CRC-32 (zlib's): it detects every burst of up to 32 flipped bits and misses one
/// random corruption in 2^32 (not an integrity guarantee). It covers the header too and is
/// checked before decoding; postcard's `to_stdvec_crc32` and `from_bytes_crc32` cover the
/// payload only, check after decoding and accept trailing bytes.
fn checksum(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

pub fn serialize<M: Serialize>(snapshot: &Snapshot<M>, guid: &str, state_version: u32) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(snapshot).map_err(|e| format!("cannot serialize the FMU state: {e}"))?;
    let guid = guid.as_bytes();
    let mut out = Vec::with_capacity(payload.len() + guid.len() + 28);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&state_version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = checksum(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(out)
}

pub fn deserialize<M: DeserializeOwned>(bytes: &[u8], guid: &str, state_version: u32) -> Result<Snapshot<M>, String> {
    let mut reader = Reader { bytes, at: 0 };
    if reader.take(8)? != MAGIC {
        return Err("not a serialized FMU state of this FMI layer (wrong magic bytes)".into());
    }
    let format = u16::from_le_bytes(reader.array()?);
    if format != FORMAT_VERSION {
        return Err(format!(
            "serialized FMU state has format version {format}, this FMU reads version {FORMAT_VERSION}"
        ));
    }
    let guid_len = u16::from_le_bytes(reader.array()?) as usize;
    let their_guid = reader.take(guid_len)?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "serialized FMU state belongs to the model with GUID {}, not to this one ({guid})",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let their_version = u32::from_le_bytes(reader.array()?);
    if their_version != state_version {
        return Err(format!(
            "serialized FMU state has model state version {their_version}, this FMU reads version {state_version}"
        ));
    }
    let payload_len = u64::from_le_bytes(reader.array()?);
    let payload_len = usize::try_from(payload_len).map_err(|_| "serialized FMU state: payload length too large")?;
    let payload = reader.take(payload_len)?;
    let body_end = reader.at;
    let sum = u32::from_le_bytes(reader.array()?);
    if reader.at != bytes.len() {
        return Err(format!("serialized FMU state has {} trailing bytes", bytes.len() - reader.at));
    }
    if sum != checksum(&bytes[..body_end]) {
        return Err("serialized FMU state is corrupted (checksum mismatch)".into());
    }
    postcard::from_bytes(payload).map_err(|e| format!("serialized FMU state cannot be decoded: {e}"))
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or_else(|| {
            format!(
                "serialized FMU state is truncated: {} bytes, at least {} needed",
                self.bytes.len(),
                self.at.saturating_add(n)
            )
        })?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Toy {
        x: Vec<f64>,
        n: u32,
    }

    fn sample() -> Snapshot<Toy> {
        Snapshot {
            model: Toy { x: vec![0.1, -3.7e-300, f64::MIN_POSITIVE, 1.0 / 3.0], n: 7 },
            state: InstanceState::StepComplete,
            time: 0.123456789,
            start_time: 0.0,
            stop_time: Some(2.0),
            last_successful_time: 0.123456789,
        }
    }

    #[test]
    fn round_trip_is_bit_identical() {
        let bytes = serialize(&sample(), "{g}", 3).unwrap();
        let back: Snapshot<Toy> = deserialize(&bytes, "{g}", 3).unwrap();
        assert_eq!(back.model, sample().model);
        for (a, b) in back.model.x.iter().zip(&sample().model.x) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(back.time.to_bits(), sample().time.to_bits());
        assert_eq!(back.state, InstanceState::StepComplete);
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_refused() {
        let bytes = serialize(&sample(), "{g}", 3).unwrap();
        for n in 0..bytes.len() {
            assert!(deserialize::<Toy>(&bytes[..n], "{g}", 3).is_err(), "truncated to {n}");
        }
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                assert!(deserialize::<Toy>(&b, "{g}", 3).is_err(), "flip at byte {i} bit {bit}");
            }
        }
    }

    #[test]
    fn the_checksum_is_the_standard_crc32() {
        // The check value of CRC-32/ISO-HDLC, which zlib.crc32 gives too.
        assert_eq!(checksum(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn foreign_states_are_refused_with_the_reason() {
        let bytes = serialize(&sample(), "{g}", 3).unwrap();
        assert!(deserialize::<Toy>(&bytes, "{other}", 3).unwrap_err().contains("GUID"));
        assert!(deserialize::<Toy>(&bytes, "{g}", 4).unwrap_err().contains("version"));
        assert!(deserialize::<Toy>(b"garbage garbage garbage", "{g}", 3).unwrap_err().contains("magic"));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(deserialize::<Toy>(&longer, "{g}", 3).unwrap_err().contains("trailing"));
    }
}
