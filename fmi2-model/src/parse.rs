//! Reading modelDescription.xml into a [`ModelDescription`], one phase per part of the file:
//! the root attributes, the ModelExchange / CoSimulation interfaces, UnitDefinitions,
//! TypeDefinitions, LogCategories, DefaultExperiment, ModelVariables and ModelStructure.
//!
//! The reader is lenient: only XML that is not well-formed (or has another root element)
//! fails. A value it cannot read is left at its FMI default, and the schema check run
//! alongside keeps the problem for [`crate::validate`], so that one run lists every mistake
//! of a file, each with its line.

use crate::schema;
use crate::types::{
    BaseUnit, Causality, CoSimulation, DefaultExperiment, DisplayUnit, EnumerationItem, Initial, LogCategory,
    ModelDescription, OutputDependency, RawUnknown, SimpleType, Unit, VarType, Variability, Variable,
    VariableSource,
};
use crate::validate::{rule_severity, Problem};
use crate::xml::{self, View};
use crate::xs::{parse_value, parse_xs_boolean, parse_xs_double, parse_xs_int, parse_xs_unsigned_int};

/// Parses modelDescription.xml. Fails only on XML that is not well-formed or whose root is
/// not `<fmiModelDescription>` (errors read "line N: what is wrong"); everything else that
/// is wrong is kept for [`crate::validate`].
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    xml::read_view(xml, |root| parse_root(xml, root))?
}

/// [`parse`] of the root element.
fn parse_root(xml: &str, root: View<'_>) -> Result<ModelDescription, String> {
    if root.qname() != schema::ROOT {
        return Err(format!(
            "line {}: the root element is <{}>, expected <{}>",
            root.line(),
            root.qname(),
            schema::ROOT
        ));
    }
    let mut md = ModelDescription::default();
    root_attributes(root, &mut md);
    interfaces(root, &mut md);
    md.units = unit_definitions(root);
    md.type_definitions = type_definitions(root);
    md.log_categories = log_categories(root);
    md.default_experiment = root.child("DefaultExperiment").map(default_experiment);
    let (variables, sources) = model_variables(root, &md.type_definitions);
    md.variables = variables;
    md.source.variables = sources;
    md.index_names();
    model_structure(root, &mut md);
    md.source.read = true;
    md.source.problems = schema::check(root);
    if let Some(enc) = declared_encoding(xml).filter(|e| !e.eq_ignore_ascii_case("UTF-8")) {
        md.source.problems.insert(
            0,
            Problem {
                line: Some(1 + xml[..xml.find("<?xml").unwrap_or(0)].matches('\n').count()),
                rule: "encoding",
                message: format!(
                    "the XML declaration says encoding=\"{enc}\", but FMI 2.0 wants modelDescription.xml \
                     in UTF-8; save it as UTF-8 and declare encoding=\"UTF-8\""
                ),
                severity: rule_severity("encoding"),
            },
        );
    }
    Ok(md)
}

/// The `encoding` of the XML declaration, if the file starts with one.
fn declared_encoding(xml: &str) -> Option<&str> {
    let decl = xml.trim_start_matches('\u{feff}').trim_start();
    let decl = &decl[..decl.strip_prefix("<?xml")?.find("?>")? + "<?xml".len()];
    let at = decl.find("encoding")? + "encoding".len();
    let rest = decl[at..].trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let value = &rest[1..];
    Some(&value[..value.find(quote)?])
}

/// Parses modelDescription.xml from its bytes: UTF-8, or ISO-8859-1 where the XML
/// declaration says so (FMI 2.0 wants UTF-8, but fmpy reads any encoding the declaration
/// names and runs such FMUs; [`parse`] keeps the declaration as an `encoding` problem).
/// Fails on bytes that are neither, and as [`parse`] does.
pub fn parse_bytes(bytes: &[u8]) -> Result<ModelDescription, String> {
    match std::str::from_utf8(bytes) {
        Ok(xml) => parse(xml),
        Err(e) => {
            // the declaration is ASCII in every encoding this reads
            let head = String::from_utf8_lossy(&bytes[..bytes.len().min(200)]);
            let latin1 = declared_encoding(&head).is_some_and(|enc| {
                ["ISO-8859-1", "ISO_8859-1", "LATIN1", "LATIN-1", "L1"]
                    .iter()
                    .any(|name| enc.eq_ignore_ascii_case(name))
            });
            if !latin1 {
                let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
                return Err(format!(
                    "line {line}: not valid UTF-8, and the XML declaration names no other encoding \
                     this reader knows (ISO-8859-1)"
                ));
            }
            // ISO-8859-1 maps each byte to the code point of its value
            parse(&bytes.iter().map(|&b| char::from(b)).collect::<String>())
        }
    }
}

