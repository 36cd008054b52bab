//! A container FMU: a whole co-simulation scenario as one FMI 2.0 Co-Simulation FMU, for the
//! tools that import FMUs but not SSP (`orchestrator export-fmu`, docs/container.md).
//!
//! The archive holds `resources/system.ssp` (the scenario as SSP, with its FMUs: whatever FMI
//! 2.0 co-simulation FMUs the scenario names) and `resources/container.toml` (the interface,
//! [`spec::Resolved`]). An instance imports the SSP into a folder of its own and steps it with
//! the `cosim` master, the same code and the same order as `orchestrator run`, so that its
//! outputs at its communication points are the run's values bit for bit.
//!
//! - [`spec`]: the `[container]` table and its resolution against the scenario;
//! - [`describe`]: the variable table, from which modelDescription.xml is written (by the
//!   exporter) and the instance is made (at fmi2Instantiate): one source;
//! - `model`: the [`Container`] model on the shared export layer (`fmi2-slave`);
//! - `reduce`: the outputs that reduce every inner step (the claims so far);
//! - `logging`: the inner FMUs' messages, out through the container's logger;
//! - [`export`]: writing the `.fmu`.
#![forbid(unsafe_code)]

pub mod export;
mod logging;
mod model;
mod reduce;
pub mod spec;

use fmi2_slave::{
    Causality, Dependencies, Initial, ModelDescription, ModelInfo, Start, VarTable, VarType, Variability,
    Variable,
};

pub use model::Container;
pub use spec::{ContainerTable, Resolved};

/// The model identifier: `binaries/linux64/container.so`.
pub const MODEL_IDENTIFIER: &str = "container";
/// The interface, in `resources/`.
pub const SPEC_FILE: &str = "container.toml";
/// The scenario with its FMUs, in `resources/`.
pub const SYSTEM_FILE: &str = "system.ssp";

/// Value references of the container's variables: the table's order is parameters (its own
/// `threads` first), inputs, outputs.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub(crate) threads: usize,
    pub(crate) parameters: std::ops::Range<usize>,
    pub(crate) inputs: std::ops::Range<usize>,
    pub(crate) outputs: std::ops::Range<usize>,
}

/// A unit name as the export layer keeps it (`&'static str`): the layer's own table when it
/// has the unit, else interned once per process.
fn unit_name(u: &Option<String>) -> Option<&'static str> {
    let u = u.as_deref()?;
    if let Some((known, _, _)) = fmi2_slave::UNITS.iter().find(|(n, _, _)| *n == u) {
        return Some(known);
    }
    static INTERNED: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
    let mut interned = INTERNED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(s) = interned.iter().find(|s| **s == u) {
        return Some(s);
    }
    let s: &'static str = Box::leak(u.to_owned().into_boxed_str());
    interned.push(s);
    Some(s)
}

/// The model description of container `r`, and where its variables are.
pub(crate) fn describe_with_layout(r: &Resolved) -> (ModelDescription, Layout) {
    let mut t = VarTable::new();
    let threads = t.parameter_int(
        spec::THREADS,
        i32::try_from(r.threads).unwrap_or(i32::MAX),
        Some(1),
        "Worker threads of the inner master (results are bit-identical for any number)",
    );
    let p0 = t.len();
    for p in &r.parameters {
        let (ty, start) = match (p.ty, &p.start) {
            (spec::ParamType::Real, cosim::StartValue::Float(x)) => (VarType::Real, Start::Real(*x)),
            (spec::ParamType::Real, cosim::StartValue::Int(x)) => (VarType::Real, Start::Real(*x as f64)),
            (spec::ParamType::Integer, cosim::StartValue::Int(x)) => {
                (VarType::Integer, Start::Integer(i32::try_from(*x).unwrap_or(0)))
            }
            (spec::ParamType::Boolean, cosim::StartValue::Bool(x)) => (VarType::Boolean, Start::Boolean(*x)),
            (spec::ParamType::Real, _) => (VarType::Real, Start::Real(0.0)),
            (spec::ParamType::Integer, _) => (VarType::Integer, Start::Integer(0)),
            (spec::ParamType::Boolean, _) => (VarType::Boolean, Start::Boolean(false)),
        };
        t.push(Variable {
            name: p.name.clone(),
            ty,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(start),
            unit: if ty == VarType::Real {
                unit_name(&p.unit)
            } else {
                None
            },
            description: p.description.clone(),
            min: p.min,
            max: p.max,
            dependencies: Dependencies::None,
        });
    }
    let i0 = t.len();
    for i in &r.inputs {
        t.push(Variable {
            name: i.name.clone(),
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: Some(Start::Real(i.start)),
            unit: unit_name(&i.unit),
            description: i.description.clone(),
            min: None,
            max: None,
            dependencies: Dependencies::None,
        });
    }
    let o0 = t.len();
    for o in &r.outputs {
        t.output(&o.name, unit_name(&o.unit), &o.description);
    }
    let o1 = t.len();
    let info = ModelInfo {
        model_name: r.model_name.clone(),
        model_identifier: MODEL_IDENTIFIER,
        description: r.description.clone(),
        version: env!("CARGO_PKG_VERSION"),
    };
    let desc = ModelDescription::new(info, t, Some((r.start, r.stop, r.step)))
        .with_state_support(r.can_get_and_set_state, r.can_serialize_state)
        .only_once_per_process(r.only_once_per_process);
    (
        desc,
        Layout {
            threads,
            parameters: p0..i0,
            inputs: i0..o0,
            outputs: o0..o1,
        },
    )
}

/// The model description of container `r` (modelDescription.xml is `describe(r).to_xml()`).
pub fn describe(r: &Resolved) -> ModelDescription {
    describe_with_layout(r).0
}
