//! SSP 1.0 (System Structure and Parameterization, the Modelica Association's companion standard
//! to FMI): a whole co-simulation system (FMUs, their wiring, parameter sets and the experiment)
//! in one `.ssp` archive that other tools open as it is.
//!
//! [`open`] turns an SSP (an archive, an unpacked folder, or a lone `.ssd`) into a
//! [`Scenario`](crate::scenario::Scenario) and its loaded FMUs, so the master runs it as it runs a
//! TOML scenario; [`write()`] does the reverse for any scenario.
//!
//! # What is read
//! - `SystemStructure.ssd` of the archive, or another SSD of it selected with a fragment
//!   (`system.ssp#variant.ssd`, the URI form SSP uses for variants); root `version` 1.x, and the
//!   `2.0` that OMSimulator writes with the SSP 1.0 elements;
//! - `ssd:Component` of type `application/x-fmu-sharedlibrary` with a relative `source` inside
//!   the package (`resources/X.fmu`), its `ssd:Connectors` checked against the FMU (name, kind
//!   against causality, type);
//! - nested `ssd:System`s, flattened: components get instance names made of the path of element
//!   names joined by `_`, and every connection is followed through system connectors to the
//!   output that drives it;
//! - `ssd:Connection` (direction from the connector kinds, as the standard says), with
//!   `ssc:LinearTransformation` only as the identity and unit conversions only where the units
//!   are the same (by name or by identical `ssd:Units` definitions) or `suppressUnitConversion`;
//!   an input wired only to system connectors with no output behind them (pamsim has no external
//!   inputs) keeps its start value, with a warning;
//! - `ssd:ParameterBindings` on components and systems: inline `ssv:ParameterSet`s and `.ssv`
//!   files, `prefix`, `ssm` parameter mappings (inline or `.ssm`, with linear, integer and
//!   boolean transformations), hierarchical names, and the standard's precedence (a later binding
//!   over an earlier one, a system's over its elements'). A name that matches no variable is
//!   ignored, as SSP 1.0 says, with a warning;
//! - `ssd:DefaultExperiment` (`startTime`, `stopTime`), the fixed communication step from
//!   OMSimulator's `org.openmodelica` annotation (`oms:FixedStepMaster stepSize`), and pamsim's
//!   own annotation (what to record, how often, metrics); `--step` and `--stop` override.
//!
//! Anything with a meaning pamsim cannot honour (signal dictionaries, components that are SSDs or
//! SSPs, Model Exchange, parameter connections, transformations other than the identity on
//! connections, `ssv:Enumeration` and `ssv:Binary` values, unknown SSD elements) is refused with
//! a one-line [`SspProblem`] naming the file and the element. An archive is checked whole when
//! it is opened, before any entry is inflated: SSP's packaging rules (every entry stored or
//! deflated, none encrypted) and the bounds of an FMU archive ([`crate::archive`]: the number
//! of entries, and the size and ratio of each); an entry read later is cut one byte past the size
//! it declares and refused.
//! Geometry, graphical elements,
//! `ssd:Enumerations` and annotations of other tools carry no simulation meaning and are skipped.
//!
//! # What is written
//! `SystemStructure.ssd`, the FMUs under `resources/`, one `.ssv` per parameter set (the
//! scenario's own parameters as `resources/parameters.ssv`, bound by the root system with
//! hierarchical names `component.variable`), and for each extra parameter set a variant SSD
//! `NAME.ssd` that binds `parameters.ssv` and then `resources/NAME.ssv`. Every file validates
//! against the SSP 1.0 schemas.

use std::fmt;

mod flatten;
mod package;
mod read;
mod ssd;
mod write;

pub use read::{Opened, Options, is_ssp, open};
pub use write::{ParameterSet, SCENARIO_SET, Written, write};