fn owned(e: View<'_>, name: &str) -> Option<String> {
    e.attr(name).map(str::to_owned)
}

fn double(e: View<'_>, name: &str) -> Option<f64> {
    e.attr(name).and_then(parse_xs_double)
}

fn boolean(e: View<'_>, name: &str) -> bool {
    e.attr(name).and_then(parse_xs_boolean).unwrap_or(false)
}

/// Phase 1: the attributes of `<fmiModelDescription>`.
fn root_attributes(root: View<'_>, md: &mut ModelDescription) {
    md.fmi_version = owned(root, "fmiVersion").unwrap_or_default();
    md.model_name = owned(root, "modelName").unwrap_or_default();
    md.guid = owned(root, "guid").unwrap_or_default();
    md.description = owned(root, "description");
    md.author = owned(root, "author");
    md.version = owned(root, "version");
    md.copyright = owned(root, "copyright");
    md.license = owned(root, "license");
    md.generation_tool = owned(root, "generationTool");
    md.generation_date_and_time = owned(root, "generationDateAndTime");
    md.variable_naming_convention = owned(root, "variableNamingConvention");
    md.number_of_event_indicators = root
        .attr("numberOfEventIndicators")
        .and_then(parse_xs_unsigned_int);
}

/// Phase 2: `<ModelExchange>` and `<CoSimulation>`.
fn interfaces(root: View<'_>, md: &mut ModelDescription) {
    md.model_exchange = root
        .child("ModelExchange")
        .map(|e| owned(e, "modelIdentifier").unwrap_or_default());
    md.co_simulation = root.child("CoSimulation").map(|e| CoSimulation {
        model_identifier: owned(e, "modelIdentifier").unwrap_or_default(),
        needs_execution_tool: boolean(e, "needsExecutionTool"),
        can_handle_variable_communication_step_size: boolean(e, "canHandleVariableCommunicationStepSize"),
        can_interpolate_inputs: boolean(e, "canInterpolateInputs"),
        max_output_derivative_order: e
            .attr("maxOutputDerivativeOrder")
            .and_then(parse_xs_unsigned_int)
            .unwrap_or(0),
        can_run_asynchronuously: boolean(e, "canRunAsynchronuously"),
        can_be_instantiated_only_once_per_process: boolean(e, "canBeInstantiatedOnlyOncePerProcess"),
        can_not_use_memory_management_functions: boolean(e, "canNotUseMemoryManagementFunctions"),
        can_get_and_set_fmu_state: boolean(e, "canGetAndSetFMUstate"),
        can_serialize_fmu_state: boolean(e, "canSerializeFMUstate"),
        provides_directional_derivative: boolean(e, "providesDirectionalDerivative"),
    });
}

/// Phase 3: `<UnitDefinitions>` (a unit without a name cannot be referred to, and is left
/// out).
fn unit_definitions(root: View<'_>) -> Vec<Unit> {
    let Some(defs) = root.child("UnitDefinitions") else {
        return Vec::new();
    };
    defs.children_named("Unit")
        .filter_map(|u| {
            Some(Unit {
                name: owned(u, "name")?,
                base_unit: u.child("BaseUnit").map(|b| BaseUnit {
                    exponents: BaseUnit::EXPONENT_NAMES
                        .map(|n| b.attr(n).and_then(parse_xs_int).unwrap_or(0)),
                    factor: double(b, "factor").unwrap_or(1.0),
                    offset: double(b, "offset").unwrap_or(0.0),
                }),
                display_units: u
                    .children_named("DisplayUnit")
                    .filter_map(|d| {
                        Some(DisplayUnit {
                            name: owned(d, "name")?,
                            factor: double(d, "factor").unwrap_or(1.0),
                            offset: double(d, "offset").unwrap_or(0.0),
                        })
                    })
                    .collect(),
                line: u.line(),
            })
        })
        .collect()
}

/// The element inside a `SimpleType` or `ScalarVariable` that gives its base type.
fn type_elements(e: View<'_>) -> impl Iterator<Item = (VarType, View<'_>)> {
    e.children()
        .filter_map(|c| VarType::from_xml(c.qname()).map(|t| (t, c)))
}

