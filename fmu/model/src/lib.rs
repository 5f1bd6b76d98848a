//! Model math of the PAM: the three-element plant and its exact integrator, and the reference
//! trajectory. Pure Rust, no FFI; the FMU crates wrap it.
//!
//! ```
//! use pam_model::{Plant, PlantParams, Reference};
//!
//! let params = PlantParams { load: 2.5, ..PlantParams::default() };
//! params.validate()?;
//! // At rest at the bottom of the reference, held by its static pressure.
//! let mut plant = Plant::new(params, 0.0, 0.0);
//! let (y_ref, _, _) = Reference::default().eval(0.0);
//! assert_eq!(plant.y(), y_ref);
//! // 100 kPa held for 10 ms contracts the muscle on the inflation branch below p0.
//! for _ in 0..100 {
//!     plant.step(100e3, 0.0, 1e-4);
//! }
//! assert!(plant.y() > 0.0 && plant.v() > 0.0);
//! assert_eq!(plant.subsystem(), 2);
//! # Ok::<(), pam_model::ParamError>(())
//! ```

#![forbid(unsafe_code)]

mod linalg;
pub mod plant;
pub mod reference;
pub mod sensor;

pub use plant::{
    DampingRule, ParamError, Plant, PlantParams, PlantState, TooStiff, damping_branch,
};
pub use reference::Reference;
pub use sensor::{Sensor, SensorParams};
