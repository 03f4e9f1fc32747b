//! A modelDescription as other tools write them (`data/typed.xml`: every SimpleType kind,
//! declared types inherited and overridden, units with display units, a ModelStructure
//! with dependencies, vendor annotations, a ModelExchange element, an alias), and what
//! FMI 2.0 forbids, each refused with its line.

use model_description::*;

const TYPED: &str = include_str!("data/typed.xml");

fn typed() -> ParsedModelDescription {
    ModelDescription::from_xml(TYPED).expect("typed.xml reads")
}

fn var<'a>(md: &'a ModelDescription, name: &str) -> &'a ScalarVariable {
    md.variable_named(name)
        .unwrap_or_else(|| panic!("no {name}"))
}

#[test]
fn the_header_and_capabilities() {
    let p = typed();
    let md = &p.description;
    assert_eq!(md.model_name, "Drives.Motor");
    assert_eq!(md.model_identifier, "Drives_Motor");
    assert_eq!(p.guid, "{5f0a6c2e-0f4b-4d7e-9c3a-2b1d8e7f6a51}");
    assert!(md.co_simulation.can_get_and_set_fmu_state);
    assert!(!md.co_simulation.can_serialize_fmu_state);
    let d = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (d.start_time, d.stop_time, d.step_size, d.tolerance),
        (0.0, 2.5, 1e-3, Some(1e-6))
    );
    let categories: Vec<&str> = md.log_categories.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(categories, ["logAll", "logStatusError"]);
}

