//! The FMI 2.0 model-description types, with the XML names of their enumerations, and the
//! causality × variability × initial table of FMI 2.0 §2.2.7 that both the writer and the
//! validation rules follow.

use std::collections::HashSet;
use std::fmt;

use crate::validate::Problem;

crate::xml_enum! {
    /// Base type of a variable: the name of its type element.
    VarType {
        Real = 0 => "Real",
        Integer = 1 => "Integer",
        Boolean = 2 => "Boolean",
        String = 3 => "String",
        Enumeration = 4 => "Enumeration",
    }
}

impl VarType {
    /// Integer and Enumeration travel as fmi2Integer.
    pub fn is_integer_like(self) -> bool {
        matches!(self, VarType::Integer | VarType::Enumeration)
    }

    /// Whether values of type `self` may feed an input of type `other`.
    pub fn connectable_to(self, other: VarType) -> bool {
        self == other || (self.is_integer_like() && other.is_integer_like())
    }
}

crate::xml_enum! {
    /// FMI 2.0 causality.
    Causality {
        Parameter = 0 => "parameter",
        CalculatedParameter = 1 => "calculatedParameter",
        Input = 2 => "input",
        Output = 3 => "output",
        Local = 4 => "local",
        Independent = 5 => "independent",
    }
}

crate::xml_enum! {
    /// FMI 2.0 variability.
    Variability {
        Constant = 0 => "constant",
        Fixed = 1 => "fixed",
        Tunable = 2 => "tunable",
        Discrete = 3 => "discrete",
        Continuous = 4 => "continuous",
    }
}

crate::xml_enum! {
    /// FMI 2.0 `initial` attribute.
    Initial {
        Exact = 0 => "exact",
        Approx = 1 => "approx",
        Calculated = 2 => "calculated",
    }
}

/// What `initial` may be for one legal combination of causality and variability (the cases
/// A–E of the table in FMI 2.0 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct InitialRule {
    /// The value when the attribute is absent; `None` where the attribute is not allowed
    /// (inputs and the independent variable).
    pub(crate) default: Option<Initial>,
    /// The values the attribute may take; empty where it is not allowed.
    pub(crate) allowed: &'static [Initial],
}

/// Case A: exact only (constants, parameters).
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
/// Cases D and E: no `initial` attribute (inputs, the independent variable).
const NO_INITIAL: InitialRule = InitialRule {
    default: None,
    allowed: &[],
};

/// The `initial` rule of a causality × variability combination, `None` when FMI 2.0 does not
/// allow the combination at all.
pub(crate) fn initial_rule(c: Causality, v: Variability) -> Option<InitialRule> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(EXACT_ONLY),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(CALCULATED_OR_APPROX),
        (C::Input, V::Discrete | V::Continuous) => Some(NO_INITIAL),
        (C::Output | C::Local, V::Constant) => Some(EXACT_ONLY),
        (C::Local, V::Fixed | V::Tunable) => Some(CALCULATED_OR_APPROX),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(ANY_INITIAL),
        (C::Independent, V::Continuous) => Some(NO_INITIAL),
        _ => None,
    }
}

/// A typed value (start values, `info` output).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
        }
    }
}

/// One `ScalarVariable`.
///
/// Code outside this crate builds variables with struct literals, so this struct cannot grow
/// fields without breaking it: the attributes only the validation rules and the writer need
/// (`derivative`, `displayUnit`, which attributes were written) are kept beside it, in the
/// description's `source`.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<Value>,
    /// The variable's unit, or its declared type's.
    pub unit: Option<String>,
    /// The variable's minimum, or its declared type's.
    pub min: Option<f64>,
    /// The variable's maximum, or its declared type's.
    pub max: Option<f64>,
    pub description: Option<String>,
    pub declared_type: Option<String>,
    /// Line of the `ScalarVariable` element in modelDescription.xml (0 when built in code).
    pub line: usize,
}

impl Variable {
    /// `initial` as written, or the default of FMI 2.0 §2.2.7 for the variable's causality
    /// and variability; `None` for inputs, the independent variable and combinations FMI 2.0
    /// does not allow.
    pub(crate) fn initial_or_default(&self) -> Option<Initial> {
        self.initial
            .or_else(|| initial_rule(self.causality, self.variability).and_then(|r| r.default))
    }
}

/// Capabilities of the `CoSimulation` element.
#[derive(Clone, Debug, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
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

