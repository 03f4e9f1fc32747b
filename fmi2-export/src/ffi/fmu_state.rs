//! FMU states: the per-instance registry of the states handed out, and the six
//! FMU-state functions of FMI 2.0 and FMI 3.0 (the same calls, spelled `fmi2*FMUstate`
//! and `fmi3*FMUState`; the entry points of each pass their [`Api`]).
//!
//! An FMU state is only ever looked up in its instance's registry, never
//! dereferenced: a pointer the instance did not hand out (a state freed already, one of
//! another instance, an uninitialised variable, or the address of the variable where the
//! state itself is expected and vice versa, which some importers mix up) is an
//! `fmi2Error` with a log line, not a crash. The registry owns the states, so
//! `fmi2FreeInstance` releases those the importer never freed.
//!
//! The one pointer that must be dereferenced is the state slot (`fmi2FMUstate*`) of
//! `fmi2GetFMUstate`, `fmi2DeSerializeFMUstate` and `fmi2FreeFMUstate` (and their FMI 3.0
//! twins); it is checked to
//! be non-NULL, aligned, and not a state itself first.

use super::args::{slice_arg, slice_mut_arg};
use super::guard::guarded;
use crate::instance::{mask, Api, Failure, Instance, Status};
use crate::model::Model;
use std::ffi::{c_int, c_void};

/// An FMU state pointer (`fmi2FMUstate`, `fmi3FMUState`).
type FmuState = *mut c_void;

/// The name of an FMU-state function in `api`.
fn name(api: Api, fmi2: &'static str, fmi3: &'static str) -> &'static str {
    match api {
        Api::Fmi2 => fmi2,
        Api::Fmi3 => fmi3,
    }
}
use std::collections::HashMap;

/// One saved state: the serialised bytes (see [`crate::state`]).
#[derive(Debug)]
struct SavedState {
    bytes: Vec<u8>,
}

/// The FMU states an instance handed out and has not freed yet, by address.
#[derive(Debug, Default)]
pub(crate) struct FmuStates {
    live: HashMap<usize, Box<SavedState>>,
}

impl FmuStates {
    fn key(s: FmuState) -> usize {
        s as usize
    }
    fn contains(&self, s: *const ()) -> bool {
        self.live.contains_key(&(s as usize))
    }
    fn get(&self, s: FmuState) -> Result<&SavedState, Failure> {
        self.live
            .get(&Self::key(s))
            .map(|b| &**b)
            .ok_or_else(|| not_live("FMUstate", s))
    }
    /// Removes a state (to restore from it while the instance is borrowed mutably, or to
    /// free it).
    fn take(&mut self, s: FmuState) -> Result<Box<SavedState>, Failure> {
        self.live
            .remove(&Self::key(s))
            .ok_or_else(|| not_live("FMUstate", s))
    }
    /// Puts back a state taken with [`FmuStates::take`]: same box, same address.
    fn put_back(&mut self, st: Box<SavedState>) {
        self.live.insert(&*st as *const SavedState as usize, st);
    }
    fn insert(&mut self, bytes: Vec<u8>) -> FmuState {
        let st = Box::new(SavedState { bytes });
        let s = &*st as *const SavedState as FmuState;
        self.put_back(st);
        s
    }
}

fn not_live(what: &str, s: FmuState) -> Failure {
    if s.is_null() {
        Failure::rejected(format!("{what} is NULL"))
    } else {
        Failure::rejected(format!(
            "{what} {s:p} is not an FMU state of this instance: it was freed already, \
             belongs to another instance, or is not an FMU state (e.g. the address of \
             the variable holding one)"
        ))
    }
}

/// Checks the `FmuState*` argument before it is dereferenced.
fn check_slot<M: Model>(
    inst: &Instance<M>,
    fname: &str,
    slot: *mut FmuState,
) -> Result<(), Failure> {
    if inst.fmu_states.contains(slot as *const ()) {
        return Err(Failure::rejected(format!(
            "the argument {slot:p} is an FMU state itself, not the address of an {} \
             variable: pass &state to {fname}{}",
            inst.api.fmu_state_type(),
            if fname.contains("Free") {
                format!(
                    " (the state stays allocated until {}FreeInstance)",
                    inst.api.prefix()
                )
            } else {
                String::new()
            }
        )));
    }
    if slot.align_offset(std::mem::align_of::<FmuState>()) != 0 {
        return Err(Failure::rejected(format!(
            "the FMUstate pointer {slot:p} is not aligned for an {}",
            inst.api.fmu_state_type()
        )));
    }
    Ok(())
}

/// Stores `bytes` into `*slot`: reuses the state already there, else registers a new one.
///
/// # Safety
/// `slot` is null or valid for reads and writes of an `FmuState`.
unsafe fn store<M: Model>(
    inst: &mut Instance<M>,
    fname: &str,
    slot: *mut FmuState,
    bytes: Vec<u8>,
) -> Result<(), Failure> {
    if slot.is_null() {
        return Err(Failure::rejected("the FMUstate pointer is NULL"));
    }
    check_slot(inst, fname, slot)?;
    // SAFETY: non-null and aligned (checked), valid per the contract.
    let current = unsafe { *slot };
    if current.is_null() {
        let s = inst.fmu_states.insert(bytes);
        // SAFETY: as above.
        unsafe { *slot = s };
        return Ok(());
    }
    match inst.fmu_states.live.get_mut(&FmuStates::key(current)) {
        Some(st) => {
            st.bytes = bytes;
            Ok(())
        }
        None => Err(Failure::rejected(format!(
            "*FMUstate = {current:p} is neither NULL nor an FMU state of this instance \
             (freed already, of another instance, or an uninitialised variable)"
        ))),
    }
}

