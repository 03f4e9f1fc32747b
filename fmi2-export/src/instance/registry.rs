//! The process-wide part of an FMU: the model description, rows and index shared by
//! the instances of a model, released when the last instance is freed or the process
//! exits.

use super::*;
use crate::model::{InstanceContext, Model};
use crate::variables::Variable;
use model_description::ModelDescription;
use std::ffi::c_int;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// What every instance of `M` in the process shares: the model description (built from
/// the declarations and the start values of a fresh model, validated), its GUID, the
/// rows and the value-reference index. They are a function of `M` alone, so they are
/// built once per process ([`shared`]) and a new instance only makes its model.
pub(crate) struct Shared<M> {
    pub(crate) md: ModelDescription,
    pub(crate) guid: String,
    /// The GUID of the same table with its enumerations declared as Integer
    /// ([`ModelDescription::with_integer_enumerations`], `cargo xtask fmu
    /// --integer-enums`): the binary is the same, so it answers to both.
    pub(crate) integer_guid: String,
    /// The FMI 3.0 instantiationToken of the same table.
    pub(crate) token: String,
    /// The model's declared variables, in the order of `md.variables`.
    pub(crate) rows: Vec<Variable<M>>,
    /// Value reference → index into `rows`, `md.variables` and `quick`.
    pub(crate) index: VrIndex,
    pub(crate) quick: Vec<Quick>,
}

impl<M: Model> Shared<M> {
    /// Builds and validates the table, of the first instance's context `ctx` (see
    /// [`Model::declared_in`]); `Err` is the message fmi2Instantiate logs.
    pub(crate) fn build(ctx: &InstanceContext) -> Result<Self, String> {
        let (md, rows) = match M::declared_in(ctx) {
            None => {
                let rows = M::variables();
                let fresh = M::new(&InstanceContext::default());
                let md = crate::variables::model_description(M::INFO, &rows, &fresh)
                    .map_err(|e| format!("the variable table of {}: {e}", M::INFO.name))?;
                (md, rows)
            }
            Some(declared) => {
                let d = declared.map_err(|e| e.to_string())?;
                (crate::model::declared_description(&d, ctx)?, d.variables)
            }
        };
        let problems: Vec<String> = md.validate().iter().map(|e| e.to_string()).collect();
        if !problems.is_empty() {
            return Err(format!(
                "the variable table of {} is invalid (a build of inconsistent sources): {}",
                md.model_name,
                problems.join("; ")
            ));
        }
        let guid = md.guid();
        let integer_guid = md.with_integer_enumerations().guid();
        let token = md.instantiation_token();
        let index = VrIndex::new(md.variables.iter().map(|sv| sv.value_reference));
        let quick = md.variables.iter().map(Quick::new).collect();
        Ok(Shared {
            md,
            guid,
            integer_guid,
            token,
            rows,
            index,
            quick,
        })
    }
}

/// The process's [`Shared`] tables, one per model type (one in an FMU binary): a map
/// by type, as a static cannot be generic. An entry is built by the first instance of its
/// type and kept for the later ones; it is released only when the library is unloaded
/// with no instance alive, see [`release_shared`], which also calls the type's
/// [`Model::release_process_caches`] (the entry's third part).
pub(crate) type Entry = (std::any::TypeId, Box<dyn std::any::Any + Send + Sync>, fn());
pub(crate) static SHARED: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

/// The instances alive, of every model type: the tables may be released only at zero.
pub(crate) static LIVE: AtomicUsize = AtomicUsize::new(0);

/// One live instance, counted in [`LIVE`] while it exists.
pub(crate) struct Live(());

impl Drop for Live {
    fn drop(&mut self) {
        LIVE.fetch_sub(1, Ordering::Release);
    }
}

/// The [`Shared`] part of `M` and the count of one more live instance, which keeps it.
pub(crate) fn shared<M: Model>(
    ctx: &InstanceContext,
) -> (&'static Result<Shared<M>, String>, Live) {
    watch_exit();
    let id = std::any::TypeId::of::<M>();
    let mut all = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    let i = match all.iter().position(|(t, _, _)| *t == id) {
        Some(i) => i,
        None => {
            all.push((
                id,
                Box::new(Shared::<M>::build(ctx)),
                M::release_process_caches,
            ));
            all.len() - 1
        }
    };
    let entry: &Result<Shared<M>, String> = all[i]
        .1
        .downcast_ref()
        .expect("the entry of a type holds that type's table");
    // Counted under the lock, so `release_shared` (which takes it) never sees an instance
    // being made as none.
    LIVE.fetch_add(1, Ordering::AcqRel);
    let live = Live(());
    // SAFETY: the entry is boxed, so it stays where it is while the vector grows, and it
    // is dropped only by `release_shared`, when no instance is alive; the reference lives
    // in the instance that `live` counts, and goes with it.
    let entry = unsafe { &*(entry as *const Result<Shared<M>, String>) };
    (entry, live)
}

/// Releases the shared tables and the models' process-wide caches when the library is
/// unloaded (`dlclose`), so that loading and unloading an FMU binary leaves no memory
/// behind. Tables in use by instances still alive are kept. At process exit nothing is freed: it would gain nothing, and other
/// libraries' exit handlers may have left the heap unfit for it (pythonfmu's binaries
/// touch freed memory when they finalise their interpreter, and a free after that can
/// abort the host).
extern "C" fn release_shared() {
    if EXITING.load(Ordering::Acquire) {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        let mut all = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        if LIVE.load(Ordering::Acquire) == 0 {
            // The vector's own buffer too.
            for (_, _, release) in std::mem::take(&mut *all) {
                release();
            }
        }
    });
}

/// The loader runs the functions of `.fini_array` when it unloads the library, and at
/// process exit.
#[cfg(target_os = "linux")]
#[used]
#[link_section = ".fini_array"]
pub(crate) static RELEASE_SHARED: extern "C" fn() = release_shared;

/// Set by an `atexit` handler of this library. At process exit, glibc runs the `atexit`
/// handlers before any library's `.fini_array`, so [`release_shared`] sees it set; at
/// `dlclose` the library's `.fini_array` runs first (the handler comes last, from the C
/// runtime's own `.fini_array` entry), so it sees it clear.
pub(crate) static EXITING: AtomicBool = AtomicBool::new(false);

extern "C" fn mark_exiting() {
    EXITING.store(true, Ordering::Release);
}

/// Registers [`mark_exiting`], once per load of the library.
pub(crate) fn watch_exit() {
    static REGISTERED: std::sync::Once = std::sync::Once::new();
    #[cfg(target_os = "linux")]
    REGISTERED.call_once(|| {
        extern "C" {
            fn atexit(f: extern "C" fn()) -> c_int;
        }
        // SAFETY: `atexit` is the C library's, given a function without arguments that
        // only stores to an atomic; it runs at exit or when this library is unloaded.
        unsafe { atexit(mark_exiting) };
    });
    #[cfg(not(target_os = "linux"))]
    REGISTERED.call_once(|| {});
}
