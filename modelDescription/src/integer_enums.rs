//! The same table with its enumerations declared as Integer, for hosts that read no
//! Enumeration variable (libcosim and Ecos skip them, so they can neither set nor record
//! one). FMI 2.0 carries an enumeration's value as an fmi2Integer, so one binary serves
//! both forms: only the modelDescription differs.

use crate::{ModelDescription, VarKind};

impl ModelDescription {
    /// This table with every Enumeration variable declared as an Integer: its range the
    /// lowest and highest item value (or its own narrower bounds), its items listed in
    /// its description (`Motion as Integer: 1 frozen, 2 two_d, 3 three_d`). The enumeration types
    /// stay in `<TypeDefinitions>`, so a tool that knows them (the composer) still takes
    /// `Motion.three_d` for such a variable. A table without enumerations comes back
    /// unchanged, with the same GUID.
    pub fn with_integer_enumerations(&self) -> ModelDescription {
        let mut out = self.clone();
        for v in &mut out.variables {
            let VarKind::Enumeration {
                type_name,
                start,
                quantity,
                min,
                max,
            } = &v.kind
            else {
                continue;
            };
            let items = self
                .enumeration(type_name)
                .map(|e| e.items.as_slice())
                .unwrap_or_default();
            let lowest = items.iter().map(|i| i.value).min();
            let highest = items.iter().map(|i| i.value).max();
            let listed: Vec<String> = items
                .iter()
                .map(|i| format!("{} {}", i.value, i.name))
                .collect();
            let note = format!("{type_name} as Integer: {}", listed.join(", "));
            v.description = Some(match &v.description {
                Some(d) if !d.is_empty() => format!("{d} ({note})"),
                _ => note,
            });
            v.kind = VarKind::Integer {
                min: min.or(lowest),
                max: max.or(highest),
                start: *start,
                quantity: quantity.clone(),
            };
            v.declared_type = None;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::{ModelDescription, VarKind};

    #[test]
    fn an_enumeration_becomes_an_integer_over_its_items_and_lists_them() {
        // The fixture's `method`: Enumeration Method (1 explicitEuler, 2 exact), start 2.
        let md = crate::fixture();
        let int = md.with_integer_enumerations();
        assert!(int.validate().is_empty(), "{:?}", int.validate());
        let v = int.variables.iter().find(|v| v.name == "method").unwrap();
        assert_eq!(
            v.kind,
            VarKind::Integer {
                min: Some(1),
                max: Some(2),
                start: Some(2),
                quantity: None
            }
        );
        assert_eq!(
            v.description.as_deref(),
            Some("Integration method (Method as Integer: 1 explicitEuler, 2 exact)")
        );
        assert_eq!(int.enumerations, md.enumerations, "the types stay declared");
        let others = |m: &ModelDescription| -> Vec<_> {
            m.variables
                .iter()
                .filter(|v| v.name != "method")
                .cloned()
                .collect()
        };
        assert_eq!(others(&int), others(&md), "nothing else changes");
        assert_ne!(int.guid(), md.guid());
        let xml = int.to_xml();
        assert!(
            xml.contains("<Integer min=\"1\" max=\"2\" start=\"2\"/>"),
            "{xml}"
        );
        assert!(!xml.contains("<Enumeration declaredType"), "{xml}");
        let back = ModelDescription::from_xml(&xml).unwrap().description;
        assert_eq!(back.variables, int.variables, "the Integer form reads back");
    }

    #[test]
    fn a_table_without_enumeration_variables_is_unchanged() {
        let mut md = crate::fixture();
        md.variables
            .retain(|v| !matches!(v.kind, VarKind::Enumeration { .. }));
        assert_eq!(md.with_integer_enumerations(), md);
        assert_eq!(md.with_integer_enumerations().guid(), md.guid());
    }
}
