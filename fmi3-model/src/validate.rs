//! The validation rules of FMI 3.0 model descriptions: what the parser could not read
//! (kept while reading) and the rules of the standard's text (§2.4) that a schema cannot
//! express.
//!
//! The FMI 2.0 way (`fmi2_model::validate`): every rule has a short id ([`RULES`]), each
//! problem says what is wrong and how to fix it, with the line where it is, and how much it
//! matters ([`Severity`]): an error for what an importer must refuse or what would make a run
//! wrong (a reference that points nowhere, a definition given twice, an array whose size
//! cannot be known); a warning for the rest of the standard's text, which changes nothing a
//! co-simulation master does. One mistake gives one problem: the rules about a variable's
//! values stay silent about a variable whose attributes could not be read or whose
//! causality, variability and initial do not fit together.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};

pub use fmi2_model::{Problem, Severity};

use crate::types::{
    initial_rule, Causality, Initial, ModelDescription, NamingConvention, TypeDefinition, Unknown, Value,
    VarType, Variability, Variable, VariableSource,
};
use crate::xs::is_c_identifier;

/// Every rule: its id and what it requires.
pub const RULES: &[(&str, &str)] = &[
    // what the parser could not read
    (
        "unknown-element",
        "only the elements FMI 3.0 defines, where it allows them",
    ),
    (
        "missing-element",
        "the required elements: ModelVariables and ModelStructure",
    ),
    (
        "unknown-attribute",
        "only the attributes FMI 3.0 defines for the element",
    ),
    (
        "missing-attribute",
        "the required attributes (modelName, modelIdentifier, name, valueReference, …)",
    ),
    (
        "attribute-value",
        "attribute values of their types: numbers in their type's range, booleans, the \
         enumerations' names, xs:dateTime, hexadecimal Binary start values",
    ),
    // the root element
    ("fmi-version", "fmiVersion is 3.x"),
    (
        "instantiation-token",
        "instantiationToken is given and not empty: the FMU checks it in fmi3Instantiate*",
    ),
    (
        "interface",
        "at least one of ModelExchange, CoSimulation, ScheduledExecution",
    ),
    (
        "model-identifier",
        "every modelIdentifier is a C identifier (it names the binary and prefixes the functions)",
    ),
    // names and references
    ("unique-name", "variable and alias names are unique"),
    (
        "unique-value-reference",
        "value references are unique: FMI 3.0 has no aliases by value reference",
    ),
    (
        "variable-name",
        "variable names are not empty and follow the naming convention (flat: no line feed, \
         carriage return or tab; structured: the grammar of FMI 3.0 §2.4.7.8)",
    ),
    (
        "definition-name",
        "unit, display unit, type and log category names are unique",
    ),
    (
        "declared-type",
        "declaredType names a type definition of the variable's base type; an Enumeration has one",
    ),
    ("unit", "units are defined in UnitDefinitions"),
    (
        "display-unit",
        "a displayUnit is a DisplayUnit of the unit of the variable or its declared type",
    ),
    ("clocks", "clocks lists value references of Clock variables"),
    (
        "derivative",
        "derivative names a Float variable of the same type other than itself",
    ),
    (
        "previous",
        "previous names a variable of the same type other than itself",
    ),
    // the causality × variability × initial table
    (
        "causality-variability",
        "causality and variability form a combination FMI 3.0 Table 21 allows",
    ),
    (
        "type-variability",
        "only Float32 and Float64 variables are continuous; Clocks are discrete inputs, outputs or \
         locals",
    ),
    (
        "initial",
        "initial takes a value FMI 3.0 Table 22 allows for the causality and variability",
    ),
    (
        "start-required",
        "a start value where initial is exact or approx, and for inputs",
    ),
    (
        "start-forbidden",
        "no start value where initial is calculated, nor for the independent variable or a Clock",
    ),
    (
        "independent",
        "exactly one independent variable (FMI 3.0 §2.4.7.4; fmpy's validation wants it too)",
    ),
    (
        "independent-type",
        "the independent variable is a scalar Float32 or Float64",
    ),
    // arrays
    (
        "dimension",
        "a Dimension has exactly one of start and valueReference; a valueReference names a scalar \
         integer structural parameter or constant (UInt64 in the standard)",
    ),
    (
        "dimension-type",
        "a Dimension's valueReference names a UInt64 (another integer type gives the size too, \
         but not the standard's way)",
    ),
    (
        "start-size",
        "a scalar has one start value; an array one per element (in row-major order) or one for all",
    ),
    // values
    ("min-max", "min ≤ max"),
    ("start-range", "min ≤ start ≤ max, for every element of an array"),
    // ModelStructure
    (
        "model-structure-reference",
        "every valueReference and dependencies entry in ModelStructure names a variable",
    ),
    (
        "outputs",
        "ModelStructure/Output lists every output once, in the order of ModelVariables, and \
         nothing else",
    ),
    (
        "continuous-state-derivatives",
        "ModelStructure/ContinuousStateDerivative lists continuous Float variables with a \
         derivative attribute, each once",
    ),
    (
        "initial-unknowns",
        "ModelStructure/InitialUnknown lists exactly the outputs with initial approx or calculated, \
         the calculated parameters, and the continuous states and derivatives with initial approx \
         or calculated",
    ),
    (
        "dependencies-kind",
        "dependenciesKind comes with dependencies and has as many entries",
    ),
    (
        "dependencies",
        "dependencies name knowns: inputs, continuous states and the independent variable (in \
         InitialUnknown also variables with initial exact)",
    ),
];