#[test]
fn every_simple_type_kind_is_read() {
    let md = typed().description;
    assert_eq!(md.simple_types.len(), 7);
    match &md.simple_type("Modelica.SIunits.Temperature").unwrap().kind {
        SimpleTypeKind::Real {
            quantity,
            unit,
            display_unit,
            min,
            nominal,
            ..
        } => {
            assert_eq!(quantity.as_deref(), Some("ThermodynamicTemperature"));
            assert_eq!(unit.as_deref(), Some("K"));
            assert_eq!(display_unit.as_deref(), Some("degC"));
            assert_eq!((*min, *nominal), (Some(0.0), Some(300.0)));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.simple_type("Gear").unwrap().kind,
        SimpleTypeKind::Integer {
            quantity: Some("GearNumber".into()),
            min: Some(1),
            max: Some(5)
        }
    );
    assert_eq!(
        md.simple_type("Label").unwrap().kind,
        SimpleTypeKind::String
    );
    let init = md.enumeration("Modelica.Blocks.Types.Init").unwrap();
    assert_eq!(init.quantity.as_deref(), Some("Initialisation"));
    assert_eq!(init.items.len(), 2);
}

#[test]
fn a_declared_type_supplies_what_the_variable_does_not_give() {
    let md = typed().description;
    // Inherited whole.
    let w = var(&md, "w");
    assert_eq!(
        w.declared_type.as_deref(),
        Some("Modelica.SIunits.AngularVelocity")
    );
    match &w.kind {
        VarKind::Real {
            unit,
            quantity,
            display_unit,
            ..
        } => {
            assert_eq!(unit.as_deref(), Some("rad/s"));
            assert_eq!(quantity.as_deref(), Some("AngularVelocity"));
            assert_eq!(display_unit.as_deref(), Some("rev/min"));
        }
        other => panic!("{other:?}"),
    }
    // The unit and min overridden, nominal inherited.
    match &var(&md, "T").kind {
        VarKind::Real {
            unit, min, nominal, ..
        } => {
            assert_eq!(unit.as_deref(), Some("degC"));
            assert_eq!((*min, *nominal), (Some(-273.15), Some(300.0)));
        }
        other => panic!("{other:?}"),
    }
    // A boolean attribute overridden to false.
    match &var(&md, "dT").kind {
        VarKind::Real {
            relative_quantity,
            start,
            ..
        } => assert_eq!((*relative_quantity, *start), (false, Some(5.0))),
        other => panic!("{other:?}"),
    }
    match &var(&md, "phi").kind {
        VarKind::Real { unbounded, .. } => assert!(unbounded),
        other => panic!("{other:?}"),
    }
    match &var(&md, "der(phi)").kind {
        VarKind::Real { derivative, .. } => assert_eq!(*derivative, Some(4)),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        var(&md, "gear").kind,
        VarKind::Integer {
            min: Some(1),
            max: Some(4),
            start: Some(2),
            quantity: Some("GearNumber".into())
        }
    );
    assert_eq!(var(&md, "on").kind, VarKind::Boolean { start: Some(true) });
    assert_eq!(
        var(&md, "label").kind,
        VarKind::String {
            start: Some("a <motor>".into())
        }
    );
    match &var(&md, "init").kind {
        VarKind::Enumeration {
            type_name,
            start,
            quantity,
            ..
        } => {
            assert_eq!(type_name, "Modelica.Blocks.Types.Init");
            assert_eq!(*start, Some(2));
            assert_eq!(quantity.as_deref(), Some("Initialisation"));
        }
        other => panic!("{other:?}"),
    }
    // Causality and variability defaults (local, continuous).
    let phi = var(&md, "phi");
    assert_eq!(
        (phi.causality, phi.variability),
        (Causality::Local, Variability::Continuous)
    );
    // An alias (two variables, one value reference) is legal FMI and read as such.
    assert_eq!(var(&md, "der(phi)").value_reference, w.value_reference);
}

#[test]
fn units_with_offsets_and_display_units() {
    let md = typed().description;
    let degc = md.unit("degC").unwrap().base_unit.clone().unwrap();
    assert_eq!((degc.k, degc.factor, degc.offset), (1, 1.0, 273.15));
    let k = md.unit("K").unwrap();
    assert_eq!(k.display_units.len(), 1);
    assert_eq!(
        (
            k.display_units[0].name.as_str(),
            k.display_units[0].factor,
            k.display_units[0].offset
        ),
        ("degC", 1.0, -273.15)
    );
    let rpm = &md.unit("rad/s").unwrap().display_units[0];
    assert_eq!(rpm.factor, 9.549296585513721);
    assert_eq!(md.unit("1").unwrap().base_unit, None);
}

#[test]
fn the_model_structure_with_its_dependencies() {
    let s = typed().structure;
    assert_eq!(s.output_indices(), [1, 2]);
    assert_eq!(s.outputs[0].dependencies, Some(vec![4, 10]));
    assert_eq!(
        s.outputs[0].dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Dependent])
    );
    assert_eq!(s.outputs[1].dependencies, Some(vec![]));
    assert_eq!(s.derivatives[0].index, 5);
    assert_eq!(s.initial_unknown_indices(), [1, 2, 5]);
    assert_eq!(
        s.initial_unknowns[0].dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Fixed])
    );
    assert_eq!(s.initial_unknowns[1].dependencies, None);
}

#[test]
fn vendor_annotations_are_kept_as_written() {
    let md = typed().description;
    assert_eq!(md.vendor_annotations.len(), 2);
    let a = &md.vendor_annotations[0];
    assert_eq!(a.name, "Tool A");
    assert!(
        a.xml.contains("<Nested>text &amp; more</Nested>"),
        "{:?}",
        a.xml
    );
    // What a tool's annotation holds is not read as the model's.
    assert!(md.variable_named("not a variable").is_none());
    assert_eq!(md.vendor_annotations[1].xml, "");
}

#[test]
fn written_again_it_reads_the_same() {
    let md = typed().description;
    let again = ModelDescription::from_xml(&md.to_xml()).unwrap();
    assert_eq!(again.description, md);
}

/// The line and message of the error `edit` makes in typed.xml.
fn error_of(edit: impl Fn(&str) -> String) -> ParseError {
    let xml = edit(TYPED);
    assert_ne!(xml, TYPED, "the edit changes nothing");
    ModelDescription::from_xml(&xml).expect_err("the edited description must be refused")
}

