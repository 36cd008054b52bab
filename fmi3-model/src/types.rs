//! The FMI 3.0 model-description types, with the XML names of their enumerations, and the
//! causality × variability × initial table of FMI 3.0 §2.4.7.4 that the writer, the
//! validation rules and the exporter all follow.
//!
//! Every struct whose fields are all public derives `Default`, so that code outside this
//! crate builds it as `Variable { name, vr, ..Default::default() }`: a field added later
//! then breaks no caller. [`ModelDescription`] keeps what only a parsed file knows in a
//! private field; build it with `ModelDescription::default()` and assign its fields.

use std::collections::{HashMap, HashSet};
use std::fmt;

pub use fmi2_model::{BaseUnit, DefaultExperiment, LogCategory};

use crate::validate::Problem;

fmi2_model::xml_enum! {
    /// Base type of a variable: the name of its element in ModelVariables.
    #[derive(Default)]
    VarType {
        Float32 => "Float32",
        #[default]
        Float64 => "Float64",
        Int8 => "Int8",
        UInt8 => "UInt8",
        Int16 => "Int16",
        UInt16 => "UInt16",
        Int32 => "Int32",
        UInt32 => "UInt32",
        Int64 => "Int64",
        UInt64 => "UInt64",
        Boolean => "Boolean",
        String => "String",
        Binary => "Binary",
        Enumeration => "Enumeration",
        Clock => "Clock",
    }
}

/// The standard's name for [`VarType`] ("the variable's base type").
pub type BaseType = VarType;

impl VarType {
    /// Float32 or Float64: the only types that may be continuous, have units, a
    /// `derivative` or a `reinit`.
    pub fn is_float(self) -> bool {
        matches!(self, VarType::Float32 | VarType::Float64)
    }

    /// One of the eight integer types (Enumeration excluded).
    pub fn is_integer(self) -> bool {
        self.integer_range().is_some() && self != VarType::Enumeration
    }

    /// An integer type or Enumeration: values with `min`/`max` held as [`Value::Int`] or
    /// [`Value::UInt`].
    pub fn is_integer_like(self) -> bool {
        self.integer_range().is_some()
    }

    /// A type with `min` and `max` attributes.
    pub fn has_bounds(self) -> bool {
        self.is_float() || self.is_integer_like()
    }

    /// Whether start values are `<Start value=".."/>` elements (String, Binary) rather than
    /// a `start` attribute.
    pub fn start_as_elements(self) -> bool {
        matches!(self, VarType::String | VarType::Binary)
    }

    /// The range of an integer type (and of Enumeration, an Int64), as i128 so that both
    /// Int64 and UInt64 fit; `None` for the others.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        Some(match self {
            VarType::Int8 => (i8::MIN as i128, i8::MAX as i128),
            VarType::UInt8 => (0, u8::MAX as i128),
            VarType::Int16 => (i16::MIN as i128, i16::MAX as i128),
            VarType::UInt16 => (0, u16::MAX as i128),
            VarType::Int32 => (i32::MIN as i128, i32::MAX as i128),
            VarType::UInt32 => (0, u32::MAX as i128),
            VarType::Int64 | VarType::Enumeration => (i64::MIN as i128, i64::MAX as i128),
            VarType::UInt64 => (0, u64::MAX as i128),
            _ => return None,
        })
    }

    /// The element name of this type in TypeDefinitions (`Float64Type`, …).
    pub fn type_definition_name(self) -> &'static str {
        match self {
            VarType::Float32 => "Float32Type",
            VarType::Float64 => "Float64Type",
            VarType::Int8 => "Int8Type",
            VarType::UInt8 => "UInt8Type",
            VarType::Int16 => "Int16Type",
            VarType::UInt16 => "UInt16Type",
            VarType::Int32 => "Int32Type",
            VarType::UInt32 => "UInt32Type",
            VarType::Int64 => "Int64Type",
            VarType::UInt64 => "UInt64Type",
            VarType::Boolean => "BooleanType",
            VarType::String => "StringType",
            VarType::Binary => "BinaryType",
            VarType::Enumeration => "EnumerationType",
            VarType::Clock => "ClockType",
        }
    }

    /// The type whose TypeDefinitions element is named `s` (`Float64Type` → Float64).
    pub fn from_type_definition_name(s: &str) -> Option<VarType> {
        VarType::ALL
            .iter()
            .copied()
            .find(|t| t.type_definition_name() == s)
    }
}

