//! The modelDescription data model of FMI 2.0 Co-Simulation (§2.2: every element an
//! importer needs; `<ModelExchange>` and variable annotations are read past) and
//! builders for writing tables concisely.

/// `causality` of a ScalarVariable (FMI 2.0 §2.2.7).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// `variability` of a ScalarVariable (FMI 2.0 §2.2.7).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` of a ScalarVariable. `None` in [`ScalarVariable::initial`] means the
/// attribute is absent (required for inputs and the independent variable).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

macro_rules! xml_names {
    ($ty:ty { $($variant:ident => $s:literal),+ }) => {
        impl $ty {
            /// The attribute value as written in modelDescription.xml.
            pub fn as_str(self) -> &'static str { match self { $(<$ty>::$variant => $s),+ } }
            /// Parses the attribute value.
            pub fn parse(s: &str) -> Option<Self> { match s { $($s => Some(<$ty>::$variant),)+ _ => None } }
        }
        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { f.write_str(self.as_str()) }
        }
    };
}
xml_names!(Causality { Parameter => "parameter", CalculatedParameter => "calculatedParameter",
    Input => "input", Output => "output", Local => "local", Independent => "independent" });
xml_names!(Variability { Constant => "constant", Fixed => "fixed", Tunable => "tunable",
    Discrete => "discrete", Continuous => "continuous" });
xml_names!(Initial { Exact => "exact", Approx => "approx", Calculated => "calculated" });

/// The type-specific part of a ScalarVariable. A variable read with a `declaredType`
/// holds the attributes it inherits from that type (FMI 2.0 §2.2.3: the variable's own
/// attributes override the type's), so every reader sees the attributes in force.
#[derive(Clone, PartialEq, Debug)]
pub enum VarKind {
    Real {
        unit: Option<String>,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        start: Option<f64>,
        /// The physical quantity (`"Length"`); variables of one quantity may be
        /// connected even if their units differ in name.
        quantity: Option<String>,
        /// The unit a tool shows the value in (one of the unit's `<DisplayUnit>`s).
        display_unit: Option<String>,
        /// A difference of two values (a temperature difference): a unit's offset
        /// does not apply.
        relative_quantity: bool,
        /// The value may grow without bound (an angle of a rotating shaft): no
        /// relative error control on it.
        unbounded: bool,
        /// 1-based index of the variable this one is the derivative of.
        derivative: Option<u32>,
        /// Model Exchange only: the state may be re-initialised at an event.
        reinit: bool,
    },
    Integer {
        min: Option<i32>,
        max: Option<i32>,
        start: Option<i32>,
        quantity: Option<String>,
    },
    Boolean {
        start: Option<bool>,
    },
    /// An enumeration; in FMI 2.0 its values travel as fmi2Integer.
    Enumeration {
        /// Name of an [`EnumerationType`] in [`ModelDescription::enumerations`] (its
        /// `declaredType`, which an enumeration must have).
        type_name: String,
        start: Option<i32>,
        quantity: Option<String>,
        /// Bounds narrower than the type's items, if given.
        min: Option<i32>,
        max: Option<i32>,
    },
    String {
        start: Option<String>,
    },
}

impl VarKind {
    /// The element name in modelDescription.xml.
    pub fn type_name(&self) -> &'static str {
        match self {
            VarKind::Real { .. } => "Real",
            VarKind::Integer { .. } => "Integer",
            VarKind::Boolean { .. } => "Boolean",
            VarKind::Enumeration { .. } => "Enumeration",
            VarKind::String { .. } => "String",
        }
    }

    /// The 1-based index of the variable a Real is the derivative of.
    pub fn derivative(&self) -> Option<u32> {
        match self {
            VarKind::Real { derivative, .. } => *derivative,
            _ => None,
        }
    }

    /// Whether a start value is given.
    pub fn has_start(&self) -> bool {
        match self {
            VarKind::Real { start, .. } => start.is_some(),
            VarKind::Integer { start, .. } | VarKind::Enumeration { start, .. } => start.is_some(),
            VarKind::Boolean { start } => start.is_some(),
            VarKind::String { start } => start.is_some(),
        }
    }
}

