//! FMI 3.0 co-simulation FMUs: what their modelDescription.xml declares that the
//! orchestrator refuses ([`refusal`]), and the *view* of the description the rest of cosim
//! works with ([`view`]).
//!
//! The master, the scenario resolver, `simulate`, `info`, SSP and campaigns read FMUs
//! through an [`fmi2_model::ModelDescription`]. An FMI 3.0 FMU is given one too: every
//! scalar variable as itself (same name, same value reference), every array variable as
//! one scalar per element, named with the FMI 3.0 structured name of the element
//! (`u[2]`, `A[1,3]`: 1-based indices, row-major order, FMI 3.0 §2.4.7.8 and §2.4.7.4)
//! and given a value reference of its own beyond the FMU's largest. The FMI 3.0 instance
//! ([`super::instance3`]) maps each of these back to (the array's value reference, the
//! element's index) and makes one fmi3Get/Set call per base type with whole arrays.
//! Float32 and Float64 are Real in the view; Int8 … UInt64 and Enumeration are Integer
//! (values beyond an i32 are an error of the call that meets them); Boolean and String are
//! themselves; Binary variables are not in the view (nothing connects or records them).

use std::collections::HashMap;
use std::path::Path;

use anyhow::Result;

use crate::error::input;
use fmi3_model::{self as m3, VarType as T3};

/// Where an element of the view is in the FMU: the FMI 3.0 variable's value reference, the
/// element's 0-based index in it, the variable's number of elements and base type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Element {
    pub(crate) vr: u32,
    pub(crate) index: usize,
    pub(crate) len: usize,
    pub(crate) ty: T3,
}

/// What an FMI 3.0 FMU file keeps beside its view.
#[derive(Debug)]
pub(crate) struct V3 {
    pub(crate) md: m3::ModelDescription,
    /// View value reference → where it is in the FMU.
    pub(crate) elements: std::sync::Arc<HashMap<u32, Element>>,
    /// The start values of each numeric array variable that has one for every element.
    pub(crate) array_starts: HashMap<u32, Vec<f64>>,
}

/// The `fmiVersion` attribute of the root element, read without parsing the file (to pick
/// the parser).
pub(crate) fn sniff_version(xml: &str) -> Option<&str> {
    let root = xml.find("<fmiModelDescription")?;
    let rest = &xml[root..];
    let end = rest.find('>').unwrap_or(rest.len());
    let rest = &rest[..end];
    let at = rest.find("fmiVersion")?;
    let rest = rest[at + "fmiVersion".len()..]
        .trim_start()
        .strip_prefix('=')?
        .trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let rest = &rest[1..];
    Some(&rest[..rest.find(quote)?])
}

/// What the orchestrator supports, for the messages about FMI 3.0 FMUs it cannot run.
const SUPPORTED3: &str = "the orchestrator runs FMI 3.0 Co-Simulation FMUs (and FMI 2.0 co-simulation)";

/// Why the FMI 3.0 FMU at `path` cannot run, if it cannot: no `<CoSimulation>` (Model
/// Exchange or Scheduled Execution only), clocks, `needsExecutionTool`.
pub(crate) fn refusal(path: &Path, md: &m3::ModelDescription) -> Option<String> {
    let shown = path.display();
    let Some(cs) = &md.co_simulation else {
        let what = match (&md.model_exchange, &md.scheduled_execution) {
            (Some(_), Some(_)) => {
                "is an FMI 3.0 Model Exchange and Scheduled Execution FMU: its \
                 modelDescription.xml has <ModelExchange> and <ScheduledExecution> but no \
                 <CoSimulation>; Model Exchange (the importer integrates) and Scheduled \
                 Execution (the importer schedules model partitions by clocks) are not supported"
            }
            (Some(_), None) => {
                "is an FMI 3.0 Model Exchange FMU: its modelDescription.xml has \
                 <ModelExchange> but no <CoSimulation>; Model Exchange (the importer brings the \
                 solver) is not supported"
            }
            (None, Some(_)) => {
                "is an FMI 3.0 Scheduled Execution FMU: its modelDescription.xml has \
                 <ScheduledExecution> but no <CoSimulation>; Scheduled Execution (the importer \
                 activates model partitions by clocks) is not supported"
            }
            (None, None) => {
                "has none of <CoSimulation>, <ModelExchange>, <ScheduledExecution> in its \
                 modelDescription.xml"
            }
        };
        return Some(format!(
            "{shown} {what}; {SUPPORTED3}: export it with FMI 3.0 Co-Simulation support (a \
             co-simulation FMU brings its own solver)"
        ));
    };
    if cs.needs_execution_tool {
        return Some(format!(
            "{shown}: modelDescription.xml line {} says needsExecutionTool=\"true\" in \
             <CoSimulation>: the FMU runs inside a tool it does not bring, which is not \
             supported; export it as a standalone co-simulation FMU",
            cs.line
        ));
    }
    let clocked: Vec<String> = md
        .variables
        .iter()
        .filter(|v| v.ty == T3::Clock || !v.clocks.is_empty())
        .take(5)
        .map(|v| {
            if v.ty == T3::Clock {
                format!("Clock variable {:?} (line {})", v.name, v.line)
            } else {
                format!("{:?} (line {}) has clocks=", v.name, v.line)
            }
        })
        .collect();
    if !clocked.is_empty() {
        return Some(format!(
            "{shown} uses clocks ({}): clocks (FMI 3.0 synchronous clocks, clocked variables) \
             are not supported — the orchestrator steps co-simulation FMUs without event mode; \
             export the model without clocks",
            clocked.join(", ")
        ));
    }
    None
}

