//! The export layer tested through the C functions that `export_fmu!` generated for the
//! example model, called exactly as an importer would.

use fmi2_example_fmu as fmu;
use model_description::example::{self, Var};
use model_description::VarEnum;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr::null_mut;
use std::sync::Mutex;

const OK: c_int = 0;
const DISCARD: c_int = 2;
const ERROR: c_int = 3;
const FATAL: c_int = 4;

/// The log of one instance: (status, category, message).
type Log = Mutex<Vec<(c_int, String, String)>>;

/// A logger with the fmi2CallbackLogger's fixed arguments, declared non-variadic as
/// fmpy does (Rust cannot define C-variadic functions): the layer passes no variadic
/// argument, and on x86_64 SysV such a call is ABI-compatible with this definition.
/// It must not panic (it cannot unwind): a bad format is recorded and asserted later.
unsafe extern "C" fn test_logger(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
) {
    // SAFETY: env is the &Log we passed; the strings are NUL-terminated (layer contract).
    unsafe {
        let log = &*(env as *const Log);
        let cat = CStr::from_ptr(category).to_string_lossy().into_owned();
        let format = CStr::from_ptr(format).to_string_lossy().into_owned();
        let msg = if format.replace("%%", "").contains('%') {
            format!("BAD FORMAT (printf directive): {format}")
        } else {
            format.replace("%%", "%")
        };
        if let Ok(mut l) = log.lock() {
            l.push((status, cat, msg));
        }
    }
}

#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

struct Fmu {
    c: *mut c_void,
    log: Box<Log>,
    _cb: Box<Callbacks>,
}

fn guid() -> CString {
    CString::new(example::model_description().guid()).unwrap()
}

impl Fmu {
    fn try_new(guid: &CStr, fmu_type: c_int) -> (Option<Fmu>, Vec<String>) {
        let log: Box<Log> = Box::default();
        let cb = Box::new(Callbacks {
            logger: test_logger as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: &*log as *const Log as *mut c_void,
        });
        // SAFETY: valid strings and a callbacks struct laid out as fmi2CallbackFunctions.
        let c = unsafe {
            fmu::fmi2Instantiate(
                c"inst".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                c"file:///tmp/some%20where/resources/".as_ptr(),
                &*cb as *const Callbacks as *const _,
                0,
                0,
            )
        };
        let msgs = log.lock().unwrap().iter().map(|m| m.2.clone()).collect();
        if c.is_null() {
            (None, msgs)
        } else {
            (Some(Fmu { c, log, _cb: cb }), msgs)
        }
    }
    fn new() -> Fmu {
        Fmu::try_new(&guid(), 1).0.expect("instantiate")
    }
    fn messages(&self) -> Vec<String> {
        self.log
            .lock()
            .unwrap()
            .iter()
            .map(|m| m.2.clone())
            .collect()
    }
    fn last(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }
    fn set_real(&self, v: Var, x: f64) -> c_int {
        // SAFETY: one VR and one value.
        unsafe { fmu::fmi2SetReal(self.c, &v.value_reference(), 1, &x) }
    }
    fn set_int(&self, v: Var, x: c_int) -> c_int {
        // SAFETY: one VR and one value.
        unsafe { fmu::fmi2SetInteger(self.c, &v.value_reference(), 1, &x) }
    }
    fn set_bool(&self, v: Var, x: bool) -> c_int {
        // SAFETY: one VR and one value.
        unsafe { fmu::fmi2SetBoolean(self.c, &v.value_reference(), 1, &(x as c_int)) }
    }
    fn real(&self, v: Var) -> f64 {
        let mut x = f64::NAN;
        // SAFETY: one VR and one slot.
        assert_eq!(
            unsafe { fmu::fmi2GetReal(self.c, &v.value_reference(), 1, &mut x) },
            OK,
            "{:?}",
            self.last()
        );
        x
    }
    fn int(&self, v: Var) -> c_int {
        let mut x = -1;
        // SAFETY: one VR and one slot.
        assert_eq!(
            unsafe { fmu::fmi2GetInteger(self.c, &v.value_reference(), 1, &mut x) },
            OK
        );
        x
    }
    fn init(&self, t0: f64) {
        // SAFETY: valid instance.
        unsafe {
            assert_eq!(fmu::fmi2SetupExperiment(self.c, 0, 0.0, t0, 0, 0.0), OK);
            assert_eq!(fmu::fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(
                fmu::fmi2ExitInitializationMode(self.c),
                OK,
                "{:?}",
                self.messages()
            );
        }
    }
    fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: valid instance.
        unsafe { fmu::fmi2DoStep(self.c, t, h, 1) }
    }
    /// Runs n steps of h from t0, returning x after each.
    fn run(&self, t0: f64, h: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                assert_eq!(self.step(t0 + i as f64 * h, h), OK, "{:?}", self.last());
                self.real(Var::X)
            })
            .collect()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: instance from fmi2Instantiate, freed once.
        unsafe { fmu::fmi2FreeInstance(self.c) }
    }
}