/// One `<ScalarVariable>`.
#[derive(Clone, PartialEq, Debug)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// `None`: attribute absent.
    pub initial: Option<Initial>,
    pub kind: VarKind,
    /// The `declaredType` of a Real, Integer, Boolean or String variable: a
    /// [`SimpleType`] of [`ModelDescription::simple_types`] (an enumeration's type is its
    /// [`VarKind::Enumeration::type_name`]). Its attributes are already in `kind`.
    pub declared_type: Option<String>,
}

impl ScalarVariable {
    /// The value of `initial` that applies: the explicit one, or the FMI 2.0 default for
    /// this causality/variability (§2.2.7, table of defaults). `None` for inputs and the
    /// independent variable, which have no `initial`.
    pub fn effective_initial(&self) -> Option<Initial> {
        use Causality as C;
        use Variability as V;
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (C::Input, _) | (C::Independent, _) => None,
            (C::Parameter, _) | (_, V::Constant) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }
}

/// Builder entry points: `real(1, "k")` (value reference, name) etc., then chain
/// causality/variability and attribute setters. Causality setters also choose the
/// matching default `initial`.
pub fn real(vr: u32, name: &str) -> ScalarVariable {
    new_var(
        vr,
        name,
        VarKind::Real {
            unit: None,
            min: None,
            max: None,
            nominal: None,
            start: None,
            quantity: None,
            display_unit: None,
            relative_quantity: false,
            unbounded: false,
            derivative: None,
            reinit: false,
        },
    )
}
/// See [`real`].
pub fn integer(vr: u32, name: &str) -> ScalarVariable {
    new_var(
        vr,
        name,
        VarKind::Integer {
            min: None,
            max: None,
            start: None,
            quantity: None,
        },
    )
}
/// See [`real`].
pub fn boolean(vr: u32, name: &str) -> ScalarVariable {
    new_var(vr, name, VarKind::Boolean { start: None })
}
/// See [`real`]. `type_name` names an [`EnumerationType`] of the same table.
pub fn enumeration(vr: u32, name: &str, type_name: &str) -> ScalarVariable {
    new_var(
        vr,
        name,
        VarKind::Enumeration {
            type_name: type_name.into(),
            start: None,
            quantity: None,
            min: None,
            max: None,
        },
    )
}

/// See [`real`].
pub fn string(vr: u32, name: &str) -> ScalarVariable {
    new_var(vr, name, VarKind::String { start: None })
}

fn new_var(vr: u32, name: &str, kind: VarKind) -> ScalarVariable {
    ScalarVariable {
        name: name.into(),
        value_reference: vr,
        description: None,
        causality: Causality::Local,
        variability: if matches!(kind, VarKind::Real { .. }) {
            Variability::Continuous
        } else {
            Variability::Discrete
        },
        initial: None,
        kind,
        declared_type: None,
    }
}