/// `DefaultExperiment`.
#[derive(Clone, Debug, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// One `<Unknown>` of ModelStructure (`Outputs`, `Derivatives` or `InitialUnknowns`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputDependency {
    /// 0-based index into [`ModelDescription::variables`].
    pub variable: usize,
    /// 0-based indices of the variables it depends on; `None` when the attribute is absent
    /// (which in FMI 2.0 means: it may depend on every known).
    pub dependencies: Option<Vec<usize>>,
}

/// `BaseUnit`: the unit in SI base units, value_SI = factor · value + offset.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponents of kg, m, s, A, K, mol, cd, rad (the order of [`BaseUnit::EXPONENT_NAMES`]).
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

impl BaseUnit {
    /// The attribute names of the exponents, in the order of [`BaseUnit::exponents`].
    pub const EXPONENT_NAMES: [&'static str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
}

impl Default for BaseUnit {
    fn default() -> Self {
        BaseUnit {
            exponents: [0; 8],
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// `DisplayUnit` of a unit: value_unit = factor · value_display + offset.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// One `Unit` of `UnitDefinitions`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
    /// Line of the `Unit` element (0 when built in code).
    pub line: usize,
}

/// One `Item` of an enumeration type.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

/// One `SimpleType` of `TypeDefinitions`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    /// The type element inside it.
    pub ty: VarType,
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The items of an Enumeration type.
    pub items: Vec<EnumerationItem>,
    /// Line of the `SimpleType` element (0 when built in code).
    pub line: usize,
}

/// One `Category` of `LogCategories`.
#[derive(Clone, Debug, PartialEq)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
    /// Line of the `Category` element (0 when built in code).
    pub line: usize,
}

/// What an importer or exporter knows about an FMU from its modelDescription.xml.
#[derive(Clone, Debug, Default)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    /// `flat` or `structured` (absent means flat).
    pub variable_naming_convention: Option<String>,
    pub number_of_event_indicators: Option<u32>,
    pub co_simulation: Option<CoSimulation>,
    /// `modelIdentifier` of the ModelExchange element, when present.
    pub model_exchange: Option<String>,
    pub default_experiment: Option<DefaultExperiment>,
    pub units: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub variables: Vec<Variable>,
    /// ModelStructure/Outputs, as far as its indices name variables.
    pub outputs: Vec<OutputDependency>,
    /// ModelStructure/Derivatives, as far as its indices name variables.
    pub derivatives: Vec<OutputDependency>,
    /// ModelStructure/InitialUnknowns, as far as its indices name variables.
    pub initial_unknowns: Vec<OutputDependency>,
    /// The indices of `variables`, ordered by name and then index, so that a name's first
    /// variable is found by binary search (a duplicated name is a problem [`crate::validate`]
    /// reports). Four bytes per variable: a map from names kept a copy of each name, 2.5 MB
    /// for a network FMU of 2 000 agents.
    pub(crate) by_name: Vec<u32>,
    /// What [`crate::parse`] read that the public fields do not keep; empty for a description
    /// built in code.
    pub(crate) source: Source,
}

