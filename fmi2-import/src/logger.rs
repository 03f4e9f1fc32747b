//! The `fmi2CallbackLogger` this importer hands to FMUs, and where its lines go.
//!
//! The logger trusts nothing the FMU passes back:
//!
//! * `componentEnvironment` is never dereferenced. Some FMUs pass an environment of their
//!   own (INTO-CPS and Overture FMI Exporter FMUs log with `(void*)1`, `(void*)2`)
//!   instead of the one they were given, and an importer that casts it to its sink
//!   segfaults. The value the importer gives is a *token*, a key into a process-wide
//!   registry of live sinks ([`Registration`]); the logger looks the value up and uses a
//!   sink only if it is registered.
//! * A value it does not know still logs: under the instance that is in a call on this
//!   thread ([`InCall`], set around every FMI call of an [`crate::Instance`]), else in
//!   the process-wide [`unclaimed_log`]. Either way the record keeps the value in
//!   [`LogRecord::foreign_environment`].
//! * `instanceName`, `category` and `message` may be NULL or point to unmapped memory:
//!   they are read with [`crate::foreign_str`], which never faults, and logged as
//!   `<null>` or `<unreadable message pointer 0x1>`.
//! * Nothing unwinds into the FMU (`catch_unwind`).

use crate::foreign_str::{self, ForeignStr};
use fmi2_sys::*;
use std::cell::Cell;
use std::collections::{BTreeMap, VecDeque};
use std::ffi::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

/// One line the FMU logged.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct LogRecord {
    pub status: fmi2Status,
    /// The category; `<null>` for a NULL pointer, `<unreadable category pointer 0x..>`
    /// for one that points to unreadable memory.
    pub category: String,
    /// The message: the format the FMU passed, with `%%` read as `%`. The logger is
    /// declared without the variadic part (Rust cannot define C-variadic functions), so
    /// an FMU that formats through printf directives shows its format, not the values.
    /// Placeholders as for `category` (`<unreadable message pointer 0x1>`); a message
    /// without a NUL in its first 64 KiB is cut there, with a note.
    pub message: String,
    /// The format had a printf directive other than `%%`: an FMU that means its message
    /// literally must double every `%` (a C importer's vsnprintf would read garbage).
    pub has_printf_directive: bool,
    /// The `instanceName` the FMU passed, if it is not the name of the instance whose
    /// log holds the line (`None`: it was that name). Placeholders as for `category`.
    /// Always `Some` in the [`unclaimed_log`], which belongs to no instance.
    pub instance_name: Option<String>,
    /// The `componentEnvironment` the FMU passed, as an address, if it was not the one
    /// the importer gave this instance (`Some(0)`: NULL). The line is then logged under
    /// the instance that was in a call on the logging thread, or in the
    /// [`unclaimed_log`] if there was none.
    pub foreign_environment: Option<usize>,
}

/// The latest lines.
#[derive(Debug)]
pub struct LogBuffer {
    pub lines: VecDeque<LogRecord>,
    capacity: usize,
}

/// Where one instance's lines go (or the unclaimed ones). `count` is how many lines were
/// logged in all (to tell a call's own lines): every call reads it before it starts, so
/// it is an atomic beside the lock rather than under it, and the common call, which logs
/// nothing, takes no lock.
#[derive(Debug)]
pub struct LogSink {
    buffer: Mutex<LogBuffer>,
    count: AtomicU64,
    /// The instance's name, to tell when the FMU passes another `instanceName`; `None`
    /// for the unclaimed sink.
    name: Option<String>,
}

impl LogSink {
    const fn new(name: Option<String>, capacity: usize) -> LogSink {
        LogSink {
            buffer: Mutex::new(LogBuffer {
                lines: VecDeque::new(),
                capacity,
            }),
            count: AtomicU64::new(0),
            name,
        }
    }
    pub fn lock(&self) -> MutexGuard<'_, LogBuffer> {
        self.buffer.lock().unwrap_or_else(|e| e.into_inner())
    }
    #[inline]
    pub fn mark(&self) -> u64 {
        self.count.load(Ordering::Acquire)
    }
    /// The lines logged since `mark` that are still kept.
    pub fn since(&self, mark: u64) -> Vec<LogRecord> {
        let b = self.lock();
        let n = usize::try_from(self.count.load(Ordering::Acquire) - mark).unwrap_or(usize::MAX);
        let skip = b.lines.len().saturating_sub(n);
        b.lines.iter().skip(skip).cloned().collect()
    }
    pub fn last_since(&self, mark: u64) -> Option<String> {
        let b = self.lock();
        (self.count.load(Ordering::Acquire) > mark)
            .then(|| b.lines.back().map(|r| r.message.clone()))
            .flatten()
    }
    fn push(&self, record: LogRecord) {
        let mut b = self.lock();
        if b.capacity == 0 {
            return;
        }
        if b.lines.len() == b.capacity {
            b.lines.pop_front();
        }
        b.lines.push_back(record);
        // Under the lock, so `since` sees the lines and the count together.
        self.count.fetch_add(1, Ordering::Release);
    }
}