impl ScalarVariable {
    pub fn describe(mut self, d: &str) -> Self {
        self.description = Some(d.into());
        self
    }
    /// `causality="parameter" variability="fixed"` (settable only before
    /// fmi2ExitInitializationMode).
    pub fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self
    }
    /// `causality="parameter" variability="tunable"` (also settable while stepping).
    pub fn tunable_parameter(self) -> Self {
        self.parameter().variability(Variability::Tunable)
    }
    /// `causality="calculatedParameter" variability="fixed" initial="calculated"`.
    pub fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// `causality="input"`; the variability stays the type's default (continuous for
    /// Real, discrete otherwise). Inputs need a start value.
    pub fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self.initial = None;
        self
    }
    /// `causality="output" initial="calculated"`.
    pub fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// `causality="local" initial="calculated"`.
    pub fn local(mut self) -> Self {
        self.causality = Causality::Local;
        self.initial = Some(Initial::Calculated);
        self
    }
    /// `causality="independent" variability="continuous"`, no initial, no start.
    pub fn independent(mut self) -> Self {
        self.causality = Causality::Independent;
        self.variability = Variability::Continuous;
        self.initial = None;
        self
    }
    pub fn variability(mut self, v: Variability) -> Self {
        self.variability = v;
        self
    }
    pub fn initial(mut self, i: Option<Initial>) -> Self {
        self.initial = i;
        self
    }
    /// Sets the Real unit (must be declared in [`ModelDescription::units`]).
    pub fn unit(mut self, u: &str) -> Self {
        if let VarKind::Real { unit, .. } = &mut self.kind {
            *unit = Some(u.into());
        }
        self
    }
    /// Sets `start` for Real variables (Integer/Enumeration: use [`Self::start_int`]).
    pub fn start(mut self, v: f64) -> Self {
        if let VarKind::Real { start, .. } = &mut self.kind {
            *start = Some(v);
        }
        self
    }
    pub fn start_int(mut self, v: i32) -> Self {
        match &mut self.kind {
            VarKind::Integer { start, .. } | VarKind::Enumeration { start, .. } => *start = Some(v),
            _ => {}
        }
        self
    }
    pub fn start_bool(mut self, v: bool) -> Self {
        if let VarKind::Boolean { start } = &mut self.kind {
            *start = Some(v);
        }
        self
    }
    pub fn start_string(mut self, v: &str) -> Self {
        if let VarKind::String { start } = &mut self.kind {
            *start = Some(v.into());
        }
        self
    }
    /// Real `min`/`max` bounds (either may be `None`).
    pub fn range(mut self, lo: Option<f64>, hi: Option<f64>) -> Self {
        if let VarKind::Real { min, max, .. } = &mut self.kind {
            *min = lo;
            *max = hi;
        }
        self
    }
    /// Integer `min`/`max` bounds.
    pub fn range_int(mut self, lo: Option<i32>, hi: Option<i32>) -> Self {
        if let VarKind::Integer { min, max, .. } = &mut self.kind {
            *min = lo;
            *max = hi;
        }
        self
    }
    pub fn nominal(mut self, v: f64) -> Self {
        if let VarKind::Real { nominal, .. } = &mut self.kind {
            *nominal = Some(v);
        }
        self
    }
}

/// Exponents of the SI base units (and rad) plus factor/offset, as in `<BaseUnit>`.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

impl BaseUnit {
    /// Factor 1, offset 0, all exponents 0 (a dimensionless unit).
    pub fn one() -> Self {
        BaseUnit {
            factor: 1.0,
            ..Default::default()
        }
    }
}

/// A `<DisplayUnit>` of a unit: value_display = factor · value + offset.
#[derive(Clone, PartialEq, Debug)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// A `<Unit>` in `<UnitDefinitions>`.
#[derive(Clone, PartialEq, Debug)]
pub struct UnitDefinition {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

impl UnitDefinition {
    /// A unit with the given base-unit exponents (factor 1): `UnitDefinition::si("1/s",
    /// BaseUnit { s: -1, ..BaseUnit::one() })`.
    pub fn si(name: &str, base: BaseUnit) -> Self {
        UnitDefinition {
            name: name.into(),
            base_unit: Some(base),
            display_units: Vec::new(),
        }
    }
}

/// One `<Item>` of an enumeration type.
#[derive(Clone, PartialEq, Debug)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// A `<SimpleType>` with an `<Enumeration>` in `<TypeDefinitions>`.
#[derive(Clone, PartialEq, Debug)]
pub struct EnumerationType {
    pub name: String,
    pub description: Option<String>,
    pub quantity: Option<String>,
    pub items: Vec<EnumerationItem>,
}

impl EnumerationType {
    /// `items` as `(name, value, description)`.
    pub fn new(name: &str, description: &str, items: &[(&str, i32, &str)]) -> Self {
        EnumerationType {
            name: name.into(),
            description: Some(description.into()).filter(|d: &String| !d.is_empty()),
            quantity: None,
            items: items
                .iter()
                .map(|(n, v, d)| EnumerationItem {
                    name: (*n).into(),
                    value: *v,
                    description: Some((*d).into()).filter(|d: &String| !d.is_empty()),
                })
                .collect(),
        }
    }
    /// Whether `value` is one of the items.
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|i| i.value == value)
    }
}

