//! Where an instance logs: the importer's logger callback, its environment, the
//! categories it enabled.

use super::*;
use std::ffi::{c_int, c_void, CString};

/// The importer's logger: `void logger(env, instanceName, status, category, message, ...)`.
pub type LoggerFn = fmi2_sys::fmi2CallbackLogger;

/// Where log lines go: the importer's callback (if any) and the enabled categories.
pub(crate) struct LogTarget {
    pub(crate) logger: Option<LoggerFn>,
    pub(crate) env: *mut c_void,
    pub(crate) instance_name: CString,
    pub(crate) logging_on: bool,
    /// Enabled category names; empty with logging on means all.
    pub(crate) categories: Vec<String>,
}

/// Replaces NUL bytes, which would truncate a C string, by U+FFFD.
pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NUL bytes were replaced")
}

impl LogTarget {
    /// Sends one line to the importer. Lines of status Warning and worse always go out;
    /// other categories only when debug logging enables them (see the crate docs).
    pub(crate) fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        if status == Status::Ok && !self.enabled(category) {
            return;
        }
        let category = c_string(category);
        // The message is the format string with every '%' doubled: it then contains no
        // conversion specifier, so a printf-style logger reads no variadic argument and
        // prints the text exactly, while loggers that take the 5th argument literally
        // (fmpy declares the callback non-variadic) also get the text. Passing it as the
        // argument of "%s" would be printf-safe too, but fmpy would only ever show "%s".
        let format = c_string(&message.replace('%', "%%"));
        // SAFETY: `logger` is the importer's fmi2CallbackLogger. The format has no
        // conversion specifiers (see above), so no variadic argument is read; all strings
        // are NUL-terminated CStrings that outlive the call; `env` is the importer's own
        // pointer, passed back untouched as the standard requires.
        unsafe {
            logger(
                self.env,
                self.instance_name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                format.as_ptr(),
            )
        }
    }
    /// Asked on every step (for `logCalls` and `logEvents`): inline, and the category
    /// list only looked at with debug logging on.
    #[inline]
    pub(crate) fn enabled(&self, category: &str) -> bool {
        self.logger.is_some()
            && self.logging_on
            && (self.categories.is_empty() || self.categories.iter().any(|c| c == category))
    }
    pub(crate) fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message)
    }
}
