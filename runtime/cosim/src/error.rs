//! Typed errors of the runtime: each renders as one line that names the file and the problem.

use crate::loader::one_line;
use std::path::{Path, PathBuf};

/// `path` for a one-line message: control characters (a newline or an escape in a file name
/// given on the command line) are written as Rust escapes (`\n`, `\u{1b}`), the rest as it is.
pub fn shown(path: &Path) -> String {
    let text = path.to_string_lossy();
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// The name of `interface` in messages.
pub fn interface_name(interface: crate::instance::Interface) -> &'static str {
    match interface {
        crate::instance::Interface::CoSimulation => "co-simulation (<CoSimulation>)",
        crate::instance::Interface::ModelExchange => "Model Exchange (<ModelExchange>)",
    }
}

/// Why an `.fmu` (archive or unpacked folder) cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FmuProblem {
    /// The path does not exist.
    #[error("no such file or folder")]
    NotFound,
    /// The file is not a readable zip archive.
    #[error("not an FMU archive (not a readable zip file: {0})")]
    NotZip(String),
    /// The archive or folder has no `modelDescription.xml` at its root.
    #[error("no modelDescription.xml at the top level")]
    NoModelDescription,
    /// `modelDescription.xml` is not well-formed or misses required content.
    #[error("invalid modelDescription.xml: {0}")]
    BadModelDescription(String),
    /// The model description declares an FMI version other than 2.0 and 3.0.
    #[error("fmiVersion is \"{0}\", not FMI 2.0 or 3.0")]
    UnsupportedVersion(String),
    /// An FMI 3.0 FMU whose outputs depend on its inputs at the same instant but that has no
    /// Event Mode, where alone FMI 3.0 lets an importer get after a set.
    #[error(
        "outputs depend directly on inputs (ModelStructure), but without hasEventMode=\"true\" \
         FMI 3.0 allows no get after a set at one communication point"
    )]
    FeedthroughWithoutEventMode,
    /// The model description has no interface this library imports: no `<CoSimulation>`, and
    /// for FMI 2.0 no `<ModelExchange>` either.
    #[error(
        "the FMU has no co-simulation interface (no <CoSimulation> element) and no FMI 2.0 Model Exchange interface"
    )]
    NoCoSimulation,
    /// An interface the FMU does not declare was asked for.
    #[error("the FMU has no {} interface", interface_name(*.0))]
    NoInterface(crate::instance::Interface),
    /// No binary for the platform this runtime runs on.
    #[error(
        "no binary for this platform: expected binaries/{platform}/{file}, the FMU has {available}"
    )]
    NoBinary {
        /// FMI platform folder of this machine, e.g. `linux64`.
        platform: String,
        /// Expected library file name.
        file: String,
        /// What the FMU carries instead, e.g. `binaries/win64`, or `no binaries`.
        available: String,
    },
    /// The platform binary exists but the dynamic loader refused it.
    #[error("cannot load binaries/{platform}/{file}: {reason}")]
    Load {
        /// FMI platform folder.
        platform: String,
        /// Library file name.
        file: String,
        /// The dynamic loader's message.
        reason: String,
    },
    /// The binary lacks a function of the FMI 2.0 or 3.0 API that every co-simulation FMU
    /// must export.
    #[error("the binary does not export {0}")]
    MissingFunction(&'static str),
    /// An instantiate function returned NULL (or a query right after it failed).
    #[error("{call} of instance '{instance}' failed{message}")]
    Instantiate {
        /// The function called.
        call: &'static str,
        /// The instance name.
        instance: String,
        /// `": "` and what the FMU logged for it, or nothing.
        message: String,
    },
    /// The archive or folder breaks a rule of extraction: a name that leaves the folder, a
    /// symbolic link or other non-regular file, or a size past the limits of [`crate::archive`].
    #[error("refused: {0}")]
    Refused(String),
    /// Reading or extracting the FMU failed.
    #[error("{0}")]
    Io(String),
}