/// A `<SimpleType>` of `<TypeDefinitions>` other than an enumeration: defaults that a
/// variable with this `declaredType` inherits.
#[derive(Clone, PartialEq, Debug)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

/// The element of a [`SimpleType`] with its attributes (FMI 2.0 §2.2.3).
#[derive(Clone, PartialEq, Debug)]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        relative_quantity: bool,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        unbounded: bool,
    },
    Integer {
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    String,
}

impl SimpleTypeKind {
    /// The element name in modelDescription.xml, as [`VarKind::type_name`].
    pub fn type_name(&self) -> &'static str {
        match self {
            SimpleTypeKind::Real { .. } => "Real",
            SimpleTypeKind::Integer { .. } => "Integer",
            SimpleTypeKind::Boolean => "Boolean",
            SimpleTypeKind::String => "String",
        }
    }
}

/// One `<Tool>` of `<VendorAnnotations>`, kept as written: its name and its content.
#[derive(Clone, PartialEq, Debug)]
pub struct ToolAnnotation {
    pub name: String,
    /// The XML between `<Tool name="…">` and `</Tool>`, verbatim.
    pub xml: String,
}

/// A `<Category>` in `<LogCategories>`.
#[derive(Clone, PartialEq, Debug)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

/// The log categories every FMU of this project supports (the export layer routes its
/// messages by these names).
pub fn standard_log_categories() -> Vec<LogCategory> {
    [
        (
            "logEvents",
            "Model events (parameter checks, early end, initialisation)",
        ),
        (
            "logStatusWarning",
            "Messages of calls returning fmi2Warning",
        ),
        (
            "logStatusDiscard",
            "Messages of calls returning fmi2Discard",
        ),
        ("logStatusError", "Messages of calls returning fmi2Error"),
        ("logStatusFatal", "Messages of calls returning fmi2Fatal"),
        ("logCalls", "Every fmi2 function call with its arguments"),
    ]
    .into_iter()
    .map(|(n, d)| LogCategory {
        name: n.into(),
        description: Some(d.into()),
    })
    .collect()
}

/// `<DefaultExperiment>`.
#[derive(Clone, PartialEq, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    /// The relative tolerance an importer passes to fmi2SetupExperiment.
    pub tolerance: Option<f64>,
}

/// Attributes of `<CoSimulation>`.
#[derive(Clone, PartialEq, Debug)]
pub struct CoSimulationCapabilities {
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl Default for CoSimulationCapabilities {
    /// What the fmi2-export layer implements: variable steps, FMU state get/set and
    /// serialisation, many instances per process, Rust's allocator (not the importer's).
    fn default() -> Self {
        CoSimulationCapabilities {
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }
    }
}

/// The generation tool written into every modelDescription.
pub const GENERATION_TOOL: &str = concat!(
    "cavity-QED feedback FMUs (model-description ",
    env!("CARGO_PKG_VERSION"),
    ")"
);

/// A whole modelDescription (everything except the GUID, which is derived from it).
#[derive(Clone, PartialEq, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub model_identifier: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub generation_tool: String,
    pub co_simulation: CoSimulationCapabilities,
    pub units: Vec<UnitDefinition>,
    pub enumerations: Vec<EnumerationType>,
    /// The Real, Integer, Boolean and String type definitions.
    pub simple_types: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<ScalarVariable>,
    pub vendor_annotations: Vec<ToolAnnotation>,
    /// FMI 3.0 variables of a type or shape this data model has no place for (Float32,
    /// the 8-, 16- and 64-bit integers, Binary, Clock, arrays): kept by name so that a
    /// system naming one is told what it is, never served.
    pub opaque_variables: Vec<OpaqueVariable>,
}

