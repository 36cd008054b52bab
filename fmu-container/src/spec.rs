//! What a container FMU is: the `[container]` table a scenario gives ([`ContainerTable`]),
//! and its resolution against the scenario's FMUs ([`Resolved`]), which travels in the
//! archive as `resources/container.toml` and from which both modelDescription.xml and the
//! running instance are made ([`crate::describe`]).

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use cosim::{Scenario, StartValue};
use fmi2_model::{Causality, ModelDescription, VarType, Variability};
use serde::{Deserialize, Serialize};

/// The `[container]` table of a scenario: the container FMU's interface.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContainerTable {
    /// modelName (default: the scenario's file stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_name: Option<String>,
    /// Default communication step (DefaultExperiment stepSize): a multiple of the
    /// scenario's `experiment.step` (default: the record interval, else that step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// Default of the container's `threads` parameter (1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<u32>,
    #[serde(default)]
    pub parameters: Vec<ParameterTable>,
    #[serde(default)]
    pub inputs: Vec<InputTable>,
    #[serde(default)]
    pub outputs: Vec<OutputTable>,
}

/// `[[container.parameters]]`: one parameter of the container, set on every target before
/// the inner instances initialize.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterTable {
    pub name: String,
    /// `instance.variable`, or `*.variable` for every instance that has it; the first
    /// target gives the type, unit, start value and description.
    pub targets: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// `[[container.inputs]]`: a Real input of the container fed to its targets (inputs of the
/// inner instances that no connection feeds) at every inner step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputTable {
    pub name: String,
    pub targets: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// `[[container.outputs]]`: one Real output; exactly one of `source`, `ratio`,
/// `max_abs_ratio` and `count_outside`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputTable {
    pub name: String,
    /// An inner variable, copied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// `[numerator, denominator]`: their quotient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<[String; 2]>,
    /// Pairs `[numerator, denominator]`: max |n/d| over the pairs and every inner step so
    /// far (a claim such as the observer's |ξ/ρ| < 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_abs_ratio: Option<Vec<[String; 2]>>,
    /// Triples `[value, lo, hi]`: how many (inner step, triple) so far had value outside
    /// the open interval (lo, hi) (a claim such as the VPPB's boundaries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count_outside: Option<Vec<[String; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// The container resolved against its scenario: every name checked, every target expanded,
/// types, units and start values taken from the inner FMUs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolved {
    pub model_name: String,
    pub description: String,
    /// The scenario's start and stop time (DefaultExperiment).
    pub start: f64,
    pub stop: f64,
    /// The inner communication step (the scenario's `experiment.step`).
    pub inner_step: f64,
    /// The default communication step of the container.
    pub step: f64,
    pub threads: u32,
    /// Every inner FMU declares canGetAndSetFMUstate / canSerializeFMUstate.
    pub can_get_and_set_state: bool,
    pub can_serialize_state: bool,
    /// Some inner FMU declares canBeInstantiatedOnlyOncePerProcess.
    #[serde(default)]
    pub only_once_per_process: bool,
    pub parameters: Vec<Parameter>,
    pub inputs: Vec<Input>,
    pub outputs: Vec<Output>,
}

/// A resolved parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub name: String,
    pub ty: ParamType,
    pub start: StartValue,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    pub description: String,
    pub targets: Vec<String>,
}

/// The types a container parameter can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamType {
    Real,
    Integer,
    Boolean,
}

/// A resolved input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Input {
    pub name: String,
    pub start: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    pub description: String,
    pub targets: Vec<String>,
}

/// A resolved output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    pub description: String,
    pub kind: OutputKind,
}

/// What an output is computed from (inner variables as `instance.variable`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    Source(String),
    Ratio([String; 2]),
    MaxAbsRatio(Vec<[String; 2]>),
    CountOutside(Vec<[String; 3]>),
}

