//! Files from the outside world: a system file or an FMU's modelDescription.xml that is
//! broken, hostile or random is an error naming the file and the cause, never a panic, a
//! hang or a stack overflow.
//!
//! The property tests feed random and mutated system files and `--set` values to the
//! parser and resolver. `PROPTEST_CASES=N` runs N cases per property instead of the
//! suite's default (see the README's Tests section).

use cosim_system::{load, load_str, MemoryCatalog, System};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn golden() -> &'static MemoryCatalog {
    static CATALOG: OnceLock<MemoryCatalog> = OnceLock::new();
    CATALOG.get_or_init(|| {
        let dir = root().join("modelDescription").join("golden");
        MemoryCatalog::from_xml_files(&[
            dir.join("AtomCavity.xml"),
            dir.join("FeedbackController.xml"),
        ])
        .expect("the golden model descriptions read")
    })
}

/// The shipped example systems, as the seeds of the mutations.
fn examples() -> &'static [String] {
    static TEXTS: OnceLock<Vec<String>> = OnceLock::new();
    TEXTS.get_or_init(|| {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "mo"))
            .collect();
        paths.sort();
        paths
            .iter()
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect()
    })
}

/// Cases per property: `PROPTEST_CASES` or `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Parses and resolves `text`; on an error, renders the diagnostics as the command line
/// does (which must not panic either). A system that loads must be well formed.
fn check(text: &str) {
    match load_str("fuzz.mo", text, Path::new("."), golden()) {
        Ok(s) => valid(&s),
        Err(d) => {
            let rendered = d.render(false);
            assert!(!rendered.is_empty());
            assert!(!d.to_string().is_empty());
        }
    }
}

fn valid(s: &System) {
    let e = s.experiment;
    assert!(e.interval > 0.0 && e.stop_time > e.start_time, "{e:?}");
    for c in &s.connections {
        assert!(c.from.component < s.components.len());
        assert!(c.to.component < s.components.len());
    }
}

/// One edit of a text's bytes.
#[derive(Clone, Debug)]
enum Edit {
    Delete {
        at: usize,
        len: usize,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Replace {
        at: usize,
        byte: u8,
    },
    /// A copy of a span of the text pasted elsewhere (duplicated declarations,
    /// unbalanced parentheses).
    Duplicate {
        from: usize,
        len: usize,
        to: usize,
    },
    Truncate {
        at: usize,
    },
}

fn edit() -> impl Strategy<Value = Edit> {
    // Bytes that matter to the grammar, and any byte.
    let interesting =
        prop::sample::select(b"()=;,.+-*/^\"'{}<>:0123456789eE \n\t\\abcdefxyz_".to_vec());
    let byte = prop_oneof![interesting, any::<u8>()];
    prop_oneof![
        (any::<usize>(), 0..40usize).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<usize>(), prop::collection::vec(byte.clone(), 1..12))
            .prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        (any::<usize>(), byte).prop_map(|(at, byte)| Edit::Replace { at, byte }),
        (any::<usize>(), 1..80usize, any::<usize>()).prop_map(|(from, len, to)| Edit::Duplicate {
            from,
            len,
            to
        }),
        any::<usize>().prop_map(|at| Edit::Truncate { at }),
    ]
}

