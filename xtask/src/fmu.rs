//! `cargo xtask fmu`: builds the FMU cdylibs and packages them as FMI 2.0 archives in
//! `target/fmu/<ModelName>.fmu` and as FMI 3.0 archives in `target/fmu/fmi3/` (the same
//! binary, which exports both standards' functions; `binaries/x86_64-linux/` there):
//!
//! ```text
//! modelDescription.xml                 written from the crate's variable table
//! binaries/linux64/<modelIdentifier>.so   renamed from lib<crate>.so
//! resources/tables/*.table             AtomCavity and FeedbackController: the coefficient
//!                                      tables of their default parameters (cavity-qed ship)
//! ```
//!
//! The XML comes from the same `model_description` table the binary is compiled
//! against, so the GUID in the archive is the one the binary checks in fmi2Instantiate.
//!
//! `--integer-enums` writes the same binaries with the table's enumerations declared as
//! Integer (`ModelDescription::with_integer_enumerations`), in
//! `target/fmu/integer-enums/`, for hosts that read no Enumeration variable (libcosim,
//! Ecos); the binary answers to both GUIDs. The full test tier packages both forms
//! (the cross-tool tests run the Integer form in libcosim and Ecos), `--fast` the first.

use crate::run_checked;
use anyhow::{bail, Context, Result};
use model_description::ModelDescription;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One FMU: the cdylib crate and the modelDescription its model generates.
pub struct FmuSpec {
    pub crate_name: &'static str,
    pub table: fn() -> ModelDescription,
    /// Whether it ships the coefficient tables of its default parameters in
    /// `resources/tables/` (written by `cavity-qed ship`), so that its first steps read
    /// them instead of building them.
    pub ships_tables: bool,
}

/// The FMUs to package. Adding one is one entry here: its cdylib crate and its model
/// (whose declarations generate the modelDescription).
pub const FMUS: &[FmuSpec] = &[
    FmuSpec {
        crate_name: "fmi2-example-fmu",
        table: fmi2_export::model_description::<fmi2_example::Example>,
        ships_tables: false,
    },
    FmuSpec {
        crate_name: "fmu-controller",
        table: fmi2_export::model_description::<feedback_controller::FeedbackController>,
        ships_tables: true,
    },
    FmuSpec {
        crate_name: "fmu-plant",
        table: fmi2_export::model_description::<atom_cavity::AtomCavity>,
        ships_tables: true,
    },
];

/// Shared libraries an FMU binary may depend on: the C runtime only (glibc, libm, the
/// unwinder libgcc_s that panic=unwind needs, the dynamic loader). Anything else would
/// have to be present on the importer's machine, which an FMU cannot assume.
const ALLOWED_LIBS: &[&str] = &[
    "linux-vdso.so",
    "libc.so",
    "libm.so",
    "libgcc_s.so",
    "ld-linux",
    "libpthread.so",
    "libdl.so",
];

/// How an archive's modelDescription declares the enumerations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// As FMI 2.0 Enumerations (`target/fmu/`).
    Enumerations,
    /// As Integer variables with the items in their description
    /// (`target/fmu/integer-enums/`).
    IntegerEnums,
    /// The FMI 3.0 archive of the same table and the same binary (`target/fmu/fmi3/`):
    /// `ModelDescription::to_fmi3_xml`, the binary in `binaries/x86_64-linux/`.
    Fmi3,
}

impl Form {
    /// The folder this form's archives go to.
    pub fn dir(self, root: &Path) -> PathBuf {
        let fmu = root.join("target").join("fmu");
        match self {
            Form::Enumerations => fmu,
            Form::IntegerEnums => fmu.join("integer-enums"),
            Form::Fmi3 => fmu.join("fmi3"),
        }
    }

    fn table(self, md: &ModelDescription) -> ModelDescription {
        match self {
            Form::Enumerations | Form::Fmi3 => md.clone(),
            Form::IntegerEnums => md.with_integer_enumerations(),
        }
    }

    /// The modelDescription.xml of `md` in this form's standard, and its token (the GUID
    /// or the instantiationToken).
    fn xml(self, md: &ModelDescription) -> (String, String) {
        match self {
            Form::Fmi3 => (md.to_fmi3_xml(), md.instantiation_token()),
            _ => (md.to_xml(), md.guid()),
        }
    }

