//! Argument checks: C strings, arrays and resource URIs turned into Rust values, with
//! NULL handled instead of dereferenced.

use crate::instance::Failure;
use std::borrow::Cow;
use std::ffi::{c_char, CStr};
use std::path::PathBuf;

/// # Safety
/// `s` is null or a NUL-terminated C string valid for the call.
pub unsafe fn str_arg<'a>(s: *const c_char) -> Option<Cow<'a, str>> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null, and the caller guarantees a NUL-terminated string.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy())
    }
}

/// # Safety
/// `p` is null or points to `n` valid `T`s for the duration of the call.
pub unsafe fn slice_arg<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null and, per the FMI calling convention, `n` elements long.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` is null or points to `n` writable `T`s for the duration of the call.
pub unsafe fn slice_mut_arg<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null and, per the FMI calling convention, `n` writable elements.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The failure of a get/set whose value-reference or value array is NULL.
pub fn null_args(fname: &str) -> Failure {
    Failure::rejected(format!("{fname}: vr or value is NULL but nvr > 0"))
}

/// Decodes a `file:` URI (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`, with or
/// without a trailing slash, percent-encoded) to a path; `None` for other schemes.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    // A '%' must start an escape of two hex digits (the decoder would keep a stray one).
    let escapes_ok = path.match_indices('%').all(|(i, _)| {
        path.get(i + 1..i + 3)
            .is_some_and(|h| h.bytes().all(|b| b.is_ascii_hexdigit()))
    });
    if !escapes_ok {
        return None;
    }
    let s = percent_encoding::percent_decode_str(path)
        .decode_utf8()
        .ok()?
        .into_owned();
    let trimmed = if s.len() > 1 {
        s.trim_end_matches('/')
    } else {
        &s
    };
    Some(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    }))
}

#[cfg(test)]
mod tests {
    use super::resource_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        let p = |s: &str| resource_path(s);
        let want = Some(PathBuf::from("/tmp/my fmu/resources"));
        assert_eq!(p("file:///tmp/my%20fmu/resources"), want);
        assert_eq!(p("file:///tmp/my%20fmu/resources/"), want);
        assert_eq!(p("file:/tmp/my%20fmu/resources/"), want);
        assert_eq!(p("file://localhost/tmp/my%20fmu/resources"), want);
        assert_eq!(p("file://otherhost/tmp"), None);
        assert_eq!(p("http://x/y"), None);
        assert_eq!(p("file:///tmp/bad%zz"), None);
        assert_eq!(p("file:///"), Some(PathBuf::from("/")));
        assert_eq!(p("file:///%C3%A9t%C3%A9"), Some(PathBuf::from("/été")));
    }
}
