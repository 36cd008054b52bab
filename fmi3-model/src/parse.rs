//! Reading an FMI 3.0 modelDescription.xml into a [`ModelDescription`], one phase per part
//! of the file: the root attributes, the three interfaces, UnitDefinitions,
//! TypeDefinitions, LogCategories, DefaultExperiment, ModelVariables and ModelStructure.
//!
//! The reader is lenient, as `fmi2_model`'s is: only XML that is not well-formed (or has
//! another root element) fails. A value it cannot read is left at its FMI default and kept
//! as a problem for [`crate::validate`], with its line, so that one run lists every mistake
//! of a file.
//!
//! `<Annotations>` (vendor data the standard leaves to tools) are allowed everywhere the
//! schema allows them and not kept: neither the exporter nor the importer of this project
//! reads them, so a file read and written again loses them.

use fmi2_model::xml::{self, View};
use fmi2_model::{parse_xs_boolean, parse_xs_double};

use crate::types::{
    Alias, BaseUnit, Causality, ClockAttributes, CoSimulation, DefaultExperiment, DependencyKind, Dimension,
    DisplayUnit, EnumerationItem, Initial, IntervalVariability, LogCategory, ModelDescription, ModelExchange,
    ModelStructure, NamingConvention, ScheduledExecution, TypeDefinition, Unit, Unknown, Value, VarType,
    Variability, Variable, VariableSource,
};
use crate::validate::{rule_severity, Problem};
use crate::xs::{parse_start_list, parse_value};

/// The root element's name.
const ROOT: &str = "fmiModelDescription";

/// The attributes of `<fmiModelDescription>`.
const ROOT_ATTRIBUTES: &[&str] = &[
    "fmiVersion",
    "modelName",
    "instantiationToken",
    "description",
    "author",
    "version",
    "copyright",
    "license",
    "generationTool",
    "generationDateAndTime",
    "variableNamingConvention",
];

/// The attributes the three interface elements share.
const INTERFACE_ATTRIBUTES: &[&str] = &[
    "modelIdentifier",
    "needsExecutionTool",
    "canBeInstantiatedOnlyOncePerProcess",
    "canGetAndSetFMUState",
    "canSerializeFMUState",
    "providesDirectionalDerivatives",
    "providesAdjointDerivatives",
    "providesPerElementDependencies",
];

/// Model Exchange's own attributes.
const ME_ATTRIBUTES: &[&str] = &["needsCompletedIntegratorStep", "providesEvaluateDiscreteStates"];

/// Co-Simulation's own attributes.
const CS_ATTRIBUTES: &[&str] = &[
    "canHandleVariableCommunicationStepSize",
    "fixedInternalStepSize",
    "maxOutputDerivativeOrder",
    "recommendedIntermediateInputSmoothness",
    "providesIntermediateUpdate",
    "mightReturnEarlyFromDoStep",
    "canReturnEarlyAfterIntermediateUpdate",
    "hasEventMode",
    "providesEvaluateDiscreteStates",
];

/// The attributes of a Clock variable or ClockType.
const CLOCK_ATTRIBUTES: &[&str] = &[
    "canBeDeactivated",
    "priority",
    "intervalVariability",
    "intervalDecimal",
    "shiftDecimal",
    "supportsFraction",
    "resolution",
    "intervalCounter",
    "shiftCounter",
];

/// The attributes a type definition and a variable of base type `ty` share.
fn type_attributes(ty: VarType) -> Vec<&'static str> {
    let mut a = Vec::new();
    if ty.has_bounds() {
        a.extend(["quantity", "min", "max"]);
    }
    if ty.is_float() {
        a.extend(["unit", "displayUnit", "relativeQuantity", "unbounded", "nominal"]);
    }
    match ty {
        VarType::Binary => a.extend(["mimeType", "maxSize"]),
        VarType::Clock => a.extend(CLOCK_ATTRIBUTES),
        _ => {}
    }
    a
}

/// The attributes of a variable of base type `ty` (a Clock's `start` included: it has its
/// own message).
fn variable_attributes(ty: VarType) -> Vec<&'static str> {
    let mut a = vec![
        "name",
        "valueReference",
        "description",
        "causality",
        "variability",
        "canHandleMultipleSetPerTimeInstant",
        "clocks",
        "declaredType",
    ];
    if ty != VarType::Clock {
        a.extend(["intermediateUpdate", "previous", "initial"]);
    }
    if !ty.start_as_elements() {
        a.push("start");
    }
    if ty.is_float() {
        a.extend(["derivative", "reinit"]);
    }
    a.extend(type_attributes(ty));
    a
}

