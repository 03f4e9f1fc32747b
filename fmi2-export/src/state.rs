//! FMU-state byte format: the one codec of the project is serde + postcard, framed so a
//! truncated, corrupted or foreign buffer is an error with a message, never a wrong
//! simulation.
//!
//! A serialised FMU state is
//!
//! ```text
//! magic "FMI2RSST" | postcard(Frame { format version, GUID, layer state, model bytes })
//! | FNV-1a 64 checksum of everything before it (little-endian u64)
//! ```
//!
//! The model bytes are what [`crate::Model::save_state`] wrote, itself with [`encode`].
//! Bump [`FORMAT_VERSION`] whenever the layout changes.

use crate::ModelError;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

pub(crate) const MAGIC: &[u8; 8] = b"FMI2RSST";
/// Version of the layer's serialisation format.
/// 2: neither fmi2LastSuccessfulTime (it is the clock's time) nor an unused step
/// counter is stored any more.
/// 3: serde + postcard instead of a hand-written byte layout.
pub const FORMAT_VERSION: u32 = 3;

/// Appends `value` to `out` in the project's codec.
pub fn encode<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) {
    let bytes = postcard::to_allocvec(value)
        .expect("postcard encodes every serde value of this project into a Vec");
    out.extend_from_slice(&bytes);
}

/// Decodes a whole buffer written by [`encode`]; `what` names it in the error.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, ModelError> {
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| {
        ModelError::new(format!(
            "FMU state: {what} cannot be read ({e}); it was written by another version of \
             this FMU or altered"
        ))
    })?;
    if !rest.is_empty() {
        return Err(ModelError::new(format!(
            "FMU state: {what} has {} unexpected trailing bytes",
            rest.len()
        )));
    }
    Ok(value)
}

/// The framed content of a serialised FMU state.
#[derive(Serialize, Deserialize, Debug)]
pub(crate) struct Frame<L> {
    pub version: u32,
    pub guid: String,
    pub layer: L,
    pub model: Vec<u8>,
}

/// Frames a state: magic, body, checksum.
pub(crate) fn seal<L: Serialize>(frame: &Frame<L>) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    encode(frame, &mut out);
    let sum = fnv1a_64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Checks the magic, the checksum and the version, and returns the frame.
pub(crate) fn open<L: DeserializeOwned>(bytes: &[u8]) -> Result<Frame<L>, ModelError> {
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(ModelError::new(format!(
            "not an FMU state of this FMU ({} bytes without the \"FMI2RSST\" header)",
            bytes.len()
        )));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    let stored = u64::from_le_bytes(sum.try_into().expect("8 bytes"));
    if fnv1a_64(body) != stored {
        return Err(ModelError::new(
            "the FMU state is corrupted (checksum mismatch): it was truncated or altered",
        ));
    }
    // The version comes first in the frame, so it is read before anything whose layout
    // may have changed.
    let (version, _): (u32, _) = postcard::take_from_bytes(&body[MAGIC.len()..])
        .map_err(|e| ModelError::new(format!("FMU state: no format version ({e})")))?;
    if version != FORMAT_VERSION {
        return Err(ModelError::new(format!(
            "FMU state format version {version} is not supported (this binary reads \
             version {FORMAT_VERSION})"
        )));
    }
    decode(&body[MAGIC.len()..], "the layer's frame")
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

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Sample {
        a: u8,
        b: bool,
        c: i32,
        d: f64,
        e: Vec<f64>,
        f: Option<u64>,
    }

    fn sample() -> Sample {
        Sample {
            a: 7,
            b: true,
            c: -3,
            d: 0.1,
            e: vec![1.0, f64::MIN_POSITIVE, -0.0],
            f: Some(u64::MAX),
        }
    }

    #[test]
    fn round_trip_is_bit_exact_and_truncation_is_an_error() {
        let mut buf = Vec::new();
        encode(&sample(), &mut buf);
        let back: Sample = decode(&buf, "sample").unwrap();
        assert_eq!(back, sample());
        assert_eq!(back.e[2].to_bits(), (-0.0f64).to_bits());
        for cut in 0..buf.len() {
            let e = decode::<Sample>(&buf[..cut], "sample").unwrap_err();
            assert!(
                e.message().contains("sample cannot be read"),
                "cut {cut}: {e}"
            );
        }
        buf.push(0);
        let e = decode::<Sample>(&buf, "sample").unwrap_err();
        assert!(e.message().contains("1 unexpected trailing bytes"), "{e}");
    }

    #[test]
    fn frames_detect_corruption_and_foreign_versions() {
        let frame = Frame {
            version: FORMAT_VERSION,
            guid: "{g}".into(),
            layer: 5u8,
            model: vec![1, 2, 3],
        };
        let sealed = seal(&frame);
        let back: Frame<u8> = open(&sealed).unwrap();
        assert_eq!(
            (back.guid.as_str(), back.layer, back.model),
            ("{g}", 5, vec![1, 2, 3])
        );
        let mut bad = sealed.clone();
        bad[10] ^= 1;
        assert!(open::<u8>(&bad).unwrap_err().message().contains("checksum"));
        assert!(open::<u8>(&sealed[..4])
            .unwrap_err()
            .message()
            .contains("header"));
        let old = seal(&Frame {
            version: 2,
            ..frame
        });
        assert!(open::<u8>(&old)
            .unwrap_err()
            .message()
            .contains("version 2"));
    }

    #[test]
    fn absurd_lengths_do_not_allocate() {
        // A length prefix of 2^63 elements must fail, not try to allocate.
        let mut buf = Vec::new();
        encode(&(u64::MAX >> 1), &mut buf);
        assert!(decode::<Vec<f64>>(&buf, "v").is_err());
    }
}