    /// The binaries folder of this form's standard for x86_64 Linux.
    fn platform(self) -> &'static str {
        match self {
            Form::Fmi3 => "x86_64-linux",
            _ => "linux64",
        }
    }
}

/// `cargo xtask fmu`'s flags.
#[derive(clap::Args, Debug, Default)]
pub struct Args {
    /// Write the FMUs with their enumerations declared as Integer (the items in each
    /// variable's description), in target/fmu/integer-enums/, for hosts that read no
    /// Enumeration variable (libcosim, Ecos); the binaries are the same
    #[arg(long)]
    pub integer_enums: bool,
}

/// `cargo xtask fmu [--integer-enums]`.
pub fn task(root: &Path, args: &Args) -> Result<()> {
    let forms: &[Form] = if args.integer_enums {
        &[Form::IntegerEnums]
    } else {
        &[Form::Enumerations, Form::Fmi3]
    };
    build_and_package(root, forms).map(drop)
}

/// Builds the FMU crates (`cargo build --release -p …`, their own features) and
/// packages them as FMI 2.0 (enumerations as Enumerations) and FMI 3.0 archives.
pub fn run(root: &Path) -> Result<Vec<PathBuf>> {
    build_and_package(root, &[Form::Enumerations, Form::Fmi3])
}

fn build_and_package(root: &Path, forms: &[Form]) -> Result<Vec<PathBuf>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut build = Command::new(&cargo);
    build.current_dir(root).args(["build", "--release"]);
    for spec in FMUS {
        build.args(["-p", spec.crate_name]);
    }
    // The cdylibs, and `cavity-qed ship`, which writes the tables the FMUs ship (from
    // the same sources: a table file is named by its build's fingerprint).
    build.args(["-p", "cavity-qed", "--lib", "--bin", "cavity-qed"]);
    package(root, Some(&mut build), forms)
}

/// Packages the FMU libraries already in `target/release` (as the test tiers' one
/// workspace build left them), without building, in each of `forms`.
pub fn package_built(root: &Path, forms: &[Form]) -> Result<Vec<PathBuf>> {
    package(root, None, forms)
}

/// Validates the tables, runs `build` (if any), then writes each archive in each form.
fn package(root: &Path, build: Option<&mut Command>, forms: &[Form]) -> Result<Vec<PathBuf>> {
    if !(cfg!(target_os = "linux") && cfg!(target_arch = "x86_64")) {
        bail!("cargo xtask fmu packages binaries/linux64 only; run it on x86_64 Linux");
    }
    let tables: Vec<(&FmuSpec, ModelDescription)> = FMUS.iter().map(|s| (s, (s.table)())).collect();
    for (spec, md) in &tables {
        let errors = md.validate();
        if !errors.is_empty() {
            let list: Vec<String> = errors.iter().map(|e| format!("  {e}")).collect();
            bail!(
                "the table of {} ({}) is not valid FMI 2.0:\n{}",
                md.model_name,
                spec.crate_name,
                list.join("\n")
            );
        }
    }

    if let Some(build) = build {
        run_checked(build)?;
    }

    let target_dir = target_dir(root);
    let shipped = shipped_tables(&target_dir)?;
    for &form in forms {
        let out_dir = form.dir(root);
        std::fs::create_dir_all(&out_dir)
            .with_context(|| format!("creating {}", out_dir.display()))?;
    }
    let mut written = Vec::new();
    for (spec, md) in &tables {
        let lib = target_dir
            .join("release")
            .join(format!("lib{}.so", spec.crate_name.replace('-', "_")));
        if !lib.exists() {
            bail!(
                "{} was not built: expected {} (is its crate-type cdylib?)",
                spec.crate_name,
                lib.display()
            );
        }
        check_links(&lib)?;
        for &form in forms {
            let out_dir = form.dir(root);
            let md = form.table(md);
            let fmu = out_dir.join(format!("{}.fmu", md.model_name));
            let tables: &[PathBuf] = if spec.ships_tables { &shipped } else { &[] };
            let (xml, token) = form.xml(&md);
            write_archive(form, &md, &xml, &lib, tables, &fmu)
                .with_context(|| format!("packaging {}", fmu.display()))?;
            eprintln!("xtask: wrote {} ({token})", fmu.display());
            written.push(fmu);
        }
    }
    Ok(written)
}