/// Parses an FMI 3.0 modelDescription.xml. Fails only on XML that is not well-formed or
/// whose root is not `<fmiModelDescription>` (errors read "line N: what is wrong");
/// everything else that is wrong is kept for [`crate::validate`].
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    xml::read_view(xml, parse_root)?
}

/// [`parse`] of the root element.
fn parse_root(root: View<'_>) -> Result<ModelDescription, String> {
    if root.qname() != ROOT {
        return Err(format!(
            "line {}: the root element is <{}>, expected <{ROOT}>",
            root.line(),
            root.qname()
        ));
    }
    let mut r = Reader::default();
    let mut md = ModelDescription::default();
    r.root_attributes(root, &mut md);
    r.interfaces(root, &mut md);
    md.units = r.unit_definitions(root);
    md.type_definitions = r.type_definitions(root);
    md.log_categories = r.log_categories(root);
    md.default_experiment = root.child("DefaultExperiment").map(|e| r.default_experiment(e));
    let (variables, sources) = r.model_variables(root);
    md.variables = variables;
    md.source.variables = sources;
    md.model_structure = r.model_structure(root);
    r.unknown_children(
        root,
        &[
            "ModelExchange",
            "CoSimulation",
            "ScheduledExecution",
            "UnitDefinitions",
            "TypeDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure",
            "Annotations",
        ],
    );
    if root.child("ModelVariables").is_none() {
        r.problem(
            root.line(),
            "missing-element",
            "<fmiModelDescription> has no <ModelVariables>; the schema requires it, even when empty".into(),
        );
    }
    if root.child("ModelStructure").is_none() {
        r.problem(
            root.line(),
            "missing-element",
            "<fmiModelDescription> has no <ModelStructure>; the schema requires it, even when empty".into(),
        );
    }
    md.source.read = true;
    md.source.root_line = root.line();
    md.source.variables_line = root.child("ModelVariables").map_or(0, |e| e.line());
    md.source.problems = r.problems;
    Ok(md)
}

/// Parses modelDescription.xml from its bytes, which FMI 3.0 wants in UTF-8 (a byte-order
/// mark is allowed). Fails on bytes that are not UTF-8, and as [`parse`] does.
pub fn parse_bytes(bytes: &[u8]) -> Result<ModelDescription, String> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(xml) => parse(xml),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            Err(format!(
                "line {line}: not valid UTF-8; FMI 3.0 wants modelDescription.xml in UTF-8"
            ))
        }
    }
}

/// The problems found while reading.
#[derive(Default)]
struct Reader {
    problems: Vec<Problem>,
}

impl Reader {
    fn problem(&mut self, line: usize, rule: &'static str, message: String) {
        self.problems.push(Problem {
            line: (line > 0).then_some(line),
            rule,
            message,
            severity: rule_severity(rule),
        });
    }