fmi2_model::xml_enum! {
    /// FMI 3.0 causality (absent means local).
    #[derive(Default)]
    Causality {
        StructuralParameter => "structuralParameter",
        Parameter => "parameter",
        CalculatedParameter => "calculatedParameter",
        Input => "input",
        Output => "output",
        #[default]
        Local => "local",
        Independent => "independent",
    }
}

fmi2_model::xml_enum! {
    /// FMI 3.0 variability.
    #[derive(Default)]
    Variability {
        Constant => "constant",
        Fixed => "fixed",
        Tunable => "tunable",
        Discrete => "discrete",
        #[default]
        Continuous => "continuous",
    }
}

impl Variability {
    /// The variability a variable has when its attribute is absent (FMI 3.0 §2.4.7.4):
    /// fixed for the parameters, continuous for Float32/Float64, discrete otherwise.
    pub fn default_for(causality: Causality, ty: VarType) -> Variability {
        match causality {
            Causality::Parameter | Causality::StructuralParameter | Causality::CalculatedParameter => {
                Variability::Fixed
            }
            _ if ty.is_float() => Variability::Continuous,
            _ => Variability::Discrete,
        }
    }
}

fmi2_model::xml_enum! {
    /// FMI 3.0 `initial` attribute.
    #[derive(Default)]
    Initial {
        Exact => "exact",
        Approx => "approx",
        #[default]
        Calculated => "calculated",
    }
}

fmi2_model::xml_enum! {
    /// An entry of `dependenciesKind` in ModelStructure.
    #[derive(Default)]
    DependencyKind {
        Independent => "independent",
        Constant => "constant",
        Fixed => "fixed",
        Tunable => "tunable",
        Discrete => "discrete",
        #[default]
        Dependent => "dependent",
    }
}

fmi2_model::xml_enum! {
    /// `intervalVariability` of a Clock.
    #[derive(Default)]
    IntervalVariability {
        #[default]
        Constant => "constant",
        Fixed => "fixed",
        Tunable => "tunable",
        Changing => "changing",
        Countdown => "countdown",
        Triggered => "triggered",
    }
}

fmi2_model::xml_enum! {
    /// `variableNamingConvention` of the root element (absent means flat).
    #[derive(Default)]
    NamingConvention {
        #[default]
        Flat => "flat",
        Structured => "structured",
    }
}

/// What `initial` may be for one legal combination of causality and variability (the cases
/// A–E of FMI 3.0 Table 22).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InitialRule {
    /// The value when the attribute is absent; `None` where the attribute is not allowed
    /// (the independent variable).
    pub default: Option<Initial>,
    /// The values the attribute may take; empty where it is not allowed.
    pub allowed: &'static [Initial],
}

/// Case A: exact only (constants, parameters, structural parameters).
const EXACT_ONLY: InitialRule = InitialRule {
    default: Some(Initial::Exact),
    allowed: &[Initial::Exact],
};
/// Case B: calculated (default) or approx (calculated parameters, fixed/tunable locals).
const CALCULATED_OR_APPROX: InitialRule = InitialRule {
    default: Some(Initial::Calculated),
    allowed: &[Initial::Approx, Initial::Calculated],
};
/// Case C: calculated (default), exact or approx (discrete/continuous outputs and locals).
const ANY_INITIAL: InitialRule = InitialRule {
    default: Some(Initial::Calculated),
    allowed: &[Initial::Exact, Initial::Approx, Initial::Calculated],
};
/// Case D: inputs, whose start value is used until the importer sets them: exact, whether
/// written or not.
const INPUT: InitialRule = EXACT_ONLY;
/// Case E: the independent variable, no `initial` (its value is fmi3EnterInitializationMode's
/// startTime).
const NO_INITIAL: InitialRule = InitialRule {
    default: None,
    allowed: &[],
};

