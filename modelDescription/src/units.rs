//! The SI units the project's FMUs use, by name, so a variable names its unit once and
//! the `<UnitDefinitions>` of a table follow from the names its variables use.

use crate::types::{BaseUnit, UnitDefinition};

/// `(name, [kg, m, s, K, rad] exponents)` of every unit [`si_unit`] knows.
const UNITS: &[(&str, [i32; 5])] = &[
    ("s", [0, 0, 1, 0, 0]),
    ("1/s", [0, 0, -1, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0]),
    ("rad/s", [0, 0, -1, 0, 1]),
    ("m", [0, 1, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0]),
    ("kg", [1, 0, 0, 0, 0]),
    ("K", [0, 0, 0, 1, 0]),
    ("N", [1, 1, -2, 0, 0]),
    ("J", [1, 2, -2, 0, 0]),
];

/// The definition of a unit by its name, with factor 1 (`None` for a name not listed).
pub fn si_unit(name: &str) -> Option<UnitDefinition> {
    let (_, [kg, m, s, k, rad]) = UNITS.iter().find(|(n, _)| *n == name)?;
    Some(UnitDefinition::si(
        name,
        BaseUnit {
            kg: *kg,
            m: *m,
            s: *s,
            k: *k,
            rad: *rad,
            ..BaseUnit::one()
        },
    ))
}

/// The names [`si_unit`] knows, for error messages.
pub fn known_units() -> impl Iterator<Item = &'static str> {
    UNITS.iter().map(|(n, _)| *n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_unit_resolves_and_unknown_ones_do_not() {
        for name in known_units() {
            assert_eq!(si_unit(name).unwrap().name, name);
        }
        assert!(si_unit("furlong").is_none());
        assert_eq!(si_unit("N").unwrap().base_unit.unwrap().kg, 1);
    }
}