/// The severity of a rule's problems.
pub(crate) fn rule_severity(rule: &str) -> Severity {
    match rule {
        // a co-simulation master reads ModelStructure only for the outputs' dependencies, and
        // takes an unlisted or wrongly listed output as depending on every input
        "outputs" | "continuous-state-derivatives" | "initial-unknowns" | "dependencies-kind"
        | "dependencies"
        // the FMU's binary decides its values: bounds that exclude the start, a second
        // independent variable or a name with a tab change nothing the master does
        | "min-max" | "start-range" | "independent" | "variable-name"
        // the size is still known: the value is an integer
        | "dimension-type" => Severity::Warning,
        _ => Severity::Error,
    }
}

/// Every problem of `md`, in the order of the file (problems of one line in the order of the
/// rules). A description read by [`crate::parse`] is checked completely; one built in code
/// has no lines and is taken to have written what it holds.
pub fn validate(md: &ModelDescription) -> Vec<Problem> {
    let cx = Cx::new(md);
    let mut out = md.source.problems.clone();
    root(&cx, &mut out);
    names(&cx, &mut out);
    definitions(&cx, &mut out);
    variables(&cx, &mut out);
    references(&cx, &mut out);
    dimensions(&cx, &mut out);
    structure(&cx, &mut out);
    out.sort_by_key(|p| p.line.unwrap_or(0));
    out
}

/// What the rules look at.
struct Cx<'a> {
    md: &'a ModelDescription,
    vars: &'a [Variable],
    src: Cow<'a, [VariableSource]>,
    /// Value reference → index of its first variable.
    by_vr: HashMap<u32, usize>,
    /// Whether the rules may judge variable i's values: its attributes could be read, and
    /// its causality, variability and initial fit together.
    trusted: Vec<bool>,
}

impl<'a> Cx<'a> {
    fn new(md: &'a ModelDescription) -> Self {
        let vars = &md.variables[..];
        // a description read and then changed in code may have more or fewer variables than
        // the parser saw: those it did not see are taken as built in code
        let assumed = |v: &Variable| VariableSource {
            readable: true,
            start_given: !v.start.is_empty(),
        };
        let src: Cow<'a, [VariableSource]> = if md.source.read && md.source.variables.len() == vars.len() {
            Cow::Borrowed(&md.source.variables[..])
        } else {
            Cow::Owned(
                vars.iter()
                    .enumerate()
                    .map(|(i, v)| md.source.variables.get(i).cloned().unwrap_or_else(|| assumed(v)))
                    .collect(),
            )
        };
        let trusted = vars
            .iter()
            .zip(src.iter())
            .map(|(v, s)| s.readable && combination_ok(v))
            .collect();
        Cx {
            md,
            vars,
            src,
            by_vr: md.vr_index(),
            trusted,
        }
    }

    fn var(&self, vr: u32) -> Option<&'a Variable> {
        self.by_vr.get(&vr).map(|&i| &self.vars[i])
    }
}

/// A problem at `line` (0: no line, for what was built in code).
fn problem(line: usize, rule: &'static str, message: String) -> Problem {
    debug_assert!(RULES.iter().any(|(id, _)| *id == rule), "unlisted rule {rule}");
    Problem {
        line: (line > 0).then_some(line),
        rule,
        message,
        severity: rule_severity(rule),
    }
}

