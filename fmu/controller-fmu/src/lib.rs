//! What the controller FMUs share, declared once: the five inputs and the block of the
//! controller's plant model that all three declare (so that a master swaps controllers by file
//! name only) and, in [`ts`], the variables, design and outputs of the T-S fuzzy controller that
//! TsController and NdotsController build on.
//!
//! The controllers are co-simulation FMUs only: sampled-data laws, evaluated at communication
//! points with the command held between them, so they have no Model Exchange interface.
//!
//! A plain library: each FMU crate exports its own fmi2 functions with `fmi2_export::export_fmu!`.

#![forbid(unsafe_code)]

pub use fmi2_export;
pub use pam_control::ReferenceSample;
pub use pam_model::PlantParams;

pub mod ts;

/// What a controller is given at a communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// The reference sample `x_r, x_r', x_r''`.
    pub reference: ReferenceSample,
    /// Measured contraction x1 \[m\].
    pub y: f64,
    /// Measured velocity x2 [m/s].
    pub v: f64,
}

impl Inputs {
    /// Every input at its start value, 0.
    pub const ZERO: Inputs = Inputs {
        reference: ReferenceSample {
            y: 0.0,
            v: 0.0,
            a: 0.0,
        },
        y: 0.0,
        v: 0.0,
    };
}

/// The inputs, value references 0 to 4 of every controller.
pub mod inputs {
    use super::Inputs;

    fmi2_export::variables! {
        /// The inputs from the reference and the plant.
        pub const ROWS, mod vr, from 0;
        read pub fn inputs -> Inputs = Inputs::ZERO;
        y_ref: Real input(0.0).unit("m"), "Reference contraction x_r" => reference.y;
        v_ref: Real input(0.0).unit("m/s"), "Reference velocity x_r'" => reference.v;
        a_ref: Real input(0.0).unit("m/s2"), "Reference acceleration x_r'' (used by the T-S laws, not by the PID)"
            => reference.a;
        y: Real input(0.0).unit("m"), "Measured contraction x1" => y;
        v: Real input(0.0).unit("m/s"), "Measured contraction velocity x2" => v;
    }
}

/// Value references of the inputs, the first rows of every controller's table.
pub use inputs::vr;

/// Declares the block of the controller's plant model from value reference `$first` on: the 14
/// coefficients F0 ... g and the command limits p_min, p_max, bound to the fields of
/// [`PlantParams`] and starting from [`PlantParams::NOMINAL`]. Each controller invokes it once, in
/// a module of its own, where it generates `vr`, `ROWS` and `fn plant(&Values) -> PlantParams`.
#[macro_export]
macro_rules! plant_block {
    ($first:expr) => {
        $crate::fmi2_export::variables! {
            /// The controller's plant model.
            pub const ROWS, mod vr, from $first;
            read pub fn plant -> $crate::PlantParams = $crate::PlantParams::NOMINAL;
            F0: Real parameter().unit("N"), "Controller's model: force at zero pressure (eq 5)" => f0;
            F1: Real parameter().unit("N/Pa").min(0.0), "Controller's model: force per pressure (eq 5)" => f1;
            K10: Real parameter().unit("N/m"), "Controller's model: spring offset for p > p0 (eq 6)" => k10;
            K11: Real parameter().unit("N/(m.Pa)"), "Controller's model: spring slope for p > p0 (eq 6)" => k11;
            K20: Real parameter().unit("N/m"), "Controller's model: spring offset for p <= p0 (eq 7)" => k20;
            K21: Real parameter().unit("N/(m.Pa)"), "Controller's model: spring slope for p <= p0 (eq 7)" => k21;
            B10: Real parameter().unit("N.s/m"), "Controller's model: damping offset while inflating (eq 3)" => b10;
            B11: Real parameter().unit("N.s/(m.Pa)"), "Controller's model: damping slope while inflating (eq 3)"
                => b11;
            B20: Real parameter().unit("N.s/m"), "Controller's model: damping offset while deflating (eq 4)" => b20;
            B21: Real parameter().unit("N.s/(m.Pa)"), "Controller's model: damping slope while deflating (eq 4)"
                => b21;
            p0: Real parameter().unit("Pa").min(0.0), "Controller's model: critical pressure of the spring switch"
                => p0;
            m0: Real parameter().unit("kg").min(0.0), "Controller's model: fixture mass (M = m0 + load)" => m0;
            load: Real parameter().unit("kg").min(0.0), "Load mass the controller believes" => load;
            g: Real parameter().unit("m/s2"), "Gravitational acceleration" => g;
            p_min: Real parameter().unit("Pa").min(0.0), "Lowest pressure command" => p_min;
            p_max: Real parameter().unit("Pa").min(0.0), "Highest pressure command" => p_max;
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_export::{Values, table};

    mod block {
        plant_block!(3);
    }

    #[test]
    fn plant_block_starts_are_the_nominal_plant_at_any_offset() {
        let values = Values::from_table(&table::<{ 3 + block::ROWS.len() }>(&[
            &inputs::ROWS[..3],
            &block::ROWS,
        ]));
        assert_eq!(block::plant(&values), PlantParams::NOMINAL);
        assert_eq!((block::vr::F0, block::vr::p_max), (3, 18));
    }

    #[test]
    fn inputs_start_at_zero() {
        assert_eq!(
            inputs::inputs(&Values::from_table(&inputs::ROWS)),
            Inputs::ZERO
        );
    }
}
