//! Shows FMU log messages with their instance name, filtered by level and instance, and keeps
//! the last warning or error of each instance so a failed call can be reported with the FMU's
//! own words.
//!
//! The logger callback of [`crate::instance`] forwards every `fmi2CallbackLogger` call to the
//! `log` facade with the instance name as target and module path [`FMU_MODULE`]; the FMI status
//! maps to the level (OK: info, Warning: warn, Discard: trace, Error/Fatal: error; fmi2Pending or
//! a number outside the enum: warn, with a note). An FMU calls its logger
//! synchronously on the thread that called into it, so the capture is kept per thread: each
//! closed loop runs on one thread and reads back only what its own instances said.

use std::cell::RefCell;
use std::io::Write;

use log::{Level, LevelFilter, Log, Metadata, Record};

use crate::instance::FMU_MODULE;

thread_local! {
    /// Last warning or error per instance name on this thread.
    static LAST_MESSAGE: RefCell<Vec<(String, String)>> = const { RefCell::new(Vec::new()) };
}

/// Prints FMU messages to stderr as `[level instance] message`.
#[derive(Debug, Clone)]
pub struct FmuLogger {
    level: LevelFilter,
    instances: Vec<String>,
    program: String,
}

impl FmuLogger {
    /// A logger that prints records at `level` or more severe; with a non-empty `instances`,
    /// only FMU messages of those instances are printed.
    pub fn new(level: LevelFilter, instances: Vec<String>) -> Self {
        Self {
            level,
            instances,
            program: env!("CARGO_PKG_NAME").to_owned(),
        }
    }

    /// The name that labels messages not from an FMU (default: `fmi-cosim`).
    pub fn program(mut self, name: &str) -> Self {
        name.clone_into(&mut self.program);
        self
    }

    /// Installs this logger for the process. Every FMU message reaches it (the callback
    /// bypasses the global maximum level), so the capture works at any filter setting.
    pub fn install(self) -> Result<(), log::SetLoggerError> {
        log::set_max_level(self.level.max(LevelFilter::Warn));
        log::set_boxed_logger(Box::new(self))
    }
}

impl Log for FmuLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= self.level
    }

    fn log(&self, record: &Record) {
        let from_fmu = record.module_path() == Some(FMU_MODULE);
        if from_fmu && record.level() <= Level::Warn {
            remember(record.target(), &record.args().to_string());
        }
        if !self.enabled(record.metadata()) {
            return;
        }
        if from_fmu
            && !self.instances.is_empty()
            && !self.instances.iter().any(|i| i == record.target())
        {
            return;
        }
        let level = record.level().as_str().to_ascii_lowercase();
        let source = if from_fmu {
            record.target()
        } else {
            self.program.as_str()
        };
        // A failed write to stderr has nowhere better to go.
        let _ = writeln!(
            std::io::stderr().lock(),
            "[{level} {source}] {}",
            record.args()
        );
    }

    fn flush(&self) {}
}

/// Keeps `message` as the last warning or error of `instance`, as if the FMU had logged it: for
/// what the importer found wrong itself (a NaN derivative of a Model Exchange FMU).
pub(crate) fn remember(instance: &str, message: &str) {
    LAST_MESSAGE.with(|cell| {
        let mut last = cell.borrow_mut();
        match last.iter_mut().find(|(name, _)| name == instance) {
            Some(entry) => message.clone_into(&mut entry.1),
            None => last.push((instance.to_owned(), message.to_owned())),
        }
    });
}

/// Takes the last warning or error that `instance` logged on this thread, if any.
pub fn take_last_message(instance: &str) -> Option<String> {
    LAST_MESSAGE.with(|cell| {
        let mut last = cell.borrow_mut();
        let pos = last.iter().position(|(name, _)| name == instance)?;
        Some(last.swap_remove(pos).1)
    })
}

/// Forgets what instances logged on this thread, before a new run starts.
pub fn clear_messages() {
    LAST_MESSAGE.with(|cell| cell.borrow_mut().clear());
}