/// How a variable is named in messages.
fn name(v: &Variable) -> String {
    format!("variable {:?}", v.name)
}

/// Whether causality, variability and initial of `v` fit together (and with its type).
fn combination_ok(v: &Variable) -> bool {
    if v.ty == VarType::Clock {
        return matches!(
            v.causality,
            Causality::Input | Causality::Output | Causality::Local
        ) && v.variability == Variability::Discrete;
    }
    if v.variability == Variability::Continuous && !v.ty.is_float() {
        return false;
    }
    initial_rule(v.causality, v.variability).is_some_and(|r| v.initial.is_none_or(|i| r.allowed.contains(&i)))
}

fn root(cx: &Cx, out: &mut Vec<Problem>) {
    let md = cx.md;
    let line = md.source.root_line;
    if !md.fmi_version.starts_with("3.") {
        out.push(problem(
            line,
            "fmi-version",
            if md.fmi_version.is_empty() {
                "fmiModelDescription has no fmiVersion; write fmiVersion=\"3.0\"".to_string()
            } else {
                format!(
                    "fmiVersion is {:?}, not 3.x: this reader is for FMI 3.0; write fmiVersion=\"3.0\" or \
                     read the file as the version it says",
                    md.fmi_version
                )
            },
        ));
    }
    if md.instantiation_token.trim().is_empty() {
        out.push(problem(
            line,
            "instantiation-token",
            "fmiModelDescription has no instantiationToken (or an empty one); the importer passes it \
             to fmi3Instantiate*, which checks it: give one, e.g. a UUID in braces"
                .to_string(),
        ));
    }
    if md.model_exchange.is_none() && md.co_simulation.is_none() && md.scheduled_execution.is_none() {
        out.push(problem(
            line,
            "interface",
            "no <ModelExchange>, <CoSimulation> or <ScheduledExecution>: an FMU has at least one interface"
                .to_string(),
        ));
    }
    let ids = [
        md.model_exchange
            .as_ref()
            .map(|i| ("ModelExchange", i.model_identifier.as_str(), i.line)),
        md.co_simulation
            .as_ref()
            .map(|i| ("CoSimulation", i.model_identifier.as_str(), i.line)),
        md.scheduled_execution
            .as_ref()
            .map(|i| ("ScheduledExecution", i.model_identifier.as_str(), i.line)),
    ];
    for (element, id, line) in ids.into_iter().flatten() {
        if !is_c_identifier(id) {
            out.push(problem(
                line,
                "model-identifier",
                format!(
                    "<{element}> modelIdentifier={id:?} is not a C identifier (letters, digits and _, not \
                     starting with a digit): it names the binary and prefixes its functions"
                ),
            ));
        }
    }
}

fn names(cx: &Cx, out: &mut Vec<Problem>) {
    let flat = cx.md.variable_naming_convention != Some(NamingConvention::Structured);
    let mut seen: HashMap<&str, usize> = HashMap::new();
    let mut seen_vr: HashMap<u32, &Variable> = HashMap::new();
    for v in cx.vars {
        let names = std::iter::once((v.name.as_str(), v.line))
            .chain(v.aliases.iter().map(|a| (a.name.as_str(), a.line)));
        for (n, line) in names {
            if let Some(first) = seen.insert(n, line) {
                out.push(problem(
                    line,
                    "unique-name",
                    format!(
                        "the name {n:?} is given a second time{}; rename one of them",
                        if first > 0 {
                            format!(" (first on line {first})")
                        } else {
                            String::new()
                        }
                    ),
                ));
                seen.insert(n, first);
            }
            if n.is_empty() || (flat && n.contains(['\n', '\r', '\t'])) {
                out.push(problem(
                    line,
                    "variable-name",
                    format!("the name {n:?} is empty or holds a line feed, carriage return or tab"),
                ));
            } else if !flat && !fmi2_model::is_structured_name(n) {
                out.push(problem(
                    line,
                    "variable-name",
                    format!(
                        "the name {n:?} does not follow the structured naming convention (FMI 3.0 §2.4.7.8: \
                         identifiers joined by '.', array indices in [..], der(..), or 'quoted names')"
                    ),
                ));
            }
        }
        if let Some(first) = seen_vr.get(&v.vr) {
            out.push(problem(
                v.line,
                "unique-value-reference",
                format!(
                    "{} has valueReference {}, as {:?} has: FMI 3.0 value references are unique (aliases \
                     are <Alias> elements); give it another",
                    name(v),
                    v.vr,
                    first.name
                ),
            ));
        } else {
            seen_vr.insert(v.vr, v);
        }
    }
}

