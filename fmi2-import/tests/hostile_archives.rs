//! Hostile `.fmu` archives: truncated, corrupted, with entries that would land outside
//! the extraction folder or are symbolic links, zip bombs, and model descriptions that
//! are not UTF-8 or declare entities. Each is an error naming the file and the cause,
//! and nothing is written outside the private folder (which is removed on the error).
//! The limits of an extraction are [`Limits::DEFAULT`]: 10 000 entries, 1 GiB unpacked,
//! 16 MiB of modelDescription.xml.

use fmi2_import::ArchiveError;
use fmi2_import::{Archive, Error, Fmu, Limits};
use std::io::Write;
use std::path::{Path, PathBuf};

fn xml() -> String {
    let xml = include_str!("../../modelDescription/golden/Fmi2Example.xml");
    model_description::ModelDescription::from_xml(xml)
        .unwrap()
        .description
        .to_xml()
}

/// Writes a deflated zip of `(name, bytes)` entries to `dir/name.fmu`.
fn archive(dir: &Path, name: &str, entries: &[(&str, &[u8])]) -> PathBuf {
    let path = dir.join(format!("{name}.fmu"));
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for (entry, bytes) in entries {
        zip.start_file(*entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

#[test]
fn a_truncated_archive_is_not_a_readable_zip() {
    let dir = tempfile::tempdir().unwrap();
    let big = vec![7u8; 100_000];
    let path = archive(
        dir.path(),
        "whole",
        &[
            ("modelDescription.xml", xml().as_bytes()),
            ("resources/data.bin", &big),
        ],
    );
    let bytes = std::fs::read(&path).unwrap();
    for keep in [0, 10, bytes.len() / 2, bytes.len() - 1] {
        let cut = dir.path().join(format!("cut{keep}.fmu"));
        std::fs::write(&cut, &bytes[..keep]).unwrap();
        let e = Archive::extract(&cut).unwrap_err();
        assert!(
            matches!(e, Error::Archive(ArchiveError::Zip { .. })),
            "{keep}: {e}"
        );
        let m = e.to_string();
        assert!(
            m.contains(&*cut.display().to_string()) && m.contains("not a readable zip archive"),
            "{m}"
        );
    }
}

#[test]
fn a_corrupted_entry_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let data: Vec<u8> = (0..200_000u32).map(|i| (i * 7919 % 251) as u8).collect();
    let path = archive(
        dir.path(),
        "corrupt",
        &[
            ("modelDescription.xml", xml().as_bytes()),
            ("resources/data.bin", &data),
        ],
    );
    let mut bytes = std::fs::read(&path).unwrap();
    // Flip bytes in the middle of the second entry's compressed data.
    let second = find(&bytes, b"resources/data.bin").unwrap() + 100;
    for b in &mut bytes[second..second + 64] {
        *b ^= 0x5a;
    }
    std::fs::write(&path, &bytes).unwrap();
    let e = Archive::extract(&path).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, Error::Archive(ArchiveError::Zip { .. })), "{m}");
    assert!(
        m.contains("corrupt.fmu") && m.contains("resources/data.bin"),
        "{m}"
    );
}

#[test]
fn parent_and_absolute_entries_write_nothing_outside() {
    let dir = tempfile::tempdir().unwrap();
    let marker = format!("fmi2-import-hostile-{}", std::process::id());
    for name in [
        format!("../{marker}"),
        format!("binaries/../../../{marker}"),
        format!("/tmp/{marker}"),
        format!("//{marker}"),
    ] {
        let path = archive(
            dir.path(),
            "escape",
            &[("modelDescription.xml", xml().as_bytes()), (&name, b"x")],
        );
        let e = Archive::extract(&path).unwrap_err();
        assert!(
            matches!(&e, Error::Archive(ArchiveError::UnsafeEntry { .. })),
            "{name}: {e}"
        );
        assert!(e.to_string().contains("escape.fmu"), "{e}");
        for place in [
            std::env::temp_dir(),
            dir.path().to_path_buf(),
            "/tmp".into(),
        ] {
            assert!(!place.join(&marker).exists(), "{name} wrote {marker}");
        }
    }
}

#[test]
fn a_symlink_entry_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    zip.start_file("modelDescription.xml", options).unwrap();
    zip.write_all(xml().as_bytes()).unwrap();
    zip.add_symlink("resources/passwd", "/etc/passwd", options)
        .unwrap();
    zip.finish().unwrap();
    let e = Archive::extract(&path).unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(e, Error::Archive(ArchiveError::UnsafeEntry { .. })),
        "{m}"
    );
    assert!(
        m.contains("link.fmu") && m.contains("resources/passwd") && m.contains("symbolic link"),
        "{m}"
    );
}

/// The first position of `needle` in `hay`.
fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// Sets the uncompressed size every header of the archive declares for its entries.
fn declare_size(bytes: &mut [u8], size: u32) {
    let mut patched = 0;
    for (signature, offset) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
        let mut at = 0;
        while let Some(p) = find(&bytes[at..], signature) {
            let field = at + p + offset;
            bytes[field..field + 4].copy_from_slice(&size.to_le_bytes());
            at += p + 4;
            patched += 1;
        }
    }
    assert!(patched >= 2);
}