impl OutputKind {
    /// The inner variables it reads.
    pub fn sources(&self) -> Vec<&str> {
        match self {
            OutputKind::Source(s) => vec![s],
            OutputKind::Ratio(p) => p.iter().map(String::as_str).collect(),
            OutputKind::MaxAbsRatio(ps) => ps.iter().flatten().map(String::as_str).collect(),
            OutputKind::CountOutside(ts) => ts.iter().flatten().map(String::as_str).collect(),
        }
    }

    /// Evaluated at every inner step (a reduction over time), not only at the end of a
    /// communication step.
    pub fn is_reduction(&self) -> bool {
        matches!(self, OutputKind::MaxAbsRatio(_) | OutputKind::CountOutside(_))
    }
}

/// The name of the container's own parameter: worker threads of the inner master.
pub const THREADS: &str = "threads";

/// Relative tolerance of "a multiple of the inner step".
const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// `h` as a whole number of inner steps `inner`, if it is one (at least one).
pub fn steps_in(h: f64, inner: f64) -> Option<u64> {
    if !(h.is_finite() && inner.is_finite() && h > 0.0 && inner > 0.0) {
        return None;
    }
    let n = (h / inner).round();
    (n >= 1.0 && (n * inner - h).abs() <= MULTIPLE_TOLERANCE * h.max(inner)).then_some(n as u64)
}

/// The inner variables by `instance.variable`: (instance index, variable).
struct Names<'a> {
    sc: &'a Scenario,
    models: &'a [&'a ModelDescription],
}

impl<'a> Names<'a> {
    fn find(&self, name: &str) -> Option<&'a fmi2_model::Variable> {
        let (inst, var) = name.split_once('.')?;
        let i = self.sc.instances.iter().position(|x| x.name == inst)?;
        self.models[i].variable(var)
    }

    /// `name` checked, with a hint when it names nothing.
    fn check(&self, name: &str, field: &str) -> Result<&'a fmi2_model::Variable> {
        if let Some(v) = self.find(name) {
            return Ok(v);
        }
        let Some((inst, var)) = name.split_once('.') else {
            bail!("[container] {field}: {name:?} is not `instance.variable`");
        };
        if !self.sc.instances.iter().any(|x| x.name == inst) {
            let known: Vec<&str> = self.sc.instances.iter().map(|x| x.name.as_str()).collect();
            bail!(
                "[container] {field}: {name:?} names no instance of the scenario (instances: {})",
                known.join(", ")
            );
        }
        bail!("[container] {field}: instance '{inst}' has no variable {var:?}; `orchestrator info` lists its variables")
    }

    /// Targets with `*.variable` expanded to every instance that has the variable.
    fn expand(&self, targets: &[String], field: &str) -> Result<Vec<String>> {
        let mut out = Vec::new();
        for t in targets {
            match t.strip_prefix("*.") {
                Some(var) => {
                    let before = out.len();
                    for (i, inst) in self.sc.instances.iter().enumerate() {
                        if self.models[i].variable(var).is_some() {
                            out.push(format!("{}.{var}", inst.name));
                        }
                    }
                    if out.len() == before {
                        bail!("[container] {field}: no instance has a variable {var:?}");
                    }
                }
                None => {
                    self.check(t, field)?;
                    out.push(t.clone());
                }
            }
        }
        if out.is_empty() {
            bail!("[container] {field}: no targets");
        }
        Ok(out)
    }
}

fn check_name(name: &str, taken: &mut BTreeMap<String, String>, what: String) -> Result<()> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
        && !name.starts_with(|c: char| c.is_ascii_digit() || c == '.');
    if !ok {
        bail!("[container] {what}: {name:?} is not a variable name (letters, digits, '_', '.')");
    }
    if let Some(first) = taken.insert(name.to_owned(), what.clone()) {
        bail!("[container] {what}: the name {name:?} is taken by {first}");
    }
    Ok(())
}

