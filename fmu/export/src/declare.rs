//! `variables!`: each variable of a model declared once, and [`table`], which joins declarations.
//!
//! A declaration lists variables in value-reference order. Each line states the name, the type,
//! the causality (with the start value where one is needed), the rest of the attributes as the
//! `const` builder calls of [`Variable`](crate::Variable), the description and, for a variable
//! that belongs to a field of a model struct, the path of that field. From it come:
//!
//! - `mod vr`: one `u32` constant per variable, named exactly as the variable, counted from the
//!   declaration's first value reference (the next declaration starts at `first + ROWS.len()`);
//! - the rows of the variable table (a `const` array of [`Variable`](crate::Variable)), from which
//!   the layer derives the model description, the start values and every check at the boundary;
//! - a reader: a function that builds the model struct from a [`Values`](crate::Values) store,
//!   starting from the declared default value of the struct and overwriting each bound field.
//!   The start value of a bound parameter is the field's value in that default, so a default
//!   such as Table I's `PlantParams::NOMINAL` is written once, in the model crate.
//!
//! The layer serialises every variable value in an FMU state, so a model re-reads its parameters
//! from the restored values ([`Model::restore`](crate::Model::restore)) instead of saving them.
//!
//! ```
//! mod model {
//!     #[derive(Clone, Copy, Debug, PartialEq)]
//!     pub struct Gain { pub k: f64, pub limit: f64 }
//!     pub const NOMINAL: Gain = Gain { k: 2.0, limit: 10.0 };
//! }
//! fmi2_export::variables! {
//!     /// The variables of a gain block.
//!     pub const ROWS, mod vr, from 0;
//!     read pub fn gain -> model::Gain = model::NOMINAL;
//!     u: Real input(0.0), "Input";
//!     y: Real output().depends_on(&[vr::u]), "Output k u";
//!     k: Real parameter().unit("1"), "Gain" => k;
//!     limit: Real parameter().min(0.0), "Largest |y|" => limit;
//! }
//! let values = fmi2_export::Values::from_table(&ROWS);
//! assert_eq!((vr::u, vr::y, vr::k, vr::limit, ROWS.len()), (0, 1, 2, 3, 4));
//! assert_eq!(ROWS[2].start, fmi2_export::Start::Real(2.0));
//! assert_eq!(gain(&values), model::NOMINAL);
//! ```
//!
//! The same declaration is meant to carry what FMI 3.0 and Model Exchange need later (for
//! example a `derivative` builder call on a state's derivative); the model description of each
//! standard is derived from the generated rows, never from a second list.