/// How many lines the [`unclaimed_log`] keeps (the latest).
pub const UNCLAIMED_LOG_CAPACITY: usize = 1000;

/// Lines that reached the logger with a `componentEnvironment` it did not give out, on a
/// thread where no instance was in a call (an FMU's own thread, a raw call through
/// [`crate::Fmu::functions`]).
static UNCLAIMED: LogSink = LogSink::new(None, UNCLAIMED_LOG_CAPACITY);

/// The lines that could not be attributed to an instance, oldest first (the latest
/// [`UNCLAIMED_LOG_CAPACITY`]): logged with a `componentEnvironment` this importer did
/// not give out (kept in [`LogRecord::foreign_environment`]) while no instance was in a
/// call on the logging thread. Process-wide, shared by all FMUs.
pub fn unclaimed_log() -> Vec<LogRecord> {
    UNCLAIMED.lock().lines.iter().cloned().collect()
}

/// Empties the [`unclaimed_log`].
pub fn clear_unclaimed_log() {
    UNCLAIMED.lock().lines.clear();
}

/// The live sinks by token. A BTreeMap, so the static needs no lazy initialisation.
static REGISTRY: Mutex<BTreeMap<usize, Arc<LogSink>>> = Mutex::new(BTreeMap::new());

fn registry() -> MutexGuard<'static, BTreeMap<usize, Arc<LogSink>>> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// The high bits of every token: no user-space address has them (they make a
/// non-canonical address on x86-64 and AArch64, a kernel one on 32-bit targets), so no
/// pointer of the FMU's and no small integer can be mistaken for a token.
#[cfg(target_pointer_width = "64")]
const TOKEN_TAG: usize = 0xF12E_0000_0000_0000;
#[cfg(not(target_pointer_width = "64"))]
const TOKEN_TAG: usize = 0xF000_0000;

/// Counts tokens; never reused, so a token of a freed instance never names a later one.
static NEXT_TOKEN: AtomicUsize = AtomicUsize::new(1);

/// An instance's sink, registered under a token (its `componentEnvironment`) from
/// creation until drop. The instance keeps it until after `fmi2FreeInstance` returns,
/// since an FMU may log while it frees.
#[derive(Debug)]
pub struct Registration {
    token: usize,
    sink: Arc<LogSink>,
}

impl Registration {
    /// A new sink for the instance `name`, keeping its latest `capacity` lines.
    pub fn new(name: &str, capacity: usize) -> Registration {
        let n = NEXT_TOKEN.fetch_add(1, Ordering::Relaxed);
        let token = TOKEN_TAG | (n & !TOKEN_TAG);
        let sink = Arc::new(LogSink::new(Some(name.to_owned()), capacity));
        registry().insert(token, Arc::clone(&sink));
        Registration { token, sink }
    }
    /// The `componentEnvironment` to give the FMU: the token, not an address.
    pub fn environment(&self) -> fmi2ComponentEnvironment {
        self.token as *mut c_void
    }
    pub fn sink(&self) -> &LogSink {
        &self.sink
    }
    /// Marks this instance as the one in a call on this thread, until the guard drops.
    #[inline]
    pub fn enter_call(&self) -> InCall {
        InCall {
            previous: IN_CALL.replace(self.token),
        }
    }
}

impl Drop for Registration {
    fn drop(&mut self) {
        registry().remove(&self.token);
    }
}

thread_local! {
    /// The token of the instance in an FMI call on this thread (0: none). A plain Cell
    /// with a const initialiser: setting it is a store to thread-local memory, no lock,
    /// no allocation, on the hot path of a 1 µs step.
    static IN_CALL: Cell<usize> = const { Cell::new(0) };
}

/// The instance of a [`Registration::enter_call`] is in a call; dropping restores the
/// one before (calls do not nest in FMI 2.0, but restoring costs nothing).
#[derive(Debug)]
#[must_use]
pub struct InCall {
    previous: usize,
}

impl Drop for InCall {
    #[inline]
    fn drop(&mut self) {
        IN_CALL.set(self.previous);
    }
}

/// The logger, declared with the fixed arguments of `fmi2CallbackLogger` only. A call
/// through the variadic type that passes no variadic argument reaches it correctly on
/// the platforms FMUs are built for (x86-64 System V, AArch64): fixed arguments are
/// passed the same way in variadic and non-variadic calls, and it reads nothing else.
unsafe extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    // Nothing may unwind into the FMU.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        log(
            env as usize,
            Some(instance_name),
            status,
            category,
            message,
            true,
        )
    }));
}

