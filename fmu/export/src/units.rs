//! SI unit definitions for the model description's `UnitDefinitions`.

/// A unit as the exponents of the SI base units (FMI 2.0 `BaseUnit`), with factor 1 and offset 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unit {
    /// Unit name as used by variables.
    pub name: &'static str,
    /// Exponent of kilogram.
    pub kg: i8,
    /// Exponent of metre.
    pub m: i8,
    /// Exponent of second.
    pub s: i8,
}

const fn u(name: &'static str, kg: i8, m: i8, s: i8) -> Unit {
    Unit { name, kg, m, s }
}

/// The units known to every model; a model adds its own through `ModelInfo::extra_units`.
pub const SI_UNITS: &[Unit] = &[
    u("s", 0, 0, 1),
    u("Hz", 0, 0, -1),
    u("1/s", 0, 0, -1),
    u("1/s2", 0, 0, -2),
    u("kg", 1, 0, 0),
    u("m", 0, 1, 0),
    u("m/s", 0, 1, -1),
    u("m/s2", 0, 1, -2),
    u("N", 1, 1, -2),
    u("Pa", 1, -1, -2),
    u("m2", 0, 2, 0),
    u("N/Pa", 0, 2, 0),
    u("N/m", 1, 0, -2),
    u("N.s/m", 1, 0, -1),
    u("N/(m.Pa)", 0, 1, 0),
    u("N.s/(m.Pa)", 0, 1, 1),
    u("Pa/s", 1, -1, -3),
    u("Pa/m", 1, -2, -2),
    u("Pa.s/m", 1, -2, -1),
    u("Pa/(m.s)", 1, -2, -3),
    u("m2/kg", -1, 2, 0),
];
