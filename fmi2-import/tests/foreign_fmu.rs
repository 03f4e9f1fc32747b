//! The importer against an FMU this project does not write: `tests/c/foreign_logger.c`,
//! compiled here with the `cc` on PATH, misuses its callbacks the way real FMUs do
//! (a componentEnvironment of its own, NULL and garbage strings). Nothing may crash, no
//! line may be lost, and each line must say what was wrong with it.

use fmi2_import::{unclaimed_log, Error, Fmu, Instance, InstanceOptions, LogRecord};
use model_description::{real, string, ModelDescription};
use std::path::{Path, PathBuf};
use std::process::Command;

const K: u32 = 0;
const Y: u32 = 1;

/// The FMU's description, built with the model_description builders.
fn description() -> ModelDescription {
    let mut d = ModelDescription::new("ForeignLogger", "foreign_logger", "misuses its logger");
    d.variables = vec![
        real(K, "k").parameter().start(1.0),
        real(Y, "y").output(),
        string(10, "null_string").output(),
        string(11, "garbage_string").output(),
        string(12, "greeting").output(),
        string(13, "unmapped_string").output(),
    ];
    d
}

/// Compiles the C FMU into `dir`, writes its modelDescription.xml beside it, loads it.
fn build(dir: &Path) -> Fmu {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let source = manifest.join("tests/c/foreign_logger.c");
    // The workspace's C test FMUs share the FMI 2.0 types (fmi2_min.h) and the functions
    // every one of them answers the same way (fmi2_stubs.c).
    let shared = manifest.join("../tests/foreign-fmus");
    let so: PathBuf = dir.join("foreign_logger.so");
    let out = Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-I"])
        .arg(&shared)
        .arg("-o")
        .arg(&so)
        .arg(&source)
        .arg(shared.join("fmi2_stubs.c"))
        .output()
        .expect("cc on PATH");
    assert!(
        out.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = description();
    std::fs::write(dir.join("modelDescription.xml"), d.to_xml()).unwrap();
    Fmu::from_parts(&so, d).unwrap()
}

fn with_logging(name: &str) -> InstanceOptions {
    InstanceOptions {
        name: name.into(),
        logging_on: true,
        ..InstanceOptions::default()
    }
}

fn find<'a>(log: &'a [LogRecord], message: &str) -> &'a LogRecord {
    log.iter()
        .find(|r| r.message == message)
        .unwrap_or_else(|| panic!("no line {message:?} in {log:#?}"))
}

/// The lines of one `misuse_logger(phase)` in the C FMU, checked one by one.
fn check_phase(log: &[LogRecord], phase: &str) {
    let line = |what: &str| find(log, &format!("{phase}: {what}"));

    let own = line("own environment");
    assert_eq!(own.foreign_environment, None);
    assert_eq!(
        own.instance_name, None,
        "the FMU passed the instance's own name"
    );
    assert_eq!(own.category, "logAll");

    // Foreign environments are logged under the calling instance, the pointer noted.
    assert_eq!(line("foreign environment 1").foreign_environment, Some(1));
    let two = line("foreign environment 2");
    assert_eq!(two.foreign_environment, Some(2));
    assert_eq!(two.status, fmi2_import::sys::fmi2Warning);
    assert_eq!(line("null environment").foreign_environment, Some(0));

    // instanceName: kept when it is not the instance's own.
    assert_eq!(
        line("null instanceName").instance_name.as_deref(),
        Some("<null>")
    );
    assert_eq!(
        line("garbage instanceName").instance_name.as_deref(),
        Some("<unreadable instanceName pointer 0x1>")
    );
    assert_eq!(
        line("another instanceName").instance_name.as_deref(),
        Some("someone else")
    );

    assert_eq!(line("null category").category, "<null>");
    assert_eq!(
        line("garbage category").category,
        "<unreadable category pointer 0x1>"
    );

    // Garbage, PROT_NONE, NULL and unterminated messages: placeholders, never a fault.
    let garbage = find(log, "<unreadable message pointer 0x1>");
    assert_eq!(garbage.foreign_environment, None);
    assert!(!garbage.has_printf_directive);
    find(log, "<null>");
    let unreadable: Vec<&LogRecord> = log
        .iter()
        .filter(|r| {
            r.message.starts_with("<unreadable message pointer 0x")
                && r.message != "<unreadable message pointer 0x1>"
        })
        .collect();
    assert_eq!(
        unreadable.len(),
        2,
        "the PROT_NONE page and the string running into it: {log:#?}"
    );
}

#[test]
fn a_foreign_environment_and_bad_strings_are_logged_safely_and_the_fmu_runs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let inst = fmu.instantiate_with(&with_logging("one")).unwrap();

    // fmi2Instantiate's lines, all in the instance's log.
    let log = inst.log();
    assert_eq!(log.len(), 13, "{log:#?}");
    check_phase(&log, "instantiate");

    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[K], &[3.0]).unwrap();
    inst.exit_initialization_mode().unwrap();
    let h = 0.25;
    for n in 0..4 {
        inst.clear_log();
        inst.do_step(f64::from(n) * h, h, true).unwrap();
        let log = inst.log();
        assert_eq!(log.len(), 13, "{log:#?}");
        check_phase(&log, "step");
        assert_eq!(inst.real(Y).unwrap(), 3.0 * f64::from(n + 1) * h);
    }
    assert_eq!(inst.real(K).unwrap(), 3.0);

    // A foreign environment in a call through the safe API: the instance's line.
    inst.clear_log();
    inst.reset().unwrap();
    assert_eq!(
        find(&inst.log(), "reset: foreign environment 1").foreign_environment,
        Some(1)
    );
    drop(inst);
    // fmi2FreeInstance logged with (void*)2 while the instance was in the call: its
    // line, not an unclaimed one.
    assert!(!unclaimed_log()
        .iter()
        .any(|r| r.message == "free: foreign environment 2"));
}