#[test]
fn start_values_reach_the_model_and_time_is_exact() {
    let f = Fmu::new();
    f.init(0.0);
    assert_eq!(f.real(Var::K), 1e3);
    assert_eq!(f.real(Var::X), 1.0);
    assert_eq!(f.real(Var::Tau), 1e-3);
    assert_eq!(f.int(Var::Method), example::METHOD_EXACT);
    let xs = f.run(0.0, 1e-6, 1000);
    // σ = 0, u = 0, exact method: x = exp(-k t).
    assert!((xs[999] - (-1.0f64).exp()).abs() < 1e-12, "{}", xs[999]);
    assert_eq!(f.real(Var::Time), 1e-3);
    assert_eq!(f.int(Var::Steps), 1000);
}

#[test]
fn instantiate_rejects_wrong_guid_and_type_with_a_log_line() {
    let (f, log) = Fmu::try_new(c"{00000000-0000-0000-0000-000000000000}", 1);
    assert!(f.is_none());
    assert!(log.iter().any(|m| m.contains("GUID mismatch")), "{log:?}");
    let (f, log) = Fmu::try_new(&guid(), 0);
    assert!(f.is_none());
    assert!(
        log.iter()
            .any(|m| m.contains("only implements Co-Simulation")),
        "{log:?}"
    );
}

