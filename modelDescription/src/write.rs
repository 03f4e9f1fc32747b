//! The XML writer. Hand-written rather than serde-derived so that attribute order and
//! number formatting are fixed (the GUID hashes this text, and the golden files diff it).

use crate::types::*;
use std::fmt::Write;

/// Escapes text for use inside a double-quoted XML attribute. Control characters other
/// than tab/newline/CR are not representable in XML 1.0 and are replaced by U+FFFD.
pub fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c if (c as u32) < 0x20 => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// Formats an f64 so that it parses back to the same bits (Rust's shortest round-trip
/// representation; `{:?}` switches to exponent form for very small/large magnitudes,
/// e.g. `1e-6`, which is valid xs:double).
pub(crate) fn fmt_f64(x: f64) -> String {
    let s = format!("{x:?}");
    // "1.0" -> "1" keeps the files tidy; both are the same xs:double.
    s.strip_suffix(".0").map(str::to_owned).unwrap_or(s)
}

pub(crate) struct Attrs<'a>(pub(crate) &'a mut String);

impl Attrs<'_> {
    pub(crate) fn s(&mut self, name: &str, v: &str) -> &mut Self {
        let _ = write!(self.0, " {name}=\"{}\"", escape_attr(v));
        self
    }
    pub(crate) fn opt(&mut self, name: &str, v: Option<&str>) -> &mut Self {
        if let Some(v) = v {
            self.s(name, v);
        }
        self
    }
    pub(crate) fn f(&mut self, name: &str, v: Option<f64>) -> &mut Self {
        if let Some(v) = v {
            self.s(name, &fmt_f64(v));
        }
        self
    }
    pub(crate) fn i(&mut self, name: &str, v: Option<i32>) -> &mut Self {
        if let Some(v) = v {
            self.s(name, &v.to_string());
        }
        self
    }
    pub(crate) fn b(&mut self, name: &str, v: bool) -> &mut Self {
        self.s(name, if v { "true" } else { "false" })
    }
}

impl ModelDescription {
    /// The complete modelDescription.xml, including the GUID.
    pub fn to_xml(&self) -> String {
        self.write_xml(Some(&self.guid()))
    }