/// Resolves `table` against scenario `sc` whose instances have the descriptions `models`
/// (in instance order).
pub fn resolve(sc: &Scenario, models: &[&ModelDescription], table: &ContainerTable) -> Result<Resolved> {
    let names = Names { sc, models };
    let inner_step = sc.experiment.step;
    let step = table.step.or(sc.record.interval).unwrap_or(inner_step);
    if steps_in(step, inner_step).is_none() {
        bail!(
            "[container] step = {step} s is not a multiple of the scenario's experiment.step = \
             {inner_step} s; give a multiple"
        );
    }
    let mut taken = BTreeMap::new();
    taken.insert(THREADS.to_owned(), "the container's own parameter".to_owned());

    let mut parameters = Vec::new();
    for (k, p) in table.parameters.iter().enumerate() {
        let field = format!("parameters[{k}] ({})", p.name);
        check_name(&p.name, &mut taken, field.clone())?;
        let targets = names.expand(&p.targets, &field)?;
        let first = names.check(&targets[0], &field)?;
        let ty = match first.ty {
            VarType::Real => ParamType::Real,
            VarType::Integer | VarType::Enumeration => ParamType::Integer,
            VarType::Boolean => ParamType::Boolean,
            VarType::String => bail!(
                "[container] {field}: {} is a String; only Real, Integer and Boolean parameters pass through",
                targets[0]
            ),
        };
        for t in &targets {
            let v = names.check(t, &field)?;
            if v.ty != first.ty {
                bail!(
                    "[container] {field}: {t} is {:?}, {} is {:?}; one parameter sets targets of one type",
                    v.ty,
                    targets[0],
                    first.ty
                );
            }
            if v.variability == Variability::Constant
                || !matches!(v.causality, Causality::Parameter | Causality::Input)
            {
                bail!("[container] {field}: {t} is not a parameter or input the container can set");
            }
        }
        let start = match (scenario_start(sc, &targets[0]), ty) {
            (Some(StartValue::Int(x)), ParamType::Real) => StartValue::Float(x as f64),
            (Some(s), _) => s,
            (None, _) => model_start(first, ty),
        };
        parameters.push(Parameter {
            name: p.name.clone(),
            ty,
            start,
            unit: first.unit.clone(),
            min: first.min,
            max: first.max,
            description: p
                .description
                .clone()
                .or_else(|| {
                    first
                        .description
                        .clone()
                        .map(|d| format!("{d} (sets {})", targets.join(", ")))
                })
                .unwrap_or_else(|| format!("Sets {}", targets.join(", "))),
            targets,
        });
    }

    let fed: Vec<&str> = sc
        .connections
        .iter()
        .filter_map(|c| c.split_once("->").map(|(_, to)| to.trim()))
        .collect();
    let mut inputs = Vec::new();
    for (k, p) in table.inputs.iter().enumerate() {
        let field = format!("inputs[{k}] ({})", p.name);
        check_name(&p.name, &mut taken, field.clone())?;
        let targets = names.expand(&p.targets, &field)?;
        let first = names.check(&targets[0], &field)?;
        for t in &targets {
            let v = names.check(t, &field)?;
            if v.ty != VarType::Real || v.causality != Causality::Input {
                bail!("[container] {field}: {t} is not a Real input");
            }
            if fed.contains(&t.as_str()) {
                bail!("[container] {field}: {t} is fed by a connection of the scenario; remove that connection or choose another target");
            }
        }
        let start = match scenario_start(sc, &targets[0]) {
            Some(StartValue::Float(x)) => x,
            Some(StartValue::Int(x)) => x as f64,
            _ => match first.start {
                Some(fmi2_model::Value::Real(x)) => x,
                _ => 0.0,
            },
        };
        inputs.push(Input {
            name: p.name.clone(),
            start,
            unit: first.unit.clone(),
            description: p
                .description
                .clone()
                .unwrap_or_else(|| format!("Feeds {}", targets.join(", "))),
            targets,
        });
    }

    let mut outputs = Vec::new();
    for (k, o) in table.outputs.iter().enumerate() {
        let field = format!("outputs[{k}] ({})", o.name);
        check_name(&o.name, &mut taken, field.clone())?;
        let kinds = [
            o.source.clone().map(OutputKind::Source),
            o.ratio.clone().map(OutputKind::Ratio),
            o.max_abs_ratio.clone().map(OutputKind::MaxAbsRatio),
            o.count_outside.clone().map(OutputKind::CountOutside),
        ];
        let mut given = kinds.into_iter().flatten();
        let (Some(kind), None) = (given.next(), given.next()) else {
            bail!("[container] {field}: give exactly one of source, ratio, max_abs_ratio, count_outside");
        };
        let sources = kind.sources();
        if sources.is_empty() {
            bail!("[container] {field}: no inner variables");
        }
        for s in &sources {
            let v = names.check(s, &field)?;
            if v.ty != VarType::Real {
                bail!("[container] {field}: {s} is not a Real");
            }
        }
        let first = names.check(sources[0], &field)?;
        let (unit, description) = match &kind {
            OutputKind::Source(s) => (
                first.unit.clone(),
                format!("{s}: {}", first.description.clone().unwrap_or_default()),
            ),
            OutputKind::Ratio([n, d]) => (None, format!("{n} / {d}")),
            OutputKind::MaxAbsRatio(p) => (
                None,
                format!("Largest |n/d| so far over every inner step and the {} pairs (n, d) from {} / {}", p.len(), p[0][0], p[0][1]),
            ),
            OutputKind::CountOutside(t) => (
                None,
                format!("Inner steps so far times triples (v, lo, hi) with v outside (lo, hi), over the {} triples from ({}, {}, {})", t.len(), t[0][0], t[0][1], t[0][2]),
            ),
        };
        outputs.push(Output {
            name: o.name.clone(),
            unit: o.unit.clone().or(unit),
            description: o.description.clone().unwrap_or(description),
            kind,
        });
    }
    if outputs.is_empty() {
        bail!("[container] outputs: none; a container FMU needs at least one output");
    }

    let every = |f: fn(&fmi2_model::CoSimulation) -> bool| {
        models.iter().all(|m| m.co_simulation.as_ref().is_some_and(f))
    };
    let can_get_and_set_state = every(|cs| cs.can_get_and_set_fmu_state);
    Ok(Resolved {
        model_name: table.model_name.clone().unwrap_or_else(|| sc.origin.stem.clone()),
        description: format!(
            "{} instances of the scenario {} stepped inside this FMU by the cosim master ({}, \
             inner step {inner_step} s): the communication step must be a whole multiple of \
             {inner_step} s",
            sc.instances.len(),
            sc.origin.stem,
            algorithm_name(sc.experiment.algorithm),
        ),
        start: sc.experiment.start,
        stop: sc.experiment.stop,
        inner_step,
        step,
        threads: table.threads.unwrap_or(1).max(1),
        can_get_and_set_state,
        can_serialize_state: can_get_and_set_state && every(|cs| cs.can_serialize_fmu_state),
        only_once_per_process: !every(|cs| !cs.can_be_instantiated_only_once_per_process),
        parameters,
        inputs,
        outputs,
    })
}

