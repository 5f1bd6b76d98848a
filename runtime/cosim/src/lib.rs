//! fmi-cosim: a general FMI 2.0 and 3.0 co-simulation library. It knows FMI and nothing of any
//! model.
//!
//! It loads any FMI 2.0 or FMI 3.0 co-simulation FMU ([`loader`]: the archive is checked and
//! extracted within documented bounds before any library is opened), creates instances with its
//! own callbacks ([`instance`], [`instance3`]), integrates FMI 2.0 Model Exchange FMUs between
//! communication points so that they step like co-simulation ones ([`me`]), all driven through
//! one [`component::Component`] trait, wires instances as a TOML scenario or an SSP 1.0 system says ([`scenario`], [`ssp`]), steps them at a fixed
//! communication step ([`master`]), records to CSV or memory ([`record`]), shows what the FMUs
//! log ([`logging`]) and describes an FMU ([`info`]). Every error is one line that names the file
//! ([`error`]).
//!
//! ```no_run
//! use std::path::Path;
//! use fmi_cosim::{master::{System, load_fmus}, record::NoRecorder, scenario::Scenario};
//!
//! let path = Path::new("examples/paper.toml");
//! let scenario = Scenario::from_file(path)?;
//! let fmus = load_fmus(&scenario)?;
//! let system = System::build(&scenario, path, fmus.as_slice())?;
//! let summary = system.run(&mut NoRecorder)?;
//! for m in &summary.metrics {
//!     println!("{}: max {:.3e}, RMS {:.3e}", m.name, m.max, m.rms);
//! }
//! # Ok::<(), fmi_cosim::Error>(())
//! ```

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod archive;
pub mod component;
pub mod error;
pub mod info;
pub mod instance;
pub mod instance3;
pub mod loader;
pub mod loader3;
pub mod logging;
pub mod master;
pub mod me;
pub mod record;
pub mod scenario;
pub mod ssp;

pub use error::Error;