fn definitions(cx: &Cx, out: &mut Vec<Problem>) {
    let md = cx.md;
    let unique = |what: &str, items: Vec<(&str, usize)>, out: &mut Vec<Problem>| {
        let mut seen = HashSet::new();
        for (n, line) in items {
            if !seen.insert(n) {
                out.push(problem(
                    line,
                    "definition-name",
                    format!("the {what} {n:?} is defined twice; remove or rename one"),
                ));
            }
        }
    };
    unique(
        "unit",
        md.units.iter().map(|u| (u.name.as_str(), u.line)).collect(),
        out,
    );
    for u in &md.units {
        unique(
            "display unit",
            u.display_units
                .iter()
                .map(|d| (d.name.as_str(), u.line))
                .collect(),
            out,
        );
    }
    unique(
        "type",
        md.type_definitions
            .iter()
            .map(|t| (t.name.as_str(), t.line))
            .collect(),
        out,
    );
    unique(
        "log category",
        md.log_categories
            .iter()
            .map(|c| (c.name.as_str(), c.line))
            .collect(),
        out,
    );
    for t in &md.type_definitions {
        units_of(
            cx,
            &t.unit,
            &t.display_unit,
            t.line,
            &format!("type {:?}", t.name),
            out,
        );
        bounds(t.ty, &t.min, &t.max, t.line, &format!("type {:?}", t.name), out);
    }
}

/// The `unit` and `displayUnit` rules for one variable or type.
fn units_of(
    cx: &Cx,
    unit: &Option<String>,
    display_unit: &Option<String>,
    line: usize,
    who: &str,
    out: &mut Vec<Problem>,
) {
    let md = cx.md;
    let Some(u) = unit else {
        if let Some(d) = display_unit {
            out.push(problem(
                line,
                "display-unit",
                format!("{who} has displayUnit {d:?} but no unit; give the unit the display unit belongs to"),
            ));
        }
        return;
    };
    let Some(def) = md.units.iter().find(|x| &x.name == u) else {
        let hint = fmi2_model::hint::did_you_mean(u, md.units.iter().map(|x| x.name.as_str()))
            .map(|s| format!(" (did you mean {s:?}?)"))
            .unwrap_or_default();
        out.push(problem(
            line,
            "unit",
            format!(
                "{who} has unit {u:?}, which UnitDefinitions does not define{hint}; add a <Unit name={u:?}>"
            ),
        ));
        return;
    };
    if let Some(d) = display_unit {
        if !def.display_units.iter().any(|x| &x.name == d) {
            out.push(problem(
                line,
                "display-unit",
                format!("{who} has displayUnit {d:?}, which is not a DisplayUnit of unit {u:?}"),
            ));
        }
    }
}

/// The `min-max` rule.
fn bounds(
    ty: VarType,
    min: &Option<Value>,
    max: &Option<Value>,
    line: usize,
    who: &str,
    out: &mut Vec<Problem>,
) {
    if let (Some(lo), Some(hi)) = (min, max) {
        if lt(hi, lo) {
            out.push(problem(
                line,
                "min-max",
                format!(
                    "{who} has min {} above max {}",
                    crate::format_value(ty, lo),
                    crate::format_value(ty, hi)
                ),
            ));
        }
    }
}

/// a < b for two numbers of one type (exact for integers of either sign).
fn lt(a: &Value, b: &Value) -> bool {
    let int = |v: &Value| match *v {
        Value::Int(x) => Some(i128::from(x)),
        Value::UInt(x) => Some(i128::from(x)),
        _ => None,
    };
    match (int(a), int(b)) {
        (Some(x), Some(y)) => x < y,
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => x < y,
            _ => false,
        },
    }
}

/// The declared type of `v`, if it names one.
fn declared<'a>(cx: &Cx<'a>, v: &Variable) -> Option<&'a TypeDefinition> {
    let t = v.declared_type.as_ref()?;
    cx.md.type_definitions.iter().find(|d| &d.name == t)
}

