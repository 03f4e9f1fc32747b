//! The FMI 3.0 side of the example's binary, through the C functions `fmi3_export::
//! export_fmu!` generated: loaded by `fmi3-import` as an importer would, deliberately
//! illegal calls through the raw function table. The same model answers through both
//! interfaces with the same numbers.

use fmi3_import::sys::{fmi3Error, fmi3False, fmi3Fatal};
use fmi3_import::{Error, Fmu, Instance};
use model_description::ModelDescription;
use std::sync::OnceLock;

const H: f64 = 1e-6;

fn model_description() -> ModelDescription {
    fmi2_export::model_description::<fmi2_example::Example>()
}

/// The example's freshly built cdylib as FMI 3.0, loaded once for all tests.
fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let lib = fmi2_import::find_cdylib("fmi2_example_fmu").unwrap();
        Fmu::from_parts(lib, model_description()).unwrap()
    })
}

fn vr(name: &str) -> u32 {
    fmu()
        .model_description()
        .variable_named(name)
        .unwrap_or_else(|| panic!("no variable {name:?}"))
        .value_reference
}

fn started() -> Instance {
    let i = fmu().instantiate("inst").unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

/// The message of an fmi3Error, which must be the call's.
fn refused<T: std::fmt::Debug>(r: fmi3_import::Result<T>) -> String {
    match r {
        Err(Error::Call {
            status, last_log, ..
        }) if status == fmi3Error => last_log.expect("a reason is logged"),
        other => panic!("expected fmi3Error, got {other:?}"),
    }
}

#[test]
fn the_token_is_checked_and_the_fmi2_guid_is_not_it() {
    for token in [
        model_description().guid(),
        "{00000000-0000-0000-0000-000000000000}".into(),
    ] {
        match fmu().instantiate_with("x", false, Some(&token)) {
            Err(Error::Instantiate { log, .. }) => assert!(
                log.iter()
                    .any(|r| r.message.contains("instantiationToken mismatch")),
                "{log:?}"
            ),
            other => panic!("{token}: {other:?}"),
        }
    }
}

#[test]
fn the_same_run_through_fmi2_and_fmi3_gives_the_same_bits() {
    let (sigma, seed, x) = (vr("sigma"), vr("seed"), vr("x"));
    let i3 = fmu().instantiate("fmi3").unwrap();
    i3.set_float64(&[sigma], &[2.0]).unwrap();
    i3.set_int32(&[seed], &[11]).unwrap();
    i3.set_int64(&[vr("method")], &[1]).unwrap();
    i3.enter_initialization_mode(None, 0.0, None).unwrap();
    i3.exit_initialization_mode().unwrap();
    let f2 = fmi2_import::Fmu::from_parts(
        fmi2_import::find_cdylib("fmi2_example_fmu").unwrap(),
        model_description(),
    )
    .unwrap();
    let i2 = f2.instantiate("fmi2").unwrap();
    i2.set_real(&[sigma], &[2.0]).unwrap();
    i2.set_integer(&[seed], &[11]).unwrap();
    i2.set_integer(&[vr("method")], &[1]).unwrap();
    i2.setup_experiment(None, 0.0, None).unwrap();
    i2.enter_initialization_mode().unwrap();
    i2.exit_initialization_mode().unwrap();
    for k in 0..200 {
        let t = k as f64 * H;
        let s = i3.do_step(t, H).unwrap();
        assert!(!s.terminate_simulation && !s.early_return && !s.event_handling_needed);
        // The FMU's clock counts steps: (k + 1)·h, not t + h summed.
        assert_eq!(s.last_successful_time, (k + 1) as f64 * H);
        i2.do_step(t, H, true).unwrap();
        let (mut a, mut b) = ([0.0], [0.0]);
        i3.get_float64(&[x], &mut a).unwrap();
        i2.get_real(&[x], &mut b).unwrap();
        assert_eq!(a[0].to_bits(), b[0].to_bits(), "step {k}");
    }
    let (mut n3, mut n2) = ([0], [0]);
    i3.get_int32(&[vr("steps")], &mut n3).unwrap();
    i2.get_integer(&[vr("steps")], &mut n2).unwrap();
    assert_eq!((n3[0], n2[0]), (200, 200));
}

#[test]
fn each_variable_through_the_call_of_its_fmi3_type() {
    let i = started();
    let m = refused(i.get_int32(&[vr("x")], &mut [0]));
    assert!(
        m.contains("is of type Float64; read it with fmi3GetFloat64 instead of fmi3GetInt32"),
        "{m}"
    );
    let m = refused(i.get_int32(&[vr("method")], &mut [0]));
    assert!(m.contains("read it with fmi3GetInt64"), "{m}");
    let start = match fmu()
        .model_description()
        .variable_named("method")
        .unwrap()
        .kind
    {
        model_description::VarKind::Enumeration { start, .. } => start.unwrap(),
        _ => unreachable!("method is an enumeration"),
    };
    let mut e = [0i64];
    i.get_int64(&[vr("method")], &mut e).unwrap();
    assert_eq!(e[0], i64::from(start));
    let mut b = [true];
    i.get_boolean(&[vr("end_early")], &mut b).unwrap();
    assert!(!b[0]);
    // nValues ≠ nValueReferences, through the raw table.
    let get = fmu().functions().get_float64;
    let mut out = [0.0; 3];
    // SAFETY: a live instance; 2 value references, a buffer of 3 values.
    let s = unsafe { get(i.raw(), [vr("x"), vr("u")].as_ptr(), 2, out.as_mut_ptr(), 3) };
    assert_eq!(s, fmi3Error);
    assert!(i
        .last_message()
        .contains("nValues = 3 but nValueReferences = 2"));
}

#[test]
fn the_state_machine_and_the_set_rules_speak_fmi3() {
    let i = fmu().instantiate("inst").unwrap();
    let m = refused(i.do_step(0.0, H));
    assert!(
        m.contains("fmi3DoStep is not allowed in state Instantiated (allowed in: StepMode)"),
        "{m}"
    );
    let m = refused(i.set_int64(&[vr("method")], &[1 << 40]));
    assert!(m.contains("not an item of any enumeration"), "{m}");
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    let m = refused(i.set_float64(&[vr("k")], &[5.0]));
    assert!(
        m.contains("fixed parameter") && m.contains("in state StepMode"),
        "{m}"
    );
    let m = refused(i.do_step(3.0 * H, H));
    assert!(
        m.contains("call fmi3DoStep from the end of the previous step"),
        "{m}"
    );
    i.terminate().unwrap();
    let m = refused(i.set_float64(&[vr("u")], &[0.5]));
    assert!(m.contains("not allowed in state Terminated"), "{m}");
}

#[test]
fn the_escape_is_terminate_simulation_at_the_escape_time() {
    let i = fmu().instantiate("inst").unwrap();
    i.set_boolean(&[vr("end_early")], &[true]).unwrap();
    i.set_float64(&[vr("t_end")], &[1.5e-6]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    assert!(!i.do_step(0.0, H).unwrap().terminate_simulation);
    let s = i.do_step(H, H).unwrap();
    assert!(s.terminate_simulation);
    assert_eq!(s.status, fmi3_import::Status::Ok);
    assert_eq!(s.last_successful_time, 1.5e-6);
    let m = refused(i.do_step(1.5e-6, H));
    assert!(m.contains("StepMode (after terminateSimulation)"), "{m}");
    i.terminate().unwrap();
}

#[test]
fn fmu_states_restore_and_travel_as_bytes() {
    let (sigma, x) = (vr("sigma"), vr("x"));
    let run = |i: &Instance, from: usize, n: usize| -> Vec<u64> {
        (from..from + n)
            .map(|k| {
                i.do_step(k as f64 * H, H).unwrap();
                let mut v = [0.0];
                i.get_float64(&[x], &mut v).unwrap();
                v[0].to_bits()
            })
            .collect()
    };
    let i = fmu().instantiate("a").unwrap();
    i.set_float64(&[sigma], &[3.0]).unwrap();
    i.enter_initialization_mode(None, 0.0, None).unwrap();
    i.exit_initialization_mode().unwrap();
    run(&i, 0, 10);
    let s = i.get_fmu_state().unwrap();
    let first = run(&i, 10, 30);
    i.set_fmu_state(&s).unwrap();
    assert_eq!(run(&i, 10, 30), first);
    let bytes = i.serialize_fmu_state(&s).unwrap();
    i.free_fmu_state(s).unwrap();
    let j = fmu().instantiate("b").unwrap();
    let restored = j.deserialize_fmu_state(&bytes).unwrap();
    j.set_fmu_state(&restored).unwrap();
    j.free_fmu_state(restored).unwrap();
    assert_eq!(run(&j, 10, 30), first);
}

#[test]
fn declined_interfaces_and_panics_are_answered_not_crashed() {
    let i = started();
    let enter_event_mode = fmu().functions().enter_event_mode;
    // SAFETY: a live instance.
    assert_eq!(unsafe { enter_event_mode(i.raw()) }, fmi3Error);
    assert!(i.last_message().contains("hasEventMode is false"));
    let me = fmu().functions().instantiate_model_exchange;
    // SAFETY: NUL-terminated strings; no callback, so nothing is logged.
    let c = unsafe {
        me(
            c"me".as_ptr(),
            c"{x}".as_ptr(),
            std::ptr::null(),
            fmi3False,
            fmi3False,
            std::ptr::null_mut(),
            None,
        )
    };
    assert!(c.is_null());
    let p = fmu().instantiate("panics").unwrap();
    p.set_int32(&[vr("panic_at_step")], &[1]).unwrap();
    p.enter_initialization_mode(None, 0.0, None).unwrap();
    p.exit_initialization_mode().unwrap();
    match p.do_step(0.0, H) {
        Err(Error::Call { status, .. }) => assert_eq!(status, fmi3Fatal),
        other => panic!("{other:?}"),
    }
    assert!(p.last_message().contains("panicked") && p.last_message().contains("fmi3FreeInstance"));
}