#[test]
fn null_callbacks_and_arguments_do_not_crash() {
    let g = guid();
    // SAFETY: null callbacks and resource location are legal inputs we must survive.
    unsafe {
        let c = fmu::fmi2Instantiate(
            c"x".as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!(fmu::fmi2DoStep(c, 0.0, 1e-6, 0), ERROR); // wrong state, no logger
        assert_eq!(fmu::fmi2GetReal(c, std::ptr::null(), 3, null_mut()), ERROR);
        fmu::fmi2FreeInstance(c);
        assert!(fmu::fmi2Instantiate(
            c"x".as_ptr(),
            1,
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        assert_eq!(fmu::fmi2DoStep(null_mut(), 0.0, 1e-6, 0), ERROR);
        fmu::fmi2FreeInstance(null_mut());
    }
}

#[test]
fn bad_sets_are_rejected_without_effect_and_named() {
    let f = Fmu::new();
    // unknown value reference
    let x = 1.0;
    // SAFETY: one VR and one value.
    assert_eq!(unsafe { fmu::fmi2SetReal(f.c, &999, 1, &x) }, ERROR);
    assert!(
        f.last().contains("unknown value reference 999"),
        "{}",
        f.last()
    );
    // NaN and out-of-range inputs
    assert_eq!(f.set_real(Var::U, f64::NAN), ERROR);
    assert!(
        f.last().contains("\"u\"") && f.last().contains("NaN"),
        "{}",
        f.last()
    );
    assert_eq!(f.set_real(Var::U, 2e6), ERROR);
    assert!(
        f.last()
            .contains("2000000 is outside its range [-1000000, 1000000]"),
        "{}",
        f.last()
    );
    // outputs and calculated parameters are never settable
    assert_eq!(f.set_real(Var::X, 1.0), ERROR);
    assert!(
        f.last().contains("\"x\"") && f.last().contains("causality \"output\""),
        "{}",
        f.last()
    );
    assert_eq!(f.set_real(Var::Tau, 1.0), ERROR);
    // wrong type, enum and integer ranges
    assert_eq!(f.set_real(Var::Seed, 1.0), ERROR);
    assert!(f.last().contains("fmi2SetInteger"), "{}", f.last());
    assert_eq!(f.set_int(Var::Method, 7), ERROR);
    assert!(
        f.last().contains("7 is not an item of enumeration Method"),
        "{}",
        f.last()
    );
    assert_eq!(f.set_int(Var::Seed, -1), ERROR);
    // a batch with one bad value sets nothing
    let vrs = [Var::X0.value_reference(), Var::U.value_reference()];
    let vals = [5.0, f64::INFINITY];
    // SAFETY: two VRs and two values.
    assert_eq!(
        unsafe { fmu::fmi2SetReal(f.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        ERROR
    );
    // The instance is still usable and unchanged.
    f.init(0.0);
    assert_eq!(f.real(Var::X0), 1.0);
    assert_eq!(f.real(Var::U), 0.0);
}

#[test]
fn parameters_follow_their_variability() {
    let f = Fmu::new();
    assert_eq!(f.set_real(Var::K, 500.0), OK); // before init: fine
    f.init(0.0);
    assert_eq!(f.set_real(Var::K, 2.0), ERROR);
    assert!(
        f.last().contains("\"k\"") && f.last().contains("fixed parameter"),
        "{}",
        f.last()
    );
    assert_eq!(f.real(Var::K), 500.0);
    assert_eq!(f.set_real(Var::Sigma, 0.5), OK, "tunable during stepping");
    assert_eq!(f.set_real(Var::U, 3.0), OK, "inputs any time");
}

#[test]
fn calls_in_the_wrong_state_name_call_and_state() {
    let f = Fmu::new();
    assert_eq!(f.step(0.0, 1e-6), ERROR);
    assert!(
        f.last()
            .contains("fmi2DoStep is not allowed in state Instantiated"),
        "{}",
        f.last()
    );
    let mut x = 0.0;
    // SAFETY: one VR, one slot.
    assert_eq!(
        unsafe { fmu::fmi2GetReal(f.c, &Var::X.value_reference(), 1, &mut x) },
        ERROR
    );
    // SAFETY: valid instance.
    assert_eq!(unsafe { fmu::fmi2ExitInitializationMode(f.c) }, ERROR);
    f.init(0.0);
    // SAFETY: valid instance.
    unsafe {
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), ERROR);
        assert_eq!(fmu::fmi2CancelStep(f.c), ERROR);
        assert_eq!(
            fmu::fmi2GetDirectionalDerivative(
                f.c,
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
            fmu::fmi2SetRealInputDerivatives(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null()
            ),
            ERROR
        );
        assert_eq!(
            fmu::fmi2GetRealOutputDerivatives(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                null_mut()
            ),
            ERROR
        );
        assert_eq!(fmu::fmi2Terminate(f.c), OK);
        assert_eq!(fmu::fmi2DoStep(f.c, 0.0, 1e-6, 0), ERROR);
        assert!(f.last().contains("state Terminated"), "{}", f.last());
    }
}

#[test]
fn do_step_checks_time_and_step_size() {
    let f = Fmu::new();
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
    let f = Fmu::new();
    assert_eq!(f.set_bool(Var::EndEarly, true), OK);
    assert_eq!(f.set_real(Var::TEnd, 2.5e-6), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 1e-6), OK);
    assert_eq!(f.step(1e-6, 1e-6), OK);
    assert_eq!(f.step(2e-6, 1e-6), DISCARD);
    let (mut term, mut last) = (0, 0.0);
    // SAFETY: valid instance and out pointers.
    unsafe {
        assert_eq!(fmu::fmi2GetBooleanStatus(f.c, 3, &mut term), OK);
        assert_eq!(fmu::fmi2GetRealStatus(f.c, 2, &mut last), OK);
    }
    assert_eq!(term, 1);
    assert_eq!(last, 2.5e-6);
    assert_eq!(f.real(Var::Time), 2.5e-6);
    assert!((f.real(Var::X) - (-2.5e-3f64).exp()).abs() < 1e-12);
    assert_eq!(f.step(2.5e-6, 1e-6), ERROR, "no stepping after the end");
    // SAFETY: valid instance.
    assert_eq!(unsafe { fmu::fmi2Terminate(f.c) }, OK);
}

#[test]
fn model_errors_move_to_the_error_state() {
    let f = Fmu::new();
    assert_eq!(f.set_bool(Var::EndEarly, true), OK);
    assert_eq!(f.set_real(Var::TEnd, 0.5), OK);
    // SAFETY: valid instance.
    unsafe {
        assert_eq!(fmu::fmi2SetupExperiment(f.c, 0, 0.0, 1.0, 0, 0.0), OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), ERROR);
        assert!(
            f.last()
                .contains("t_end = 0.5 s lies before the start time 1 s"),
            "{}",
            f.last()
        );
        assert_eq!(fmu::fmi2DoStep(f.c, 1.0, 1e-6, 0), ERROR);
        assert!(f.last().contains("state Error"));
        // Reset recovers, with start values.
        assert_eq!(fmu::fmi2Reset(f.c), OK);
    }
    f.init(0.0);
    assert_eq!(f.real(Var::TEnd), 5e-4);
}

#[test]
fn panics_become_fatal_and_never_unwind_into_the_host() {
    let f = Fmu::new();
    assert_eq!(f.set_int(Var::PanicAtStep, 3), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 1e-6), OK);
    assert_eq!(f.step(1e-6, 1e-6), OK);
    assert_eq!(f.step(2e-6, 1e-6), FATAL);
    assert!(
        f.last().contains("panicked: panic_at_step = 3 reached"),
        "{}",
        f.last()
    );
    assert_eq!(f.log.lock().unwrap().last().unwrap().1, "logStatusFatal");
    // SAFETY: valid instance.
    unsafe {
        assert_eq!(fmu::fmi2Reset(f.c), ERROR);
    }
    assert!(f.last().contains("state Fatal"));
}

fn noisy() -> Fmu {
    let f = Fmu::new();
    assert_eq!(f.set_real(Var::Sigma, 3.0), OK);
    assert_eq!(f.set_int(Var::Seed, 1234), OK);
    f
}

#[test]
fn fmu_state_restores_exactly_including_the_rng() {
    let f = noisy();
    f.init(0.0);
    f.run(0.0, 1e-6, 50);
    let mut s: *mut c_void = null_mut();
    // SAFETY: valid instance and state slot.
    assert_eq!(unsafe { fmu::fmi2GetFMUstate(f.c, &mut s) }, OK);
    let first = f.run(50e-6, 1e-6, 100);
    // SAFETY: state from fmi2GetFMUstate.
    assert_eq!(unsafe { fmu::fmi2SetFMUstate(f.c, s) }, OK);
    assert_eq!(f.real(Var::Time), 50.0 * 1e-6); // t0 + n·h, exactly
    let again = f.run(50e-6, 1e-6, 100);
    assert_eq!(first, again);

    // Serialise, restore into a *fresh* instance, and continue identically.
    let mut size = 0usize;
    // SAFETY: valid pointers; buffer sized by fmi2SerializedFMUstateSize.
    let buf = unsafe {
        assert_eq!(fmu::fmi2SerializedFMUstateSize(f.c, s, &mut size), OK);
        let mut buf = vec![0u8; size];
        assert_eq!(
            fmu::fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr(), size),
            OK
        );
        assert_eq!(
            fmu::fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr(), size - 1),
            ERROR
        );
        assert_eq!(fmu::fmi2FreeFMUstate(f.c, &mut s), OK);
        assert!(s.is_null());
        buf
    };
    let g = Fmu::new(); // just instantiated, other parameters: the state carries them
    let mut s2: *mut c_void = null_mut();
    // SAFETY: valid buffer of `size` bytes.
    unsafe {
        assert_eq!(
            fmu::fmi2DeSerializeFMUstate(g.c, buf.as_ptr(), size, &mut s2),
            OK,
            "{:?}",
            g.last()
        );
        assert_eq!(fmu::fmi2SetFMUstate(g.c, s2), OK);
        fmu::fmi2FreeFMUstate(g.c, &mut s2);
    }
    assert_eq!(g.run(50e-6, 1e-6, 100), first);

    // Malformed buffers: every truncation and a flipped byte are clean errors.
    for cut in [0, 4, 8, 20, size / 2, size - 1] {
        let mut s3: *mut c_void = null_mut();
        // SAFETY: `cut` readable bytes.
        assert_eq!(
            unsafe { fmu::fmi2DeSerializeFMUstate(g.c, buf.as_ptr(), cut, &mut s3) },
            ERROR,
            "cut {cut}"
        );
        assert!(s3.is_null());
    }
    let mut bad = buf.clone();
    bad[size / 2] ^= 0x40;
    let mut s4: *mut c_void = null_mut();
    // SAFETY: `size` readable bytes.
    assert_eq!(
        unsafe { fmu::fmi2DeSerializeFMUstate(g.c, bad.as_ptr(), size, &mut s4) },
        ERROR
    );
    assert!(g.last().contains("checksum"), "{}", g.last());
}