/// A `min` or `max` attribute: xs:double on Real, xs:int on Integer and Enumeration, absent
/// on the others. `Err` when present but unreadable.
fn bound(ty: VarType, e: View<'_>, name: &str) -> Result<Option<f64>, ()> {
    let Some(s) = e.attr(name) else {
        return Ok(None);
    };
    let v = match ty {
        VarType::Real => parse_xs_double(s),
        VarType::Integer | VarType::Enumeration => parse_xs_int(s).map(f64::from),
        VarType::Boolean | VarType::String => return Ok(None),
    };
    v.map(Some).ok_or(())
}

/// Phase 4: `<TypeDefinitions>`.
fn type_definitions(root: View<'_>) -> Vec<SimpleType> {
    let Some(defs) = root.child("TypeDefinitions") else {
        return Vec::new();
    };
    defs.children_named("SimpleType")
        .filter_map(|t| {
            let name = owned(t, "name")?;
            let (ty, el) = match type_elements(t).next() {
                Some((ty, el)) => (ty, Some(el)),
                None => (VarType::Real, None),
            };
            let get = |k: &str| el.and_then(|e| owned(e, k));
            Some(SimpleType {
                name,
                description: owned(t, "description"),
                ty,
                quantity: get("quantity"),
                unit: get("unit"),
                display_unit: get("displayUnit"),
                min: el.and_then(|e| bound(ty, e, "min").ok().flatten()),
                max: el.and_then(|e| bound(ty, e, "max").ok().flatten()),
                items: el
                    .filter(|_| ty == VarType::Enumeration)
                    .map(|e| {
                        e.children_named("Item")
                            .filter_map(|i| {
                                Some(EnumerationItem {
                                    name: owned(i, "name")?,
                                    value: i.attr("value").and_then(parse_xs_int)?,
                                    description: owned(i, "description"),
                                })
                            })
                            .collect()
                    })
                    .unwrap_or_default(),
                line: t.line(),
            })
        })
        .collect()
}

/// Phase 5: `<LogCategories>`.
fn log_categories(root: View<'_>) -> Vec<LogCategory> {
    let Some(cats) = root.child("LogCategories") else {
        return Vec::new();
    };
    cats.children_named("Category")
        .filter_map(|c| {
            Some(LogCategory {
                name: owned(c, "name")?,
                description: owned(c, "description"),
                line: c.line(),
            })
        })
        .collect()
}

/// Phase 6: `<DefaultExperiment>`.
fn default_experiment(e: View<'_>) -> DefaultExperiment {
    DefaultExperiment {
        start_time: double(e, "startTime"),
        stop_time: double(e, "stopTime"),
        tolerance: double(e, "tolerance"),
        step_size: double(e, "stepSize"),
    }
}

/// Phase 7: `<ModelVariables>`. Every `ScalarVariable` is kept, even one that cannot be
/// read, because ModelStructure refers to variables by position.
fn model_variables(root: View<'_>, types: &[SimpleType]) -> (Vec<Variable>, Vec<VariableSource>) {
    let Some(vars) = root.child("ModelVariables") else {
        return (Vec::new(), Vec::new());
    };
    // sized first: grown by doubling, the two lists held up to twice their bytes, and
    // copying them left their old buffers' pages resident
    let n = vars.children_named("ScalarVariable").count();
    let (mut variables, mut sources) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for sv in vars.children_named("ScalarVariable") {
        let (v, src) = scalar_variable(sv, types);
        variables.push(v);
        sources.push(src);
    }
    (variables, sources)
}

/// Attribute `name` read with `f`: `None` when absent; when present but unreadable, `None`
/// and `*readable` cleared (the default then stands in, and the schema check says why).
fn attr_as<T>(e: View<'_>, name: &str, f: impl Fn(&str) -> Option<T>, readable: &mut bool) -> Option<T> {
    let v = f(e.attr(name)?);
    if v.is_none() {
        *readable = false;
    }
    v
}