/// The `initial` rule of a causality × variability combination (FMI 3.0 Tables 21 and 22),
/// `None` when FMI 3.0 does not allow the combination at all.
pub fn initial_rule(c: Causality, v: Variability) -> Option<InitialRule> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::StructuralParameter | C::Parameter, V::Fixed | V::Tunable) => Some(EXACT_ONLY),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(CALCULATED_OR_APPROX),
        (C::Input, V::Discrete | V::Continuous) => Some(INPUT),
        (C::Output | C::Local, V::Constant) => Some(EXACT_ONLY),
        (C::Local, V::Fixed | V::Tunable) => Some(CALCULATED_OR_APPROX),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(ANY_INITIAL),
        (C::Independent, V::Continuous) => Some(NO_INITIAL),
        _ => None,
    }
}

/// One typed value: a start value, a bound, an element of an array's start.
///
/// The integer types share two variants, signed (Int8 … Int64, Enumeration) and unsigned
/// (UInt8 … UInt64), and Float32 values are held as the f64 they convert to exactly: the
/// variable's [`VarType`] says which type the value is of, and the writer formats it so.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Float(f64),
    Int(i64),
    UInt(u64),
    Boolean(bool),
    String(String),
    /// The bytes of a Binary start value (written as hexadecimal digits).
    Binary(Vec<u8>),
}

impl Value {
    /// The value as a number, for comparisons with bounds (integers beyond 2^53 lose
    /// precision, which no bound check of the project is near).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Float(x) => Some(x),
            Value::Int(x) => Some(x as f64),
            Value::UInt(x) => Some(x as f64),
            _ => None,
        }
    }

    /// The value as an unsigned integer (array sizes from structural parameters).
    pub fn as_u64(&self) -> Option<u64> {
        match *self {
            Value::UInt(x) => Some(x),
            Value::Int(x) => u64::try_from(x).ok(),
            _ => None,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Float(v) => write!(f, "{v}"),
            Value::Int(v) => write!(f, "{v}"),
            Value::UInt(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
            Value::Binary(v) => {
                for b in v {
                    write!(f, "{b:02x}")?;
                }
                Ok(())
            }
        }
    }
}

/// One `<Dimension>` of an array variable: exactly one of `start` (a fixed size) and
/// `value_reference` (the size is the value of a structural parameter or constant) is set
/// in a valid description; the parser keeps both or neither for the validation to report.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Dimension {
    pub start: Option<u64>,
    pub value_reference: Option<u32>,
    /// Line of the `Dimension` element (0 when built in code).
    pub line: usize,
}

impl Dimension {
    /// A dimension of fixed size `n`.
    pub fn fixed(n: u64) -> Self {
        Dimension {
            start: Some(n),
            ..Default::default()
        }
    }

    /// A dimension whose size is the value of the structural parameter `vr`.
    pub fn structural(vr: u32) -> Self {
        Dimension {
            value_reference: Some(vr),
            ..Default::default()
        }
    }
}

/// One `<Alias>` of a variable: another name for the same value.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Alias {
    pub name: String,
    pub description: Option<String>,
    pub display_unit: Option<String>,
    pub line: usize,
}

/// The attributes of a Clock variable or a ClockType.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClockAttributes {
    pub can_be_deactivated: Option<bool>,
    pub priority: Option<u32>,
    pub interval_variability: Option<IntervalVariability>,
    pub interval_decimal: Option<f64>,
    pub shift_decimal: Option<f64>,
    pub supports_fraction: Option<bool>,
    pub resolution: Option<u64>,
    pub interval_counter: Option<u64>,
    pub shift_counter: Option<u64>,
}