fn variables(cx: &Cx, out: &mut Vec<Problem>) {
    let mut independent: Option<&Variable> = None;
    for (i, v) in cx.vars.iter().enumerate() {
        let who = name(v);
        if !cx.src[i].readable {
            continue;
        }
        // the table
        if v.ty == VarType::Clock {
            if !combination_ok(v) {
                out.push(problem(
                    v.line,
                    "type-variability",
                    format!(
                        "{who} is a Clock with causality {} and variability {}: a Clock is an input, output \
                         or local, and discrete",
                        v.causality, v.variability
                    ),
                ));
            }
        } else if v.variability == Variability::Continuous && !v.ty.is_float() {
            out.push(problem(
                v.line,
                "type-variability",
                format!(
                    "{who} is a continuous {}: only Float32 and Float64 variables are continuous; make it \
                     discrete (the default for its type)",
                    v.ty
                ),
            ));
        } else {
            match initial_rule(v.causality, v.variability) {
                None => out.push(problem(
                    v.line,
                    "causality-variability",
                    format!(
                        "{who} has causality {} with variability {}, which FMI 3.0 does not allow{}",
                        v.causality,
                        v.variability,
                        match v.causality {
                            Causality::Parameter
                            | Causality::StructuralParameter
                            | Causality::CalculatedParameter => "; parameters are fixed or tunable",
                            Causality::Input => "; inputs are discrete or continuous",
                            Causality::Independent => "; the independent variable is continuous",
                            _ => "",
                        }
                    ),
                )),
                Some(rule) => {
                    if let Some(init) = v.initial.filter(|x| !rule.allowed.contains(x)) {
                        let allowed = if rule.allowed.is_empty() {
                            "no initial attribute".to_string()
                        } else {
                            rule.allowed
                                .iter()
                                .map(|x| x.xml_name())
                                .collect::<Vec<_>>()
                                .join(" or ")
                        };
                        out.push(problem(
                            v.line,
                            "initial",
                            format!(
                                "{who} has initial {init}, but causality {} with variability {} allows {allowed}",
                                v.causality, v.variability
                            ),
                        ));
                    }
                }
            }
        }
        if v.causality == Causality::Independent {
            if !v.ty.is_float() || v.is_array() {
                out.push(problem(
                    v.line,
                    "independent-type",
                    format!(
                        "{who} is the independent variable, a {}: it must be a scalar Float32 or Float64",
                        v.ty
                    ),
                ));
            }
            match independent {
                Some(first) => out.push(problem(
                    v.line,
                    "independent",
                    format!(
                        "{who} is a second independent variable ({:?} is the first); an FMU has exactly one",
                        first.name
                    ),
                )),
                None => independent = Some(v),
            }
        }
        if !cx.trusted[i] {
            continue;
        }
        // start values
        let has_start = cx.src[i].start_given;
        let init = v.initial_or_default();
        if v.ty == VarType::Clock || v.causality == Causality::Independent {
            if has_start {
                out.push(problem(
                    v.line,
                    "start-forbidden",
                    format!(
                        "{who} has a start value, which {} does not have; remove it",
                        if v.ty == VarType::Clock {
                            "a Clock"
                        } else {
                            "the independent variable (its start is fmi3EnterInitializationMode's startTime)"
                        }
                    ),
                ));
            }
        } else if init == Some(Initial::Calculated) && has_start {
            out.push(problem(
                v.line,
                "start-forbidden",
                format!("{who} has initial calculated (written or by default) and a start value; remove the start or make initial exact or approx"),
            ));
        } else if !has_start
            && (matches!(init, Some(Initial::Exact | Initial::Approx)) || v.causality == Causality::Input)
        {
            out.push(problem(
                v.line,
                "start-required",
                format!(
                    "{who} has no start value, which {} needs; give one",
                    if v.causality == Causality::Input {
                        "an input".to_string()
                    } else {
                        format!(
                            "initial {} (written or by default)",
                            init.map_or("", |x| x.xml_name())
                        )
                    }
                ),
            ));
        }
        // bounds, from the variable or its declared type
        let decl = declared(cx, v).filter(|d| d.ty == v.ty);
        let min = v.min.clone().or_else(|| decl.and_then(|d| d.min.clone()));
        let max = v.max.clone().or_else(|| decl.and_then(|d| d.max.clone()));
        bounds(v.ty, &v.min, &v.max, v.line, &who, out);
        for s in &v.start {
            let below = min.as_ref().filter(|m| lt(s, m));
            let above = max.as_ref().filter(|m| lt(m, s));
            if let Some(b) = below.or(above) {
                out.push(problem(
                    v.line,
                    "start-range",
                    format!(
                        "{who} has start {} {} its {} {}",
                        crate::format_value(v.ty, s),
                        if below.is_some() { "below" } else { "above" },
                        if below.is_some() { "min" } else { "max" },
                        crate::format_value(v.ty, b)
                    ),
                ));
                break;
            }
        }
        // units
        if v.ty.is_float() {
            let unit = v.unit.clone().or_else(|| decl.and_then(|d| d.unit.clone()));
            units_of(cx, &unit, &v.display_unit, v.line, &who, out);
            for a in v.aliases.iter().filter(|a| a.display_unit.is_some()) {
                let line = if a.line > 0 { a.line } else { v.line };
                let alias = format!("alias {:?} of {who}", a.name);
                match &unit {
                    // an undefined unit is already reported for the variable
                    Some(u) if !cx.md.units.iter().any(|x| &x.name == u) => {}
                    _ => units_of(cx, &unit, &a.display_unit, line, &alias, out),
                }
            }
        }
    }
    if independent.is_none() {
        out.push(problem(
            cx.md.source.variables_line,
            "independent",
            "no variable has causality independent; FMI 3.0 wants exactly one (usually a Float64 \"time\", \
             without start value)"
                .to_string(),
        ));
    }
}

