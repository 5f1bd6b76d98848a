//! pamsim: the study of the PAM paper's controllers on the general co-simulation library
//! [`fmi_cosim`]: the comparison of PID, TS and NDOTS ([`compare`]), its figures ([`plot`]), the
//! benchmark ([`bench`](mod@bench)) and the Monte Carlo sweeps ([`sweep`]).
//!
//! ```no_run
//! use std::path::Path;
//! use fmi_cosim::{master::{System, load_fmus}, record::NoRecorder, scenario::Scenario};
//!
//! let dir = Path::new("target/fmu");
//! let origin = Path::new("<built-in scenario>");
//! let scenario = Scenario::parse(pamsim::compare::BUILT_IN, origin, dir)?;
//! let fmus = load_fmus(&scenario)?;
//! let system = System::build(&scenario, origin, fmus.as_slice())?;
//! let summary = system.run(&mut NoRecorder)?;
//! for m in &summary.metrics {
//!     println!("{}: max {:.3} mm, RMS {:.3} mm", m.name, m.max * 1e3, m.rms * 1e3);
//! }
//! # Ok::<(), fmi_cosim::Error>(())
//! ```

#![forbid(unsafe_code)]

pub mod bench;
pub mod compare;
pub mod plot;
pub mod sweep;

pub use fmi_cosim::Error;