/// One variable of ModelVariables, of any base type, scalar or array.
///
/// Attributes are kept as written: `None` where the file leaves them out (their FMI
/// default applies, see [`Variable::initial_or_default`]); `variability` is always
/// resolved (the parser applies [`Variability::default_for`]), and the writer always
/// writes it. The start value is a list: empty when absent, one value for a scalar, the
/// array's elements in row-major order for an array.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    pub intermediate_update: Option<bool>,
    /// `previous`: the value reference of the variable holding this one's previous value.
    pub previous: Option<u32>,
    /// `clocks`: the value references of the Clocks this variable is clocked by.
    pub clocks: Vec<u32>,
    pub declared_type: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub unbounded: Option<bool>,
    pub min: Option<Value>,
    pub max: Option<Value>,
    pub nominal: Option<f64>,
    /// `derivative`: the value reference of the state this variable is the derivative of.
    pub derivative: Option<u32>,
    pub reinit: Option<bool>,
    /// Binary: `mimeType` and `maxSize`.
    pub mime_type: Option<String>,
    pub max_size: Option<u32>,
    /// The attributes of a Clock variable.
    pub clock: ClockAttributes,
    pub start: Vec<Value>,
    /// The `<Dimension>` children: empty for a scalar.
    pub dimensions: Vec<Dimension>,
    pub aliases: Vec<Alias>,
    /// Line of the variable's element in modelDescription.xml (0 when built in code).
    pub line: usize,
}

impl Variable {
    /// A scalar local continuous (Float) or discrete (other types) variable, to be
    /// completed field by field.
    pub fn new(name: impl Into<String>, vr: u32, ty: VarType) -> Self {
        Variable {
            name: name.into(),
            vr,
            ty,
            variability: Variability::default_for(Causality::Local, ty),
            ..Default::default()
        }
    }

    /// Whether the variable is an array (has `<Dimension>` children).
    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }

    /// `initial` as written, or the default of FMI 3.0 Table 22 for the variable's causality
    /// and variability; `None` for the independent variable, Clocks and combinations FMI 3.0
    /// does not allow.
    pub fn initial_or_default(&self) -> Option<Initial> {
        if self.ty == VarType::Clock {
            return None;
        }
        self.initial
            .or_else(|| initial_rule(self.causality, self.variability).and_then(|r| r.default))
    }
}

/// The capabilities shared by the three interface elements, and Model Exchange's own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub provides_per_element_dependencies: bool,
    pub needs_completed_integrator_step: bool,
    pub provides_evaluate_discrete_states: bool,
    /// Line of the element (0 when built in code).
    pub line: usize,
}

/// `<ScheduledExecution>`: kept so that an importer can refuse it by name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScheduledExecution {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub provides_per_element_dependencies: bool,
    pub line: usize,
}

/// `<CoSimulation>`: the interface this project exports and imports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub provides_per_element_dependencies: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub fixed_internal_step_size: Option<f64>,
    pub max_output_derivative_order: u32,
    pub recommended_intermediate_input_smoothness: i32,
    pub provides_intermediate_update: bool,
    pub might_return_early_from_do_step: bool,
    pub can_return_early_after_intermediate_update: bool,
    pub has_event_mode: bool,
    pub provides_evaluate_discrete_states: bool,
    pub line: usize,
}

/// `DisplayUnit` of a unit: value_unit = factor · value_display + offset (or its inverse,
/// value_unit = 1 / value_display, when `inverse`).
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
    pub inverse: bool,
}

impl Default for DisplayUnit {
    fn default() -> Self {
        DisplayUnit {
            name: String::new(),
            factor: 1.0,
            offset: 0.0,
            inverse: false,
        }
    }
}

/// One `Unit` of `UnitDefinitions`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
    pub line: usize,
}

/// One `Item` of an EnumerationType.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i64,
    pub description: Option<String>,
}

