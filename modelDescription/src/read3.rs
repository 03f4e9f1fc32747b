//! Reading FMI 3.0: the FMI 2.0 reader with FMI 3.0's elements mapped onto its own
//! (FMI 3.0 §2.4), so one reader, one data model and one set of checks serve both.
//!
//! * A variable is one element named by its type (`<Float64 name=… unit=… start=…/>`):
//!   read as FMI 2.0's `<ScalarVariable>` and its type element at once (Float64 as Real,
//!   Int32 as Integer; a String's start is its `<Start value>` child).
//! * Type definitions are `<Float64Type>`, `<Int32Type>`, `<EnumerationType>`, …: read as
//!   a `<SimpleType>` with its element.
//! * `<ModelStructure>` lists `<Output valueReference>`, `<InitialUnknown …>`: turned into
//!   FMI 2.0's 1-based indices once every variable is read, and checked as FMI 2.0's are.
//! * The types and shapes the data model has no place for (Float32, the 8-, 16- and
//!   64-bit integers, Binary, Clock, variables with `<Dimension>`) are kept as
//!   [`crate::OpaqueVariable`]s; their type definitions are read past.
//! * The capability flags spelled `…FMUState`; `<ModelExchange>`, `<ScheduledExecution>`,
//!   `<Annotations>` and the terminals are read past, as Event Mode and clocks are out
//!   of the importer's scope.

use crate::read::{Attrs, OpenType, State};
use crate::structure::Unknown;
use crate::types::*;

type Step = Result<(), String>;

/// The FMI 2.0 type element a served FMI 3.0 variable or type element stands for.
fn served_type(tag: &str) -> Option<&'static str> {
    Some(match tag {
        "Float64" | "Float64Type" => "Real",
        "Int32" | "Int32Type" => "Integer",
        "Boolean" | "BooleanType" => "Boolean",
        "String" | "StringType" => "String",
        "Enumeration" | "EnumerationType" => "Enumeration",
        _ => return None,
    })
}

/// The FMI 3.0 variable elements the data model does not serve.
const OPAQUE: [&str; 10] = [
    "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "Binary", "Clock",
];

/// The FMI 2.0 tag whose end an FMI 3.0 end tag is.
pub(crate) fn end_tag(tag: &str) -> &str {
    match tag {
        "Float64" | "Int32" | "Boolean" | "String" | "Enumeration" => "ScalarVariable",
        t if t.ends_with("Type") && served_type(t).is_some() => "SimpleType",
        t => t,
    }
}

impl State {
    /// One start (or empty) element of an FMI 3.0 file.
    pub(crate) fn element3(&mut self, parent: &str, a: &Attrs, line: usize) -> Step {
        match (parent, a.tag.as_str()) {
            ("fmiModelDescription", "CoSimulation") => self.co_simulation3(a),
            ("TypeDefinitions", t) => match served_type(t) {
                Some(kind) => {
                    let name = a.req("name")?;
                    if self.md.simple_type(&name).is_some() || self.md.enumeration(&name).is_some()
                    {
                        return Err(format!("the type \"{name}\" is defined twice"));
                    }
                    self.open_type = Some(OpenType {
                        name,
                        description: a.opt("description"),
                        done: false,
                    });
                    self.simple_type(kind, a)
                }
                // A type only the opaque variables can have.
                None => Ok(()),
            },
            ("EnumerationType", "Item") => self.element2("Enumeration", a, line),
            ("ModelVariables", t) => match served_type(t) {
                Some(kind) => {
                    self.scalar_variable(a)?;
                    self.var_line = line;
                    self.variable_type(kind, a)?;
                    if let Some(ScalarVariable {
                        kind: VarKind::Real { derivative, .. },
                        ..
                    }) = &mut self.var
                    {
                        // FMI 3.0 names the state by value reference; a Co-Simulation
                        // importer does not use it.
                        *derivative = None;
                    }
                    Ok(())
                }
                None if OPAQUE.contains(&t) => self.opaque(a, t.to_owned()),
                None => Err(format!(
                    "<ModelVariables> holds <{t}>, which is not an FMI 3.0 variable element"
                )),
            },
            ("String", "Start") => {
                if let Some(ScalarVariable {
                    kind: VarKind::String { start },
                    ..
                }) = &mut self.var
                {
                    *start = Some(a.req("value")?);
                }
                Ok(())
            }
            (var, "Dimension") if served_type(var).is_some() => {
                // An array: the data model holds scalars only.
                match self.var.take() {
                    Some(v) => {
                        self.md.opaque_variables.push(OpaqueVariable {
                            name: v.name,
                            value_reference: v.value_reference,
                            type_name: format!("{var}[]"),
                            causality: v.causality,
                        });
                        Ok(())
                    }
                    None => Ok(()),
                }
            }
            ("ModelStructure", t) => {
                let vr = a
                    .u32("valueReference")?
                    .ok_or_else(|| format!("<{t}> lacks the attribute valueReference"))?;
                self.structure3.push((t.to_owned(), vr, line));
                Ok(())
            }
            ("fmiModelDescription", "ModelStructure") => {
                self.structure_line = Some(line);
                Ok(())
            }
            // Units, log categories, the default experiment: as in FMI 2.0.
            ("fmiModelDescription", "DefaultExperiment" | "UnitDefinitions" | "LogCategories")
            | ("UnitDefinitions", "Unit")
            | ("Unit", "BaseUnit" | "DisplayUnit")
            | ("LogCategories", "Category")
            | ("", _) => self.element2(parent, a, line),
            _ => Ok(()),
        }
    }

