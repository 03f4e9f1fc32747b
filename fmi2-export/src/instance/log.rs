//! Where an instance logs: the importer's logger callback, its environment, the
//! categories it enabled.

use super::*;
use std::ffi::{c_int, c_void, CString};

/// The importer's logger, of the interface the instance was made through.
#[derive(Clone, Copy, Debug)]
pub enum Sink {
    /// `void logger(env, instanceName, status, category, message, ...)`, printf-style.
    Fmi2(fmi2_sys::fmi2CallbackLogger),
    /// `void logMessage(env, status, category, message)`: the text as it is.
    Fmi3(fmi3_sys::fmi3LogMessageFn),
}

/// Where log lines go: the importer's callback (if any) and the enabled categories.
#[derive(Debug)]
pub struct LogTarget {
    pub(crate) logger: Option<Sink>,
    pub(crate) env: *mut c_void,
    pub(crate) instance_name: CString,
    pub(crate) logging_on: bool,
    /// Enabled category names; empty with logging on means all.
    pub(crate) categories: Vec<String>,
}

/// Replaces NUL bytes, which would truncate a C string, by U+FFFD.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NUL bytes were replaced")
}

impl LogTarget {
    /// A target for an instance being made: the importer's logger, its environment, the
    /// instance's name and whether debug logging starts on (all categories).
    pub fn new(
        logger: Option<Sink>,
        env: *mut c_void,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        LogTarget {
            logger,
            env,
            instance_name: c_string(instance_name),
            logging_on,
            categories: Vec::new(),
        }
    }

    /// Sends one line to the importer. Lines of status Warning and worse always go out;
    /// other categories only when debug logging enables them (see the crate docs).
    pub fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        if status == Status::Ok && !self.enabled(category) {
            return;
        }
        let category = c_string(category);
        match logger {
            Sink::Fmi2(logger) => {
                // The message is the format string with every '%' doubled: it then
                // contains no conversion specifier, so a printf-style logger reads no
                // variadic argument and prints the text exactly, while loggers that take
                // the 5th argument literally (fmpy declares the callback non-variadic)
                // also get the text. Passing it as the argument of "%s" would be
                // printf-safe too, but fmpy would only ever show "%s".
                let format = c_string(&message.replace('%', "%%"));
                // SAFETY: `logger` is the importer's fmi2CallbackLogger. The format has no
                // conversion specifiers (see above), so no variadic argument is read; all
                // strings are NUL-terminated CStrings that outlive the call; `env` is the
                // importer's own pointer, passed back untouched as the standard requires.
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
            Sink::Fmi3(logger) => {
                let message = c_string(message);
                // SAFETY: `logger` is the importer's fmi3LogMessageCallback (not
                // variadic); the strings are NUL-terminated CStrings that outlive the
                // call; `env` is the importer's instanceEnvironment, passed back untouched.
                unsafe {
                    logger(
                        self.env,
                        status as c_int,
                        category.as_ptr(),
                        message.as_ptr(),
                    )
                }
            }
        }
    }
    /// Asked on every step (for `logCalls` and `logEvents`): inline, and the category
    /// list only looked at with debug logging on.
    #[inline]
    pub fn enabled(&self, category: &str) -> bool {
        self.logger.is_some()
            && self.logging_on
            && (self.categories.is_empty() || self.categories.iter().any(|c| c == category))
    }
    pub fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message)
    }
}