/// Namespace of the SSD elements (`ssd:`).
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// Namespace of the common elements (`ssc:`).
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// Namespace of parameter values (`ssv:`).
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// Namespace of parameter mappings (`ssm:`).
pub const NS_SSM: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";
/// Namespace of OMSimulator's annotations (`oms:`), where it keeps the fixed step.
pub const NS_OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// Annotation type of OMSimulator's annotations.
pub const OMS_ANNOTATION: &str = "org.openmodelica";
/// Namespace of pamsim's annotation: what to record and the metrics.
pub const NS_PAMSIM: &str = "urn:pamsim:ssp:1";
/// Annotation type of pamsim's annotation.
pub const PAMSIM_ANNOTATION: &str = "pamsim";
/// The default SSD of an SSP.
pub const DEFAULT_SSD: &str = "SystemStructure.ssd";
/// MIME type of FMU components, the default of `ssd:Component type`.
pub const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// Why an SSP cannot be run or written. `file` is the file inside the package (for example
/// `SystemStructure.ssd` or `resources/plant.ssv`); the package itself is named by
/// [`Error::Ssp`](crate::Error::Ssp).
#[derive(Debug, Clone, PartialEq)]
pub enum SspProblem {
    /// The path does not exist.
    NotFound,
    /// The file is not a readable zip archive.
    NotZip(String),
    /// A file the SSP needs is not in the package.
    Missing {
        /// The file that refers to it (empty for the SSD itself).
        file: String,
        /// What is missing, for example `resources/PamPlant.fmu`.
        entry: String,
    },
    /// A path or URI that points outside the package, or is absolute.
    LeavesPackage {
        /// The file where the path was found (empty for the archive's own entry list).
        file: String,
        /// The path as written.
        path: String,
    },
    /// The XML is not well-formed.
    Xml {
        /// The file.
        file: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// Well-formed XML that is not a valid SSP file.
    Malformed {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// Valid SSP that uses something pamsim does not support.
    Unsupported {
        /// The file.
        file: String,
        /// What it uses.
        what: String,
    },
    /// A connection naming an element or connector that does not exist.
    UnknownConnector {
        /// The file.
        file: String,
        /// The connection, as `start -> end`.
        connection: String,
        /// The end that names nothing.
        end: String,
    },
    /// A parameter value whose type does not fit its variable.
    ParameterType {
        /// The file holding the value.
        file: String,
        /// The parameter name as written.
        parameter: String,
        /// The value's element, for example `ssv:Real`.
        given: &'static str,
        /// The variable, `instance.variable`.
        variable: String,
        /// The variable's type, for example `Integer`.
        kind: &'static str,
    },
    /// A component connector that does not fit its FMU.
    Connector {
        /// The file.
        file: String,
        /// `component.connector`.
        connector: String,
        /// What does not fit.
        reason: String,
    },
    /// An archive that breaks SSP's packaging rules (a compression method other than 0 or 8,
    /// encryption) or the bounds an FMU archive is held to (the number of entries, the size and
    /// ratio of one, an entry that inflates past the size it declares).
    Refused(String),
    /// No value for a setting of the run (the step or the stop time).
    Experiment(String),
    /// Reading or writing failed.
    Io(String),
}

impl fmt::Display for SspProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = |file: &str| {
            if file.is_empty() {
                String::new()
            } else {
                format!("{file}: ")
            }
        };
        match self {
            SspProblem::NotFound => write!(f, "no such file or folder"),
            SspProblem::NotZip(why) => {
                write!(f, "not an SSP archive (not a readable zip file: {why})")
            }
            SspProblem::Missing { file, entry } => {
                write!(f, "{}no {entry} in the package", at(file))
            }
            SspProblem::LeavesPackage { file, path } => {
                write!(
                    f,
                    "{}the path \"{path}\" leaves the package (only relative paths inside it are allowed)",
                    at(file)
                )
            }
            SspProblem::Xml { file, message } => {
                write!(f, "{file}: not well-formed XML: {message}")
            }
            SspProblem::Malformed { file, message } => write!(f, "{file}: {message}"),
            SspProblem::Unsupported { file, what } => {
                write!(f, "{file}: {what} is not supported by pamsim")
            }
            SspProblem::UnknownConnector {
                file,
                connection,
                end,
            } => {
                write!(f, "{file}: connection {connection}: {end}")
            }
            SspProblem::ParameterType {
                file,
                parameter,
                given,
                variable,
                kind,
            } => {
                write!(
                    f,
                    "{file}: parameter \"{parameter}\" is an {given}, but {variable} is of type {kind}"
                )
            }
            SspProblem::Connector {
                file,
                connector,
                reason,
            } => write!(f, "{file}: connector {connector}: {reason}"),
            SspProblem::Refused(why) => write!(f, "refused: {why}"),
            SspProblem::Experiment(what) => write!(f, "{what}"),
            SspProblem::Io(why) => write!(f, "{why}"),
        }
    }
}