fn references(cx: &Cx, out: &mut Vec<Problem>) {
    for v in cx.vars {
        let who = name(v);
        match (&v.declared_type, declared(cx, v)) {
            (None, _) if v.ty == VarType::Enumeration => out.push(problem(
                v.line,
                "declared-type",
                format!("{who} is an Enumeration without declaredType; name its EnumerationType"),
            )),
            (Some(t), None) => {
                let hint =
                    fmi2_model::hint::did_you_mean(t, cx.md.type_definitions.iter().map(|d| d.name.as_str()))
                        .map(|s| format!(" (did you mean {s:?}?)"))
                        .unwrap_or_default();
                out.push(problem(
                    v.line,
                    "declared-type",
                    format!("{who} has declaredType {t:?}, which TypeDefinitions does not define{hint}"),
                ));
            }
            (Some(t), Some(d)) if d.ty != v.ty => out.push(problem(
                v.line,
                "declared-type",
                format!(
                    "{who} is a {} but its declaredType {t:?} is a {}; use a {}",
                    v.ty,
                    d.ty.type_definition_name(),
                    v.ty.type_definition_name()
                ),
            )),
            _ => {}
        }
        for c in &v.clocks {
            if cx.var(*c).is_none_or(|x| x.ty != VarType::Clock) {
                out.push(problem(
                    v.line,
                    "clocks",
                    format!(
                        "{who} lists {c} in clocks, which is {}: clocks names Clock variables",
                        cx.var(*c)
                            .map_or("no variable's value reference".to_string(), |x| format!(
                                "the {} {:?}",
                                x.ty, x.name
                            ))
                    ),
                ));
            }
        }
        if let Some(d) = v.derivative {
            match cx.var(d) {
                Some(s) if s.ty == v.ty && s.vr != v.vr => {}
                Some(s) => {
                    out.push(problem(
                        v.line,
                        "derivative",
                        format!(
                        "{who} is the derivative of {:?}, which is {}: derivative names another {} variable",
                        s.name,
                        if s.vr == v.vr { "itself".to_string() } else { format!("a {}", s.ty) },
                        v.ty
                    ),
                    ))
                }
                None => out.push(problem(
                    v.line,
                    "derivative",
                    format!("{who} has derivative {d}, which is no variable's value reference"),
                )),
            }
        }
        if let Some(p) = v.previous {
            match cx.var(p) {
                Some(s) if s.ty == v.ty && s.vr != v.vr => {}
                Some(s) => out.push(problem(
                    v.line,
                    "previous",
                    format!(
                        "{who} has previous {p}, {:?}, which is {}: previous names another variable of its type",
                        s.name,
                        if s.vr == v.vr { "itself".to_string() } else { format!("a {}", s.ty) }
                    ),
                )),
                None => out.push(problem(
                    v.line,
                    "previous",
                    format!("{who} has previous {p}, which is no variable's value reference"),
                )),
            }
        }
    }
}

