//! Shared pieces of the fuzz targets: a byte cursor that turns libFuzzer's input into arguments,
//! the FMU harnesses ([`fmu`] for FMI 2.0, [`fmu3`] for FMI 3.0) and the only module that calls into pamsim ([`pamsim_side`]).

pub mod fmu;
pub mod fmu3;
pub mod pamsim_side;

pub use libfuzzer_sys;

/// Records in `untrusted` whether the FMU state `s` may hold values the FMU would refuse to be
/// set (see [`fmu`]); a null pointer is no state.
/// (`fmi2FMUstate` and `fmi3FMUState` are both `void *`.)
pub(crate) fn mark(untrusted: &mut Vec<*mut std::ffi::c_void>, s: *mut std::ffi::c_void, trusted: bool) {
    untrusted.retain(|p| *p != s);
    if !trusted && !s.is_null() {
        untrusted.push(s);
    }
}

/// Reads arguments from the fuzzer's bytes; once they run out, every read gives zero.
pub struct Bytes<'a> {
    data: &'a [u8],
}

/// Doubles a master may pass for a time, a step or a value: the edges of f64 and of the models'
/// ranges, so that the fuzzer reaches them without guessing 8 exact bytes.
const SPECIAL: [f64; 24] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e-4,
    1e-5,
    1e-2,
    0.1,
    0.0125,
    2.5,
    7e5,
    1e6,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::EPSILON,
    20.0,
    -3e5,
];

impl<'a> Bytes<'a> {
    /// A cursor over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data }
    }

    /// Whether every byte was read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next `n` bytes (fewer at the end).
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let (head, tail) = self.data.split_at(n.min(self.data.len()));
        self.data = tail;
        head
    }

    /// What is left.
    pub fn rest(&mut self) -> &'a [u8] {
        self.take(self.data.len())
    }

    /// One byte.
    pub fn u8(&mut self) -> u8 {
        self.take(1).first().copied().unwrap_or(0)
    }

    /// A flag.
    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    /// Four bytes, little-endian.
    pub fn u32(&mut self) -> u32 {
        let mut b = [0; 4];
        let t = self.take(4);
        b[..t.len()].copy_from_slice(t);
        u32::from_le_bytes(b)
    }

    /// A double: one of [`SPECIAL`] for most tags, else 8 raw bytes, else a small multiple of 1e-4.
    pub fn f64(&mut self) -> f64 {
        let tag = self.u8();
        match tag {
            0..=191 => SPECIAL[usize::from(tag) % SPECIAL.len()],
            192..=223 => {
                let mut b = [0; 8];
                let t = self.take(8);
                b[..t.len()].copy_from_slice(t);
                f64::from_le_bytes(b)
            }
            _ => f64::from(self.u8()) * 1e-4,
        }
    }
}
