//! The master's logger: categories, loggingOn, and the unsafe calls of the
//! master's C function (FMI 2.0's variadic fmi2CallbackLogger, FMI 3.0's
//! fmi3LogMessageCallback).

use model_description::LogCategory;
use std::ffi::{c_char, c_int, c_void, CStr, CString};

/// fmi2CallbackLogger: printf-style and variadic; Rust only calls it.
pub type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// fmi3LogMessageCallback: (instanceEnvironment, status, category, message),
/// no instance name and no format.
pub type LogMessageFn = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// fmi2CallbackFunctions, field for field.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

/// The log categories of modelDescription.xml, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Error = 0,
    Warning = 1,
    Discard = 2,
    Events = 3,
    Solver = 4,
}

const N_CATEGORIES: usize = 5;
const CATEGORY_NAMES: [&CStr; N_CATEGORIES] = [
    c"logStatusError",
    c"logStatusWarning",
    c"logStatusDiscard",
    c"logEvents",
    c"logSolver",
];

/// The log categories for modelDescription.xml, in the order of [`Category`]
/// (a test checks the names against the ones the logger honours).
pub const LOG_CATEGORIES: [LogCategory; 5] = [
    LogCategory {
        name: "logStatusError",
        description: "Errors: illegal calls, bad arguments, bad parameters",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "Warnings",
    },
    LogCategory {
        name: "logStatusDiscard",
        description: "Steps that could not be completed",
    },
    LogCategory {
        name: "logEvents",
        description: "Initialization, reset and termination",
    },
    LogCategory {
        name: "logSolver",
        description: "Solver statistics at fmi2Terminate",
    },
];

/// fmi2Status values.
pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

impl CallbackFunctions {
    /// No callbacks: nothing is logged (for running an instance from Rust).
    pub fn none() -> CallbackFunctions {
        CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        }
    }
}

/// Where messages go: the callback of the standard the instance was made by.
enum Sink {
    Fmi2(CallbackFunctions),
    Fmi3 {
        environment: *mut c_void,
        log_message: Option<LogMessageFn>,
    },
}

pub struct Logger {
    sink: Sink,
    instance_name: CString,
    logging_on: bool,
    enabled: [bool; N_CATEGORIES],
}

impl Logger {
    pub fn new(callbacks: CallbackFunctions, instance_name: &str, logging_on: bool) -> Logger {
        Self::with_sink(Sink::Fmi2(callbacks), instance_name, logging_on)
    }

    /// The logger of an FMI 3.0 instance: `log_message` may be NULL (then
    /// nothing is logged).
    pub fn new_fmi3(
        environment: *mut c_void,
        log_message: Option<LogMessageFn>,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        let sink = Sink::Fmi3 {
            environment,
            log_message,
        };
        Self::with_sink(sink, instance_name, logging_on)
    }

    fn with_sink(sink: Sink, instance_name: &str, logging_on: bool) -> Logger {
        Logger {
            sink,
            instance_name: CString::new(instance_name.replace('\0', "")).unwrap_or_default(),
            logging_on,
            enabled: [true; N_CATEGORIES],
        }
    }

    #[cfg(feature = "panic-probe")]
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("")
    }

    /// fmi2SetDebugLogging: no categories means all of them; with loggingOn
    /// and a list, only the listed categories are logged (FMI 2.0, 2.1.5).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut chosen = Vec::with_capacity(categories.len());
        for name in categories {
            let i = CATEGORY_NAMES
                .iter()
                .position(|c| c.to_bytes() == name.as_bytes())
                .ok_or_else(|| {
                    let known: Vec<_> =
                        CATEGORY_NAMES.iter().map(|c| c.to_string_lossy()).collect();
                    format!(
                        "unknown log category {name:?} (known: {})",
                        known.join(", ")
                    )
                })?;
            chosen.push(i);
        }
        self.logging_on = on;
        if chosen.is_empty() {
            self.enabled = [on; N_CATEGORIES];
        } else {
            if on {
                self.enabled = [false; N_CATEGORIES];
            }
            for i in chosen {
                self.enabled[i] = on;
            }
        }
        Ok(())
    }

    /// Errors, discards and warnings always reach the master; the other
    /// categories only with loggingOn and the category enabled.
    pub fn log(&self, category: Category, message: std::fmt::Arguments<'_>) {
        let status = match category {
            Category::Error => ERROR,
            Category::Warning => WARNING,
            Category::Discard => DISCARD,
            _ => OK,
        };
        let always = status != OK;
        if !(always || self.logging_on && self.enabled[category as usize]) {
            return;
        }
        self.emit(
            status,
            CATEGORY_NAMES[category as usize],
            &message.to_string(),
        );
    }

    /// A message after a panic, with status fmi2Fatal.
    pub fn fatal(&self, message: &str) {
        self.emit(FATAL, CATEGORY_NAMES[Category::Error as usize], message);
    }

    fn emit(&self, status: c_int, category: &CStr, message: &str) {
        match self.sink {
            Sink::Fmi2(callbacks) => {
                let Some(logger) = callbacks.logger else {
                    return;
                };
                // '#' starts a value-reference escape in FMI 2.0 messages; '##' is a literal '#'
                let text =
                    CString::new(message.replace('#', "##").replace('\0', " ")).unwrap_or_default();
                // SAFETY: `logger` is the master's fmi2CallbackLogger; every pointer passed is a
                // valid NUL-terminated string that outlives the call, and the message goes
                // through a literal "%s" format so that no '%' in it is read as a conversion.
                unsafe {
                    logger(
                        callbacks.component_environment,
                        self.instance_name.as_ptr(),
                        status,
                        category.as_ptr(),
                        c"%s".as_ptr(),
                        text.as_ptr(),
                    );
                }
            }
            Sink::Fmi3 {
                environment,
                log_message,
            } => {
                let Some(log_message) = log_message else {
                    return;
                };
                let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: `log_message` is the master's fmi3LogMessageCallback, given with its
                // instanceEnvironment; category and message are valid NUL-terminated strings that
                // outlive the call (FMI 3.0 messages are plain text, no format).
                unsafe { log_message(environment, status, category.as_ptr(), text.as_ptr()) };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_categories_are_the_ones_the_logger_knows() {
        let declared: Vec<_> = LOG_CATEGORIES.iter().map(|c| c.name).collect();
        let known: Vec<_> = CATEGORY_NAMES.iter().map(|c| c.to_str().unwrap()).collect();
        assert_eq!(declared, known);
    }
}