/// The view's type of an FMI 3.0 base type, if it has one.
fn view_type(ty: T3) -> Option<fmi2_model::VarType> {
    use fmi2_model::VarType as T2;
    Some(match ty {
        T3::Float32 | T3::Float64 => T2::Real,
        T3::Boolean => T2::Boolean,
        T3::String => T2::String,
        T3::Binary | T3::Clock => return None,
        _ => T2::Integer,
    })
}

fn view_value(ty: fmi2_model::VarType, v: &m3::Value) -> Option<fmi2_model::Value> {
    use fmi2_model::{Value as V2, VarType as T2};
    match (ty, v) {
        (T2::Real, m3::Value::Float(x)) => Some(V2::Real(*x)),
        (T2::Integer, m3::Value::Int(x)) => i32::try_from(*x).ok().map(V2::Integer),
        (T2::Integer, m3::Value::UInt(x)) => i32::try_from(*x).ok().map(V2::Integer),
        (T2::Boolean, m3::Value::Boolean(b)) => Some(V2::Boolean(*b)),
        (T2::String, m3::Value::String(s)) => Some(V2::String(s.clone())),
        _ => None,
    }
}

fn causality(c: m3::Causality) -> fmi2_model::Causality {
    use fmi2_model::Causality as C2;
    use m3::Causality as C3;
    match c {
        C3::Parameter | C3::StructuralParameter => C2::Parameter,
        C3::CalculatedParameter => C2::CalculatedParameter,
        C3::Input => C2::Input,
        C3::Output => C2::Output,
        C3::Local => C2::Local,
        C3::Independent => C2::Independent,
    }
}

fn variability(v: m3::Variability) -> fmi2_model::Variability {
    use fmi2_model::Variability as V2;
    use m3::Variability as V3;
    match v {
        V3::Constant => V2::Constant,
        V3::Fixed => V2::Fixed,
        V3::Tunable => V2::Tunable,
        V3::Discrete => V2::Discrete,
        V3::Continuous => V2::Continuous,
    }
}

fn initial(i: m3::Initial) -> fmi2_model::Initial {
    match i {
        m3::Initial::Exact => fmi2_model::Initial::Exact,
        m3::Initial::Approx => fmi2_model::Initial::Approx,
        m3::Initial::Calculated => fmi2_model::Initial::Calculated,
    }
}

