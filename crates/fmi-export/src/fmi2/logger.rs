//! Messages to the host through the logger callback it passed to fmi2Instantiate.
//!
//! The callback is a C variadic function that may treat the message as a printf format, so
//! every message is formatted here and passed with `%` escaped as `%%` and no arguments.
//! Status messages (errors, warnings, discarded steps) are on from the start; the debug
//! categories follow `loggingOn` and fmi2SetDebugLogging.

use super::sys;
use std::ffi::CString;

/// Return status of the FMI functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl Status {
    pub fn raw(self) -> sys::fmi2Status {
        match self {
            Status::Ok => sys::fmi2Status_fmi2OK,
            Status::Warning => sys::fmi2Status_fmi2Warning,
            Status::Discard => sys::fmi2Status_fmi2Discard,
            Status::Error => sys::fmi2Status_fmi2Error,
            Status::Fatal => sys::fmi2Status_fmi2Fatal,
        }
    }
}

/// The log categories this layer writes to; a model must declare all of them in its
/// LogCategories.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Error,
    Warning,
    Discard,
    Fatal,
    /// Every FMI call with its arguments (debug).
    Calls,
    /// Mode changes of the instance (debug).
    Events,
}

impl Category {
    pub const ALL: [Category; 6] =
        [Category::Error, Category::Warning, Category::Discard, Category::Fatal, Category::Calls, Category::Events];

    /// The names of [`Category::ALL`], in that order: what a model's LogCategories must
    /// declare at least.
    pub const NAMES: [&'static str; 6] =
        ["logStatusError", "logStatusWarning", "logStatusDiscard", "logStatusFatal", "logCalls", "logEvents"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self.index()]
    }

    /// Position in [`Category::ALL`].
    fn index(self) -> usize {
        match self {
            Category::Error => 0,
            Category::Warning => 1,
            Category::Discard => 2,
            Category::Fatal => 3,
            Category::Calls => 4,
            Category::Events => 5,
        }
    }

    fn is_debug(self) -> bool {
        matches!(self, Category::Calls | Category::Events)
    }

    fn for_status(status: Status) -> Category {
        match status {
            Status::Ok => Category::Events,
            Status::Warning => Category::Warning,
            Status::Discard => Category::Discard,
            Status::Error => Category::Error,
            Status::Fatal => Category::Fatal,
        }
    }
}

/// Where messages go: the host's callback of either standard.
#[derive(Clone, Copy)]
enum Sink {
    /// FMI 2.0's variadic logger, which takes the instance name.
    Fmi2(sys::fmi2CallbackLogger),
    /// FMI 3.0's logMessage, which takes the message as it is.
    Fmi3(crate::fmi3::sys::fmi3LogMessageCallback),
}

pub struct Logger {
    sink: Sink,
    environment: sys::fmi2ComponentEnvironment,
    instance_name: CString,
    /// The model's declared categories and whether each is on.
    categories: Vec<(&'static str, bool)>,
    /// Whether each category of this layer (by [`Category::index`]) is declared and on:
    /// `categories` looked up once per change instead of at every call that may log.
    enabled: [bool; Category::ALL.len()],
}

fn enabled_of(categories: &[(&'static str, bool)]) -> [bool; Category::ALL.len()] {
    Category::ALL.map(|c| categories.iter().any(|&(name, on)| on && name == c.name()))
}

impl Logger {
    pub fn new(
        callback: sys::fmi2CallbackLogger,
        environment: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
        declared: &'static [&'static str],
    ) -> Self {
        let categories: Vec<_> = declared
            .iter()
            .map(|&name| {
                let debug = Category::ALL.iter().find(|c| c.name() == name).is_none_or(|c| c.is_debug());
                (name, !debug || logging_on)
            })
            .collect();
        let enabled = enabled_of(&categories);
        Self { sink: Sink::Fmi2(callback), environment, instance_name: c_string(instance_name), categories, enabled }
    }

    /// A logger for messages before an instance exists (bad fmi2Instantiate arguments).
    pub fn bare(
        callback: sys::fmi2CallbackLogger,
        environment: sys::fmi2ComponentEnvironment,
        instance_name: &str,
    ) -> Self {
        let categories: Vec<_> = Category::ALL.iter().filter(|c| !c.is_debug()).map(|c| (c.name(), true)).collect();
        let enabled = enabled_of(&categories);
        Self { sink: Sink::Fmi2(callback), environment, instance_name: c_string(instance_name), categories, enabled }
    }

    /// An FMI 3.0 logger (section 2.3.1, loggingOn): every declared category follows
    /// `logging_on`; errors and fatal errors are logged whatever the categories say.
    pub fn fmi3(
        callback: crate::fmi3::sys::fmi3LogMessageCallback,
        environment: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
        declared: &'static [&'static str],
    ) -> Self {
        let categories: Vec<_> = declared.iter().map(|&name| (name, logging_on)).collect();
        let enabled = enabled_of(&categories);
        Self { sink: Sink::Fmi3(callback), environment, instance_name: c_string(instance_name), categories, enabled }
    }

    #[inline]
    pub fn is_enabled(&self, category: Category) -> bool {
        self.enabled[category.index()]
    }

    /// Writes `message` with `status` under the category that matches the status.
    pub fn status(&self, status: Status, message: &str) {
        self.log(status, Category::for_status(status), message);
    }

    pub fn log(&self, status: Status, category: Category, message: &str) {
        match self.sink {
            Sink::Fmi2(Some(callback)) if self.is_enabled(category) => {
                let text = c_string(&message.replace('%', "%%"));
                let category = c_string(category.name());
                // SAFETY: the host gave this callback for exactly this use; every string is a
                // valid, NUL-terminated C string that outlives the call, and the message has
                // no conversion specifications left, so the variadic part is never read.
                unsafe {
                    callback(
                        self.environment,
                        self.instance_name.as_ptr(),
                        status.raw(),
                        category.as_ptr(),
                        text.as_ptr(),
                    )
                };
            }
            Sink::Fmi3(Some(callback)) if self.is_enabled(category) || status >= Status::Error => {
                let (text, category) = (c_string(message), c_string(category.name()));
                // SAFETY: as above; FMI 3.0's callback takes the message as it is.
                unsafe { callback(self.environment, status.raw(), category.as_ptr(), text.as_ptr()) };
            }
            _ => {}
        }
    }

    /// fmi2SetDebugLogging: with no category names, switches every debug category (FMI 3.0's
    /// fmi3SetDebugLogging: every category, errors being logged anyway); with names, switches
    /// exactly those (status categories included). Unknown names are an error and change
    /// nothing.
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        if names.is_empty() {
            let every = matches!(self.sink, Sink::Fmi3(_));
            for (name, enabled) in &mut self.categories {
                if every || Category::ALL.iter().find(|c| c.name() == *name).is_none_or(|c| c.is_debug()) {
                    *enabled = on;
                }
            }
            self.enabled = enabled_of(&self.categories);
            return Ok(());
        }
        if let Some(unknown) = names.iter().find(|n| !self.categories.iter().any(|(c, _)| c == n)) {
            let known: Vec<&str> = self.categories.iter().map(|(c, _)| *c).collect();
            return Err(format!("unknown log category '{unknown}' (declared: {})", known.join(", ")));
        }
        for (name, enabled) in &mut self.categories {
            if names.iter().any(|n| n == name) {
                *enabled = on;
            }
        }
        self.enabled = enabled_of(&self.categories);
        Ok(())
    }
}

