//! Byte encoding of FMU states for `fmi2SerializeFMUstate`: little-endian fields behind a header
//! with a magic word, a format version, the model's interface hash and the payload length, and an
//! FNV-1a checksum behind the payload, so that a blob of another model, another format version, a
//! truncated or a corrupted blob is refused with a reason instead of being read.

use std::fmt;

const MAGIC: &[u8; 8] = b"PAMFMUST";
/// Version of the serialized layout; bump it whenever the encoding of any model changes.
pub const FORMAT_VERSION: u32 = 3;
/// Bytes before the payload: magic word 8, format version 4, interface hash 8, payload length 8.
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;
/// Bytes after the payload: its checksum.
pub const TRAILER_LEN: usize = 8;

/// Why a serialized FMU state was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StateError {
    /// Shorter than its header and trailer, or than the payload length it declares.
    Truncated {
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// Does not start with the magic word of this layer.
    NotAState,
    /// Written by another format version.
    Version {
        /// Version found in the blob.
        found: u32,
    },
    /// Written by another model (its interface hash differs).
    OtherModel,
    /// The checksum does not match the payload.
    Checksum,
    /// The payload ended before a field, or a field holds an impossible value.
    Malformed(&'static str),
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::Truncated { len, needed } => {
                write!(
                    f,
                    "serialized state truncated: {len} bytes, {needed} needed"
                )
            }
            StateError::NotAState => write!(f, "bytes are not a serialized FMU state of this FMU"),
            StateError::Version { found } => write!(
                f,
                "serialized state has format version {found}, this FMU reads version {FORMAT_VERSION}"
            ),
            StateError::OtherModel => write!(f, "serialized state belongs to another FMU"),
            StateError::Checksum => write!(f, "serialized state is corrupted (checksum mismatch)"),
            StateError::Malformed(what) => write!(f, "serialized state is malformed: {what}"),
        }
    }
}

impl std::error::Error for StateError {}

/// 64-bit FNV-1a, used for the interface hash and the payload checksum.
pub(crate) fn fnv1a(bytes: &[u8], seed: u64) -> u64 {
    let mut h = seed;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

pub(crate) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The checksum a serialized state ends with, over its payload (the bytes between the header and
/// the checksum). Also for tests and fuzzers that change a state's bytes and keep it well framed.
pub fn payload_checksum(payload: &[u8]) -> u64 {
    fnv1a(payload, FNV_OFFSET)
}

/// Makes the checksum of `blob`, a serialized state whose payload bytes were changed in place,
/// right again, for tests and fuzzers that must get past the checksum to what lies behind it.
///
/// # Panics
/// If `blob` is shorter than a header and a trailer.
pub fn reseal(blob: &mut [u8]) {
    let end = blob.len() - TRAILER_LEN;
    let sum = payload_checksum(&blob[HEADER_LEN..end]);
    blob[end..].copy_from_slice(&sum.to_le_bytes());
}

/// Appends fields to a serialized state.
#[derive(Debug, Default)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    pub(crate) fn new() -> Self {
        StateWriter {
            buf: Vec::with_capacity(256),
        }
    }

    /// Appends a float, bit for bit.
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Appends an unsigned integer.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Appends a signed integer.
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Appends a flag.
    pub fn bool(&mut self, x: bool) {
        self.buf.push(u8::from(x));
    }

    /// Appends a length-prefixed byte string.
    pub fn bytes(&mut self, x: &[u8]) {
        self.u64(x.len() as u64);
        self.buf.extend_from_slice(x);
    }

    /// The framed blob: header, payload, checksum.
    pub(crate) fn finish(self, interface_hash: u64) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_LEN + self.buf.len() + TRAILER_LEN);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&interface_hash.to_le_bytes());
        out.extend_from_slice(&(self.buf.len() as u64).to_le_bytes());
        out.extend_from_slice(&self.buf);
        out.extend_from_slice(&payload_checksum(&self.buf).to_le_bytes());
        out
    }
}

/// Reads fields back in the order they were written.
#[derive(Debug)]
pub struct StateReader<'a> {
    rest: &'a [u8],
}