#[test]
fn a_foreign_environment_outside_any_call_goes_to_the_unclaimed_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let name = format!("unclaimed-{}", std::process::id());
    let inst = fmu.instantiate(&name).unwrap();
    inst.clear_log();
    // A raw call: no instance is in a call on this thread.
    // SAFETY: a live instance of this library.
    let status = unsafe { (fmu.functions().reset)(inst.raw()) };
    assert_eq!(status, fmi2_import::sys::fmi2OK);
    assert!(inst.log().is_empty());
    let unclaimed = unclaimed_log();
    let r = unclaimed
        .iter()
        .find(|r| r.instance_name.as_deref() == Some(name.as_str()))
        .unwrap_or_else(|| panic!("{unclaimed:#?}"));
    assert_eq!(r.message, "reset: foreign environment 1");
    assert_eq!(r.foreign_environment, Some(1));
}

#[test]
fn a_refused_instantiation_reports_its_foreign_lines() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let e = fmu
        .instantiate_with(&InstanceOptions {
            name: "refused".into(),
            guid: Some("refuse".into()),
            ..InstanceOptions::default()
        })
        .unwrap_err();
    match &e {
        Error::Instantiate { log, .. } => {
            assert_eq!(log.len(), 1, "{log:#?}");
            assert_eq!(log[0].message, "instantiate: refused");
            assert_eq!(log[0].foreign_environment, Some(1));
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("instantiate: refused"), "{e}");
}

#[test]
fn null_and_garbage_strings_from_get_string_are_errors_naming_the_variable() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let inst = fmu.instantiate("strings").unwrap();
    assert_eq!(inst.string(12).unwrap(), "hello");
    for (vr, name, what) in [
        (10, "null_string", "a NULL string"),
        (11, "garbage_string", "unreadable memory (0x1)"),
        (13, "unmapped_string", "unreadable memory (0x"),
    ] {
        let e = inst.string(vr).unwrap_err();
        assert!(matches!(e, Error::Protocol { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains(&format!("variable {name:?} (value reference {vr})"))
                && text.contains(what),
            "{text}"
        );
    }
    let e = inst.get_string(&[12, 11]).unwrap_err().to_string();
    assert!(e.contains("garbage_string"), "{e}");
    let e = inst.pending_status().unwrap_err().to_string();
    assert!(
        e.contains("fmi2GetStringStatus") && e.contains("0x1"),
        "{e}"
    );
}

#[test]
fn instances_on_threads_each_get_their_own_foreign_lines() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let run = |name: &'static str| {
        let fmu = fmu.clone();
        std::thread::spawn(move || {
            let inst: Instance = fmu.instantiate_with(&with_logging(name)).unwrap();
            for n in 0..200 {
                inst.clear_log();
                inst.do_step(f64::from(n), 1.0, true).unwrap();
                let log = inst.log();
                assert_eq!(log.len(), 13);
                // The FMU passes its own name with (void*)1: the line is in the log of
                // the instance of that name, so it was attributed to the right one.
                let foreign = find(&log, "step: foreign environment 1");
                assert_eq!(foreign.instance_name, None, "{foreign:?}");
            }
        })
    };
    let threads = [run("a"), run("b"), run("c")];
    for t in threads {
        t.join().unwrap();
    }
}

/// The cost the safe API adds to a call (the "instance in a call" marker among it), as
/// fmi2DoStep of the C FMU (which does almost nothing) through `Instance::do_step` and
/// through the raw table. Run with `cargo test -p fmi2-import --release --test
/// foreign_fmu -- --ignored --nocapture`.
#[test]
#[ignore = "a timing, not a check"]
fn the_safe_call_costs_next_to_nothing() {
    use std::hint::black_box;
    use std::time::Instant;
    const STEPS: u32 = 5_000_000;
    let dir = tempfile::tempdir().unwrap();
    let fmu = build(dir.path());
    let inst = fmu.instantiate("quiet").unwrap();
    let do_step = fmu.functions().do_step;
    for round in 0..3 {
        let start = Instant::now();
        for n in 0..STEPS {
            black_box(inst.do_step(black_box(f64::from(n)), 1e-6, true)).unwrap();
        }
        let safe = start.elapsed().as_secs_f64() / f64::from(STEPS) * 1e9;
        let start = Instant::now();
        for n in 0..STEPS {
            // SAFETY: a live instance of this library, plain values.
            let s = unsafe { do_step(black_box(inst.raw()), black_box(f64::from(n)), 1e-6, 1) };
            assert_eq!(black_box(s), fmi2_import::sys::fmi2OK);
        }
        let raw = start.elapsed().as_secs_f64() / f64::from(STEPS) * 1e9;
        eprintln!("round {round}: Instance::do_step {safe:.2} ns, raw fmi2DoStep {raw:.2} ns");
    }
}