/// A C string from Rust text; interior NULs (which would cut the message) become '?'.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "?")).unwrap_or_default()
}

#[cfg(test)]
pub(crate) mod capture {
    //! Captures what instances log, through fmi-sys' C variadic logger and the `log` crate
    //! (Rust cannot define a C variadic function). That logger applies printf formatting, so
    //! an escaped `%%` arrives as `%`, and it keeps status and instance name, not category.
    use std::sync::{Mutex, Once};

    pub static MESSAGES: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

    struct Capture;
    impl log::Log for Capture {
        fn enabled(&self, _: &log::Metadata) -> bool {
            true
        }
        fn log(&self, record: &log::Record) {
            MESSAGES.lock().unwrap().push((record.target().to_string(), record.level(), record.args().to_string()));
        }
        fn flush(&self) {}
    }

    pub fn install() -> fmi_sys::fmi2::fmi2CallbackLogger {
        static ONCE: Once = Once::new();
        ONCE.call_once(|| {
            log::set_logger(&Capture).unwrap();
            log::set_max_level(log::LevelFilter::Trace);
        });
        Some(fmi_sys::fmi2::logger::callback_logger_handler)
    }

    /// Messages logged so far by the instance called `name`.
    pub fn of(name: &str) -> Vec<(log::Level, String)> {
        MESSAGES.lock().unwrap().iter().filter(|m| m.0 == name).map(|m| (m.1, m.2.clone())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECLARED: &[&str] =
        &["logStatusError", "logStatusWarning", "logStatusDiscard", "logStatusFatal", "logCalls", "logEvents"];

    #[test]
    fn status_messages_are_on_debug_follows_logging_on_and_percent_survives() {
        let name = "logger-unit-test";
        let mut log = Logger::new(capture::install(), std::ptr::null_mut(), name, false, DECLARED);
        log.status(Status::Error, "100% wrong, %s %d");
        log.log(Status::Ok, Category::Calls, "hidden");
        log.set_debug_logging(true, &[]).unwrap();
        log.log(Status::Ok, Category::Calls, "shown");
        assert!(log.set_debug_logging(true, &["nope".into()]).unwrap_err().contains("nope"));
        log.set_debug_logging(false, &["logStatusError".into()]).unwrap();
        log.status(Status::Error, "muted");
        let seen = capture::of(name);
        assert_eq!(seen.len(), 2, "{seen:?}");
        // The printf-style handler got "%%" and printed "%": nothing was read from varargs.
        assert_eq!(seen[0], (log::Level::Error, "100% wrong, %s %d".to_string()));
        assert_eq!(seen[1].1, "shown");
    }

    #[test]
    fn category_indices_follow_all() {
        for (i, c) in Category::ALL.iter().enumerate() {
            assert_eq!(c.index(), i, "{c:?}");
        }
    }

    #[test]
    fn interior_nul_does_not_truncate() {
        assert_eq!(c_string("a\0b").to_str().unwrap(), "a?b");
    }
}