impl ModelDescription {
    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.index_of(name).map(|i| &self.variables[i])
    }

    /// Index of the variable called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        let name_of = |k: u32| self.variables.get(k as usize).map_or("", |v| v.name.as_str());
        let at = self.by_name.partition_point(|&k| name_of(k) < name);
        let &k = self.by_name.get(at)?;
        (name_of(k) == name).then_some(k as usize)
    }

    /// Orders the name index after `variables` changed (the parser does it once).
    pub(crate) fn index_names(&mut self) {
        let vars = &self.variables;
        let mut order: Vec<u32> = (0..vars.len() as u32).collect();
        // stable: of two variables with one name, the first comes first
        order.sort_by(|&a, &b| vars[a as usize].name.cmp(&vars[b as usize].name));
        self.by_name = order;
    }

    /// Frees what only [`crate::validate`] reads: the attributes as written (which the
    /// public fields do not keep) and ModelStructure's lists as written. An importer calls
    /// it once the description is validated; a description without them validates as one
    /// built in code would.
    pub fn forget_source(&mut self) {
        self.source = Source::default();
    }

    /// Whether any output has direct feedthrough: its `dependencies` attribute is absent or
    /// lists at least one variable, or it is an output that ModelStructure does not list.
    pub fn has_feedthrough(&self) -> bool {
        let listed: HashSet<usize> = self.outputs.iter().map(|o| o.variable).collect();
        let unlisted_output = self
            .variables
            .iter()
            .enumerate()
            .any(|(i, v)| v.causality == Causality::Output && !listed.contains(&i));
        unlisted_output
            || self
                .outputs
                .iter()
                .any(|o| o.dependencies.as_ref().is_none_or(|d| !d.is_empty()))
    }

    /// 0-based index of the state whose derivative variable `i` is (its `derivative`
    /// attribute), when it names a variable. Only a description read by [`crate::parse`]
    /// knows `derivative` attributes.
    pub(crate) fn state_of(&self, i: usize) -> Option<usize> {
        let k = self.source.variables.get(i)?.derivative? as usize;
        (1..=self.variables.len()).contains(&k).then(|| k - 1)
    }

    /// The 0-based indices, ascending, that ModelStructure/InitialUnknowns must list
    /// (FMI 2.0 §2.2.8): the outputs with initial approx or calculated, the calculated
    /// parameters, and the continuous states and state derivatives (from `<Derivatives>`)
    /// with initial approx or calculated. The exporter writes this list, the validation
    /// rules expect it.
    pub fn expected_initial_unknowns(&self) -> Vec<usize> {
        let approx_or_calculated = |v: &Variable| {
            matches!(
                v.initial_or_default(),
                Some(Initial::Approx | Initial::Calculated)
            )
        };
        let mut out: Vec<usize> = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| {
                (v.causality == Causality::Output && approx_or_calculated(v))
                    || v.causality == Causality::CalculatedParameter
            })
            .map(|(i, _)| i)
            .collect();
        for d in &self.derivatives {
            for i in [Some(d.variable), self.state_of(d.variable)]
                .into_iter()
                .flatten()
            {
                if approx_or_calculated(&self.variables[i]) {
                    out.push(i);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// What the reader saw beyond the public fields: the schema problems found while reading,
/// the attributes [`Variable`] does not keep, and ModelStructure as written (indices that
/// name no variable cannot be kept in [`OutputDependency`], but must be reported).
#[derive(Clone, Debug, Default)]
pub(crate) struct Source {
    /// Set by [`crate::parse`]; a description built in code has no source.
    pub(crate) read: bool,
    /// Schema problems (see `schema.rs`), in document order.
    pub(crate) problems: Vec<Problem>,
    /// One per variable, in ModelVariables order.
    pub(crate) variables: Vec<VariableSource>,
    pub(crate) outputs: Vec<RawUnknown>,
    pub(crate) derivatives: Vec<RawUnknown>,
    pub(crate) initial_unknowns: Vec<RawUnknown>,
    /// Whether ModelStructure has an `<Outputs>` element (for the message about an output
    /// it does not list).
    pub(crate) outputs_element: bool,
}

/// The attributes of one `ScalarVariable` and its type element that [`Variable`] does not
/// keep.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct VariableSource {
    /// Every attribute value could be read and the type element is there, once. When not,
    /// the schema check has reported why, and the rules about this variable's values stay
    /// silent (they would only repeat the same mistake).
    pub(crate) readable: bool,
    pub(crate) variability_given: bool,
    /// A `start` attribute is present (even one that could not be read).
    pub(crate) start_given: bool,
    /// The variable's own unit, min and max attributes (not its declared type's).
    pub(crate) unit_given: bool,
    pub(crate) min_given: bool,
    pub(crate) max_given: bool,
    pub(crate) display_unit: Option<String>,
    /// The `derivative` attribute: a 1-based index as written.
    pub(crate) derivative: Option<u32>,
}

impl VariableSource {
    /// What a variable built in code is taken to have written: everything it holds.
    pub(crate) fn assumed(v: &Variable) -> Self {
        VariableSource {
            readable: true,
            variability_given: true,
            start_given: v.start.is_some(),
            unit_given: v.unit.is_some(),
            min_given: v.min.is_some(),
            max_given: v.max.is_some(),
            display_unit: None,
            derivative: None,
        }
    }
}

/// One `<Unknown>` as written: 1-based indices, not yet checked against ModelVariables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct RawUnknown {
    /// `None` when the index attribute is missing or not an unsigned integer.
    pub(crate) index: Option<u32>,
    /// The readable entries of `dependencies`; `None` when the attribute is absent.
    pub(crate) dependencies: Option<Vec<u32>>,
    /// Number of entries of `dependenciesKind`; `None` when the attribute is absent.
    pub(crate) kinds: Option<usize>,
    /// Both lists could be read entirely.
    pub(crate) readable: bool,
    pub(crate) line: usize,
}

impl RawUnknown {
    /// An entry of a description built in code.
    pub(crate) fn assumed(u: &OutputDependency) -> Self {
        RawUnknown {
            index: u32::try_from(u.variable + 1).ok(),
            dependencies: u
                .dependencies
                .as_ref()
                .map(|d| d.iter().filter_map(|j| u32::try_from(j + 1).ok()).collect()),
            kinds: None,
            readable: true,
            line: 0,
        }
    }
}