/// The master algorithm as the docs name it.
pub(crate) fn algorithm_name(a: cosim::Algorithm) -> &'static str {
    match a {
        cosim::Algorithm::GaussSeidel => "Gauss-Seidel",
        cosim::Algorithm::Jacobi => "Jacobi",
    }
}

/// The scenario's start value of `instance.variable`, if it sets one.
fn scenario_start(sc: &Scenario, target: &str) -> Option<StartValue> {
    let (inst, var) = target.split_once('.')?;
    sc.instances
        .iter()
        .find(|i| i.name == inst)?
        .start
        .get(var)
        .cloned()
}

/// The model's start value of a variable as a container parameter's start.
fn model_start(v: &fmi2_model::Variable, ty: ParamType) -> StartValue {
    match (&v.start, ty) {
        (Some(fmi2_model::Value::Real(x)), _) => StartValue::Float(*x),
        (Some(fmi2_model::Value::Integer(x)), _) => StartValue::Int(i64::from(*x)),
        (Some(fmi2_model::Value::Boolean(x)), _) => StartValue::Bool(*x),
        (_, ParamType::Real) => StartValue::Float(0.0),
        (_, ParamType::Integer) => StartValue::Int(0),
        (_, ParamType::Boolean) => StartValue::Bool(false),
    }
}
