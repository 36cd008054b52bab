//! FMI 2.0 model descriptions, for the exporter (`fmi2-slave`) and the importer (`cosim`)
//! alike: one set of types, their reading from and writing to modelDescription.xml, and the
//! validation rules.
//!
//! * `types`: the enumerations with their XML names (causality, variability, initial, base
//!   types) and the causality × variability × initial table of FMI 2.0 §2.2.7, [`Variable`],
//!   [`ModelDescription`] and the rest of the file's contents.
//! * `parse`: [`parse`], lenient: it fails only on XML that is not well-formed, and keeps
//!   everything else that is wrong for [`validate`], with line numbers.
//! * `write`: [`write()`], the file from a description; the exporter writes its
//!   modelDescription.xml with it.
//! * `validate`: [`validate`], the schema (`schema`, checked while reading) and the rules of
//!   the standard's text, each with an id ([`RULES`]).
//! * `hint`, `time`: the one "did you mean" rule and the one time tolerance of the
//!   project, shared by the exporter, the importer and the models.
//! * `xs`: the XML Schema datatypes ([`parse_xs_double`], [`parse_value`]).
//! * `xml`: the one XML reading layer of the project, elements that know their lines:
//!   modelDescription.xml (FMI 2.0 and 3.0) is read into a compact tree of offsets (quick-xml
//!   cuts the text, `xml` checks every piece), a fraction of a DOM's memory, or by roxmltree
//!   when it lies outside the subset that tree reads; the importer's SSP files are read by
//!   roxmltree into an owned tree.
//!
//! Why an own reader rather than the `fmi` crate's: its model drops `unit`, `min`, `max`,
//! type definitions and the difference between an absent and an empty `dependencies`
//! attribute, all of which the importer needs (units for `info`, min/max for start-value
//! checks, dependencies for the Gauss–Seidel order: an output whose `dependencies` attribute
//! is absent or non-empty has direct feedthrough), it reports no lines, and its strict parser
//! refuses files that fmpy and the FMI Library run. The importer reads modelDescription.xml
//! with this crate only.

pub mod hint;
mod parse;
mod schema;
pub mod time;
mod types;
mod validate;
mod write;
pub mod xml;
mod xml_enum;
pub mod xml_out;
mod xs;

#[cfg(test)]
mod tests;

pub use parse::{parse, parse_bytes};
pub use types::{
    BaseUnit, Causality, CoSimulation, DefaultExperiment, DisplayUnit, EnumerationItem, Initial, LogCategory,
    ModelDescription, OutputDependency, SimpleType, Unit, Value, VarType, Variability, Variable,
};
pub use validate::{is_structured_name, validate, Problem, Severity, RULES};
pub use write::write;
pub use xs::{format_xs_double, is_xs_date_time, parse_value, parse_xs_boolean, parse_xs_double};

/// Escapes `&`, `<`, `>`, `'` and `"` for XML and HTML text and attribute values: the one
/// escaper of the project (modelDescription.xml, the FMUs' documentation, the reports).
pub use quick_xml::escape::escape;
