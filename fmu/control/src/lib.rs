//! Controllers for the PAM: the switched T-S fuzzy model, PDC gains by LMIs (Clarabel SDP), the
//! T-S control law, the nonlinear disturbance observer (NDOTS) and the paper's PID.
//!
//! Every equation follows the project's reading of the paper, `docs/paper-reading.md`. Pure Rust math: no FFI, no FMI.

#![forbid(unsafe_code)]

pub mod fuzzy;
pub mod law;
pub mod lmi;
pub mod paper;
pub mod pid;

pub use clarabel::solver::SolverStatus;
pub use fuzzy::{
    FRange, FuzzyDesign, FuzzySubsystem, Memberships, RangeOverride, Scheduling, Subsystem,
    SubsystemModel,
};
pub use law::{DisturbanceObserver, GainDesign, Inversion, LawOutput, ReferenceSample, TsLaw};
pub use lmi::{
    SubsystemGains, VertexCheck, check_vertices, synthesize, synthesize_all, synthesize_theorem1,
};
pub use pid::{Pid, PidGains, PidOutput};

use std::fmt;

/// Why a controller could not be designed.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// The controller's plant model is invalid (the model crate's reason).
    InvalidModel(String),
    /// A design parameter is out of range.
    InvalidDesign {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The f range of a subsystem is empty or not finite (e.g. a constant reference).
    DegenerateRange {
        /// Subsystem number 1-4.
        subsystem: i32,
        /// Lower end.
        f_min: f64,
        /// Upper end.
        f_max: f64,
    },
    /// The f range reaches zero or below: the law would divide by a non-positive gain.
    NonPositivePremise {
        /// Subsystem number 1-4.
        subsystem: i32,
        /// Lower end of the range.
        f_min: f64,
    },
    /// The subsystem's matrices are not finite.
    NonFiniteModel {
        /// Subsystem number 1-4.
        subsystem: i32,
    },
    /// Clarabel rejected the problem data or settings.
    SolverSetup {
        /// Subsystem number 1-4.
        subsystem: i32,
        /// Clarabel's message.
        reason: String,
    },
    /// Clarabel ended without an optimal solution (infeasible, iteration limit, ...).
    SynthesisFailed {
        /// Subsystem number 1-4.
        subsystem: i32,
        /// The solver's final status.
        status: SolverStatus,
    },
    /// The solved `Q` is not positive definite.
    SingularLyapunov {
        /// Subsystem number 1-4.
        subsystem: i32,
    },
    /// The gains fail inequality (40) at a vertex.
    LyapunovCheck {
        /// Subsystem number 1-4.
        subsystem: i32,
        /// Largest eigenvalue of the Lyapunov expression (must be negative).
        max_eigenvalue: f64,
    },
    /// The observer's forward-Euler step diverges: `|1 - c2 h| >= 1`.
    UnstableObserver {
        /// Observer gain [1/s].
        c2: f64,
        /// Step \[s\].
        step: f64,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::InvalidModel(reason) => write!(f, "invalid controller model: {reason}"),
            ControlError::InvalidDesign { name, value } => {
                write!(f, "invalid design parameter {name} = {value}")
            }
            ControlError::DegenerateRange {
                subsystem,
                f_min,
                f_max,
            } => write!(
                f,
                "subsystem {subsystem}: f range [{f_min:e}, {f_max:e}] is empty; \
                 give a moving reference or override f_min/f_max"
            ),
            ControlError::NonPositivePremise { subsystem, f_min } => write!(
                f,
                "subsystem {subsystem}: f range starts at {f_min:e} <= 0, the law cannot invert it"
            ),
            ControlError::NonFiniteModel { subsystem } => {
                write!(f, "subsystem {subsystem}: model matrices are not finite")
            }
            ControlError::SolverSetup { subsystem, reason } => {
                write!(
                    f,
                    "subsystem {subsystem}: LMI solver setup failed: {reason}"
                )
            }
            ControlError::SynthesisFailed { subsystem, status } => write!(
                f,
                "subsystem {subsystem}: LMI synthesis failed, solver status {status:?}"
            ),
            ControlError::SingularLyapunov { subsystem } => {
                write!(
                    f,
                    "subsystem {subsystem}: solved Q is not positive definite"
                )
            }
            ControlError::LyapunovCheck {
                subsystem,
                max_eigenvalue,
            } => write!(
                f,
                "subsystem {subsystem}: gains violate inequality (40), largest eigenvalue \
                 {max_eigenvalue:e} >= 0"
            ),
            ControlError::UnstableObserver { c2, step } => write!(
                f,
                "observer gain c2 = {c2} 1/s with step {step} s: the forward-Euler observer error \
                 d_tilde(n+1) = (1 - c2 h) d_tilde(n) grows unless c2 h < 2 (here {}); lower c2 or \
                 the communication step",
                c2 * step
            ),
        }
    }
}

impl std::error::Error for ControlError {}