    /// Writes the XML; `guid: None` omits the attribute (the text the GUID hashes).
    pub(crate) fn write_xml(&self, guid: Option<&str>) -> String {
        let mut x = String::new();
        x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription");
        Attrs(&mut x)
            .s("fmiVersion", "2.0")
            .s("modelName", &self.model_name)
            .opt("guid", guid)
            .opt("description", self.description.as_deref())
            .opt("author", self.author.as_deref())
            .s("generationTool", &self.generation_tool)
            .s("variableNamingConvention", "flat")
            .s("numberOfEventIndicators", "0");
        x.push_str(">\n");

        let cs = &self.co_simulation;
        x.push_str("  <CoSimulation");
        Attrs(&mut x)
            .s("modelIdentifier", &self.model_identifier)
            .b("needsExecutionTool", false)
            .b(
                "canHandleVariableCommunicationStepSize",
                cs.can_handle_variable_communication_step_size,
            )
            .b("canInterpolateInputs", cs.can_interpolate_inputs)
            .s(
                "maxOutputDerivativeOrder",
                &cs.max_output_derivative_order.to_string(),
            )
            .b("canRunAsynchronuously", cs.can_run_asynchronuously)
            .b(
                "canBeInstantiatedOnlyOncePerProcess",
                cs.can_be_instantiated_only_once_per_process,
            )
            .b(
                "canNotUseMemoryManagementFunctions",
                cs.can_not_use_memory_management_functions,
            )
            .b("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)
            .b("canSerializeFMUstate", cs.can_serialize_fmu_state)
            .b(
                "providesDirectionalDerivative",
                cs.provides_directional_derivative,
            );
        x.push_str("/>\n");

        write_units(&mut x, &self.units);

        if !self.enumerations.is_empty() || !self.simple_types.is_empty() {
            x.push_str("  <TypeDefinitions>\n");
            for t in &self.simple_types {
                x.push_str("    <SimpleType");
                Attrs(&mut x)
                    .s("name", &t.name)
                    .opt("description", t.description.as_deref());
                x.push_str(">\n      <");
                x.push_str(t.kind.type_name());
                simple_type_attrs(&mut Attrs(&mut x), &t.kind);
                x.push_str("/>\n    </SimpleType>\n");
            }
            for e in &self.enumerations {
                x.push_str("    <SimpleType");
                Attrs(&mut x)
                    .s("name", &e.name)
                    .opt("description", e.description.as_deref());
                x.push_str(">\n      <Enumeration");
                Attrs(&mut x).opt("quantity", e.quantity.as_deref());
                x.push_str(">\n");
                for it in &e.items {
                    x.push_str("        <Item");
                    Attrs(&mut x)
                        .s("name", &it.name)
                        .i("value", Some(it.value))
                        .opt("description", it.description.as_deref());
                    x.push_str("/>\n");
                }
                x.push_str("      </Enumeration>\n    </SimpleType>\n");
            }
            x.push_str("  </TypeDefinitions>\n");
        }

        write_log_categories_and_experiment(&mut x, self);

        if !self.vendor_annotations.is_empty() {
            x.push_str("  <VendorAnnotations>\n");
            for t in &self.vendor_annotations {
                x.push_str("    <Tool");
                Attrs(&mut x).s("name", &t.name);
                // Verbatim: it was read as well-formed XML content.
                let _ = writeln!(x, ">{}</Tool>", t.xml);
            }
            x.push_str("  </VendorAnnotations>\n");
        }

        x.push_str("  <ModelVariables>\n");
        for (i, v) in self.variables.iter().enumerate() {
            let _ = writeln!(x, "    <!-- {} -->", i + 1);
            x.push_str("    <ScalarVariable");
            Attrs(&mut x)
                .s("name", &v.name)
                .s("valueReference", &v.value_reference.to_string())
                .opt("description", v.description.as_deref())
                .s("causality", v.causality.as_str())
                .s("variability", v.variability.as_str())
                .opt("initial", v.initial.map(Initial::as_str));
            x.push_str(">\n      <");
            x.push_str(v.kind.type_name());
            kind_attrs(
                &mut Attrs(&mut x),
                v,
                v.kind.derivative().map(|d| d.to_string()),
                true,
            );
            x.push_str("/>\n    </ScalarVariable>\n");
        }
        x.push_str("  </ModelVariables>\n");

        x.push_str("  <ModelStructure>\n");
        for (tag, idx) in [
            ("Outputs", self.output_indices()),
            ("InitialUnknowns", self.initial_unknown_indices()),
        ] {
            // Both elements need at least one <Unknown> in the schema: omit when empty.
            if idx.is_empty() {
                continue;
            }
            let _ = writeln!(x, "    <{tag}>");
            for i in idx {
                let _ = writeln!(x, "      <Unknown index=\"{i}\"/>");
            }
            let _ = writeln!(x, "    </{tag}>");
        }
        x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        x
    }
}

/// The attributes of a type definition's kind, the same in FMI 2.0 (on the element
/// inside `<SimpleType>`) and FMI 3.0 (on `<Float64Type>` and the like).
pub(crate) fn simple_type_attrs(a: &mut Attrs, kind: &SimpleTypeKind) {
    match kind {
        SimpleTypeKind::Real {
            quantity,
            unit,
            display_unit,
            relative_quantity,
            min,
            max,
            nominal,
            unbounded,
        } => {
            a.opt("quantity", quantity.as_deref())
                .opt("unit", unit.as_deref())
                .opt("displayUnit", display_unit.as_deref());
            if *relative_quantity {
                a.b("relativeQuantity", true);
            }
            a.f("min", *min).f("max", *max).f("nominal", *nominal);
            if *unbounded {
                a.b("unbounded", true);
            }
        }
        SimpleTypeKind::Integer { quantity, min, max } => {
            a.opt("quantity", quantity.as_deref())
                .i("min", *min)
                .i("max", *max);
        }
        SimpleTypeKind::Boolean | SimpleTypeKind::String => {}
    }
}

/// The type-specific attributes of a variable, the same in FMI 2.0 (on its type element)
/// and FMI 3.0 (on its one element): `derivative_ref` is what `derivative` says (FMI 2.0:
/// an index, 3.0: a value reference); `string_start`: a String's start is an attribute
/// (FMI 2.0), not a `<Start>` child (3.0).
pub(crate) fn kind_attrs(
    a: &mut Attrs,
    v: &ScalarVariable,
    derivative_ref: Option<String>,
    string_start: bool,
) {
    match &v.kind {
        VarKind::Real {
            unit,
            min,
            max,
            nominal,
            start,
            quantity,
            display_unit,
            relative_quantity,
            unbounded,
            reinit,
            ..
        } => {
            a.opt("declaredType", v.declared_type.as_deref())
                .opt("quantity", quantity.as_deref())
                .opt("unit", unit.as_deref())
                .opt("displayUnit", display_unit.as_deref());
            // Explicit when a declared type could say otherwise.
            let typed = v.declared_type.is_some();
            if *relative_quantity || typed {
                a.b("relativeQuantity", *relative_quantity);
            }
            a.f("min", *min).f("max", *max).f("nominal", *nominal);
            if *unbounded || typed {
                a.b("unbounded", *unbounded);
            }
            a.f("start", *start)
                .opt("derivative", derivative_ref.as_deref());
            if *reinit {
                a.b("reinit", true);
            }
        }
        VarKind::Integer {
            min,
            max,
            start,
            quantity,
        } => {
            a.opt("declaredType", v.declared_type.as_deref())
                .opt("quantity", quantity.as_deref())
                .i("min", *min)
                .i("max", *max)
                .i("start", *start);
        }
        VarKind::Boolean { start } => {
            a.opt("declaredType", v.declared_type.as_deref());
            if let Some(s) = start {
                a.b("start", *s);
            }
        }
        VarKind::Enumeration {
            type_name,
            start,
            quantity,
            min,
            max,
        } => {
            a.s("declaredType", type_name)
                .opt("quantity", quantity.as_deref())
                .i("min", *min)
                .i("max", *max)
                .i("start", *start);
        }
        VarKind::String { start } => {
            a.opt("declaredType", v.declared_type.as_deref());
            if string_start {
                a.opt("start", start.as_deref());
            }
        }
    }
}

/// `<UnitDefinitions>`, the same element in FMI 2.0 and 3.0 (nothing when there are no
/// units).
pub(crate) fn write_units(x: &mut String, units: &[UnitDefinition]) {
    if !units.is_empty() {
        x.push_str("  <UnitDefinitions>\n");
        for u in units {
            x.push_str("    <Unit");
            Attrs(x).s("name", &u.name);
            if u.base_unit.is_none() && u.display_units.is_empty() {
                x.push_str("/>\n");
                continue;
            }
            x.push_str(">\n");
            if let Some(b) = &u.base_unit {
                x.push_str("      <BaseUnit");
                let mut a = Attrs(x);
                for (n, e) in [
                    ("kg", b.kg),
                    ("m", b.m),
                    ("s", b.s),
                    ("A", b.a),
                    ("K", b.k),
                    ("mol", b.mol),
                    ("cd", b.cd),
                    ("rad", b.rad),
                ] {
                    if e != 0 {
                        a.i(n, Some(e));
                    }
                }
                if b.factor != 1.0 {
                    a.f("factor", Some(b.factor));
                }
                if b.offset != 0.0 {
                    a.f("offset", Some(b.offset));
                }
                x.push_str("/>\n");
            }
            for d in &u.display_units {
                x.push_str("      <DisplayUnit");
                let mut a = Attrs(x);
                a.s("name", &d.name);
                if d.factor != 1.0 {
                    a.f("factor", Some(d.factor));
                }
                if d.offset != 0.0 {
                    a.f("offset", Some(d.offset));
                }
                x.push_str("/>\n");
            }
            x.push_str("    </Unit>\n");
        }
        x.push_str("  </UnitDefinitions>\n");
    }
}

/// `<LogCategories>` and `<DefaultExperiment>`, the same elements in FMI 2.0 and 3.0.
pub(crate) fn write_log_categories_and_experiment(x: &mut String, md: &ModelDescription) {
    if !md.log_categories.is_empty() {
        x.push_str("  <LogCategories>\n");
        for c in &md.log_categories {
            x.push_str("    <Category");
            Attrs(x)
                .s("name", &c.name)
                .opt("description", c.description.as_deref());
            x.push_str("/>\n");
        }
        x.push_str("  </LogCategories>\n");
    }

    if let Some(d) = &md.default_experiment {
        x.push_str("  <DefaultExperiment");
        Attrs(x)
            .f("startTime", Some(d.start_time))
            .f("stopTime", Some(d.stop_time))
            .f("stepSize", Some(d.step_size))
            .f("tolerance", d.tolerance);
        x.push_str("/>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_every_special_character() {
        assert_eq!(
            escape_attr("a<b>&\"c\"'d'\n\u{1}"),
            "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos;&#10;\u{FFFD}"
        );
    }

    #[test]
    fn floats_round_trip() {
        for x in [1e-6, 0.1, 1.0, -2.5, 1e300, 6.02214076e23, 0.0, 123456.789] {
            assert_eq!(
                fmt_f64(x).parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x}"
            );
        }
        assert_eq!(fmt_f64(1e-6), "1e-6");
        assert_eq!(fmt_f64(1.0), "1");
    }
}
