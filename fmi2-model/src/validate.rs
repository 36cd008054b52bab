//! The validation rules of FMI 2.0 model descriptions: the schema (checked while reading,
//! see `schema.rs`) and the rules of the standard's text (§2.2.7 and §2.2.8) that a schema
//! cannot express, with at least every check of fmpy's `validate_fmu`.
//!
//! Every rule has a short id ([`RULES`]) and each problem says what is wrong and how to fix
//! it, with the line where it is, and how much it matters ([`Severity`]): an error for what
//! fmpy's `simulate_fmu` refuses, what the FMI Library does not load, or what would make a run
//! wrong (a reference that points nowhere, an ambiguous definition); a warning for the rest of
//! the standard's text, which fmpy flags only in `validate_fmu` (docs/decisions.md, "Errors
//! and warnings of the validation"). One mistake gives one problem: a rule stays silent about a
//! variable whose attributes could not be read or whose causality, variability and initial
//! do not fit together, since whatever it found there would repeat that first problem.

mod names;
pub use names::is_structured_name;
mod references;
mod structure;
mod variables;

use std::borrow::Cow;
use std::fmt;

use crate::types::{initial_rule, ModelDescription, RawUnknown, Variable, VariableSource};

/// One way a model description departs from FMI 2.0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// Line in modelDescription.xml; `None` for a description built in code.
    pub line: Option<usize>,
    /// The rule's id, one of [`RULES`].
    pub rule: &'static str,
    /// What is wrong and how to fix it.
    pub message: String,
    /// Whether an importer must refuse the file or may run it with a warning.
    pub severity: Severity,
}

/// How much a [`Problem`] matters to an importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// Refuse the FMU: fmpy's `simulate_fmu` refuses it too (the schema and its own checks),
    /// the FMI Library does not load it, or a run would be wrong (a reference that points
    /// nowhere, a definition given twice, a variable of the wrong type).
    Error,
    /// Run the FMU and say what breaks the standard: fmpy simulates such a file and flags it
    /// only in `validate_fmu`, and nothing a run uses is wrong.
    Warning,
}

/// The severity of a rule's problems; for a rule with problems of both kinds, that of most
/// of them, the exceptions being made where the problem is found ([`Problem::warning`]).
pub(crate) fn rule_severity(rule: &str) -> Severity {
    match rule {
        // fmpy's simulate_fmu checks neither (validate_fmu checks the names and
        // ModelStructure only), and a co-simulation run reads ModelStructure only for the
        // outputs' dependencies, which it takes as "all inputs" where they are unlisted
        "variable-name" | "outputs" | "derivatives" | "initial-unknowns" | "dependencies-kind"
        | "dependencies"
        // neither checks these: the FMU's binary decides what its values are, and a second
        // independent variable, a bound that excludes the start or an alias the standard
        // does not allow change nothing the master does
        | "independent" | "min-max" | "start-range" | "value-reference"
        // fmpy's XML reader decodes whatever encoding the declaration names, and so does
        // crate::parse_bytes for ISO-8859-1
        | "encoding" => Severity::Warning,
        _ => Severity::Error,
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(line) = self.line {
            write!(f, "line {line}: ")?;
        }
        write!(f, "{} [{}]", self.message, self.rule)
    }
}

impl Problem {
    /// This problem as a warning: for the problems of an error rule that fmpy simulates and
    /// that leave the run right.
    pub(crate) fn warning(self) -> Self {
        Problem {
            severity: Severity::Warning,
            ..self
        }
    }