/// The structured name of element `k` (0-based, row-major) of an array of `shape`:
/// `name[i,j]` with 1-based indices.
pub(crate) fn element_name(name: &str, shape: &[u64], k: u64) -> String {
    let mut idx = vec![0u64; shape.len()];
    let mut rest = k;
    for (d, &n) in shape.iter().enumerate().rev() {
        idx[d] = rest % n.max(1) + 1;
        rest /= n.max(1);
    }
    let list: Vec<String> = idx.iter().map(u64::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

/// Most elements an array of the view may have (a larger one is refused: it would be
/// recorded and exchanged element by element).
const MAX_ELEMENTS: u64 = 1 << 20;

/// The FMI 2.0-shaped view of the FMI 3.0 description `md` of the FMU at `path`, and the
/// map back to the FMU's variables (see the module documentation).
pub(crate) fn view(path: &Path, md: m3::ModelDescription) -> Result<(fmi2_model::ModelDescription, V3)> {
    let shown = path.display();
    let mut next = u64::from(md.variables.iter().map(|v| v.vr).max().unwrap_or(0)) + 1;
    let mut vars: Vec<fmi2_model::Variable> = Vec::new();
    let mut elements: HashMap<u32, Element> = HashMap::new();
    // FMI 3.0 value reference → indices of its elements in the view
    let mut of_vr: HashMap<u32, Vec<usize>> = HashMap::new();
    let mut array_starts: HashMap<u32, Vec<f64>> = HashMap::new();
    for v in &md.variables {
        let Some(ty) = view_type(v.ty) else { continue };
        let shape = md.shape(v).map_err(|e| {
            input(format!(
                "{shown}: modelDescription.xml line {}: the size of array {:?} is unknown: {e}; \
                 fix the <Dimension> elements of the variable",
                v.line, v.name
            ))
        })?;
        let n: u64 = shape.iter().product();
        if n > MAX_ELEMENTS {
            return Err(input(format!(
                "{shown}: array {:?} (line {}) has {n} elements; at most {MAX_ELEMENTS} are \
                 supported",
                v.name, v.line
            )));
        }
        let start: Vec<Option<fmi2_model::Value>> = match v.start.as_slice() {
            [] => vec![None; n as usize],
            [one] if v.is_array() => vec![view_value(ty, one); n as usize],
            list => {
                let mut s: Vec<Option<fmi2_model::Value>> = list.iter().map(|x| view_value(ty, x)).collect();
                s.resize(n as usize, None);
                s
            }
        };
        if v.is_array() && ty != fmi2_model::VarType::String {
            let numbers: Option<Vec<f64>> = start
                .iter()
                .map(|s| match s {
                    Some(fmi2_model::Value::Real(x)) => Some(*x),
                    Some(fmi2_model::Value::Integer(x)) => Some(f64::from(*x)),
                    Some(fmi2_model::Value::Boolean(b)) => Some(f64::from(u8::from(*b))),
                    _ => None,
                })
                .collect();
            if let Some(n) = numbers {
                array_starts.insert(v.vr, n);
            }
        }
        let base = fmi2_model::Variable {
            name: v.name.clone(),
            vr: v.vr,
            ty,
            causality: causality(v.causality),
            variability: variability(v.variability),
            initial: v.initial.map(initial),
            start: None,
            unit: v.unit.clone(),
            min: v.min.as_ref().and_then(m3::Value::as_f64),
            max: v.max.as_ref().and_then(m3::Value::as_f64),
            description: v.description.clone(),
            declared_type: None,
            line: v.line,
        };
        let slots = of_vr.entry(v.vr).or_default();
        if !v.is_array() {
            slots.push(vars.len());
            elements.insert(
                v.vr,
                Element {
                    vr: v.vr,
                    index: 0,
                    len: 1,
                    ty: v.ty,
                },
            );
            vars.push(fmi2_model::Variable {
                start: start.into_iter().next().flatten(),
                ..base
            });
            continue;
        }
        for (k, s) in start.into_iter().enumerate() {
            let vr = u32::try_from(next).map_err(|_| {
                input(format!(
                    "{shown}: too many array elements to number beyond value reference {}",
                    u32::MAX
                ))
            })?;
            next += 1;
            slots.push(vars.len());
            elements.insert(
                vr,
                Element {
                    vr: v.vr,
                    index: k,
                    len: n as usize,
                    ty: v.ty,
                },
            );
            vars.push(fmi2_model::Variable {
                name: element_name(&v.name, &shape, k as u64),
                vr,
                start: s,
                ..base.clone()
            });
        }
    }
    let unknowns = |list: &[m3::Unknown]| -> Vec<fmi2_model::OutputDependency> {
        let mut out = Vec::new();
        for u in list {
            let deps = u.dependencies.as_ref().map(|d| {
                d.iter()
                    .flat_map(|vr| of_vr.get(vr).cloned().unwrap_or_default())
                    .collect::<Vec<usize>>()
            });
            for &i in of_vr.get(&u.vr).map(Vec::as_slice).unwrap_or_default() {
                out.push(fmi2_model::OutputDependency {
                    variable: i,
                    dependencies: deps.clone(),
                });
            }
        }
        out
    };
    let co_simulation = md.co_simulation.as_ref().map(|cs| fmi2_model::CoSimulation {
        model_identifier: cs.model_identifier.clone(),
        needs_execution_tool: cs.needs_execution_tool,
        can_handle_variable_communication_step_size: cs.can_handle_variable_communication_step_size,
        can_interpolate_inputs: false,
        max_output_derivative_order: cs.max_output_derivative_order,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
        can_serialize_fmu_state: cs.can_serialize_fmu_state,
        provides_directional_derivative: cs.provides_directional_derivatives,
    });
    let mut built = fmi2_model::ModelDescription::default();
    built.fmi_version = md.fmi_version.clone();
    built.model_name = md.model_name.clone();
    built.guid = md.instantiation_token.clone();
    built.description = md.description.clone();
    built.author = md.author.clone();
    built.version = md.version.clone();
    built.copyright = md.copyright.clone();
    built.license = md.license.clone();
    built.generation_tool = md.generation_tool.clone();
    built.generation_date_and_time = md.generation_date_and_time.clone();
    built.variable_naming_convention = md.variable_naming_convention.map(|c| c.to_string());
    built.co_simulation = co_simulation;
    built.model_exchange = md.model_exchange.as_ref().map(|me| me.model_identifier.clone());
    built.default_experiment = md.default_experiment.clone();
    built.log_categories = md.log_categories.clone();
    built.outputs = unknowns(&md.model_structure.outputs);
    built.initial_unknowns = unknowns(&md.model_structure.initial_unknowns);
    built.variables = vars;
    // fmi2_model indexes names only in its parser: the view goes through its writer and
    // parser once (the view's file is never shown to anyone)
    let mut desc = fmi2_model::parse(&fmi2_model::write(&built)).map_err(|e| {
        anyhow::anyhow!("{shown}: the FMI 2.0 view of the FMI 3.0 description does not read back: {e}")
    })?;
    desc.fmi_version = md.fmi_version.clone();
    Ok((
        desc,
        V3 {
            md,
            elements: std::sync::Arc::new(elements),
            array_starts,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_version_is_read_from_the_root_element_only() {
        let xml = r#"<?xml version="1.0"?><fmiModelDescription modelName="m" fmiVersion = '3.0'>"#;
        assert_eq!(sniff_version(xml), Some("3.0"));
        assert_eq!(
            sniff_version(r#"<fmiModelDescription fmiVersion="2.0" x="1">"#),
            Some("2.0")
        );
        assert_eq!(
            sniff_version(r#"<fmiModelDescription a="1"><x fmiVersion="3.0"/>"#),
            None
        );
    }

    #[test]
    fn a_two_dimensional_array_becomes_one_view_variable_per_element_mapped_back_to_its_index() {
        let xml = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Float32 name="A" valueReference="5" causality="output" start="1 2 3 4 5 6">
      <Dimension start="2"/><Dimension start="3"/>
    </Float32>
    <Int16 name="c" valueReference="6" causality="input" start="7"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="6"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>"#;
        let md = m3::parse(xml).unwrap();
        let (view, v3) = view(Path::new("m.fmu"), md).unwrap();
        let names: Vec<&str> = view.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            ["time", "A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]", "A[2,3]", "c"]
        );
        let a23 = view.variable("A[2,3]").unwrap();
        assert_eq!(a23.ty, fmi2_model::VarType::Real);
        assert_eq!(a23.start, Some(fmi2_model::Value::Real(6.0)));
        // element value references beyond the FMU's largest, mapped back to (A, 5)
        assert!(a23.vr > 6);
        assert_eq!(
            v3.elements[&a23.vr],
            Element {
                vr: 5,
                index: 5,
                len: 6,
                ty: T3::Float32
            }
        );
        // the scalar keeps its value reference; Int16 is an Integer of the view
        let c = view.variable("c").unwrap();
        assert_eq!((c.vr, c.ty), (6, fmi2_model::VarType::Integer));
        // every element is an output depending on c
        assert_eq!(view.outputs.len(), 6);
        let ci = view.index_of("c").unwrap();
        assert!(view
            .outputs
            .iter()
            .all(|o| o.dependencies.as_deref() == Some(&[ci][..])));
        assert_eq!(v3.array_starts[&5], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }

    #[test]
    fn element_names_are_one_based_and_row_major() {
        assert_eq!(element_name("u", &[3], 0), "u[1]");
        assert_eq!(element_name("u", &[3], 2), "u[3]");
        assert_eq!(element_name("A", &[2, 3], 1), "A[1,2]");
        assert_eq!(element_name("A", &[2, 3], 3), "A[2,1]");
    }
}
