//! The FMI 3.0 writer: the same table as FMI 2.0's [`crate::ModelDescription::to_xml`],
//! in FMI 3.0's elements (FMI 3.0 §2.4), so one declaration serves both standards.
//!
//! What changes between the two: the variable elements are named by type (`Float64`,
//! `Int32`, `Boolean`, `String`, `Enumeration`; a String's start is a `<Start>` child);
//! type definitions are `Float64Type`, `Int32Type`, `EnumerationType`; the capability
//! flags are spelled `…FMUState` and gain the FMI 3.0 ones (declined: no event mode, no
//! early return, no intermediate update); `<ModelStructure>` lists value references
//! instead of indices; the GUID is the `instantiationToken`. Units, log categories and
//! the default experiment are written by the same code as FMI 2.0's.

use crate::guid::{fnv1a_128, format_guid};
use crate::types::*;
use crate::write::{
    kind_attrs, simple_type_attrs, write_log_categories_and_experiment, write_units, Attrs,
};
use std::fmt::Write;

impl VarKind {
    /// The element name in an FMI 3.0 modelDescription.xml.
    pub fn fmi3_type_name(&self) -> &'static str {
        match self {
            VarKind::Real { .. } => "Float64",
            VarKind::Integer { .. } => "Int32",
            VarKind::Boolean { .. } => "Boolean",
            VarKind::Enumeration { .. } => "Enumeration",
            VarKind::String { .. } => "String",
        }
    }
}

impl ModelDescription {
    /// The complete FMI 3.0 modelDescription.xml, with its instantiation token.
    pub fn to_fmi3_xml(&self) -> String {
        self.write_fmi3_xml(Some(&self.instantiation_token()))
    }

    /// The `instantiationToken`: the hash of the FMI 3.0 text written without it, formed
    /// like the GUID, so the binary (which checks it in fmi3InstantiateCoSimulation) and
    /// the packager agree by construction.
    pub fn instantiation_token(&self) -> String {
        format_guid(fnv1a_128(self.write_fmi3_xml(None).as_bytes()))
    }

    fn write_fmi3_xml(&self, token: Option<&str>) -> String {
        let mut x = String::new();
        x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription");
        Attrs(&mut x)
            .s("fmiVersion", "3.0")
            .s("modelName", &self.model_name)
            .opt("instantiationToken", token)
            .opt("description", self.description.as_deref())
            .opt("author", self.author.as_deref())
            .s("generationTool", &self.generation_tool)
            .s("variableNamingConvention", "flat");
        x.push_str(">\n");

        let cs = &self.co_simulation;
        x.push_str("  <CoSimulation");
        Attrs(&mut x)
            .s("modelIdentifier", &self.model_identifier)
            .b("needsExecutionTool", false)
            .b(
                "canBeInstantiatedOnlyOncePerProcess",
                cs.can_be_instantiated_only_once_per_process,
            )
            .b("canGetAndSetFMUState", cs.can_get_and_set_fmu_state)
            .b("canSerializeFMUState", cs.can_serialize_fmu_state)
            .b(
                "providesDirectionalDerivatives",
                cs.provides_directional_derivative,
            )
            .b("providesAdjointDerivatives", false)
            .b("providesPerElementDependencies", false)
            .s(
                "maxOutputDerivativeOrder",
                &cs.max_output_derivative_order.to_string(),
            )
            .b("providesIntermediateUpdate", false)
            .b("mightReturnEarlyFromDoStep", false)
            .b("canReturnEarlyAfterIntermediateUpdate", false)
            .b(
                "canHandleVariableCommunicationStepSize",
                cs.can_handle_variable_communication_step_size,
            )
            .b("hasEventMode", false)
            .b("providesEvaluateDiscreteStates", false);
        x.push_str("/>\n");

        write_units(&mut x, &self.units);
        self.write_fmi3_types(&mut x);
        write_log_categories_and_experiment(&mut x, self);
        self.write_fmi3_variables(&mut x);

        x.push_str("  <ModelStructure>\n");
        for (tag, idx) in [
            ("Output", self.output_indices()),
            ("InitialUnknown", self.initial_unknown_indices()),
        ] {
            for i in idx {
                let vr = self.variables[i - 1].value_reference;
                let _ = writeln!(x, "    <{tag} valueReference=\"{vr}\"/>");
            }
        }
        x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        x
    }