#[test]
fn reset_returns_to_start_values() {
    let f = noisy();
    f.init(0.0);
    f.run(0.0, 1e-6, 10);
    // SAFETY: valid instance.
    assert_eq!(unsafe { fmu::fmi2Reset(f.c) }, OK);
    f.init(0.0);
    assert_eq!(f.real(Var::Sigma), 0.0);
    assert_eq!(f.int(Var::Seed), 1);
    assert_eq!(f.int(Var::Steps), 0);
    assert_eq!(f.real(Var::X), 1.0);
}

#[test]
fn debug_logging_categories() {
    let f = Fmu::new();
    let cats = [c"logEvents".as_ptr()];
    let bad = [c"logNonsense".as_ptr()];
    // SAFETY: valid instance and category arrays.
    unsafe {
        assert_eq!(fmu::fmi2SetDebugLogging(f.c, 1, 1, bad.as_ptr()), ERROR);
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
        assert_eq!(fmu::fmi2Reset(f.c), OK);
        assert_eq!(fmu::fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()), OK);
    }
    f.init(0.0);
    let log = f.log.lock().unwrap();
    assert!(
        log.iter()
            .any(|(s, c, m)| *s == OK && c == "logEvents" && m.starts_with("initialised")),
        "{log:?}"
    );
    assert!(
        !log.iter().any(|(_, c, _)| c == "logCalls"),
        "logCalls not enabled"
    );
}

#[test]
fn instances_on_many_threads_are_independent() {
    let run = |seed: c_int| {
        let f = noisy();
        assert_eq!(f.set_int(Var::Seed, seed), OK);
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
    // SAFETY: static strings.
    unsafe {
        assert_eq!(
            CStr::from_ptr(fmu::fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
        assert_eq!(
            CStr::from_ptr(fmu::fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}