fn scalar_variable(sv: View<'_>, types: &[SimpleType]) -> (Variable, VariableSource) {
    let mut readable = true;
    let name = owned(sv, "name");
    let vr = attr_as(sv, "valueReference", parse_xs_unsigned_int, &mut readable);
    if name.is_none() || vr.is_none() {
        readable = false;
    }
    let causality = attr_as(sv, "causality", Causality::from_xml, &mut readable);
    let variability = attr_as(sv, "variability", Variability::from_xml, &mut readable);
    let initial = attr_as(sv, "initial", Initial::from_xml, &mut readable);
    let elements: Vec<(VarType, View<'_>)> = type_elements(sv).collect();
    if elements.len() != 1 {
        readable = false;
    }
    let (ty, el) = match elements.first() {
        Some(&(ty, el)) => (ty, Some(el)),
        None => (VarType::Real, None),
    };
    let mut v = Variable {
        name: name.unwrap_or_default(),
        vr: vr.unwrap_or(0),
        ty,
        causality: causality.unwrap_or(Causality::Local),
        variability: variability.unwrap_or(Variability::Continuous),
        initial,
        start: None,
        unit: None,
        min: None,
        max: None,
        description: owned(sv, "description"),
        declared_type: None,
        line: sv.line(),
    };
    let mut src = VariableSource {
        readable: true,
        variability_given: sv.attr("variability").is_some(),
        start_given: false,
        unit_given: false,
        min_given: false,
        max_given: false,
        display_unit: None,
        derivative: None,
    };
    if let Some(el) = el {
        v.declared_type = owned(el, "declaredType");
        // Attributes the variable does not give come from its declared type (of the same
        // base type; a mismatch is a problem of its own).
        let base = v
            .declared_type
            .as_ref()
            .and_then(|d| types.iter().find(|t| &t.name == d && t.ty == ty));
        src.unit_given = el.attr("unit").is_some();
        v.unit = owned(el, "unit").or_else(|| base.and_then(|b| b.unit.clone()));
        let min = bound(ty, el, "min");
        let max = bound(ty, el, "max");
        if min.is_err() || max.is_err() {
            readable = false;
        }
        src.min_given = matches!(min, Ok(Some(_)));
        src.max_given = matches!(max, Ok(Some(_)));
        v.min = min.ok().flatten().or_else(|| base.and_then(|b| b.min));
        v.max = max.ok().flatten().or_else(|| base.and_then(|b| b.max));
        if let Some(s) = el.attr("start") {
            src.start_given = true;
            match parse_value(ty, s) {
                Ok(x) => v.start = Some(x),
                Err(_) => readable = false,
            }
        }
        src.display_unit = owned(el, "displayUnit");
        src.derivative = attr_as(el, "derivative", parse_xs_unsigned_int, &mut readable);
    }
    src.readable = readable;
    (v, src)
}

/// Phase 8: `<ModelStructure>`: the lists as written (for the validation rules) and, as
/// far as their indices name variables, as 0-based indices (for importers). A
/// `dependencies` list that cannot be read entirely is taken as absent: "may depend on
/// every known" is the safe reading for an importer.
fn model_structure(root: View<'_>, md: &mut ModelDescription) {
    let Some(ms) = root.child("ModelStructure") else {
        return;
    };
    let n = md.variables.len();
    let lists = ["Outputs", "Derivatives", "InitialUnknowns"].map(|name| ms.child(name));
    md.source.outputs_element = lists[0].is_some();
    let [outputs, derivatives, initial_unknowns] = lists.map(unknowns);
    md.outputs = resolved(&outputs, n);
    md.derivatives = resolved(&derivatives, n);
    md.initial_unknowns = resolved(&initial_unknowns, n);
    md.source.outputs = outputs;
    md.source.derivatives = derivatives;
    md.source.initial_unknowns = initial_unknowns;
}

fn unknowns(list: Option<View<'_>>) -> Vec<RawUnknown> {
    let Some(list) = list else {
        return Vec::new();
    };
    list.children_named("Unknown")
        .map(|u| {
            let index = u.attr("index").and_then(parse_xs_unsigned_int);
            let mut readable = index.is_some();
            let dependencies = u.attr("dependencies").map(|s| {
                let entries: Vec<Option<u32>> = s.split_whitespace().map(parse_xs_unsigned_int).collect();
                readable &= entries.iter().all(Option::is_some);
                entries.into_iter().flatten().collect()
            });
            let kinds = u.attr("dependenciesKind").map(|s| s.split_whitespace().count());
            RawUnknown {
                index,
                dependencies,
                kinds,
                readable,
                line: u.line(),
            }
        })
        .collect()
}

/// The entries whose index names a variable, 0-based.
fn resolved(raw: &[RawUnknown], n: usize) -> Vec<OutputDependency> {
    let position = |k: u32| (1..=n).contains(&(k as usize)).then(|| k as usize - 1);
    let mut out = Vec::with_capacity(raw.len());
    out.extend(raw.iter().filter_map(|u| {
        let variable = position(u.index?)?;
        let dependencies = match &u.dependencies {
            Some(d) if u.readable => d.iter().map(|&k| position(k)).collect::<Option<Vec<_>>>(),
            _ => None,
        };
        Some(OutputDependency {
            variable,
            dependencies,
        })
    }));
    out
}