impl<'a> StateReader<'a> {
    /// Checks the frame of `blob` and returns a reader over its payload.
    pub(crate) fn open(blob: &'a [u8], interface_hash: u64) -> Result<Self, StateError> {
        let min = HEADER_LEN + TRAILER_LEN;
        if blob.len() < min {
            return Err(StateError::Truncated {
                len: blob.len(),
                needed: min,
            });
        }
        if &blob[..8] != MAGIC {
            return Err(StateError::NotAState);
        }
        let version = u32::from_le_bytes(blob[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(StateError::Version { found: version });
        }
        let hash = u64::from_le_bytes(blob[12..20].try_into().expect("8 bytes"));
        if hash != interface_hash {
            return Err(StateError::OtherModel);
        }
        let declared = u64::from_le_bytes(blob[20..28].try_into().expect("8 bytes"));
        let needed = usize::try_from(declared)
            .ok()
            .and_then(|n| n.checked_add(min))
            .ok_or(StateError::Malformed("payload length"))?;
        if blob.len() != needed {
            return Err(StateError::Truncated {
                len: blob.len(),
                needed,
            });
        }
        let payload = &blob[HEADER_LEN..needed - TRAILER_LEN];
        let sum = u64::from_le_bytes(blob[needed - TRAILER_LEN..].try_into().expect("8 bytes"));
        if sum != payload_checksum(payload) {
            return Err(StateError::Checksum);
        }
        Ok(StateReader { rest: payload })
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], StateError> {
        if self.rest.len() < n {
            return Err(StateError::Malformed(what));
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    /// Reads a float.
    pub fn f64(&mut self, what: &'static str) -> Result<f64, StateError> {
        Ok(f64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }

    /// Reads an unsigned integer.
    pub fn u64(&mut self, what: &'static str) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }

    /// Reads a signed integer.
    pub fn i32(&mut self, what: &'static str) -> Result<i32, StateError> {
        Ok(i32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }

    /// Reads a flag.
    pub fn bool(&mut self, what: &'static str) -> Result<bool, StateError> {
        match self.take(1, what)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(StateError::Malformed(what)),
        }
    }

    /// Reads a length-prefixed byte string.
    pub fn bytes(&mut self, what: &'static str) -> Result<&'a [u8], StateError> {
        let n = usize::try_from(self.u64(what)?).map_err(|_| StateError::Malformed(what))?;
        self.take(n, what)
    }

    /// Fails unless every byte was read.
    pub(crate) fn finish(self) -> Result<(), StateError> {
        if self.rest.is_empty() {
            Ok(())
        } else {
            Err(StateError::Malformed("trailing bytes"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob() -> Vec<u8> {
        let mut w = StateWriter::new();
        w.f64(-0.0);
        w.f64(f64::from_bits(0x7ff8_0000_0000_0001));
        w.i32(-7);
        w.bool(true);
        w.bytes(b"abc");
        w.finish(42)
    }

    #[test]
    fn round_trip_is_bitwise() {
        let b = blob();
        let mut r = StateReader::open(&b, 42).unwrap();
        assert_eq!(r.f64("a").unwrap().to_bits(), (-0.0f64).to_bits());
        assert_eq!(r.f64("b").unwrap().to_bits(), 0x7ff8_0000_0000_0001);
        assert_eq!(r.i32("c").unwrap(), -7);
        assert!(r.bool("d").unwrap());
        assert_eq!(r.bytes("e").unwrap(), b"abc");
        r.finish().unwrap();
    }

    #[test]
    fn every_truncation_is_refused() {
        let b = blob();
        for n in 0..b.len() {
            assert!(
                StateReader::open(&b[..n], 42).is_err(),
                "prefix of {n} bytes accepted"
            );
        }
    }

    #[test]
    fn corruption_other_model_and_version_are_refused() {
        let b = blob();
        assert_eq!(
            StateReader::open(&b, 43).unwrap_err(),
            StateError::OtherModel
        );
        let mut c = b.clone();
        c[30] ^= 1;
        assert_eq!(StateReader::open(&c, 42).unwrap_err(), StateError::Checksum);
        let mut v = b.clone();
        v[8] = 9;
        assert_eq!(
            StateReader::open(&v, 42).unwrap_err(),
            StateError::Version { found: 9 }
        );
        let mut m = b;
        m[0] = b'X';
        assert_eq!(
            StateReader::open(&m, 42).unwrap_err(),
            StateError::NotAState
        );
    }
}