/// An FMI 3.0 variable the project does not serve (see
/// [`ModelDescription::opaque_variables`]).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct OpaqueVariable {
    pub name: String,
    pub value_reference: u32,
    /// Its element (`Float32`, `Int64`, `Binary`, `Clock`, …), with `[]` for an array.
    pub type_name: String,
    pub causality: Causality,
}

impl ModelDescription {
    /// A description with the project's defaults: standard log categories, default
    /// CS capabilities, a default experiment from 0 to `stop_time` with a 1 µs step.
    pub fn new(model_name: &str, model_identifier: &str, description: &str) -> Self {
        ModelDescription {
            model_name: model_name.into(),
            model_identifier: model_identifier.into(),
            description: Some(description.into()).filter(|d: &String| !d.is_empty()),
            author: None,
            generation_tool: GENERATION_TOOL.into(),
            co_simulation: CoSimulationCapabilities::default(),
            units: Vec::new(),
            enumerations: Vec::new(),
            simple_types: Vec::new(),
            log_categories: standard_log_categories(),
            default_experiment: Some(DefaultExperiment {
                start_time: 0.0,
                stop_time: 1e-3,
                step_size: 1e-6,
                tolerance: None,
            }),
            variables: Vec::new(),
            vendor_annotations: Vec::new(),
            opaque_variables: Vec::new(),
        }
    }

    /// The variable with this value reference.
    pub fn variable(&self, vr: u32) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.value_reference == vr)
    }

    /// The variable with this name.
    pub fn variable_named(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Why `name` is not among the variables although the FMU declares it: an FMI 3.0
    /// variable of a type or shape that is not served ([`Self::opaque_variables`]).
    pub fn unserved(&self, name: &str) -> Option<String> {
        self.opaque_variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| {
                format!(
                    "`{name}` is an FMI 3.0 {} variable, which is not served here (Float64, \
                 Int32, Boolean, String and Enumeration scalars are)",
                    v.type_name
                )
            })
    }

    /// The enumeration type with this name.
    pub fn enumeration(&self, name: &str) -> Option<&EnumerationType> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// The Real, Integer, Boolean or String type with this name.
    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.simple_types.iter().find(|e| e.name == name)
    }

    /// The unit definition with this name.
    pub fn unit(&self, name: &str) -> Option<&UnitDefinition> {
        self.units.iter().find(|u| u.name == name)
    }

    /// 1-based indices (into `<ModelVariables>`) of the outputs, in order:
    /// `<ModelStructure><Outputs>`.
    pub fn output_indices(&self) -> Vec<usize> {
        self.indices_where(|v| v.causality == Causality::Output)
    }

    /// 1-based indices of the initial unknowns (FMI 2.0 §2.2.8, Co-Simulation without
    /// exposed derivatives): outputs with initial approx/calculated, and every
    /// calculatedParameter, in ascending order.
    pub fn initial_unknown_indices(&self) -> Vec<usize> {
        self.indices_where(|v| {
            (v.causality == Causality::Output
                && matches!(
                    v.effective_initial(),
                    Some(Initial::Approx | Initial::Calculated)
                ))
                || v.causality == Causality::CalculatedParameter
        })
    }

    fn indices_where(&self, f: impl Fn(&ScalarVariable) -> bool) -> Vec<usize> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| f(v))
            .map(|(i, _)| i + 1)
            .collect()
    }
}