fn dimensions(cx: &Cx, out: &mut Vec<Problem>) {
    for (i, v) in cx.vars.iter().enumerate() {
        let who = name(v);
        let mut sizes_known = true;
        for d in &v.dimensions {
            let line = if d.line > 0 { d.line } else { v.line };
            match (d.start, d.value_reference) {
                (Some(_), None) => {}
                (None, Some(vr)) => match cx.var(vr) {
                    None => {
                        sizes_known = false;
                        out.push(problem(
                            line,
                            "dimension",
                            format!("{who}: a Dimension has valueReference {vr}, which no variable has"),
                        ));
                    }
                    Some(p) => {
                        let structural = p.causality == Causality::StructuralParameter
                            || p.variability == Variability::Constant;
                        if !structural || !p.ty.is_integer() || p.is_array() {
                            sizes_known = false;
                            out.push(problem(
                                line,
                                "dimension",
                                format!(
                                    "{who}: a Dimension refers to {:?}, {} with causality {} and variability {}: an array size is a \
                                     scalar integer (UInt64) structural parameter or constant",
                                    p.name,
                                    if p.is_array() { format!("an array of {}", p.ty) } else { format!("a {}", p.ty) },
                                    p.causality,
                                    p.variability
                                ),
                            ));
                        } else if p.ty != VarType::UInt64 {
                            out.push(problem(
                                line,
                                "dimension-type",
                                format!(
                                    "{who}: a Dimension refers to {:?}, a {}: FMI 3.0 sizes arrays with UInt64 variables \
                                     (fmi3GetUInt64 is what an importer calls for the size); make it a UInt64",
                                    p.name, p.ty
                                ),
                            ));
                        }
                    }
                },
                _ => {
                    sizes_known = false;
                    out.push(problem(
                        line,
                        "dimension",
                        format!(
                            "{who}: a Dimension has {}; give exactly one of start (a fixed size) and valueReference (a \
                             structural parameter)",
                            if d.start.is_some() { "both start and valueReference" } else { "neither start nor valueReference" }
                        ),
                    ));
                }
            }
        }
        if !cx.trusted[i] || !sizes_known || v.start.is_empty() || v.ty == VarType::Clock {
            continue;
        }
        let n = v.start.len() as u64;
        if !v.is_array() {
            if n != 1 {
                out.push(problem(
                    v.line,
                    "start-size",
                    format!("{who} is a scalar with {n} start values; give one, or add its <Dimension>s"),
                ));
            }
            continue;
        }
        match cx.md.array_size(v) {
            Ok(size) if n == size || n == 1 => {}
            Ok(size) => out.push(problem(
                v.line,
                "start-size",
                format!(
                    "{who} is an array of {size} elements (its structural parameters at their start values) with {n} \
                     start values; give {size} (row-major order) or one for all"
                ),
            )),
            // the structural parameter has no usable start: the start-required rule says why
            Err(_) => {}
        }
    }
}

