//! The export layer tested through the C functions that `export_fmu!` generated for the
//! example model: its cdylib loaded by `fmi2-import` and called exactly as an importer
//! would, deliberately illegal calls through the raw function table.

use fmi2_import::sys::{fmi2Component, fmi2FMUstate, fmi2Status, Fmi2Functions};
use fmi2_import::{find_cdylib, Fmu, Instance, InstanceOptions, RawStatus};
use model_description::ModelDescription;
use std::ffi::{c_int, CString};
use std::ptr::null_mut;
use std::sync::OnceLock;

const OK: fmi2Status = fmi2_import::sys::fmi2OK;
const DISCARD: fmi2Status = fmi2_import::sys::fmi2Discard;
const ERROR: fmi2Status = fmi2_import::sys::fmi2Error;
const FATAL: fmi2Status = fmi2_import::sys::fmi2Fatal;

/// The example FMU's freshly built cdylib, loaded once for all tests.
fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let lib = find_cdylib("fmi2_example_fmu").unwrap();
        Fmu::from_parts(lib, model_description()).unwrap()
    })
}

/// The example's modelDescription, from its declarations.
fn model_description() -> ModelDescription {
    fmi2_export::model_description::<fmi2_example::Example>()
}

/// The value reference of a variable, by name.
fn vr(name: &str) -> u32 {
    fmu()
        .model_description()
        .variable_named(name)
        .unwrap_or_else(|| panic!("Fmi2Example has no variable {name:?}"))
        .value_reference
}

fn raw() -> &'static Fmi2Functions {
    fmu().functions()
}

/// One instance, with helpers that return the raw status as the C functions do.
struct Inst(Instance);

fn status(r: fmi2_import::Result<fmi2_import::Status>) -> fmi2Status {
    r.raw_status().expect("a status returned by the FMU")
}

impl Inst {
    fn try_new(guid: &str, fmu_type: c_int) -> (Option<Inst>, Vec<String>) {
        let options = InstanceOptions {
            name: "inst".into(),
            guid: Some(guid.into()),
            fmu_type,
            resource_location: Some("file:///tmp/some%20where/resources/".into()),
            ..InstanceOptions::default()
        };
        match fmu().instantiate_with(&options) {
            Ok(i) => {
                let msgs = i.messages();
                (Some(Inst(i)), msgs)
            }
            Err(fmi2_import::Error::Instantiate { log, .. }) => {
                (None, log.into_iter().map(|r| r.message).collect())
            }
            Err(e) => panic!("{e}"),
        }
    }
    fn new() -> Inst {
        Inst::try_new(fmu().guid(), 1).0.expect("instantiate")
    }
    fn c(&self) -> fmi2Component {
        self.0.raw()
    }
    fn messages(&self) -> Vec<String> {
        self.0.messages()
    }
    fn last(&self) -> String {
        self.0.last_message()
    }
    fn set_real(&self, v: &str, x: f64) -> fmi2Status {
        status(self.0.set_real(&[vr(v)], &[x]))
    }
    fn set_int(&self, v: &str, x: c_int) -> fmi2Status {
        status(self.0.set_integer(&[vr(v)], &[x]))
    }
    fn set_bool(&self, v: &str, x: bool) -> fmi2Status {
        status(self.0.set_boolean(&[vr(v)], &[x]))
    }
    fn real(&self, v: &str) -> f64 {
        self.0.real(vr(v)).unwrap()
    }
    fn int(&self, v: &str) -> c_int {
        self.0.integer(vr(v)).unwrap()
    }
    fn init(&self, t0: f64) {
        assert_eq!(status(self.0.setup_experiment(None, t0, None)), OK);
        assert_eq!(status(self.0.enter_initialization_mode()), OK);
        assert_eq!(
            status(self.0.exit_initialization_mode()),
            OK,
            "{:?}",
            self.messages()
        );
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        status(self.0.do_step(t, h, true))
    }
    /// Runs n steps of h from t0, returning x after each.
    fn run(&self, t0: f64, h: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                assert_eq!(self.step(t0 + i as f64 * h, h), OK, "{:?}", self.last());
                self.real("x")
            })
            .collect()
    }
}