fn line_of(needle: &str) -> usize {
    1 + TYPED[..TYPED.find(needle).expect(needle)]
        .matches('\n')
        .count()
}

fn assert_error(e: &ParseError, line: usize, fragment: &str) {
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.message.contains(fragment), "{e} lacks {fragment:?}");
    assert!(e
        .to_string()
        .starts_with(&format!("modelDescription.xml line {line}: ")));
}

#[test]
fn an_undefined_declared_type_names_its_line() {
    let e = error_of(|x| x.replace("declaredType=\"Gear\"", "declaredType=\"Gears\""));
    assert_error(
        &e,
        line_of("<Integer declaredType=\"Gear\""),
        "declaredType=\"Gears\", which <TypeDefinitions> does not define",
    );
}

#[test]
fn a_declared_type_of_another_kind_is_refused() {
    let e = error_of(|x| {
        x.replace(
            "<Integer declaredType=\"Gear\" start=\"2\" max=\"4\"/>",
            "<Integer declaredType=\"Label\" start=\"2\"/>",
        )
    });
    assert_error(
        &e,
        line_of("<Integer declaredType=\"Gear\""),
        "is <Integer> but its declaredType \"Label\" is a String type",
    );
    let e = error_of(|x| {
        x.replace(
            "<Real unit=\"N.m\" start=\"0\"/>",
            "<Real declaredType=\"Modelica.Blocks.Types.Init\" start=\"0\"/>",
        )
    });
    assert_error(&e, line_of("<Real unit=\"N.m\""), "is a Enumeration type");
}

#[test]
fn structure_indices_outside_the_variables_are_refused() {
    let e = error_of(|x| {
        x.replace(
            "<Unknown index=\"5\" dependencies=\"10\"/>",
            "<Unknown index=\"11\"/>",
        )
    });
    assert_error(
        &e,
        line_of("<Unknown index=\"5\" dependencies=\"10\"/>"),
        "there are 10 variables",
    );
    let e = error_of(|x| x.replace("dependencies=\"4 10\"", "dependencies=\"4 0\""));
    assert_error(
        &e,
        line_of("dependencies=\"4 10\""),
        "dependency 0 is not a variable index",
    );
    let e = error_of(|x| x.replace("dependencies=\"3 4\"", "dependencies=\"3\""));
    assert_error(
        &e,
        line_of("dependencies=\"3 4\""),
        "1 dependencies but 2 dependenciesKind",
    );
}

#[test]
fn outputs_must_be_the_outputs() {
    let e = error_of(|x| x.replace("      <Unknown index=\"2\" dependencies=\"\"/>\n", ""));
    assert_error(
        &e,
        line_of("<ModelStructure>"),
        "the output \"T\" (index 2) is missing",
    );
    let e = error_of(|x| {
        x.replace(
            "<Unknown index=\"2\" dependencies=\"\"/>",
            "<Unknown index=\"2\"/><Unknown index=\"3\"/>",
        )
    });
    assert_error(
        &e,
        line_of("<Unknown index=\"2\" dependencies"),
        "\"dT\" has causality=\"parameter\"",
    );
}