    fn opaque(&mut self, a: &Attrs, type_name: String) -> Step {
        let name = a.req("name")?;
        let causality = a.opt("causality").unwrap_or_else(|| "local".into());
        self.md.opaque_variables.push(OpaqueVariable {
            value_reference: a
                .u32("valueReference")?
                .ok_or_else(|| format!("\"{name}\" lacks the attribute valueReference"))?,
            causality: Causality::parse(&causality)
                .ok_or_else(|| format!("\"{name}\": causality=\"{causality}\" is not FMI 3.0's"))?,
            name,
            type_name,
        });
        Ok(())
    }

    fn co_simulation3(&mut self, a: &Attrs) -> Step {
        self.md.model_identifier = a.req("modelIdentifier")?;
        let cs = &mut self.md.co_simulation;
        let b = |k: &str| a.bool(k).map(|v| v.unwrap_or(false));
        cs.can_handle_variable_communication_step_size =
            b("canHandleVariableCommunicationStepSize")?;
        cs.max_output_derivative_order = a
            .parse("maxOutputDerivativeOrder", "an unsigned integer")?
            .unwrap_or(0);
        cs.can_be_instantiated_only_once_per_process = b("canBeInstantiatedOnlyOncePerProcess")?;
        cs.can_get_and_set_fmu_state = b("canGetAndSetFMUState")?;
        cs.can_serialize_fmu_state = b("canSerializeFMUState")?;
        cs.provides_directional_derivative = b("providesDirectionalDerivatives")?;
        Ok(())
    }

    /// FMI 3.0's structure by value reference, as FMI 2.0's by index (entries of
    /// opaque variables dropped: they are not among the variables).
    pub(crate) fn fmi3_structure(&mut self) {
        let index: std::collections::HashMap<u32, usize> = self
            .md
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.value_reference, i + 1))
            .collect();
        for (tag, vr, line) in std::mem::take(&mut self.structure3) {
            let list = match tag.as_str() {
                "Output" => &mut self.structure.outputs,
                "ContinuousStateDerivative" => &mut self.structure.derivatives,
                "InitialUnknown" => &mut self.structure.initial_unknowns,
                _ => continue,
            };
            if let Some(&i) = index.get(&vr) {
                list.push(Unknown {
                    index: i,
                    dependencies: None,
                    dependencies_kind: None,
                    line,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::*;

    #[test]
    fn the_fmi3_text_reads_back_to_the_same_table() {
        let md = fixture();
        let back = ModelDescription::from_xml(&md.to_fmi3_xml()).expect("reads");
        assert_eq!(back.fmi_version, "3.0");
        assert_eq!(back.guid, md.instantiation_token());
        assert_eq!(back.description.variables, md.variables);
        assert_eq!(back.description.enumerations, md.enumerations);
        assert_eq!(back.description.units, md.units);
        assert_eq!(back.description.co_simulation, md.co_simulation);
        assert_eq!(back.structure.output_indices(), md.output_indices());
        assert!(back.description.opaque_variables.is_empty());
    }

    #[test]
    fn types_without_a_place_are_kept_opaque() {
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
  <CoSimulation modelIdentifier="M" canGetAndSetFMUState="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="f" valueReference="1" causality="output" variability="continuous"/>
    <Float64 name="v" valueReference="2" causality="output" variability="continuous">
      <Dimension start="3"/>
    </Float64>
    <String name="s" valueReference="3" causality="parameter" variability="fixed">
      <Start value="a &amp; b"/>
    </String>
    <Int32 name="y" valueReference="4" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <Output valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>"#;
        let p = ModelDescription::from_xml(xml).expect("reads");
        let names: Vec<_> = p.description.variables.iter().map(|v| &v.name).collect();
        assert_eq!(names, ["time", "s", "y"]);
        let opaque: Vec<_> = p
            .description
            .opaque_variables
            .iter()
            .map(|v| (v.name.as_str(), v.type_name.as_str()))
            .collect();
        assert_eq!(opaque, [("f", "Float32"), ("v", "Float64[]")]);
        assert!(matches!(
            &p.description.variables[1].kind,
            VarKind::String { start: Some(s) } if s == "a & b"
        ));
        assert_eq!(p.structure.output_indices(), [3]);
        assert!(p.description.co_simulation.can_get_and_set_fmu_state);
    }
}