#[test]
fn start_values_reach_the_model_and_time_is_exact() {
    let f = Inst::new();
    f.init(0.0);
    assert_eq!(f.real("k"), 1e3);
    assert_eq!(f.real("x"), 1.0);
    assert_eq!(f.real("tau"), 1e-3);
    assert_eq!(f.int("method"), 2);
    let xs = f.run(0.0, 1e-6, 1000);
    // σ = 0, u = 0, exact method: x = exp(-k t).
    assert!((xs[999] - (-1.0f64).exp()).abs() < 1e-12, "{}", xs[999]);
    assert_eq!(f.real("time"), 1e-3);
    assert_eq!(f.int("steps"), 1000);
}

#[test]
fn the_binary_answers_to_its_table_with_enumerations_as_integer_too() {
    // One binary, two modelDescriptions (`cargo xtask fmu --integer-enums`): the
    // enumeration `method` set through fmi2SetInteger either way.
    let int = model_description().with_integer_enumerations();
    assert_ne!(int.guid(), fmu().guid());
    let (f, log) = Inst::try_new(&int.guid(), 1);
    let f = f.unwrap_or_else(|| panic!("instantiated with the Integer form's GUID: {log:?}"));
    assert_eq!(f.set_int("method", 1), OK);
    f.init(0.0);
    assert_eq!(f.int("method"), 1);
}

#[test]
fn instantiate_rejects_wrong_guid_and_type_with_a_log_line() {
    let (f, log) = Inst::try_new("{00000000-0000-0000-0000-000000000000}", 1);
    assert!(f.is_none());
    assert!(log.iter().any(|m| m.contains("GUID mismatch")), "{log:?}");
    let (f, log) = Inst::try_new(fmu().guid(), 0);
    assert!(f.is_none());
    assert!(
        log.iter()
            .any(|m| m.contains("only implements Co-Simulation")),
        "{log:?}"
    );
}