fn structure(cx: &Cx, out: &mut Vec<Problem>) {
    let ms = &cx.md.model_structure;
    let lists: [(&str, &[Unknown]); 5] = [
        ("Output", &ms.outputs),
        ("ContinuousStateDerivative", &ms.continuous_state_derivatives),
        ("ClockedState", &ms.clocked_states),
        ("InitialUnknown", &ms.initial_unknowns),
        ("EventIndicator", &ms.event_indicators),
    ];
    // the continuous states: the variables the derivatives are of
    let states: HashSet<u32> = ms
        .continuous_state_derivatives
        .iter()
        .filter_map(|u| cx.var(u.vr)?.derivative)
        .collect();
    for (element, list) in lists {
        let mut seen = HashSet::new();
        for u in list {
            let Some(v) = cx.var(u.vr) else {
                out.push(problem(
                    u.line,
                    "model-structure-reference",
                    format!("<{element}> valueReference {} names no variable", u.vr),
                ));
                continue;
            };
            if !seen.insert(u.vr) {
                let rule = match element {
                    "Output" => "outputs",
                    "InitialUnknown" => "initial-unknowns",
                    _ => "continuous-state-derivatives",
                };
                if element != "ClockedState" && element != "EventIndicator" {
                    out.push(problem(
                        u.line,
                        rule,
                        format!("<{element}> lists {} twice", name(v)),
                    ));
                }
            }
            match element {
                "Output" if v.causality != Causality::Output => out.push(problem(
                    u.line,
                    "outputs",
                    format!("<Output> lists {}, whose causality is {}, not output", name(v), v.causality),
                )),
                "ContinuousStateDerivative"
                    if !(v.ty.is_float() && v.variability == Variability::Continuous && v.derivative.is_some()) =>
                {
                    out.push(problem(
                        u.line,
                        "continuous-state-derivatives",
                        format!(
                            "<ContinuousStateDerivative> lists {}, which is not a continuous Float variable with a \
                             derivative attribute",
                            name(v)
                        ),
                    ))
                }
                _ => {}
            }
            match (&u.dependencies, &u.dependencies_kind) {
                (None, Some(_)) => out.push(problem(
                    u.line,
                    "dependencies-kind",
                    format!(
                        "<{element}> of {} has dependenciesKind without dependencies",
                        name(v)
                    ),
                )),
                (Some(d), Some(k)) if d.len() != k.len() => out.push(problem(
                    u.line,
                    "dependencies-kind",
                    format!(
                        "<{element}> of {} has {} dependencies but {} dependenciesKind entries",
                        name(v),
                        d.len(),
                        k.len()
                    ),
                )),
                _ => {}
            }
            for d in u.dependencies.iter().flatten() {
                let Some(k) = cx.var(*d) else {
                    out.push(problem(
                        u.line,
                        "model-structure-reference",
                        format!(
                            "<{element}> of {} depends on value reference {d}, which names no variable",
                            name(v)
                        ),
                    ));
                    continue;
                };
                let known = matches!(k.causality, Causality::Input | Causality::Independent)
                    || states.contains(&k.vr)
                    || (element == "InitialUnknown" && k.initial_or_default() == Some(Initial::Exact))
                    || (element == "ClockedState" || element == "EventIndicator");
                if !known {
                    out.push(problem(
                        u.line,
                        "dependencies",
                        format!(
                            "<{element}> of {} depends on {}, which is not a known here (an input, a continuous \
                             state or the independent variable{})",
                            name(v),
                            name(k),
                            if element == "InitialUnknown" { ", or a variable with initial exact" } else { "" }
                        ),
                    ));
                }
            }
        }
    }
    // every output, in ModelVariables order
    let outputs: Vec<u32> = cx
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.vr)
        .collect();
    let listed: Vec<u32> = ms.outputs.iter().map(|u| u.vr).collect();
    for v in cx.vars.iter().filter(|v| v.causality == Causality::Output) {
        if !listed.contains(&v.vr) {
            out.push(problem(
                v.line,
                "outputs",
                format!(
                    "{} is an output that ModelStructure does not list; add <Output valueReference=\"{}\"/>",
                    name(v),
                    v.vr
                ),
            ));
        }
    }
    let listed_outputs: Vec<u32> = listed.iter().copied().filter(|vr| outputs.contains(vr)).collect();
    let expected_order: Vec<u32> = outputs.iter().copied().filter(|vr| listed.contains(vr)).collect();
    if listed_outputs != expected_order {
        let line = ms.outputs.first().map_or(0, |u| u.line);
        out.push(problem(
            line,
            "outputs",
            "ModelStructure lists the outputs in another order than ModelVariables; list them in the same order"
                .to_string(),
        ));
    }
    // the initial unknowns
    let expected: HashSet<u32> = cx
        .md
        .expected_initial_unknowns()
        .into_iter()
        .filter(|vr| cx.trusted[cx.by_vr[vr]])
        .collect();
    let given: HashSet<u32> = ms.initial_unknowns.iter().map(|u| u.vr).collect();
    for v in cx
        .vars
        .iter()
        .filter(|v| expected.contains(&v.vr) && !given.contains(&v.vr))
    {
        out.push(problem(
            v.line,
            "initial-unknowns",
            format!(
                "{} is determined in Initialization Mode (initial approx or calculated) but ModelStructure has no \
                 <InitialUnknown valueReference=\"{}\"/>",
                name(v),
                v.vr
            ),
        ));
    }
    for u in ms.initial_unknowns.iter() {
        if let Some(v) = cx.var(u.vr) {
            let i = cx.by_vr[&u.vr];
            if cx.trusted[i] && !expected.contains(&u.vr) {
                out.push(problem(
                    u.line,
                    "initial-unknowns",
                    format!(
                        "<InitialUnknown> lists {}, which is not an output, calculated parameter, state or \
                         derivative with initial approx or calculated",
                        name(v)
                    ),
                ));
            }
        }
    }
}