/// fmi2GetFMUstate, fmi3GetFMUState.
///
/// # Safety
/// As for `guarded`; `state` is null or points to an `FmuState`.
pub unsafe fn get_fmu_state<M: Model>(api: Api, c: *mut c_void, state: *mut FmuState) -> c_int {
    let fname = name(api, "fmi2GetFMUstate", "fmi3GetFMUState");
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, mask::FMU_STATE, |inst| {
            inst.fmu_states_served()?;
            let bytes = inst.save()?;
            store(inst, fname, state, bytes)?;
            Ok(Status::Ok)
        })
    }
}

/// fmi2SetFMUstate, fmi3SetFMUState.
///
/// # Safety
/// As for `guarded`; `state` is any pointer (only looked up, never dereferenced).
pub unsafe fn set_fmu_state<M: Model>(api: Api, c: *mut c_void, state: FmuState) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            name(api, "fmi2SetFMUstate", "fmi3SetFMUState"),
            mask::FMU_STATE,
            |inst| {
                inst.fmu_states_served()?;
                let st = inst.fmu_states.take(state)?;
                let result = inst.restore(&st.bytes);
                inst.fmu_states.put_back(st);
                result
            },
        )
    }
}

/// fmi2FreeFMUstate, fmi3FreeFMUState.
///
/// # Safety
/// As for `guarded`; `state` is null or points to an `FmuState`.
pub unsafe fn free_fmu_state<M: Model>(api: Api, c: *mut c_void, state: *mut FmuState) -> c_int {
    let fname = name(api, "fmi2FreeFMUstate", "fmi3FreeFMUState");
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, mask::FMU_STATE, |inst| {
            if state.is_null() {
                return Ok(Status::Ok);
            }
            check_slot(inst, fname, state)?;
            // SAFETY: non-null and aligned (checked), valid per the contract.
            let s = *state;
            if s.is_null() {
                return Ok(Status::Ok);
            }
            drop(inst.fmu_states.take(s).map_err(|_| {
                Failure::rejected(format!(
                    "*FMUstate = {s:p} is not an FMU state of this instance (freed twice, \
                     or of another instance?)"
                ))
            })?);
            *state = std::ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// fmi2SerializedFMUstateSize, fmi3SerializedFMUStateSize.
///
/// # Safety
/// As for `guarded`; `size` is null or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    api: Api,
    c: *mut c_void,
    state: FmuState,
    size: *mut usize,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            name(
                api,
                "fmi2SerializedFMUstateSize",
                "fmi3SerializedFMUStateSize",
            ),
            mask::FMU_STATE,
            |inst| {
                inst.fmu_states_served()?;
                let st = inst.fmu_states.get(state)?;
                if size.is_null() {
                    return Err(Failure::rejected("size is NULL"));
                }
                *size = st.bytes.len();
                Ok(Status::Ok)
            },
        )
    }
}

/// fmi2SerializeFMUstate, fmi3SerializeFMUState.
///
/// # Safety
/// As for `guarded`; `buf` is null or has `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    api: Api,
    c: *mut c_void,
    state: FmuState,
    buf: *mut u8,
    size: usize,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            name(api, "fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
            mask::FMU_STATE,
            |inst| {
                inst.fmu_states_served()?;
                let st = inst.fmu_states.get(state)?;
                if size < st.bytes.len() {
                    return Err(Failure::rejected(format!(
                        "the buffer has {size} bytes but the state needs {} (ask \
                     {}SerializedFMU{}Size)",
                        st.bytes.len(),
                        api.prefix(),
                        name(api, "state", "State")
                    )));
                }
                let out = slice_mut_arg(buf, st.bytes.len())
                    .ok_or_else(|| Failure::rejected("serializedState is NULL"))?;
                out.copy_from_slice(&st.bytes);
                Ok(Status::Ok)
            },
        )
    }
}

/// fmi2DeSerializeFMUstate: checks the buffer completely (header, checksum, GUID, model
/// part) before handing out a state.
///
/// # Safety
/// As for `guarded`; `buf` is null or has `size` readable bytes; `state` is null or
/// points to an `FmuState`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    api: Api,
    c: *mut c_void,
    buf: *const u8,
    size: usize,
    state: *mut FmuState,
) -> c_int {
    let fname = name(api, "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState");
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, mask::FMU_STATE, |inst| {
            inst.fmu_states_served()?;
            let bytes =
                slice_arg(buf, size).ok_or_else(|| Failure::rejected("serializedState is NULL"))?;
            inst.check_state(bytes)?;
            store(inst, fname, state, bytes.to_vec())?;
            Ok(Status::Ok)
        })
    }
}