#[test]
fn a_zip_bomb_is_refused_above_the_documented_limit() {
    assert_eq!(Limits::DEFAULT.max_total_bytes, 1 << 30);
    assert_eq!(Limits::DEFAULT.max_xml_bytes, 16 << 20);
    let dir = tempfile::tempdir().unwrap();
    let zeros = vec![0u8; 8 << 20];

    // Declared beyond the default limit: refused before a byte is written.
    let path = archive(dir.path(), "declared", &[("resources/zeros.bin", &zeros)]);
    let mut bytes = std::fs::read(&path).unwrap();
    declare_size(&mut bytes, u32::MAX);
    std::fs::write(&path, &bytes).unwrap();
    let e = Archive::extract(&path).unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(e, Error::Archive(ArchiveError::TooLarge { .. })),
        "{m}"
    );
    assert!(
        m.contains("declared.fmu")
            && m.contains("resources/zeros.bin")
            && m.contains("4294967295")
            && m.contains("1073741824"),
        "{m}"
    );

    // Declared small, inflating to more (a lying header): counted as it inflates.
    let limits = Limits {
        max_total_bytes: 1 << 20,
        ..Limits::DEFAULT
    };
    let path = archive(dir.path(), "lying", &[("resources/zeros.bin", &zeros)]);
    let mut bytes = std::fs::read(&path).unwrap();
    declare_size(&mut bytes, 1000);
    std::fs::write(&path, &bytes).unwrap();
    let e = Archive::extract_with(&path, &limits).unwrap_err();
    let m = e.to_string();
    assert!(
        matches!(
            e,
            Error::Archive(ArchiveError::TooLarge { .. })
                | Error::Archive(ArchiveError::Zip { .. })
        ),
        "{m}"
    );
    assert!(m.contains("lying.fmu"), "{m}");

    // Honest, but many entries together beyond the total.
    let chunk = vec![0u8; 300 << 10];
    let path = archive(
        dir.path(),
        "many",
        &[
            ("a.bin", &chunk),
            ("b.bin", &chunk),
            ("c.bin", &chunk),
            ("d.bin", &chunk),
        ],
    );
    let e = Archive::extract_with(&path, &limits).unwrap_err();
    assert!(
        matches!(&e, Error::Archive(ArchiveError::TooLarge { entry, .. }) if entry == "d.bin"),
        "{e}"
    );

    // Too many entries.
    let names: Vec<String> = (0..20).map(|i| format!("f{i}")).collect();
    let entries: Vec<(&str, &[u8])> = names.iter().map(|n| (n.as_str(), &b""[..])).collect();
    let path = archive(dir.path(), "entries", &entries);
    let e = Archive::extract_with(
        &path,
        &Limits {
            max_entries: 10,
            ..Limits::DEFAULT
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("has 20 entries"), "{e}");

    // A 17 MiB modelDescription.xml.
    let big = vec![b' '; 17 << 20];
    let path = archive(dir.path(), "bigxml", &[("modelDescription.xml", &big)]);
    let e = Archive::extract(&path).unwrap_err();
    assert!(
        matches!(&e, Error::Archive(ArchiveError::TooLarge { entry, .. }) if entry == "modelDescription.xml"),
        "{e}"
    );
}

#[test]
fn model_descriptions_that_are_not_utf8_or_declare_entities_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let so = b"\x7fELF";
    let mut latin1 = xml().into_bytes();
    let at = find(&latin1, b"description=\"").unwrap() + 13;
    latin1.insert(at, 0xe9);
    let laughs = {
        let mut x = String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE fmiModelDescription [\n<!ENTITY a \"aaaaaaaaaa\">\n");
        let mut prev = "a".to_string();
        for i in 0..9 {
            let name = format!("a{i}");
            x.push_str(&format!(
                "<!ENTITY {name} \"{}\">\n",
                format!("&{prev};").repeat(10)
            ));
            prev = name;
        }
        x.push_str("]>\n");
        x.push_str(
            &xml()
                .replacen("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", "", 1)
                .replacen("description=\"", &format!("description=\"&{prev};"), 1),
        );
        x.into_bytes()
    };
    for (name, bytes, expected) in [
        ("latin1", latin1, "not UTF-8 text: the byte 0xE9"),
        ("laughs", laughs, "<!DOCTYPE> declaration is not allowed"),
        (
            "invalid",
            b"<fmiModelDescription fmiVersion=\"2.0\" modelName=\"x\" <<".to_vec(),
            "modelDescription.xml",
        ),
    ] {
        let path = archive(
            dir.path(),
            name,
            &[
                ("modelDescription.xml", &bytes),
                ("binaries/linux64/Fmi2Example.so", so),
            ],
        );
        let e = Fmu::open(&path).unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, Error::ModelDescription { .. }), "{name}: {m}");
        assert!(
            m.contains(&format!("{name}.fmu")) && m.contains(expected),
            "{name}: {m}"
        );
    }
}

#[test]
fn a_model_description_naming_a_missing_binary_says_what_is_there() {
    let dir = tempfile::tempdir().unwrap();
    let path = archive(
        dir.path(),
        "other",
        &[
            ("modelDescription.xml", xml().as_bytes()),
            ("binaries/linux64/SomethingElse.so", b"\x7fELF"),
        ],
    );
    let e = Fmu::open(&path).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, Error::MissingFile { .. }), "{m}");
    assert!(
        m.contains("other.fmu")
            && m.contains("no binaries/linux64/Fmi2Example.so")
            && m.contains("binaries/linux64/SomethingElse.so"),
        "{m}"
    );
}