#[test]
fn null_callbacks_and_arguments_do_not_crash() {
    let g = CString::new(fmu().guid()).unwrap();
    let f = raw();
    // SAFETY: null callbacks and resource location are legal inputs we must survive.
    unsafe {
        let c = (f.instantiate)(
            c"x".as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!((f.do_step)(c, 0.0, 1e-6, 0), ERROR); // wrong state, no logger
        assert_eq!((f.get_real)(c, std::ptr::null(), 3, null_mut()), ERROR);
        (f.free_instance)(c);
        assert!((f.instantiate)(
            c"x".as_ptr(),
            1,
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        assert_eq!((f.do_step)(null_mut(), 0.0, 1e-6, 0), ERROR);
        (f.free_instance)(null_mut());
    }
}

#[test]
fn bad_sets_are_rejected_without_effect_and_named() {
    let f = Inst::new();
    // unknown value reference
    assert_eq!(status(f.0.set_real(&[999], &[1.0])), ERROR);
    assert!(
        f.last().contains("unknown value reference 999"),
        "{}",
        f.last()
    );
    // NaN and out-of-range inputs
    assert_eq!(f.set_real("u", f64::NAN), ERROR);
    assert!(
        f.last().contains("\"u\"") && f.last().contains("NaN"),
        "{}",
        f.last()
    );
    assert_eq!(f.set_real("u", 2e6), ERROR);
    assert!(
        f.last()
            .contains("2000000 is outside its range [-1000000, 1000000]"),
        "{}",
        f.last()
    );
    // outputs and calculated parameters are never settable
    assert_eq!(f.set_real("x", 1.0), ERROR);
    assert!(
        f.last().contains("\"x\"") && f.last().contains("causality \"output\""),
        "{}",
        f.last()
    );
    assert_eq!(f.set_real("tau", 1.0), ERROR);
    // wrong type, enum and integer ranges
    assert_eq!(f.set_real("seed", 1.0), ERROR);
    assert!(f.last().contains("fmi2SetInteger"), "{}", f.last());
    assert_eq!(f.set_int("method", 7), ERROR);
    assert!(
        f.last().contains("7 is not an item of enumeration Method"),
        "{}",
        f.last()
    );
    assert_eq!(f.set_int("seed", -1), ERROR);
    assert_eq!(status(f.0.set_string(&[vr("u")], &["1"])), ERROR);
    assert!(f.last().contains("set it with fmi2SetReal"), "{}", f.last());
    // a batch with one bad value sets nothing
    let vrs = [vr("x0"), vr("u")];
    assert_eq!(status(f.0.set_real(&vrs, &[5.0, f64::INFINITY])), ERROR);
    // The instance is still usable and unchanged.
    f.init(0.0);
    assert_eq!(f.real("x0"), 1.0);
    assert_eq!(f.real("u"), 0.0);
    // A read with the getter of another type is named too.
    let e = f.0.get_string(&[vr("x")]).unwrap_err();
    assert_eq!(e.status(), Some(ERROR));
    assert!(
        f.last().contains("read it with fmi2GetReal"),
        "{}",
        f.last()
    );
}

#[test]
fn parameters_follow_their_variability() {
    let f = Inst::new();
    assert_eq!(f.set_real("k", 500.0), OK); // before init: fine
    f.init(0.0);
    assert_eq!(f.set_real("k", 2.0), ERROR);
    assert!(
        f.last().contains("\"k\"") && f.last().contains("fixed parameter"),
        "{}",
        f.last()
    );
    assert_eq!(f.real("k"), 500.0);
    assert_eq!(f.set_real("sigma", 0.5), OK, "tunable during stepping");
    assert_eq!(f.set_real("u", 3.0), OK, "inputs any time");
}

#[test]
fn calls_in_the_wrong_state_name_call_and_state() {
    let f = Inst::new();
    assert_eq!(f.step(0.0, 1e-6), ERROR);
    assert!(
        f.last()
            .contains("fmi2DoStep is not allowed in state Instantiated"),
        "{}",
        f.last()
    );
    // The importer's error names the call, the status and the FMU's last log line.
    let e = f.0.do_step(0.0, 1e-6, true).unwrap_err().to_string();
    assert!(
        e.starts_with("fmi2DoStep returned fmi2Error; the FMU logged: \"fmi2DoStep is not allowed"),
        "{e}"
    );
    let mut x = 0.0;
    assert_eq!(
        status(f.0.get_real(&[vr("x")], std::slice::from_mut(&mut x))),
        ERROR
    );
    assert_eq!(status(f.0.exit_initialization_mode()), ERROR);
    f.init(0.0);
    assert_eq!(status(f.0.enter_initialization_mode()), ERROR);
    assert_eq!(status(f.0.cancel_step()), ERROR);
    let r = raw();
    // SAFETY: valid instance; zero-length arrays may be NULL.
    unsafe {
        assert_eq!(
            (r.get_directional_derivative)(
                f.c(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                null_mut()
            ),
            ERROR
        );
        assert!(f.last().contains("not supported"), "{}", f.last());
        assert_eq!(
            (r.set_real_input_derivatives)(
                f.c(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null()
            ),
            ERROR
        );
        assert_eq!(
            (r.get_real_output_derivatives)(
                f.c(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                null_mut()
            ),
            ERROR
        );
    }
    assert_eq!(status(f.0.terminate()), OK);
    assert_eq!(f.step(0.0, 1e-6), ERROR);
    assert!(f.last().contains("state Terminated"), "{}", f.last());
}

#[test]
fn do_step_checks_time_and_step_size() {
    let f = Inst::new();
    f.init(1.0);
    assert_eq!(f.step(1.0 + 1e-6, 1e-6), ERROR);
    let m = f.last();
    assert!(
        m.contains("currentCommunicationPoint = 1.000001e0") && m.contains("FMU's time 1e0"),
        "{m}"
    );
    assert_eq!(f.step(1.0, 0.0), ERROR);
    assert_eq!(f.step(1.0, f64::NAN), ERROR);
    assert!(
        f.last().contains("communicationStepSize = NaN"),
        "{}",
        f.last()
    );
    // A few ulps of importer rounding are fine.
    assert_eq!(f.step(1.0 + 1e-15, 1e-6), OK);
}

#[test]
fn early_end_is_discard_plus_terminated() {
    let f = Inst::new();
    assert_eq!(f.set_bool("end_early", true), OK);
    assert_eq!(f.set_real("t_end", 2.5e-6), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 1e-6), OK);
    assert_eq!(f.step(1e-6, 1e-6), OK);
    assert_eq!(f.step(2e-6, 1e-6), DISCARD);
    // Some(_): the status query returned fmi2OK with a value.
    assert_eq!(f.0.terminated().unwrap(), Some(true));
    assert_eq!(f.0.last_successful_time().unwrap(), Some(2.5e-6));
    assert_eq!(f.0.do_step_status().unwrap(), Some(DISCARD));
    assert_eq!(
        f.0.pending_status().unwrap(),
        None,
        "fmi2Discard: not available"
    );
    assert_eq!(f.real("time"), 2.5e-6);
    assert!((f.real("x") - (-2.5e-3f64).exp()).abs() < 1e-12);
    assert_eq!(f.step(2.5e-6, 1e-6), ERROR, "no stepping after the end");
    assert_eq!(status(f.0.terminate()), OK);
}

#[test]
fn model_errors_move_to_the_error_state() {
    let f = Inst::new();
    assert_eq!(f.set_bool("end_early", true), OK);
    assert_eq!(f.set_real("t_end", 0.5), OK);
    assert_eq!(status(f.0.setup_experiment(None, 1.0, None)), OK);
    assert_eq!(status(f.0.enter_initialization_mode()), OK);
    assert_eq!(status(f.0.exit_initialization_mode()), ERROR);
    assert!(
        f.last()
            .contains("t_end = 0.5 s lies before the start time 1 s"),
        "{}",
        f.last()
    );
    assert_eq!(status(f.0.do_step(1.0, 1e-6, false)), ERROR);
    assert!(f.last().contains("state Error"));
    // Reset recovers, with start values.
    assert_eq!(status(f.0.reset()), OK);
    f.init(0.0);
    assert_eq!(f.real("t_end"), 5e-4);
}

#[test]
fn panics_become_fatal_and_never_unwind_into_the_host() {
    let f = Inst::new();
    assert_eq!(f.set_int("panic_at_step", 3), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 1e-6), OK);
    assert_eq!(f.step(1e-6, 1e-6), OK);
    assert_eq!(f.step(2e-6, 1e-6), FATAL);
    assert!(
        f.last().contains("panicked: panic_at_step = 3 reached"),
        "{}",
        f.last()
    );
    assert_eq!(f.0.log().last().unwrap().category, "logStatusFatal");
    assert_eq!(status(f.0.reset()), ERROR);
    assert!(f.last().contains("state Fatal"));
}

fn noisy() -> Inst {
    let f = Inst::new();
    assert_eq!(f.set_real("sigma", 3.0), OK);
    assert_eq!(f.set_int("seed", 1234), OK);
    f
}

#[test]
fn fmu_state_restores_exactly_including_the_rng() {
    let f = noisy();
    f.init(0.0);
    f.run(0.0, 1e-6, 50);
    let s = f.0.get_fmu_state().unwrap();
    let first = f.run(50e-6, 1e-6, 100);
    assert_eq!(status(f.0.set_fmu_state(&s)), OK);
    assert_eq!(f.real("time"), 50.0 * 1e-6); // t0 + n·h, exactly
    let again = f.run(50e-6, 1e-6, 100);
    assert_eq!(first, again);

    // Serialise, restore into a *fresh* instance, and continue identically.
    let buf = f.0.serialize_fmu_state(&s).unwrap();
    let size = buf.len();
    let mut short = vec![0u8; size - 1];
    // SAFETY: a state of this instance and a buffer of `size - 1` bytes.
    assert_eq!(
        unsafe {
            (raw().serialize_fmu_state)(f.c(), s.as_raw(), short.as_mut_ptr().cast(), size - 1)
        },
        ERROR
    );
    // Checks that the FMU set the state to NULL.
    assert_eq!(status(f.0.free_fmu_state(s)), OK);
    let g = Inst::new(); // just instantiated, other parameters: the state carries them
    let s2 = g.0.deserialize_fmu_state(&buf).unwrap();
    assert_eq!(status(g.0.set_fmu_state(&s2)), OK);
    assert_eq!(status(g.0.free_fmu_state(s2)), OK);
    assert_eq!(g.run(50e-6, 1e-6, 100), first);

    // Malformed buffers: every truncation and a flipped byte are clean errors.
    for cut in [0, 4, 8, 20, size / 2, size - 1] {
        let mut s3: fmi2FMUstate = null_mut();
        // SAFETY: `cut` readable bytes and a NULL state slot.
        assert_eq!(
            unsafe { (raw().deserialize_fmu_state)(g.c(), buf.as_ptr().cast(), cut, &mut s3) },
            ERROR,
            "cut {cut}"
        );
        assert!(s3.is_null());
    }
    let mut bad = buf.clone();
    bad[size / 2] ^= 0x40;
    let mut s4: fmi2FMUstate = null_mut();
    // SAFETY: `size` readable bytes and a NULL state slot.
    assert_eq!(
        unsafe { (raw().deserialize_fmu_state)(g.c(), bad.as_ptr().cast(), size, &mut s4) },
        ERROR
    );
    assert!(s4.is_null());
    assert!(g.last().contains("checksum"), "{}", g.last());
}

/// Importers that mix up an FMU state and its address, pass a freed state, one of
/// another instance, or an uninitialised variable get fmi2Error and a log line naming
/// the problem, never a crash: the instance only looks pointers up in its registry.
#[test]
fn foreign_and_confused_state_pointers_are_errors_not_crashes() {
    let f = Inst::new();
    f.init(0.0);
    let r = raw();
    let mut s: fmi2FMUstate = null_mut();
    // SAFETY: every pointer passed is either a valid slot or a value the
    // FMU must only look up; the point is that it never dereferences the wrong ones.
    unsafe {
        assert_eq!((r.get_fmu_state)(f.c(), &mut s), OK);
        assert!(!s.is_null());

        // fmi2FreeFMUstate given the state itself instead of its address.
        assert_eq!((r.free_fmu_state)(f.c(), s as *mut fmi2FMUstate), ERROR);
        let m = f.last();
        assert!(
            m.contains("is an FMU state itself, not the address") && m.contains("fmi2FreeInstance"),
            "{m}"
        );
        // ... and to fmi2GetFMUstate, which must not write into the state.
        assert_eq!((r.get_fmu_state)(f.c(), s as *mut fmi2FMUstate), ERROR);
        // The address of the variable where the state itself is expected.
        let address = &mut s as *mut fmi2FMUstate as fmi2FMUstate;
        assert_eq!((r.set_fmu_state)(f.c(), address), ERROR);
        assert!(
            f.last().contains("is not an FMU state of this instance"),
            "{}",
            f.last()
        );
        let mut size = 0usize;
        assert_eq!(
            (r.serialized_fmu_state_size)(f.c(), address, &mut size),
            ERROR
        );
        let mut buf = [0u8; 16];
        assert_eq!(
            (r.serialize_fmu_state)(f.c(), address, buf.as_mut_ptr().cast(), buf.len()),
            ERROR
        );
        // Made-up pointers, and an uninitialised (garbage) slot for fmi2GetFMUstate.
        for bogus in [0x10usize, 0xdead_beef, usize::MAX & !7] {
            assert_eq!((r.set_fmu_state)(f.c(), bogus as fmi2FMUstate), ERROR);
            let mut garbage = bogus as fmi2FMUstate;
            assert_eq!((r.get_fmu_state)(f.c(), &mut garbage), ERROR);
            assert!(
                f.last().contains("neither NULL nor an FMU state"),
                "{}",
                f.last()
            );
            assert_eq!((r.free_fmu_state)(f.c(), &mut garbage), ERROR);
            assert_eq!(garbage, bogus as fmi2FMUstate, "the slot is left alone");
        }
        // A misaligned slot is refused before it is read.
        assert_eq!(
            (r.free_fmu_state)(f.c(), (address as usize + 1) as *mut fmi2FMUstate),
            ERROR
        );
        assert!(f.last().contains("not aligned"), "{}", f.last());

        // A state of another instance.
        let g = Inst::new();
        assert_eq!((r.set_fmu_state)(g.c(), s), ERROR);
        assert_eq!((r.free_fmu_state)(g.c(), &mut s), ERROR);
        assert!(
            !s.is_null(),
            "another instance's free leaves the slot alone"
        );

        // The state is intact after all that: restore, then a correct free.
        assert_eq!((r.set_fmu_state)(f.c(), s), OK);
        let stale = s;
        assert_eq!((r.free_fmu_state)(f.c(), &mut s), OK);
        assert!(s.is_null());
        // Freed twice, and used after the free.
        let mut again = stale;
        assert_eq!((r.free_fmu_state)(f.c(), &mut again), ERROR);
        assert!(f.last().contains("freed twice"), "{}", f.last());
        assert_eq!((r.set_fmu_state)(f.c(), stale), ERROR);
        // NULL slots and NULL states are ignored, as the standard says.
        assert_eq!((r.free_fmu_state)(f.c(), null_mut()), OK);
        assert_eq!((r.free_fmu_state)(f.c(), &mut s), OK);

        // States never freed go with the instance (valgrind checks it in the leak
        // check): one left in a live slot, one whose free was refused above.
        assert_eq!((r.get_fmu_state)(f.c(), &mut s), OK);
        let mut t: fmi2FMUstate = null_mut();
        assert_eq!((r.get_fmu_state)(f.c(), &mut t), OK);
        assert_eq!((r.free_fmu_state)(f.c(), t as *mut fmi2FMUstate), ERROR);
    }
    drop(f);
}

#[test]
fn states_cannot_cross_instances_through_the_safe_api() {
    let f = Inst::new();
    let g = Inst::new();
    f.init(0.0);
    let s = f.0.get_fmu_state().unwrap();
    let e = g.0.set_fmu_state(&s).unwrap_err();
    assert!(e.to_string().contains("belongs to another instance"), "{e}");
    assert_eq!(status(f.0.free_fmu_state(s)), OK);
}

#[test]
fn reset_returns_to_start_values() {
    let f = noisy();
    f.init(0.0);
    f.run(0.0, 1e-6, 10);
    assert_eq!(status(f.0.reset()), OK);
    f.init(0.0);
    assert_eq!(f.real("sigma"), 0.0);
    assert_eq!(f.int("seed"), 1);
    assert_eq!(f.int("steps"), 0);
    assert_eq!(f.real("x"), 1.0);
}

#[test]
fn debug_logging_categories() {
    let f = Inst::new();
    assert_eq!(status(f.0.set_debug_logging(true, &["logNonsense"])), ERROR);
    assert!(
        f.last().contains("unknown log category \"logNonsense\""),
        "{}",
        f.last()
    );
    f.init(0.0);
    assert!(
        !f.messages().iter().any(|m| m.starts_with("initialised")),
        "events are off by default"
    );
    assert_eq!(status(f.0.reset()), OK);
    assert_eq!(status(f.0.set_debug_logging(true, &["logEvents"])), OK);
    f.init(0.0);
    let log = f.0.log();
    assert!(
        log.iter().any(|r| r.status == OK
            && r.category == "logEvents"
            && r.message.starts_with("initialised")),
        "{log:?}"
    );
    assert!(
        !log.iter().any(|r| r.category == "logCalls"),
        "logCalls not enabled"
    );
    assert!(!log.iter().any(|r| r.has_printf_directive), "{log:?}");
}

#[test]
fn instances_on_many_threads_are_independent() {
    let run = |seed: c_int| {
        let f = noisy();
        assert_eq!(f.set_int("seed", seed), OK);
        f.init(0.0);
        f.run(0.0, 1e-6, 2000)
    };
    let reference = run(7);
    let handles: Vec<_> = (0..8)
        .map(|i| std::thread::spawn(move || (i, run(if i % 2 == 0 { 7 } else { 8 }))))
        .collect();
    for h in handles {
        let (i, xs) = h.join().unwrap();
        if i % 2 == 0 {
            assert_eq!(xs, reference, "thread {i}");
        } else {
            assert_ne!(
                xs, reference,
                "thread {i}: another seed must give another path"
            );
        }
    }
}

#[test]
fn exported_strings() {
    assert_eq!(fmu().version(), "2.0");
    assert_eq!(fmu().types_platform(), "default");
}
