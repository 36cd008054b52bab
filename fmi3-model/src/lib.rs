//! FMI 3.0 model descriptions, for the FMI 3.0 exporter and the importer (`cosim`) alike:
//! one set of types, their reading from and writing to modelDescription.xml, and the
//! validation rules. The FMI 2.0 twin is `fmi2_model`, whose generic parts this crate uses
//! rather than repeats: the XML reading layer with lines (`fmi2_model::xml`), xs:double,
//! the escaper, the "did you mean" rule, and [`Problem`]/[`Severity`].
//!
//! * `types`: the enumerations with their XML names (base types, causality, variability,
//!   initial, dependency kinds), the causality × variability × initial table of FMI 3.0
//!   ([`initial_rule`]), [`Variable`] (scalar or array, any of the fifteen base types),
//!   [`ModelDescription`] and the rest of the file's contents, and the array sizes of
//!   variables whose dimensions are structural parameters ([`ModelDescription::array_size`]).
//! * `parse`: [`parse`], lenient: it fails only on XML that is not well-formed or whose root
//!   is not `<fmiModelDescription>`, and keeps everything else that is wrong for
//!   [`validate`], with line numbers.
//! * `write`: [`write()`], the file from a description, deterministic (the same description
//!   gives the same bytes).
//! * `validate`: [`validate`], the rules of the standard's text, each with an id ([`RULES`]).
//!   The schema itself is checked by fmpy in the project's Python tests.
//! * `xs`: the values of the fifteen base types as written ([`parse_value`],
//!   [`format_value`], [`parse_start_list`]).
//!
//! An importer reads, refuses what has errors, and sizes its arrays:
//!
//! ```
//! let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
//!   <CoSimulation modelIdentifier="m"/>
//!   <ModelVariables>
//!     <Float64 name="time" valueReference="0" causality="independent"/>
//!     <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
//!     <Float64 name="x" valueReference="2" causality="output">
//!       <Dimension valueReference="1"/>
//!     </Float64>
//!   </ModelVariables>
//!   <ModelStructure>
//!     <Output valueReference="2"/>
//!     <InitialUnknown valueReference="2"/>
//!   </ModelStructure>
//! </fmiModelDescription>"#;
//! let md = fmi3_model::parse(xml)?;
//! assert!(fmi3_model::validate(&md).iter().all(|p| !p.is_error()));
//! let x = md.variable("x").unwrap();
//! assert_eq!(md.array_size(x)?, 3);
//! // the importer sets n to 5 in Configuration Mode
//! assert_eq!(md.array_size_with(x, &[(1, 5)].into())?, 5);
//! // and an exporter writes what it built
//! assert!(fmi3_model::write(&md).contains(r#"<Dimension valueReference="1"/>"#));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod parse;
mod types;
mod validate;
mod write;
mod xs;

#[cfg(test)]
mod tests;

pub use fmi2_model::{escape, hint, xml};
pub use parse::{parse, parse_bytes};
pub use types::{
    initial_rule, Alias, BaseType, BaseUnit, Causality, ClockAttributes, CoSimulation, DefaultExperiment,
    DependencyKind, Dimension, DisplayUnit, EnumerationItem, Initial, InitialRule, IntervalVariability,
    LogCategory, ModelDescription, ModelExchange, ModelStructure, NamingConvention, ScheduledExecution,
    SizeError, TypeDefinition, Unit, Unknown, Value, VarType, Variability, Variable,
};
pub use validate::{validate, Problem, Severity, RULES};
pub use write::write;
pub use xs::{format_value, is_c_identifier, parse_start_list, parse_value};