/// One type of `TypeDefinitions` (`Float64Type`, …, `ClockType`): the attributes its
/// element may have, by its base type `ty`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TypeDefinition {
    pub name: String,
    pub ty: VarType,
    pub description: Option<String>,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub relative_quantity: Option<bool>,
    pub unbounded: Option<bool>,
    pub min: Option<Value>,
    pub max: Option<Value>,
    pub nominal: Option<f64>,
    pub mime_type: Option<String>,
    pub max_size: Option<u32>,
    /// The items of an EnumerationType.
    pub items: Vec<EnumerationItem>,
    pub clock: ClockAttributes,
    pub line: usize,
}

/// One entry of ModelStructure (`Output`, `ContinuousStateDerivative`, `ClockedState`,
/// `InitialUnknown`, `EventIndicator`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Unknown {
    pub vr: u32,
    /// The value references it depends on; `None` when the attribute is absent (it may
    /// depend on every known), `Some(empty)` for no dependency at all.
    pub dependencies: Option<Vec<u32>>,
    /// One kind per dependency; `None` when the attribute is absent.
    pub dependencies_kind: Option<Vec<DependencyKind>>,
    pub line: usize,
}

impl Unknown {
    /// An entry with no dependency information.
    pub fn new(vr: u32) -> Self {
        Unknown {
            vr,
            ..Default::default()
        }
    }
}

/// `<ModelStructure>`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub continuous_state_derivatives: Vec<Unknown>,
    pub clocked_states: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
    pub event_indicators: Vec<Unknown>,
}

/// An FMI 3.0 modelDescription.xml (`<fmiModelDescription fmiVersion="3.0">`).
#[derive(Clone, Debug, Default)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub instantiation_token: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: Option<NamingConvention>,
    pub model_exchange: Option<ModelExchange>,
    pub co_simulation: Option<CoSimulation>,
    pub scheduled_execution: Option<ScheduledExecution>,
    pub units: Vec<Unit>,
    pub type_definitions: Vec<TypeDefinition>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<Variable>,
    pub model_structure: ModelStructure,
    /// What [`crate::parse`] found that the public fields cannot hold; empty for a
    /// description built in code.
    pub(crate) source: Source,
}

/// What a parsed file said beyond the public fields: the problems found while reading
/// (unreadable values, missing attributes, unknown elements) and, per variable, which
/// attributes were written.
#[derive(Clone, Debug, Default)]
pub(crate) struct Source {
    pub(crate) read: bool,
    /// Lines of `<fmiModelDescription>` and `<ModelVariables>`, for the problems of the file
    /// as a whole and of its variables as a whole (0: built in code, or no such element).
    pub(crate) root_line: usize,
    pub(crate) variables_line: usize,
    pub(crate) problems: Vec<Problem>,
    /// One per variable, in ModelVariables order (empty when built in code).
    pub(crate) variables: Vec<VariableSource>,
}

/// What the parser saw of one variable.
#[derive(Clone, Debug, Default)]
pub(crate) struct VariableSource {
    /// Every attribute value of the variable could be read (when not, the reading problem is
    /// reported and the rules about its values stay silent).
    pub(crate) readable: bool,
    /// A start value was written (even one that could not be read).
    pub(crate) start_given: bool,
}

/// Why a variable's array size cannot be resolved.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SizeError(pub String);

impl fmt::Display for SizeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SizeError {}