    /// An attribute's value and line.
    fn raw<'e>(e: View<'e>, name: &str) -> Option<(&'e str, usize)> {
        e.attrs()
            .find(|a| a.ns.is_none() && a.name == name)
            .map(|a| (a.value, a.line))
    }

    fn string(&mut self, e: View<'_>, name: &str) -> Option<String> {
        e.attr(name).map(str::to_owned)
    }

    /// A required attribute; a missing one is a problem and reads as "".
    fn required(&mut self, e: View<'_>, name: &str) -> String {
        match e.attr(name) {
            Some(v) => v.to_owned(),
            None => {
                self.problem(
                    e.line(),
                    "missing-attribute",
                    format!("<{}> has no {name} attribute, which FMI 3.0 requires", e.qname()),
                );
                String::new()
            }
        }
    }

    /// An attribute read with `read`; an unreadable value is a problem (saying it is not
    /// `what`) and reads as absent.
    fn typed<T>(
        &mut self,
        e: View<'_>,
        name: &str,
        what: &str,
        read: impl Fn(&str) -> Option<T>,
    ) -> Option<T> {
        let (value, line) = Self::raw(e, name)?;
        let parsed = read(value);
        if parsed.is_none() {
            self.problem(
                line,
                "attribute-value",
                format!("<{}> {name}={value:?} is not {what}", e.qname()),
            );
        }
        parsed
    }

    fn boolean(&mut self, e: View<'_>, name: &str) -> Option<bool> {
        self.typed(e, name, "a boolean (true or false)", parse_xs_boolean)
    }

    fn flag(&mut self, e: View<'_>, name: &str) -> bool {
        self.boolean(e, name).unwrap_or(false)
    }

    fn double(&mut self, e: View<'_>, name: &str) -> Option<f64> {
        self.typed(e, name, "a number (xs:double)", parse_xs_double)
    }

    fn uint32(&mut self, e: View<'_>, name: &str) -> Option<u32> {
        self.typed(e, name, "an unsigned 32-bit integer", |s| s.trim().parse().ok())
    }

    fn uint64(&mut self, e: View<'_>, name: &str) -> Option<u64> {
        self.typed(e, name, "an unsigned 64-bit integer", |s| s.trim().parse().ok())
    }

    fn int32(&mut self, e: View<'_>, name: &str) -> Option<i32> {
        self.typed(e, name, "a 32-bit integer", |s| s.trim().parse().ok())
    }

    fn one_of<T: Copy + std::fmt::Display>(
        &mut self,
        e: View<'_>,
        name: &str,
        all: &[T],
        from: impl Fn(&str) -> Option<T>,
    ) -> Option<T> {
        let names = all.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", ");
        self.typed(e, name, &format!("one of {names}"), from)
    }

    /// A list of value references (`clocks`, `dependencies`).
    fn vr_list(&mut self, e: View<'_>, name: &str) -> Option<Vec<u32>> {
        self.typed(
            e,
            name,
            "a list of value references (unsigned 32-bit integers)",
            |s| s.split_ascii_whitespace().map(|t| t.parse().ok()).collect(),
        )
    }

    /// A value of type `ty` (`min`, `max`).
    fn value(&mut self, e: View<'_>, name: &str, ty: VarType) -> Option<Value> {
        let (value, line) = Self::raw(e, name)?;
        match parse_value(ty, value) {
            Ok(v) => Some(v),
            Err(why) => {
                self.problem(line, "attribute-value", format!("<{}> {name}: {why}", e.qname()));
                None
            }
        }
    }

    /// Every unqualified attribute of `e` whose name is not in `known` is a problem (a typo
    /// would otherwise leave the attribute at its default without a word).
    fn unknown_attributes(&mut self, e: View<'_>, known: &[&str]) {
        for a in e.attrs().filter(|a| a.ns.is_none()) {
            if !known.contains(&a.name) {
                let hint = fmi2_model::hint::did_you_mean(a.name, known.iter().copied())
                    .map(|s| format!("; did you mean {s}?"))
                    .unwrap_or_default();
                self.problem(
                    a.line,
                    "unknown-attribute",
                    format!(
                        "<{}> has an attribute {} that FMI 3.0 does not define for it{hint}",
                        e.qname(),
                        a.name
                    ),
                );
            }
        }
    }

    /// Every child whose name is not in `known` is a problem.
    fn unknown_children(&mut self, e: View<'_>, known: &[&str]) {
        for c in e.children() {
            if !known.contains(&c.qname()) {
                self.unknown_element(e.qname(), c, known);
            }
        }
    }

    /// `c`, inside `parent`, is none of the elements `known` that FMI 3.0 allows there.
    fn unknown_element(&mut self, parent: &str, c: View<'_>, known: &[&str]) {
        let hint = fmi2_model::hint::did_you_mean(c.qname(), known.iter().copied())
            .map(|s| format!("; did you mean <{s}>?"))
            .unwrap_or_default();
        self.problem(
            c.line(),
            "unknown-element",
            format!(
                "<{}> is not an element FMI 3.0 allows inside <{parent}>{hint}",
                c.qname()
            ),
        );
    }

    /// Phase 1: the attributes of `<fmiModelDescription>`.
    fn root_attributes(&mut self, root: View<'_>, md: &mut ModelDescription) {
        self.unknown_attributes(root, ROOT_ATTRIBUTES);
        // an absent fmiVersion or instantiationToken is the `fmi-version` or
        // `instantiation-token` rule's, which also judges their values
        md.fmi_version = self.string(root, "fmiVersion").unwrap_or_default();
        md.model_name = self.required(root, "modelName");
        md.instantiation_token = self.string(root, "instantiationToken").unwrap_or_default();
        md.description = self.string(root, "description");
        md.author = self.string(root, "author");
        md.version = self.string(root, "version");
        md.copyright = self.string(root, "copyright");
        md.license = self.string(root, "license");
        md.generation_tool = self.string(root, "generationTool");
        md.generation_date_and_time = self.string(root, "generationDateAndTime");
        if let Some((value, line)) = Self::raw(root, "generationDateAndTime") {
            if !fmi2_model::is_xs_date_time(value) {
                self.problem(
                    line,
                    "attribute-value",
                    format!("generationDateAndTime={value:?} is not an xs:dateTime (YYYY-MM-DDThh:mm:ssZ)"),
                );
            }
        }
        md.variable_naming_convention = self.one_of(
            root,
            "variableNamingConvention",
            NamingConvention::ALL,
            NamingConvention::from_xml,
        );
    }

    /// Phase 2: `<ModelExchange>`, `<CoSimulation>` and `<ScheduledExecution>`.
    fn interfaces(&mut self, root: View<'_>, md: &mut ModelDescription) {
        for (name, own) in [
            ("ModelExchange", ME_ATTRIBUTES),
            ("CoSimulation", CS_ATTRIBUTES),
            ("ScheduledExecution", &[][..]),
        ] {
            if let Some(e) = root.child(name) {
                let known: Vec<&str> = INTERFACE_ATTRIBUTES.iter().chain(own).copied().collect();
                self.unknown_attributes(e, &known);
            }
        }
        md.model_exchange = root.child("ModelExchange").map(|e| ModelExchange {
            model_identifier: self.required(e, "modelIdentifier"),
            needs_execution_tool: self.flag(e, "needsExecutionTool"),
            can_be_instantiated_only_once_per_process: self.flag(e, "canBeInstantiatedOnlyOncePerProcess"),
            can_get_and_set_fmu_state: self.flag(e, "canGetAndSetFMUState"),
            can_serialize_fmu_state: self.flag(e, "canSerializeFMUState"),
            provides_directional_derivatives: self.flag(e, "providesDirectionalDerivatives"),
            provides_adjoint_derivatives: self.flag(e, "providesAdjointDerivatives"),
            provides_per_element_dependencies: self.flag(e, "providesPerElementDependencies"),
            needs_completed_integrator_step: self.flag(e, "needsCompletedIntegratorStep"),
            provides_evaluate_discrete_states: self.flag(e, "providesEvaluateDiscreteStates"),
            line: e.line(),
        });
        md.co_simulation = root.child("CoSimulation").map(|e| CoSimulation {
            model_identifier: self.required(e, "modelIdentifier"),
            needs_execution_tool: self.flag(e, "needsExecutionTool"),
            can_be_instantiated_only_once_per_process: self.flag(e, "canBeInstantiatedOnlyOncePerProcess"),
            can_get_and_set_fmu_state: self.flag(e, "canGetAndSetFMUState"),
            can_serialize_fmu_state: self.flag(e, "canSerializeFMUState"),
            provides_directional_derivatives: self.flag(e, "providesDirectionalDerivatives"),
            provides_adjoint_derivatives: self.flag(e, "providesAdjointDerivatives"),
            provides_per_element_dependencies: self.flag(e, "providesPerElementDependencies"),
            can_handle_variable_communication_step_size: self
                .flag(e, "canHandleVariableCommunicationStepSize"),
            fixed_internal_step_size: self.double(e, "fixedInternalStepSize"),
            max_output_derivative_order: self.uint32(e, "maxOutputDerivativeOrder").unwrap_or(0),
            recommended_intermediate_input_smoothness: self
                .int32(e, "recommendedIntermediateInputSmoothness")
                .unwrap_or(0),
            provides_intermediate_update: self.flag(e, "providesIntermediateUpdate"),
            might_return_early_from_do_step: self.flag(e, "mightReturnEarlyFromDoStep"),
            can_return_early_after_intermediate_update: self.flag(e, "canReturnEarlyAfterIntermediateUpdate"),
            has_event_mode: self.flag(e, "hasEventMode"),
            provides_evaluate_discrete_states: self.flag(e, "providesEvaluateDiscreteStates"),
            line: e.line(),
        });
        md.scheduled_execution = root.child("ScheduledExecution").map(|e| ScheduledExecution {
            model_identifier: self.required(e, "modelIdentifier"),
            needs_execution_tool: self.flag(e, "needsExecutionTool"),
            can_be_instantiated_only_once_per_process: self.flag(e, "canBeInstantiatedOnlyOncePerProcess"),
            can_get_and_set_fmu_state: self.flag(e, "canGetAndSetFMUState"),
            can_serialize_fmu_state: self.flag(e, "canSerializeFMUState"),
            provides_directional_derivatives: self.flag(e, "providesDirectionalDerivatives"),
            provides_adjoint_derivatives: self.flag(e, "providesAdjointDerivatives"),
            provides_per_element_dependencies: self.flag(e, "providesPerElementDependencies"),
            line: e.line(),
        });
    }

    /// Phase 3: `<UnitDefinitions>`.
    fn unit_definitions(&mut self, root: View<'_>) -> Vec<Unit> {
        let Some(defs) = root.child("UnitDefinitions") else {
            return Vec::new();
        };
        self.unknown_children(defs, &["Unit"]);
        let mut units = Vec::new();
        for u in defs.children_named("Unit") {
            self.unknown_attributes(u, &["name"]);
            for b in u.children_named("BaseUnit") {
                let known: Vec<&str> = BaseUnit::EXPONENT_NAMES
                    .iter()
                    .copied()
                    .chain(["factor", "offset"])
                    .collect();
                self.unknown_attributes(b, &known);
            }
            for d in u.children_named("DisplayUnit") {
                self.unknown_attributes(d, &["name", "factor", "offset", "inverse"]);
            }
            let name = self.required(u, "name");
            let base_unit = u.child("BaseUnit").map(|b| {
                let mut exponents = [0; 8];
                for (x, n) in exponents.iter_mut().zip(BaseUnit::EXPONENT_NAMES) {
                    *x = self.int32(b, n).unwrap_or(0);
                }
                BaseUnit {
                    exponents,
                    factor: self.double(b, "factor").unwrap_or(1.0),
                    offset: self.double(b, "offset").unwrap_or(0.0),
                }
            });
            let display_units = u
                .children_named("DisplayUnit")
                .map(|d| DisplayUnit {
                    name: self.required(d, "name"),
                    factor: self.double(d, "factor").unwrap_or(1.0),
                    offset: self.double(d, "offset").unwrap_or(0.0),
                    inverse: self.flag(d, "inverse"),
                })
                .collect();
            self.unknown_children(u, &["BaseUnit", "DisplayUnit", "Annotations"]);
            units.push(Unit {
                name,
                base_unit,
                display_units,
                line: u.line(),
            });
        }
        units
    }

    /// The attributes of a Clock variable or ClockType.
    fn clock_attributes(&mut self, e: View<'_>) -> ClockAttributes {
        ClockAttributes {
            can_be_deactivated: self.boolean(e, "canBeDeactivated"),
            priority: self.uint32(e, "priority"),
            interval_variability: self.one_of(
                e,
                "intervalVariability",
                IntervalVariability::ALL,
                IntervalVariability::from_xml,
            ),
            interval_decimal: self.double(e, "intervalDecimal"),
            shift_decimal: self.double(e, "shiftDecimal"),
            supports_fraction: self.boolean(e, "supportsFraction"),
            resolution: self.uint64(e, "resolution"),
            interval_counter: self.uint64(e, "intervalCounter"),
            shift_counter: self.uint64(e, "shiftCounter"),
        }
    }

    /// Phase 4: `<TypeDefinitions>`.
    fn type_definitions(&mut self, root: View<'_>) -> Vec<TypeDefinition> {
        let Some(defs) = root.child("TypeDefinitions") else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for e in defs.children() {
            let Some(ty) = VarType::from_type_definition_name(e.qname()) else {
                let known: Vec<&str> = VarType::ALL.iter().map(|t| t.type_definition_name()).collect();
                self.unknown_element(defs.qname(), e, &known);
                continue;
            };
            let mut known = vec!["name", "description"];
            known.extend(type_attributes(ty));
            self.unknown_attributes(e, &known);
            let mut t = TypeDefinition {
                name: self.required(e, "name"),
                ty,
                description: self.string(e, "description"),
                line: e.line(),
                ..Default::default()
            };
            if ty.has_bounds() {
                t.quantity = self.string(e, "quantity");
                t.min = self.value(e, "min", ty);
                t.max = self.value(e, "max", ty);
            }
            if ty.is_float() {
                t.unit = self.string(e, "unit");
                t.display_unit = self.string(e, "displayUnit");
                t.relative_quantity = self.boolean(e, "relativeQuantity");
                t.unbounded = self.boolean(e, "unbounded");
                t.nominal = self.double(e, "nominal");
            }
            match ty {
                VarType::Binary => {
                    t.mime_type = self.string(e, "mimeType");
                    t.max_size = self.uint32(e, "maxSize");
                }
                VarType::Clock => t.clock = self.clock_attributes(e),
                VarType::Enumeration => {
                    for i in e.children_named("Item") {
                        self.unknown_attributes(i, &["name", "value", "description"]);
                        let name = self.required(i, "name");
                        let value = match Self::raw(i, "value") {
                            Some(_) => self
                                .typed(i, "value", "a 64-bit integer", |s| s.trim().parse().ok())
                                .unwrap_or(0),
                            None => {
                                self.required(i, "value");
                                0
                            }
                        };
                        t.items.push(EnumerationItem {
                            name,
                            value,
                            description: self.string(i, "description"),
                        });
                    }
                }
                _ => {}
            }
            out.push(t);
        }
        out
    }

    /// Phase 5: `<LogCategories>`.
    fn log_categories(&mut self, root: View<'_>) -> Vec<LogCategory> {
        let Some(cats) = root.child("LogCategories") else {
            return Vec::new();
        };
        self.unknown_children(cats, &["Category"]);
        let mut out = Vec::new();
        for c in cats.children_named("Category") {
            self.unknown_attributes(c, &["name", "description"]);
            out.push(LogCategory {
                name: self.required(c, "name"),
                description: self.string(c, "description"),
                line: c.line(),
            });
        }
        out
    }

    /// Phase 6: `<DefaultExperiment>`.
    fn default_experiment(&mut self, e: View<'_>) -> DefaultExperiment {
        self.unknown_attributes(e, &["startTime", "stopTime", "tolerance", "stepSize"]);
        DefaultExperiment {
            start_time: self.double(e, "startTime"),
            stop_time: self.double(e, "stopTime"),
            tolerance: self.double(e, "tolerance"),
            step_size: self.double(e, "stepSize"),
        }
    }

    /// Phase 7: `<ModelVariables>`, each variable with what the parser saw of it.
    fn model_variables(&mut self, root: View<'_>) -> (Vec<Variable>, Vec<VariableSource>) {
        let Some(vars) = root.child("ModelVariables") else {
            return (Vec::new(), Vec::new());
        };
        let mut out = Vec::new();
        let mut sources = Vec::new();
        for e in vars.children() {
            let Some(ty) = VarType::from_xml(e.qname()) else {
                let known: Vec<&str> = VarType::ALL.iter().map(|t| t.xml_name()).collect();
                self.unknown_element(vars.qname(), e, &known);
                continue;
            };
            let before = self.problems.len();
            let (v, start_given) = self.variable(e, ty);
            sources.push(VariableSource {
                readable: self.problems.len() == before,
                start_given,
            });
            out.push(v);
        }
        (out, sources)
    }

    /// One variable; also whether a start value was written.
    fn variable(&mut self, e: View<'_>, ty: VarType) -> (Variable, bool) {
        self.unknown_attributes(e, &variable_attributes(ty));
        let mut v = Variable {
            name: self.required(e, "name"),
            vr: match Self::raw(e, "valueReference") {
                Some(_) => self.uint32(e, "valueReference").unwrap_or(0),
                None => {
                    self.required(e, "valueReference");
                    0
                }
            },
            ty,
            description: self.string(e, "description"),
            line: e.line(),
            ..Default::default()
        };
        v.causality = self
            .one_of(e, "causality", Causality::ALL, Causality::from_xml)
            .unwrap_or_default();
        v.variability = self
            .one_of(e, "variability", Variability::ALL, Variability::from_xml)
            .unwrap_or_else(|| Variability::default_for(v.causality, ty));
        v.can_handle_multiple_set_per_time_instant = self.boolean(e, "canHandleMultipleSetPerTimeInstant");
        v.clocks = self.vr_list(e, "clocks").unwrap_or_default();
        v.declared_type = self.string(e, "declaredType");
        if ty != VarType::Clock {
            v.initial = self.one_of(e, "initial", Initial::ALL, Initial::from_xml);
            v.intermediate_update = self.boolean(e, "intermediateUpdate");
            v.previous = self.uint32(e, "previous");
        }
        if ty.has_bounds() {
            v.quantity = self.string(e, "quantity");
            v.min = self.value(e, "min", ty);
            v.max = self.value(e, "max", ty);
        }
        if ty.is_float() {
            v.unit = self.string(e, "unit");
            v.display_unit = self.string(e, "displayUnit");
            v.relative_quantity = self.boolean(e, "relativeQuantity");
            v.unbounded = self.boolean(e, "unbounded");
            v.nominal = self.double(e, "nominal");
            v.derivative = self.uint32(e, "derivative");
            v.reinit = self.boolean(e, "reinit");
        }
        if ty == VarType::Binary {
            v.mime_type = self.string(e, "mimeType");
            v.max_size = self.uint32(e, "maxSize");
        }
        if ty == VarType::Clock {
            v.clock = self.clock_attributes(e);
        }
        let mut start_given = false;
        if ty.start_as_elements() {
            for s in e.children_named("Start") {
                self.unknown_attributes(s, &["value"]);
                start_given = true;
                // the schema lets `value` out; an empty value is what it then means
                let value = self.string(s, "value").unwrap_or_default();
                match parse_value(ty, &value) {
                    Ok(x) => v.start.push(x),
                    Err(why) => self.problem(s.line(), "attribute-value", format!("<Start> value: {why}")),
                }
            }
        } else if let Some((value, line)) = Self::raw(e, "start") {
            start_given = true;
            if ty == VarType::Clock {
                self.problem(
                    line,
                    "unknown-attribute",
                    "a Clock has no start attribute: its ticks come from the importer or the FMU".into(),
                );
            } else {
                match parse_start_list(ty, value) {
                    Ok(list) => v.start = list,
                    Err(why) => {
                        self.problem(line, "attribute-value", format!("<{}> start: {why}", e.qname()))
                    }
                }
            }
        }
        for d in e.children_named("Dimension") {
            self.unknown_attributes(d, &["start", "valueReference"]);
            v.dimensions.push(Dimension {
                start: self.uint64(d, "start"),
                value_reference: self.uint32(d, "valueReference"),
                line: d.line(),
            });
        }
        for a in e.children_named("Alias") {
            self.unknown_attributes(a, &["name", "description", "displayUnit"]);
            v.aliases.push(Alias {
                name: self.required(a, "name"),
                description: self.string(a, "description"),
                display_unit: self.string(a, "displayUnit"),
                line: a.line(),
            });
        }
        let known: &[&str] = if ty.start_as_elements() {
            &["Dimension", "Start", "Alias", "Annotations"]
        } else if ty == VarType::Clock {
            // a Clock is not arrayable
            &["Alias", "Annotations"]
        } else {
            &["Dimension", "Alias", "Annotations"]
        };
        self.unknown_children(e, known);
        (v, start_given)
    }

    /// Phase 8: `<ModelStructure>`.
    fn model_structure(&mut self, root: View<'_>) -> ModelStructure {
        let mut ms = ModelStructure::default();
        let Some(e) = root.child("ModelStructure") else {
            return ms;
        };
        self.unknown_children(
            e,
            &[
                "Output",
                "ContinuousStateDerivative",
                "ClockedState",
                "InitialUnknown",
                "EventIndicator",
            ],
        );
        for c in e.children() {
            let list = match c.qname() {
                "Output" => &mut ms.outputs,
                "ContinuousStateDerivative" => &mut ms.continuous_state_derivatives,
                "ClockedState" => &mut ms.clocked_states,
                "InitialUnknown" => &mut ms.initial_unknowns,
                "EventIndicator" => &mut ms.event_indicators,
                _ => continue,
            };
            self.unknown_attributes(c, &["valueReference", "dependencies", "dependenciesKind"]);
            let vr = match Self::raw(c, "valueReference") {
                Some(_) => self.uint32(c, "valueReference"),
                None => {
                    self.required(c, "valueReference");
                    None
                }
            };
            let dependencies = self.vr_list(c, "dependencies");
            let dependencies_kind = self.typed(
                c,
                "dependenciesKind",
                "a list of dependency kinds (independent, constant, fixed, tunable, discrete, dependent)",
                |s| s.split_ascii_whitespace().map(DependencyKind::from_xml).collect(),
            );
            if let Some(vr) = vr {
                list.push(Unknown {
                    vr,
                    dependencies,
                    dependencies_kind,
                    line: c.line(),
                });
            }
        }
        ms
    }
}