/// Declares variables once; see the documentation of this module (`declare`) for what it generates.
///
/// Each line is `name: Type causality(start?) .builder()..., "description" (=> field.path)?;`
/// with `Type` one of `Real`, `Integer`, `Boolean` and `causality` one of the builder methods
/// `input`, `output`, `parameter`, `calculated_parameter`. A bound `parameter()` takes its start
/// value from the reader's default. The `read` line may be left out when no variable is bound.
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis const $rows:ident, mod $vr:ident, from $first:expr;
        $( $name:ident : $($line:tt)* )?
    ) => {
        $crate::variables! {
            $(#[$meta])*
            $vis const $rows, mod $vr, from $first;
            read fn __no_bound_field -> () = ();
            $( $name : $($line)* )?
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis const $rows:ident, mod $vr:ident, from $first:expr;
        read $read_vis:vis fn $read:ident -> $target:ty = $default:expr;
        $(
            $name:ident : $ty:ident $role:ident ( $($start:expr)? ) $( . $method:ident ( $($arg:expr),* ) )*,
            $description:literal $( => $($field:ident).+ )?;
        )*
    ) => {
        /// Value references, one per variable of the declaration, named as the variable.
        #[allow(non_upper_case_globals, unused_imports, dead_code, clippy::all)]
        pub mod $vr {
            use super::*;
            #[allow(non_camel_case_types)]
            #[repr(u32)]
            enum __Order { $($name,)* __End }
            const __FIRST: u32 = $first;
            $(
                #[doc = $description]
                pub const $name: u32 = __FIRST + __Order::$name as u32;
            )*
            /// Number of variables in the declaration (outside, `ROWS.len()`).
            pub(super) const __LEN: usize = __Order::__End as usize;
        }

        $(#[$meta])*
        $vis const $rows: [$crate::Variable; $vr::__LEN] = [
            $(
                $crate::__variable_row!(
                    $vr::$name, $name, $ty, $description, $default, $role ($($start)?) [$($($field).+)?]
                ) $( . $method ( $($arg),* ) )*
            ),*
        ];

        /// The model struct of the bound variables: the declared default with each bound field read
        /// from `values`.
        #[allow(dead_code, unused_mut, clippy::let_unit_value)]
        $read_vis fn $read(values: &$crate::Values) -> $target {
            let mut read: $target = $default;
            $( $( read.$($field).+ = $crate::__variable_get!($ty, values, $vr::$name); )? )*
            read
        }
    };
}

/// One row of [`variables!`]: the constructor of the type and the causality with its start value.
#[doc(hidden)]
#[macro_export]
macro_rules! __variable_row {
    ($vr:expr, $name:ident, $ty:ident, $d:literal, $default:expr, parameter () [$($field:ident).+]) => {
        $crate::__variable_new!($ty, $vr, $name, $d).parameter($crate::Start::$ty($default.$($field).+))
    };
    ($vr:expr, $name:ident, $ty:ident, $d:literal, $default:expr, $role:ident ($start:expr) [$($f:tt)*]) => {
        $crate::__variable_new!($ty, $vr, $name, $d).$role($crate::Start::$ty($start))
    };
    ($vr:expr, $name:ident, $ty:ident, $d:literal, $default:expr, $role:ident () [$($f:tt)*]) => {
        $crate::__variable_new!($ty, $vr, $name, $d).$role()
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variable_new {
    (Real, $vr:expr, $name:ident, $d:literal) => {
        $crate::Variable::real($vr, stringify!($name), $d)
    };
    (Integer, $vr:expr, $name:ident, $d:literal) => {
        $crate::Variable::integer($vr, stringify!($name), $d)
    };
    (Boolean, $vr:expr, $name:ident, $d:literal) => {
        $crate::Variable::boolean($vr, stringify!($name), $d)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variable_get {
    (Real, $values:ident, $vr:expr) => {
        $values.real($vr)
    };
    (Integer, $values:ident, $vr:expr) => {
        $values.integer($vr)
    };
    (Boolean, $values:ident, $vr:expr) => {
        $values.boolean($vr)
    };
}

use crate::Variable;

/// Joins declarations into one table of `N` rows. Evaluated at compile time, so a wrong `N` or
/// a value reference that is not its row's position fails the build:
///
/// ```compile_fail
/// use fmi2_export::Variable;
/// const T: [Variable; 1] = fmi2_export::table(&[&[Variable::real(1, "x", "")]]);
/// ```
pub const fn table<const N: usize>(parts: &[&[Variable]]) -> [Variable; N] {
    let mut rows = [Variable::real(0, "", ""); N];
    let mut n = 0;
    let mut p = 0;
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            assert!(
                parts[p][i].vr as usize == n,
                "a value reference is not its row's position"
            );
            rows[n] = parts[p][i];
            n += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(n == N, "the parts are shorter than the table");
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_keeps_the_order_of_its_parts() {
        let rows: [Variable; 3] = table(&[
            &[Variable::real(0, "a", "")],
            &[],
            &[Variable::real(1, "b", ""), Variable::real(2, "c", "")],
        ]);
        let names: Vec<_> = rows.iter().map(|v| v.name).collect();
        assert_eq!(names, ["a", "b", "c"]);
    }
}