    fn write_fmi3_types(&self, x: &mut String) {
        if self.enumerations.is_empty() && self.simple_types.is_empty() {
            return;
        }
        x.push_str("  <TypeDefinitions>\n");
        for t in &self.simple_types {
            let element = match t.kind {
                SimpleTypeKind::Real { .. } => "Float64Type",
                SimpleTypeKind::Integer { .. } => "Int32Type",
                SimpleTypeKind::Boolean => "BooleanType",
                SimpleTypeKind::String => "StringType",
            };
            let _ = write!(x, "    <{element}");
            let mut a = Attrs(x);
            a.s("name", &t.name)
                .opt("description", t.description.as_deref());
            simple_type_attrs(&mut a, &t.kind);
            x.push_str("/>\n");
        }
        for e in &self.enumerations {
            x.push_str("    <EnumerationType");
            Attrs(x)
                .s("name", &e.name)
                .opt("description", e.description.as_deref())
                .opt("quantity", e.quantity.as_deref());
            x.push_str(">\n");
            for it in &e.items {
                x.push_str("      <Item");
                Attrs(x)
                    .s("name", &it.name)
                    .i("value", Some(it.value))
                    .opt("description", it.description.as_deref());
                x.push_str("/>\n");
            }
            x.push_str("    </EnumerationType>\n");
        }
        x.push_str("  </TypeDefinitions>\n");
    }

    fn write_fmi3_variables(&self, x: &mut String) {
        x.push_str("  <ModelVariables>\n");
        for v in &self.variables {
            let _ = write!(x, "    <{}", v.kind.fmi3_type_name());
            let mut a = Attrs(x);
            a.s("name", &v.name)
                .s("valueReference", &v.value_reference.to_string())
                .opt("description", v.description.as_deref())
                .s("causality", v.causality.as_str())
                .s("variability", v.variability.as_str())
                .opt("initial", v.initial.map(Initial::as_str));
            // FMI 3.0 names the state by its value reference, not its index.
            let derivative = v
                .kind
                .derivative()
                .map(|d| self.variables[d as usize - 1].value_reference.to_string());
            kind_attrs(&mut a, v, derivative, false);
            let string_start = match &v.kind {
                VarKind::String { start } => start.as_deref(),
                _ => None,
            };
            match string_start {
                None => x.push_str("/>\n"),
                Some(s) => {
                    x.push_str(">\n      <Start");
                    Attrs(x).s("value", s);
                    x.push_str("/>\n    </String>\n");
                }
            }
        }
        x.push_str("  </ModelVariables>\n");
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_token_is_the_hash_of_the_text_and_differs_from_the_guid() {
        let md = crate::fixture();
        let xml = md.to_fmi3_xml();
        let token = md.instantiation_token();
        assert!(xml.contains(&format!("instantiationToken=\"{token}\"")));
        assert!(xml.contains("fmiVersion=\"3.0\""));
        assert_ne!(token, md.guid());
        let mut changed = md.clone();
        changed.variables[1].description = Some("another".into());
        assert_ne!(changed.instantiation_token(), token);
    }

    #[test]
    fn every_variable_is_written_by_type_and_the_structure_by_value_reference() {
        let md = crate::fixture();
        let xml = md.to_fmi3_xml();
        for v in &md.variables {
            let open = format!(
                "<{} name=\"{}\" valueReference=\"{}\"",
                v.kind.fmi3_type_name(),
                crate::escape_attr(&v.name),
                v.value_reference
            );
            assert!(xml.contains(&open), "{open} missing in\n{xml}");
        }
        for i in md.output_indices() {
            let vr = md.variables[i - 1].value_reference;
            assert!(xml.contains(&format!("<Output valueReference=\"{vr}\"/>")));
        }
        assert!(!xml.contains("ScalarVariable"));
    }
}