/// The coefficient tables the FMUs ship, written afresh into `target/fmu-tables/` by the
/// release `cavity-qed ship` (a folder of one build: the files are named by its
/// fingerprint, and an FMU reads only its own build's).
fn shipped_tables(target_dir: &Path) -> Result<Vec<PathBuf>> {
    let bin = target_dir.join("release").join("cavity-qed");
    if !bin.exists() {
        bail!(
            "{} was not built: the FMUs ship the tables it writes (cargo build --release -p cavity-qed)",
            bin.display()
        );
    }
    let dir = target_dir.join("fmu-tables");
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("emptying {}", dir.display()))?;
    }
    run_checked(Command::new(&bin).arg("ship").arg("--out").arg(&dir))?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .map(|e| e.map(|e| e.path()))
        .collect::<std::io::Result<_>>()?;
    files.sort();
    Ok(files)
}

/// The cargo target directory: `CARGO_TARGET_DIR` (relative to the workspace root) or
/// `target/`.
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| if p.is_absolute() { p } else { root.join(p) })
        .unwrap_or_else(|| root.join("target"))
}

/// Fails if `lib` links anything beyond [`ALLOWED_LIBS`] (skipped with a note if `ldd`
/// is not installed).
fn check_links(lib: &Path) -> Result<()> {
    let out = match Command::new("ldd").arg(lib).output() {
        Ok(o) if o.status.success() => o,
        _ => {
            eprintln!(
                "xtask: note: ldd unavailable, not checking the libraries {} links",
                lib.display()
            );
            return Ok(());
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let extra: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .filter(|l| {
            !ALLOWED_LIBS
                .iter()
                .any(|a| l.starts_with(a) || l.contains(&format!("/{a}")))
        })
        .collect();
    if !extra.is_empty() {
        bail!(
            "{} links libraries an importer may not have:\n  {}\nOnly libc, libm, libgcc_s and the loader are allowed: drop the dependency or link it statically",
            lib.display(),
            extra.join("\n  ")
        );
    }
    Ok(())
}

/// Writes the archive, `xml` its modelDescription.xml. Timestamps are fixed so the same
/// inputs give the same bytes.
fn write_archive(
    form: Form,
    md: &ModelDescription,
    xml: &str,
    lib: &Path,
    tables: &[PathBuf],
    fmu: &Path,
) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let binary = std::fs::read(lib).with_context(|| format!("reading {}", lib.display()))?;
    let tmp = fmu.with_extension("fmu.tmp");
    let file =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    zip.start_file("modelDescription.xml", opts.unix_permissions(0o644))?;
    zip.write_all(xml.as_bytes())?;
    // Forward slashes always: fmpy validate rejects backslashes in archive paths.
    zip.start_file(
        format!("binaries/{}/{}.so", form.platform(), md.model_identifier),
        opts.unix_permissions(0o755),
    )?;
    zip.write_all(&binary)?;
    for table in tables {
        let name = table
            .file_name()
            .with_context(|| format!("{} has no file name", table.display()))?;
        zip.start_file(
            format!(
                "resources/{}/{}",
                cavity_qed::store::SHIPPED_FOLDER,
                name.to_string_lossy()
            ),
            opts.unix_permissions(0o644),
        )?;
        zip.write_all(
            &std::fs::read(table).with_context(|| format!("reading {}", table.display()))?,
        )?;
    }
    zip.finish()?;
    std::fs::rename(&tmp, fmu)
        .with_context(|| format!("renaming {} to {}", tmp.display(), fmu.display()))?;
    Ok(())
}

/// Packages the FMUs and builds the composer binary; returns the binary's path (for the
/// tasks that run it: `drop`, `reproduce`).
pub fn composer(root: &Path) -> Result<PathBuf> {
    run(root)?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run_checked(std::process::Command::new(&cargo).current_dir(root).args([
        "build",
        "--release",
        "--quiet",
        "-p",
        "composer-cli",
        "--bins",
    ]))?;
    Ok(root.join("target/release/composer"))
}
