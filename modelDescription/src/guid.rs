//! The GUID: 128-bit FNV-1a over the modelDescription XML written without its `guid`
//! attribute. FNV is not cryptographic; it only has to change whenever the table changes
//! and be identical in the packager and the FMU binary, which both run this code.

const FNV128_OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
const FNV128_PRIME: u128 = 0x0000000001000000000000000000013b;

/// 128-bit FNV-1a hash of `bytes`.
pub fn fnv1a_128(bytes: &[u8]) -> u128 {
    bytes.iter().fold(FNV128_OFFSET, |h, &b| {
        (h ^ u128::from(b)).wrapping_mul(FNV128_PRIME)
    })
}

/// Formats a 128-bit hash as `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` (lower-case hex).
pub(crate) fn format_guid(h: u128) -> String {
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

impl crate::ModelDescription {
    /// The GUID of this description (see the module docs).
    pub fn guid(&self) -> String {
        format_guid(fnv1a_128(self.write_xml(None).as_bytes()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_known_vectors() {
        // Published FNV-1a 128-bit test vectors (empty string and "a").
        assert_eq!(fnv1a_128(b""), 0x6c62272e07bb014262b821756295c58d);
        assert_eq!(fnv1a_128(b"a"), 0xd228cb696f1a8caf78912b704e4a8964);
    }

    #[test]
    fn guid_format() {
        let g = format_guid(0x0123456789abcdef0011223344556677);
        assert_eq!(g, "{01234567-89ab-cdef-0011-223344556677}");
    }

    #[test]
    fn guid_is_deterministic_and_tracks_changes() {
        let md = crate::fixture();
        assert_eq!(md.guid(), crate::fixture().guid());
        let mut changed = md.clone();
        changed.variables[1].description = Some("another description".into());
        assert_ne!(md.guid(), changed.guid());
        // The written XML carries exactly this GUID.
        assert!(md.to_xml().contains(&format!("guid=\"{}\"", md.guid())));
    }
}