fn apply(text: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = text.to_vec();
    for e in edits {
        let n = b.len().max(1);
        match e {
            Edit::Delete { at, len } => {
                let at = at % n;
                let end = (at + len).min(b.len());
                if at < end {
                    b.drain(at..end);
                }
            }
            Edit::Insert { at, bytes } => {
                let at = at % (b.len() + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Edit::Replace { at, byte } => {
                if !b.is_empty() {
                    let at = at % b.len();
                    b[at] = *byte;
                }
            }
            Edit::Duplicate { from, len, to } => {
                if !b.is_empty() {
                    let from = from % b.len();
                    let span: Vec<u8> = b[from..(from + len).min(b.len())].to_vec();
                    let to = to % (b.len() + 1);
                    b.splice(to..to, span);
                }
            }
            Edit::Truncate { at } => b.truncate(at % n),
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1500), ..ProptestConfig::default() })]

    /// A shipped example with up to 8 random edits.
    #[test]
    fn mutated_system_files_are_errors_or_valid_systems(
        which in any::<prop::sample::Index>(),
        edits in prop::collection::vec(edit(), 1..8),
    ) {
        let base = which.get(examples());
        let text = String::from_utf8_lossy(&apply(base.as_bytes(), &edits)).into_owned();
        check(&text);
    }

    /// Text made of the grammar's tokens in random order.
    #[test]
    fn random_token_soup_is_an_error_or_a_valid_system(
        words in prop::collection::vec(prop::sample::select(vec![
            "model", "end", "parameter", "equation", "connect", "annotation", "M", "M;",
            "Real", "Integer", "AtomCavity", "FeedbackController", "plant", "controller",
            "plant.drive", "controller.drive", "plant.transmission", "(", ")", "(", ")",
            ",", ";", ";", "=", ".", "+", "-", "*", "/", "^", "1", "2.5e-3", "1e400",
            "\"text\"", "\"", "/*", "*/", "//", "\n", "'q'", "true", "false", "seed",
            "experiment", "StopTime", "Interval", "StartTime", "Motion.three_d",
            "Strategy.naive", "__Composer", "fmu", "{", "}", ":=", "\u{e9}",
        ]), 0..120),
    ) {
        check(&words.join(" "));
    }

    /// Any bytes at all (read as the lossy UTF-8 a reader would see).
    #[test]
    fn random_bytes_are_an_error(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        check(&String::from_utf8_lossy(&bytes));
    }

    /// A random `--set` value applied to a valid system: an error leaves it unchanged.
    #[test]
    fn random_overrides_are_errors_or_valid_systems(
        target in prop::sample::select(vec![
            "seed", "plant.seed", "controller.lim", "controller.strategy", "plant.motion",
            "plant.drive", "x", "plant.", ".seed", "", "plant.seed.x", "controller.alpha",
        ]),
        value in prop::collection::vec(prop::sample::select(vec![
            "1", "-", "(", ")", "+", "2.5", "*", "/", "^", "seed", "Strategy.naive",
            "Motion.frozen", "true", "\"s\"", "1e308", "0", ".", "=", "9999999999999999999",
        ]), 0..12),
    ) {
        let mut s = load(&root().join("examples/WaitCycle3D.mo"), golden()).unwrap();
        let before = format!("{:?}", s.components[0].start_values);
        let assignment = format!("{target}={}", value.join(""));
        match s.set(&assignment) {
            Ok(()) => valid(&s),
            Err(d) => {
                assert!(!d.render(false).is_empty());
                assert_eq!(format!("{:?}", s.components[0].start_values), before);
            }
        }
    }
}

/// The error of a system text, as the command line prints it (no colour).
fn error(text: &str) -> String {
    match load_str("hostile.mo", text, Path::new("."), golden()) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(d) => d.render(false),
    }
}

#[test]
fn deeply_nested_parentheses_are_refused_not_a_stack_overflow() {
    for depth in [33, 10_000, 1_000_000] {
        let text = format!(
            "model M\n  parameter Real p = {}1{};\nend M;\n",
            "(".repeat(depth),
            ")".repeat(depth)
        );
        let e = error(&text);
        assert!(
            e.contains("parentheses nested more than 32 deep") && e.contains("hostile.mo"),
            "{e}"
        );
    }
    // 32 levels are fine.
    let text = format!(
        "model M\n  parameter Real p = {}1{};\nend M;\n",
        "(".repeat(32),
        ")".repeat(32)
    );
    assert!(!error(&text).contains("nested"));
}

