//! Test support for loading packed FMUs the way a foreign importer does: unzip the `.fmu`, read
//! its `modelDescription.xml`, `dlopen` the binary and call the fmi2 functions through C function
//! pointers, with a C logger that records every message per instance.
//!
//! The suites in `tests/` use it to attack the six FMUs of the project in `target/fmu` (run
//! `cargo run --release -p fmu-pack` first; a missing FMU, or one packed before the last change
//! of the FMU sources, fails the suites): API misuse, panic containment, concurrency, lifetime,
//! random call sequences and determinism. The FMI 3.0 FMUs of `target/fmu3` are loaded through
//! [`fmi3`], FMI 3.0's importer, by the `fmi3` suite.

#![deny(clippy::undocumented_unsafe_blocks)]

mod capture;
mod closed_loop;
mod description;
pub mod fmi3;
mod importer;
mod rng;

pub use capture::{Capture, Message};
pub use closed_loop::{Loop, Trajectory, is_controller};
pub use description::{Causality, Description, ScalarVariable, VarType, Variability};
pub use importer::{
    Api, Fmu, Instance, LoadError, PACKED, PLATFORM, State, built_library, fmu_dir, is_failure,
    pack_fmu, packed_fmus, resident_bytes, target_dir,
};
pub use rng::Rng;

pub use fmi_sys::fmi2 as sys;

/// `fmi2OK`.
pub const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
/// `fmi2Warning`.
pub const WARNING: sys::fmi2Status = sys::fmi2Status_fmi2Warning;
/// `fmi2Discard`.
pub const DISCARD: sys::fmi2Status = sys::fmi2Status_fmi2Discard;
/// `fmi2Error`.
pub const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
/// `fmi2Fatal`.
pub const FATAL: sys::fmi2Status = sys::fmi2Status_fmi2Fatal;

/// Whether the random call sequences run on the FMU `model_identifier`: every FMU, unless
/// `FMU_CONFORMANCE_ONLY` names some, separated by commas (for long runs by hand, one FMU per
/// process). The other FMUs are still loaded, for the foreign states they hand over.
pub fn sequences_run_on(model_identifier: &str) -> bool {
    std::env::var("FMU_CONFORMANCE_ONLY").map_or(true, |only| {
        only.split(',').any(|id| id.trim() == model_identifier)
    })
}

/// The name of a status, for assertion messages.
pub fn status_name(status: sys::fmi2Status) -> &'static str {
    match status {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        sys::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "not an fmi2Status",
    }
}