/// Why a scenario is malformed or does not fit its FMUs.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioProblem {
    /// TOML syntax error or a missing/unknown key.
    #[error("malformed scenario: {0}")]
    Syntax(String),
    /// `step` is zero, negative or not finite.
    #[error("step must be positive and finite, got {0}")]
    NonPositiveStep(f64),
    /// Start or stop time not finite or stop before start.
    #[error("need finite start < stop, got start = {start}, stop = {stop}")]
    BadInterval {
        /// Start time \[s\].
        start: f64,
        /// Stop time \[s\].
        stop: f64,
    },
    /// `stop - start` is not a whole number of steps.
    #[error("stop - start = {span} s is not a whole number of steps of {step} s")]
    NotWholeSteps {
        /// Simulated span \[s\].
        span: f64,
        /// Communication step \[s\].
        step: f64,
    },
    /// `record_every` is zero.
    #[error("record_every must be at least 1")]
    ZeroRecordEvery,
    /// A component name that is empty, repeated or has characters other than letters, digits and `_`.
    #[error("component name '{0}' must be unique and made of letters, digits and '_'")]
    BadComponentName(String),
    /// A reference `instance.variable` without the dot.
    #[error("'{0}' is not of the form instance.variable")]
    BadReference(String),
    /// A reference to a component the scenario does not declare.
    #[error("'{reference}': no component named '{component}'")]
    UnknownComponent {
        /// The reference as written.
        reference: String,
        /// The component name in it.
        component: String,
    },
    /// A variable the FMU's model description does not declare.
    #[error("'{reference}': {fmu} has no variable '{variable}'")]
    UnknownVariable {
        /// The reference as written.
        reference: String,
        /// The FMU file name.
        fmu: String,
        /// The variable name.
        variable: String,
    },
    /// A connection between variables of different types.
    #[error("connection {from} -> {to}: type mismatch, {from_type} output to {to_type} input")]
    TypeMismatch {
        /// Source reference.
        from: String,
        /// Source type.
        from_type: &'static str,
        /// Destination reference.
        to: String,
        /// Destination type.
        to_type: &'static str,
    },
    /// A connection end with the wrong causality.
    #[error(
        "connection {from} -> {to}: {reference} has causality {causality}, expected {expected}"
    )]
    Causality {
        /// Source reference.
        from: String,
        /// Destination reference.
        to: String,
        /// The offending end.
        reference: String,
        /// Its causality.
        causality: String,
        /// What a connection needs at that end.
        expected: &'static str,
    },
    /// An input fed by two connections.
    #[error("input {0} is connected twice")]
    InputConnectedTwice(String),
    /// A type of variable that connections and recording do not carry.
    #[error("{reference}: {kind} variables cannot be connected or recorded")]
    UnsupportedType {
        /// The reference.
        reference: String,
        /// Its type.
        kind: &'static str,
    },
    /// A parameter value of the wrong TOML type, or a variable that cannot be set.
    #[error("parameter {reference}: {reason}")]
    BadParameter {
        /// `instance.variable`.
        reference: String,
        /// Why it cannot be set.
        reason: String,
    },
    /// Two instances of an FMU that allows one per process.
    #[error("{0} declares canBeInstantiatedOnlyOncePerProcess: it cannot serve two components")]
    OncePerProcess(String),
    /// An interface or integration setting that does not fit the component's FMU.
    #[error("component '{component}': {reason}")]
    Interface {
        /// The component's name.
        component: String,
        /// What does not fit.
        reason: String,
    },
    /// Components whose outputs depend on each other's inputs in a cycle.
    #[error("algebraic loop through direct feedthrough: {0}")]
    AlgebraicLoop(String),
    /// A metric whose start time lies outside the run.
    #[error("metric '{name}': from = {from} s lies outside [start, stop]")]
    MetricFrom {
        /// Metric name.
        name: String,
        /// Its start time \[s\].
        from: f64,
    },
}

/// Every error the runtime reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An `.fmu` that cannot be used.
    #[error("{}: {}", shown(path), one_line(&problem.to_string()))]
    Fmu {
        /// The FMU path as given.
        path: PathBuf,
        /// What is wrong with it.
        problem: FmuProblem,
    },
    /// A scenario that is malformed or does not fit its FMUs.
    #[error("{}: {}", shown(path), one_line(&problem.to_string()))]
    Scenario {
        /// The scenario file (or `<built-in>`).
        path: PathBuf,
        /// What is wrong with it (boxed: it is the largest variant).
        problem: Box<ScenarioProblem>,
    },
    /// An SSP (archive, folder or `.ssd`) that is malformed or uses what pamsim does not support.
    #[error("{}: {}", shown(path), one_line(&problem.to_string()))]
    Ssp {
        /// The SSP as given.
        path: PathBuf,
        /// What is wrong with it (boxed, as for scenarios).
        problem: Box<crate::ssp::SspProblem>,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", shown(path))]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An FMU call failed or returned an unexpected status during a run.
    #[error("{instance}: {call} returned {status} at t = {time} s: {message}")]
    Simulation {
        /// Instance name.
        instance: String,
        /// The fmi2 function.
        call: &'static str,
        /// The returned status (Discard, Error, Fatal, Pending).
        status: String,
        /// Communication point of the failing call \[s\].
        time: f64,
        /// What the FMU logged for it, or a note that it logged nothing.
        message: String,
    },
}

impl Error {
    /// Builds an [`Error::Fmu`].
    pub fn fmu(path: impl Into<PathBuf>, problem: FmuProblem) -> Self {
        Error::Fmu {
            path: path.into(),
            problem,
        }
    }

    /// Builds an [`Error::Scenario`].
    pub fn scenario(path: impl Into<PathBuf>, problem: ScenarioProblem) -> Self {
        Error::Scenario {
            path: path.into(),
            problem: Box::new(problem),
        }
    }

    /// Builds an [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// Process exit code: 1 for a failed simulation, 2 for bad input.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Simulation { .. } => 1,
            _ => 2,
        }
    }
}