    /// Whether an importer must refuse the file.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// Every rule: its id and what it requires.
pub const RULES: &[(&str, &str)] = &[
    // the schema
    (
        "unknown-element",
        "only the elements the FMI 2.0 schema defines, where it allows them",
    ),
    ("element-order", "elements in the schema's order"),
    ("element-count", "no element more often than the schema allows"),
    (
        "missing-element",
        "the required elements: ModelExchange or CoSimulation, ModelVariables, ModelStructure, \
         one type element per ScalarVariable, at least one entry in each list",
    ),
    (
        "unknown-attribute",
        "only the attributes the schema defines for the element",
    ),
    (
        "missing-attribute",
        "the required attributes (fmiVersion, modelName, guid, modelIdentifier, name, \
         valueReference, index, …)",
    ),
    (
        "attribute-value",
        "attribute values of the schema's types: numbers, booleans, enumerations, \
         xs:dateTime, fmiVersion=\"2.0\"",
    ),
    (
        "unexpected-text",
        "no text inside elements: values go in attributes",
    ),
    (
        "encoding",
        "the file is UTF-8 and its XML declaration says so (FMI 2.0 §2.2: modelDescription.xml \
         is encoded in UTF-8)",
    ),
    // names
    ("unique-name", "variable names are unique"),
    (
        "variable-name",
        "variable names follow the naming convention (flat: no line feed, carriage return or \
         tab; structured: the grammar of FMI 2.0 §2.2.9)",
    ),
    (
        "definition-name",
        "unit, display unit, type and log category names are unique, and no type is named \
         like a variable",
    ),
    // variables
    (
        "type-variability",
        "only Real variables are continuous (the default variability)",
    ),
    (
        "causality-variability",
        "causality and variability form a combination FMI 2.0 §2.2.7 allows",
    ),
    (
        "initial",
        "initial takes a value FMI 2.0 §2.2.7 allows for the causality and variability",
    ),
    (
        "start-required",
        "a start value where initial is exact or approx, and for inputs",
    ),
    (
        "start-forbidden",
        "no start value where initial is calculated, nor for the independent variable",
    ),
    ("independent", "at most one independent variable"),
    ("min-max", "min ≤ max"),
    ("start-range", "min ≤ start ≤ max"),
    // references
    (
        "value-reference",
        "variables of one base type share a value reference only as aliases FMI 2.0 allows: \
         not two settable ones, at most one non-constant with a start value, constants only \
         with constants of the same start value",
    ),
    (
        "declared-type",
        "declaredType names a SimpleType of the variable's base type",
    ),
    ("unit", "units are defined in UnitDefinitions"),
    (
        "display-unit",
        "a displayUnit is a DisplayUnit of the variable's unit",
    ),
    (
        "derivative",
        "a derivative attribute names a continuous Real variable other than itself",
    ),
    // ModelStructure
    (
        "model-structure-index",
        "every index and dependencies entry in ModelStructure is a 1-based position in \
         ModelVariables",
    ),
    (
        "outputs",
        "ModelStructure/Outputs lists every output exactly once, and nothing else",
    ),
    (
        "derivatives",
        "ModelStructure/Derivatives lists continuous Real variables with a derivative \
         attribute, each once",
    ),
    (
        "initial-unknowns",
        "ModelStructure/InitialUnknowns lists exactly the outputs with initial approx or \
         calculated, the calculated parameters and the states and derivatives with initial \
         approx or calculated",
    ),
    (
        "dependencies-kind",
        "dependenciesKind comes with dependencies and has as many entries",
    ),
    (
        "dependencies",
        "dependencies name knowns: inputs, continuous states and the independent variable (in \
         InitialUnknowns: inputs, variables with initial exact and the independent variable)",
    ),
];

/// Every problem of `md`, in the order of the file. A description read by [`crate::parse`]
/// is checked completely; one built in code lacks what only the file says (the schema,
/// `derivative` and `displayUnit` attributes, lines), which is then taken as absent.
pub fn validate(md: &ModelDescription) -> Vec<Problem> {
    let cx = Cx::new(md);
    let mut out = md.source.problems.clone();
    names::check(&cx, &mut out);
    variables::check(&cx, &mut out);
    references::check(&cx, &mut out);
    structure::check(&cx, &mut out);
    // stable: problems of one line keep the order of the rules
    out.sort_by_key(|p| p.line.unwrap_or(0));
    out
}

/// What the rules look at: the description, and what its source adds (or what is assumed
/// of a description built in code).
pub(crate) struct Cx<'a> {
    pub(crate) md: &'a ModelDescription,
    pub(crate) vars: &'a [Variable],
    pub(crate) src: Cow<'a, [VariableSource]>,
    pub(crate) outputs: Cow<'a, [RawUnknown]>,
    pub(crate) derivatives: Cow<'a, [RawUnknown]>,
    pub(crate) initial_unknowns: Cow<'a, [RawUnknown]>,
    /// Whether the rules may judge variable i: its attributes could be read, and its
    /// causality, variability and initial fit together.
    pub(crate) trusted: Vec<bool>,
}

impl<'a> Cx<'a> {
    fn new(md: &'a ModelDescription) -> Self {
        let vars = &md.variables[..];
        let (src, outputs, derivatives, initial_unknowns) = if md.source.read {
            (
                Cow::Borrowed(&md.source.variables[..]),
                Cow::Borrowed(&md.source.outputs[..]),
                Cow::Borrowed(&md.source.derivatives[..]),
                Cow::Borrowed(&md.source.initial_unknowns[..]),
            )
        } else {
            let raw = |l: &[crate::types::OutputDependency]| -> Cow<'a, [RawUnknown]> {
                Cow::Owned(l.iter().map(RawUnknown::assumed).collect())
            };
            (
                Cow::Owned(vars.iter().map(VariableSource::assumed).collect()),
                raw(&md.outputs),
                raw(&md.derivatives),
                raw(&md.initial_unknowns),
            )
        };
        let trusted = vars
            .iter()
            .zip(src.iter())
            .map(|(v, s)| {
                s.readable
                    && initial_rule(v.causality, v.variability)
                        .is_some_and(|r| v.initial.is_none_or(|i| r.allowed.contains(&i)))
            })
            .collect();
        Cx {
            md,
            vars,
            src,
            outputs,
            derivatives,
            initial_unknowns,
            trusted,
        }
    }

    /// A problem at `line` (0: no line, for what was built in code).
    pub(crate) fn problem(&self, line: usize, rule: &'static str, message: String) -> Problem {
        debug_assert!(RULES.iter().any(|(id, _)| *id == rule), "unlisted rule {rule}");
        Problem {
            line: (line > 0).then_some(line),
            rule,
            message,
            severity: rule_severity(rule),
        }
    }

    /// How a variable is named in messages.
    pub(crate) fn name(&self, i: usize) -> String {
        format!("variable {:?}", self.vars[i].name)
    }

    /// The 0-based variable a 1-based ModelStructure index names.
    pub(crate) fn position(&self, k: u32) -> Option<usize> {
        (1..=self.vars.len())
            .contains(&(k as usize))
            .then(|| k as usize - 1)
    }
}