#[test]
fn malformed_values_and_elements_name_their_line() {
    let e = error_of(|x| x.replace("valueReference=\"5\"", "valueReference=\"-5\""));
    assert_error(
        &e,
        line_of("valueReference=\"5\""),
        "not an unsigned 32-bit integer",
    );
    let e = error_of(|x| x.replace("min=\"0.0\" nominal", "min=\"zero\" nominal"));
    assert_error(
        &e,
        line_of("min=\"0.0\" nominal"),
        "<Real min=\"zero\">: not a number",
    );
    let e = error_of(|x| {
        x.replace(
            "causality=\"input\" variability=\"discrete\"",
            "causality=\"inputs\"",
        )
    });
    assert_error(
        &e,
        line_of("causality=\"input\" variability=\"discrete\""),
        "causality=\"inputs\" is not one of",
    );
    let e = error_of(|x| {
        x.replace(
            "<Real unit=\"N.m\" start=\"0\"/>",
            "<Real unit=\"N.m\" start=\"0\"/><Real/>",
        )
    });
    assert_error(
        &e,
        line_of("<Real unit=\"N.m\""),
        "a second type element <Real>",
    );
    let e = error_of(|x| {
        x.replace(
            "<Real declaredType=\"Modelica.SIunits.Angle\" start=\"0\"/>",
            "",
        )
    });
    assert!(e.message.contains("\"phi\" has no type element"), "{e}");
    let e = error_of(|x| x.replace("<String/>", "<Text/>"));
    assert_error(&e, line_of("<String/>"), "has the element <Text>");
    let e = error_of(|x| x.replace("<Boolean/>\n", ""));
    assert!(e.message.contains("BooleanInput\" has no element"), "{e}");
    let e = error_of(|x| x.replacen("name=\"Gear\"", "name=\"Label\"", 1));
    // Reported at the second definition.
    assert_error(
        &e,
        line_of("<SimpleType name=\"Label\">"),
        "the type \"Label\" is defined twice",
    );
    let e = error_of(|x| x.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\""));
    assert_error(
        &e,
        2,
        "this reader reads FMI 2.0 (fmiVersion=\"2.0\") and FMI 3.0",
    );
    // Not well-formed: the line of the fault.
    let e = error_of(|x| x.replace("</Settings>", "</Setting>"));
    assert_eq!(e.line, Some(line_of("</Settings>")), "{e}");
}

#[test]
fn rules_of_fmi_broken_by_a_readable_description_are_listed_with_their_lines() {
    // typed.xml's one: the Angle type's unit `rad` is not in its UnitDefinitions (an
    // alias, which FMI 2.0 allows, is not among them).
    let breaks = typed().rule_breaks();
    assert_eq!(breaks.len(), 1, "{breaks:?}");
    assert_eq!(
        breaks[0].line,
        Some(line_of("<ScalarVariable name=\"phi\""))
    );
    assert!(
        breaks[0]
            .message
            .contains("\"phi\": unit \"rad\" is not declared"),
        "{}",
        breaks[0]
    );
    // As some exporters write them: an Integer output left continuous (the default), a
    // start value on an output whose initial is calculated.
    let xml = TYPED
        .replace(
            "<Real unit=\"N.m\" start=\"0\"/>",
            "<Real unit=\"N.m\" start=\"0\"/>\n    </ScalarVariable>\n    <ScalarVariable \
             name=\"counter\" valueReference=\"20\" causality=\"output\" initial=\"exact\">\n      \
             <Integer start=\"1\"/>",
        )
        .replace(
            "<Unknown index=\"2\" dependencies=\"\"/>",
            "<Unknown index=\"2\" dependencies=\"\"/><Unknown index=\"11\"/>",
        )
        .replace(
            "<Real declaredType=\"Modelica.SIunits.AngularVelocity\"/>",
            "<Real declaredType=\"Modelica.SIunits.AngularVelocity\" start=\"1\"/>",
        );
    let parsed = ModelDescription::from_xml(&xml).expect("readable");
    let breaks: Vec<String> = parsed.rule_breaks().iter().map(|e| e.to_string()).collect();
    let line = |needle: &str| 1 + xml[..xml.find(needle).unwrap()].matches('\n').count();
    let w = line("<ScalarVariable name=\"w\"");
    let counter = line("<ScalarVariable name=\"counter\"");
    assert!(
        breaks.iter().any(
            |b| b.starts_with(&format!("modelDescription.xml line {counter}: "))
                && b.contains("Integer variables cannot be continuous")
        ),
        "{breaks:#?}"
    );
    assert!(
        breaks.iter().any(
            |b| b.starts_with(&format!("modelDescription.xml line {w}: "))
                && b.contains("\"w\": must not have a start value")
        ),
        "{breaks:#?}"
    );
}