impl ModelDescription {
    /// The first variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Index in [`Self::variables`] of the first variable called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// The first variable with value reference `vr` (in FMI 3.0 value references are unique
    /// across all types, and ModelStructure names variables by them).
    pub fn variable_by_vr(&self, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    /// Value reference → index in [`Self::variables`] (the first variable of a duplicated
    /// value reference).
    pub fn vr_index(&self) -> HashMap<u32, usize> {
        let mut m = HashMap::with_capacity(self.variables.len());
        for (i, v) in self.variables.iter().enumerate() {
            m.entry(v.vr).or_insert(i);
        }
        m
    }

    /// The value references, in ModelVariables order, that ModelStructure/InitialUnknown must
    /// list (FMI 3.0 §2.4.8, as fmpy checks it): the outputs with initial approx or
    /// calculated that no clock ticks, the calculated parameters, and the continuous states
    /// and state derivatives (from ContinuousStateDerivative) with initial approx or
    /// calculated. The exporter writes this list, the validation rules expect it.
    pub fn expected_initial_unknowns(&self) -> Vec<u32> {
        let by_vr = self.vr_index();
        let derivatives: HashSet<u32> = self
            .model_structure
            .continuous_state_derivatives
            .iter()
            .map(|u| u.vr)
            .collect();
        let states: HashSet<u32> = derivatives
            .iter()
            .filter_map(|vr| self.variables.get(*by_vr.get(vr)?)?.derivative)
            .collect();
        let approx_or_calculated = |v: &Variable| {
            matches!(
                v.initial_or_default(),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        self.variables
            .iter()
            .filter(|v| {
                (v.causality == Causality::Output && v.clocks.is_empty() && approx_or_calculated(v))
                    || v.causality == Causality::CalculatedParameter
                    || ((states.contains(&v.vr) || derivatives.contains(&v.vr)) && approx_or_calculated(v))
            })
            .map(|v| v.vr)
            .collect()
    }

    /// The `modelIdentifier` of the Co-Simulation interface, if the FMU has one.
    pub fn co_simulation_identifier(&self) -> Option<&str> {
        self.co_simulation.as_ref().map(|c| c.model_identifier.as_str())
    }

    /// The sizes of `v`'s dimensions, with each structural parameter's value taken from
    /// `values` (value reference → value) and, where it has none, from its start value. A
    /// scalar has no dimensions.
    pub fn shape_with(&self, v: &Variable, values: &HashMap<u32, u64>) -> Result<Vec<u64>, SizeError> {
        v.dimensions
            .iter()
            .map(|d| match (d.start, d.value_reference) {
                (Some(n), None) => Ok(n),
                (None, Some(vr)) => {
                    if let Some(&n) = values.get(&vr) {
                        return Ok(n);
                    }
                    let p = self.variable_by_vr(vr).ok_or_else(|| {
                        SizeError(format!(
                            "variable {:?}: a dimension refers to value reference {vr}, which no variable has",
                            v.name
                        ))
                    })?;
                    match p.start.as_slice() {
                        [x] => x.as_u64().ok_or_else(|| {
                            SizeError(format!(
                                "variable {:?}: the size of a dimension is the start value of {:?}, {x}, \
                                 which is not an unsigned integer",
                                v.name, p.name
                            ))
                        }),
                        _ => Err(SizeError(format!(
                            "variable {:?}: the size of a dimension is the value of {:?}, which has no scalar \
                             start value",
                            v.name, p.name
                        ))),
                    }
                }
                _ => Err(SizeError(format!(
                    "variable {:?}: a <Dimension> needs exactly one of start and valueReference",
                    v.name
                ))),
            })
            .collect()
    }

    /// The sizes of `v`'s dimensions with every structural parameter at its start value.
    pub fn shape(&self, v: &Variable) -> Result<Vec<u64>, SizeError> {
        self.shape_with(v, &HashMap::new())
    }

    /// The number of values of `v` (1 for a scalar) with the structural parameters in
    /// `values` and the others at their start values.
    pub fn array_size_with(&self, v: &Variable, values: &HashMap<u32, u64>) -> Result<u64, SizeError> {
        self.shape_with(v, values)?
            .into_iter()
            .try_fold(1u64, |acc, n| acc.checked_mul(n))
            .ok_or_else(|| SizeError(format!("variable {:?}: the array size overflows 64 bits", v.name)))
    }

    /// The number of values of `v` (1 for a scalar) with every structural parameter at its
    /// start value.
    pub fn array_size(&self, v: &Variable) -> Result<u64, SizeError> {
        self.array_size_with(v, &HashMap::new())
    }
}
