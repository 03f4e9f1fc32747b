//! FMU-state byte format, and the helpers models use to write their part.
//!
//! A serialised FMU state is
//!
//! ```text
//! magic "FMI2RSST" | format version u32 | GUID (u32 length + UTF-8)
//! | layer state (machine state, clock, start/stop time, termination)
//! | model state (u64 length + bytes from Model::save_state)
//! | FNV-1a 64 checksum of everything before it
//! ```
//!
//! little-endian throughout. The checksum and GUID make a truncated, corrupted or foreign
//! buffer an error with a message instead of a wrong simulation; bump
//! [`FORMAT_VERSION`] whenever the layout changes.

use crate::ModelError;

pub(crate) const MAGIC: &[u8; 8] = b"FMI2RSST";
/// Version of the layer's serialisation format.
/// 2: neither fmi2LastSuccessfulTime (it is the clock's time) nor an unused step
/// counter is stored any more.
pub const FORMAT_VERSION: u32 = 2;

/// Appends little-endian values to a byte buffer.
#[derive(Debug)]
pub struct StateWriter<'a> {
    out: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        StateWriter { out }
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.out.push(v);
        self
    }
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(v as u8)
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u128(&mut self, v: u128) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Bit-exact.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.u64(v.to_bits())
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.u64(v.len() as u64);
        self.out.extend_from_slice(v);
        self
    }
    /// Length-prefixed f64 slice.
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.u64(v.len() as u64);
        for x in v {
            self.f64(*x);
        }
        self
    }
}

/// Reads what [`StateWriter`] wrote; every read checks the remaining length.
#[derive(Debug)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        StateReader { buf, pos: 0 }
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ModelError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                ModelError::new(format!(
                    "FMU state is truncated: reading {what} ({n} bytes) at offset {} of {}",
                    self.pos,
                    self.buf.len()
                ))
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], ModelError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }
    pub fn u8(&mut self, what: &str) -> Result<u8, ModelError> {
        Ok(self.take(1, what)?[0])
    }
    pub fn bool(&mut self, what: &str) -> Result<bool, ModelError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(ModelError::new(format!(
                "FMU state: {what} is {b}, not a boolean"
            ))),
        }
    }
    pub fn u32(&mut self, what: &str) -> Result<u32, ModelError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    pub fn i32(&mut self, what: &str) -> Result<i32, ModelError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }
    pub fn u64(&mut self, what: &str) -> Result<u64, ModelError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    pub fn u128(&mut self, what: &str) -> Result<u128, ModelError> {
        Ok(u128::from_le_bytes(self.array(what)?))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64, ModelError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], ModelError> {
        let n = self.u64(what)?;
        let n = usize::try_from(n)
            .map_err(|_| ModelError::new(format!("FMU state: {what} length {n} is too large")))?;
        self.take(n, what)
    }
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>, ModelError> {
        let n = self.u64(what)?;
        // Bound the allocation by what the buffer can hold before allocating.
        if n > (self.remaining() / 8) as u64 {
            return Err(ModelError::new(format!(
                "FMU state is truncated: {what} claims {n} values but only {} bytes remain",
                self.remaining()
            )));
        }
        (0..n).map(|_| self.f64(what)).collect()
    }
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// Fails if bytes are left over (a state of another layout).
    pub fn finish(&self) -> Result<(), ModelError> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(ModelError::new(format!(
                "FMU state has {} unexpected trailing bytes",
                self.remaining()
            )))
        }
    }
}

/// 64-bit FNV-1a (the frame checksum).
pub(crate) fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100000001b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_truncation() {
        let mut buf = Vec::new();
        StateWriter::new(&mut buf)
            .u8(7)
            .bool(true)
            .i32(-3)
            .f64(0.1)
            .f64s(&[1.0, 2.0])
            .bytes(b"xy");
        let mut r = StateReader::new(&buf);
        assert_eq!(r.u8("a").unwrap(), 7);
        assert!(r.bool("b").unwrap());
        assert_eq!(r.i32("c").unwrap(), -3);
        assert_eq!(r.f64("d").unwrap(), 0.1);
        assert_eq!(r.f64s("e").unwrap(), vec![1.0, 2.0]);
        assert_eq!(r.bytes("f").unwrap(), b"xy");
        r.finish().unwrap();
        for cut in 0..buf.len() {
            let mut r = StateReader::new(&buf[..cut]);
            let res = (|| -> Result<(), ModelError> {
                r.u8("a")?;
                r.bool("b")?;
                r.i32("c")?;
                r.f64("d")?;
                r.f64s("e")?;
                r.bytes("f")?;
                Ok(())
            })();
            assert!(
                res.unwrap_err().message().contains("truncated"),
                "cut {cut}"
            );
        }
    }

    #[test]
    fn absurd_lengths_do_not_allocate() {
        let mut buf = Vec::new();
        StateWriter::new(&mut buf).u64(u64::MAX);
        assert!(StateReader::new(&buf).f64s("v").is_err());
        assert!(StateReader::new(&buf).bytes("v").is_err());
    }
}
