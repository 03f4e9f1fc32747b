//! The modelDescription reader on random and mutated input: an `Err` or a description,
//! never a panic. A description that reads is validated and written again too (which
//! must not panic either). `PROPTEST_CASES=N` runs N cases per property instead of the
//! default.

use model_description::{xml_text, ModelDescription};
use proptest::prelude::*;

const GOLDEN: [&str; 3] = [
    include_str!("../golden/Fmi2Example.xml"),
    include_str!("../golden/AtomCavity.xml"),
    include_str!("../golden/FeedbackController.xml"),
];

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn read(bytes: &[u8]) {
    let Ok(text) = xml_text(bytes) else { return };
    match ModelDescription::from_xml(text) {
        Ok(parsed) => {
            let _ = parsed.description.validate();
            let _ = parsed.description.to_xml();
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// One edit of the bytes; positions are taken modulo the length.
#[derive(Clone, Debug)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, Vec<u8>),
    Replace(usize, u8),
    Duplicate(usize, usize, usize),
    Truncate(usize),
    /// An attribute value replaced (`"..."` → a random short value).
    Value(usize, Vec<u8>),
}

fn edit() -> impl Strategy<Value = Edit> {
    let interesting = prop::sample::select(b"<>/=\"'&;!?[]- \n0123456789.eE-xyzTRUEtrue".to_vec());
    let byte = prop_oneof![interesting, any::<u8>()];
    prop_oneof![
        (any::<usize>(), 0..60usize).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), prop::collection::vec(byte.clone(), 1..10))
            .prop_map(|(a, b)| Edit::Insert(a, b)),
        (any::<usize>(), byte.clone()).prop_map(|(a, b)| Edit::Replace(a, b)),
        (any::<usize>(), 1..200usize, any::<usize>())
            .prop_map(|(a, n, t)| Edit::Duplicate(a, n, t)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), prop::collection::vec(byte, 0..8)).prop_map(|(a, b)| Edit::Value(a, b)),
    ]
}

fn apply(text: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = text.to_vec();
    for e in edits {
        let n = b.len().max(1);
        match e {
            Edit::Delete(at, len) => {
                let at = at % n;
                let end = (at + len).min(b.len());
                if at < end {
                    b.drain(at..end);
                }
            }
            Edit::Insert(at, bytes) => {
                let at = at % (b.len() + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Edit::Replace(at, byte) => {
                if !b.is_empty() {
                    let at = at % b.len();
                    b[at] = *byte;
                }
            }
            Edit::Duplicate(from, len, to) => {
                if !b.is_empty() {
                    let from = from % b.len();
                    let span = b[from..(from + len).min(b.len())].to_vec();
                    let to = to % (b.len() + 1);
                    b.splice(to..to, span);
                }
            }
            Edit::Truncate(at) => b.truncate(at % n),
            Edit::Value(at, bytes) => {
                // The attribute value after the at-th `="`.
                let quotes: Vec<usize> = b
                    .windows(2)
                    .enumerate()
                    .filter(|(_, w)| w == b"=\"")
                    .map(|(i, _)| i + 2)
                    .collect();
                if !quotes.is_empty() {
                    let start = quotes[at % quotes.len()];
                    if let Some(len) = b[start..].iter().position(|&c| c == b'"') {
                        b.splice(start..start + len, bytes.iter().copied());
                    }
                }
            }
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1500), ..ProptestConfig::default() })]

    #[test]
    fn mutated_golden_descriptions_read_or_fail_cleanly(
        which in 0..GOLDEN.len(),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        read(&apply(GOLDEN[which].as_bytes(), &edits));
    }

    #[test]
    fn random_bytes_read_or_fail_cleanly(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        read(&bytes);
        let mut with_root =
            b"<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">".to_vec();
        with_root.extend_from_slice(&bytes);
        read(&with_root);
    }
}

#[test]
fn a_byte_order_mark_is_accepted_and_other_encodings_named() {
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend_from_slice(GOLDEN[0].as_bytes());
    assert!(ModelDescription::from_xml(xml_text(&bom).unwrap()).is_ok());
    let e = xml_text(b"<a>\xff</a>").unwrap_err().to_string();
    assert!(e.contains("0xFF at offset 3"), "{e}");
}