/// The longest string the logger reads (64 KiB); a longer message is cut there, with a
/// note.
const MAX_LOGGED: usize = 64 << 10;

/// The body of [`logger`]: finds the sink, reads the strings without trusting them.
/// Records one line an FMU logged through environment `env`. `instance_name` is FMI
/// 2.0's argument (FMI 3.0's callback has none: `None`); `printf`: the message is a
/// printf format (FMI 2.0), whose `%%` reads as `%`, not text as it is (FMI 3.0).
pub fn log(
    env: usize,
    instance_name: Option<fmi2String>,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    printf: bool,
) {
    let (sink, foreign_environment) = {
        let registry = registry();
        match registry.get(&env) {
            Some(sink) => (Some(Arc::clone(sink)), None),
            None => (registry.get(&IN_CALL.get()).cloned(), Some(env)),
        }
    };
    let sink: &LogSink = sink.as_deref().unwrap_or(&UNCLAIMED);
    let category = foreign_str::read(category, MAX_LOGGED).render("category");
    let (message, has_printf_directive) = match foreign_str::read(message, MAX_LOGGED) {
        text @ ForeignStr::Text { .. } if printf => {
            let format = text.render("message");
            let directive = format.replace("%%", "").contains('%');
            (format.replace("%%", "%"), directive)
        }
        other => (other.render("message"), false),
    };
    let instance_name = instance_name.and_then(|p| match foreign_str::read(p, MAX_LOGGED) {
        ForeignStr::Text {
            ref bytes,
            truncated: false,
        } if sink.name.as_deref().map(str::as_bytes) == Some(bytes.as_slice()) => None,
        other => Some(other.render("instanceName")),
    });
    sink.push(LogRecord {
        status,
        category,
        message,
        has_printf_directive,
        instance_name,
        foreign_environment,
    });
}

/// [`logger`] as the variadic `fmi2CallbackLogger` of the callback table.
pub(crate) fn logger_fn() -> fmi2CallbackLogger {
    type Fixed = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
    );
    // SAFETY: both are function pointers of one size; the call compatibility is argued
    // at `logger`.
    unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(logger as Fixed) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn call(env: usize, name: &std::ffi::CStr, message: usize) {
        // SAFETY: the logger reads nothing it has not checked.
        unsafe {
            logger(
                env as fmi2ComponentEnvironment,
                name.as_ptr(),
                fmi2OK,
                c"logAll".as_ptr(),
                message as fmi2String,
            )
        }
    }

    #[test]
    fn known_foreign_and_unclaimed_environments() {
        let a = Registration::new("a", 10);
        let b = Registration::new("b", 10);
        let own = c"own %% line";
        // The right environment, from any thread, in any call.
        call(a.token, c"a", own.as_ptr() as usize);
        // A foreign one while b is in a call: b's line, noted.
        {
            let _in_call = b.enter_call();
            call(1, c"b", c"foreign".as_ptr() as usize);
            call(0, c"other", 1);
        }
        let a_log = a.sink().since(0);
        assert_eq!(a_log.len(), 1);
        assert_eq!(a_log[0].message, "own % line");
        assert_eq!(a_log[0].foreign_environment, None);
        assert_eq!(a_log[0].instance_name, None);
        let b_log = b.sink().since(0);
        assert_eq!(b_log.len(), 2);
        assert_eq!(b_log[0].foreign_environment, Some(1));
        assert_eq!(b_log[1].foreign_environment, Some(0));
        assert_eq!(b_log[1].message, "<unreadable message pointer 0x1>");
        assert_eq!(b_log[1].instance_name.as_deref(), Some("other"));
        // After the call, and with the token of a freed instance: unclaimed.
        let dead = a.token;
        drop(a);
        let marker = format!("unclaimed from the logger test {}\0", std::process::id());
        call(dead, c"a", marker.as_ptr() as usize);
        let unclaimed = unclaimed_log();
        let r = unclaimed
            .iter()
            .find(|r| r.message == marker.trim_end_matches('\0'))
            .expect("the line is kept");
        assert_eq!(r.foreign_environment, Some(dead));
        assert_eq!(r.instance_name.as_deref(), Some("a"));
        assert_eq!(IN_CALL.get(), 0, "the guard restored the thread's state");
    }

    #[test]
    fn tokens_are_not_addresses_and_are_never_reused() {
        let a = Registration::new("a", 1);
        let t = a.token;
        drop(a);
        let b = Registration::new("b", 1);
        assert_ne!(b.token, t);
        assert_eq!(b.token & TOKEN_TAG, TOKEN_TAG);
    }
}