#[test]
fn a_million_term_sum_is_refused_not_a_stack_overflow() {
    let text = format!(
        "model M\n  parameter Real p = 1{};\nend M;\n",
        "+1".repeat(1_000_000)
    );
    let e = error(&text);
    assert!(
        e.contains("more than 1000 operators in one statement"),
        "{e}"
    );
    let mut s = load(&root().join("examples/WaitCycle3D.mo"), golden()).unwrap();
    let e = s
        .set(&format!("seed=1{}", "+0".repeat(5000)))
        .unwrap_err()
        .render(false);
    assert!(e.contains("more than 1000 operators"), "{e}");
}

#[test]
fn a_system_file_that_is_not_utf8_is_named_with_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.mo");
    std::fs::write(&path, b"model M \"caf\xe9\"\nend M;\n").unwrap();
    let e = load(&path, golden()).unwrap_err().render(false);
    assert!(e.contains("latin1.mo") && e.contains("valid UTF-8"), "{e}");
}

/// modelDescription.xml files read by the catalog, each broken in one way.
#[test]
fn broken_model_descriptions_are_named_with_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let golden_xml =
        std::fs::read_to_string(root().join("modelDescription/golden/AtomCavity.xml")).unwrap();
    let laughs = {
        let mut dtd =
            String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n<!ENTITY lol \"lol\">\n");
        for i in 1..10 {
            let prev = if i == 1 {
                "lol".to_string()
            } else {
                format!("lol{}", i - 1)
            };
            dtd.push_str(&format!(
                "<!ENTITY lol{i} \"{}\">\n",
                format!("&{prev};").repeat(10)
            ));
        }
        dtd.push_str("]>\n");
        let body = golden_xml.replacen("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", "", 1);
        format!(
            "{dtd}{}",
            body.replacen("description=\"", "description=\"&lol9;", 1)
        )
    };
    let mut latin1 = golden_xml.clone().into_bytes();
    let at = golden_xml.find("description=\"").unwrap() + 13;
    latin1.insert(at, 0xe9);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("latin1", latin1, "not UTF-8 text: the byte 0xE9 at offset"),
        (
            "laughs",
            laughs.into_bytes(),
            "<!DOCTYPE> declaration is not allowed",
        ),
        (
            "invalid",
            b"<fmiModelDescription fmiVersion=\"2.0\"".to_vec(),
            "modelDescription.xml",
        ),
        (
            "unclosed",
            golden_xml.as_bytes()[..golden_xml.len() / 2].to_vec(),
            "modelDescription.xml",
        ),
        (
            "mismatched",
            b"<fmiModelDescription fmiVersion=\"2.0\" modelName=\"M\" guid=\"g\"></other>".to_vec(),
            "modelDescription.xml",
        ),
    ];
    for (name, bytes, expected) in cases {
        for packed in [false, true] {
            let path = if packed {
                let path = dir.path().join(format!("{name}.fmu"));
                let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
                zip.start_file(
                    "modelDescription.xml",
                    zip::write::SimpleFileOptions::default(),
                )
                .unwrap();
                std::io::Write::write_all(&mut zip, &bytes).unwrap();
                zip.finish().unwrap();
                path
            } else {
                let path = dir.path().join(format!("{name}.xml"));
                std::fs::write(&path, &bytes).unwrap();
                path
            };
            let e = cosim_system::catalog::read_fmu(&path)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&*path.display().to_string()) && e.contains(expected),
                "{name}: {e}"
            );
        }
    }
}

#[test]
fn an_oversized_model_description_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    zip.start_file(
        "modelDescription.xml",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    let chunk = vec![b' '; 1 << 20];
    for _ in 0..17 {
        std::io::Write::write_all(&mut zip, &chunk).unwrap();
    }
    zip.finish().unwrap();
    let e = cosim_system::catalog::read_fmu(&path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("huge.fmu") && e.contains("larger than the limit of 16777216 bytes"),
        "{e}"
    );
}
