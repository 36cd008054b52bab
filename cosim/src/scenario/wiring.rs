//! Resolving names against the model descriptions: connections, start values, records,
//! the Gauss–Seidel order; the [`Wiring`] the master is built from.

use std::collections::{HashMap, HashSet};

use anyhow::Result;

use crate::error::did_you_mean;
use fmi2_model::{Causality, ModelDescription, Value, VarType};

use super::errors::line_of;
use super::types::split_ref;
use super::validation::article;
use super::*;

impl Scenario {
    /// Checks the scenario against the FMUs' model descriptions and resolves every name.
    /// `models[i]` is the model description of instance `i`.
    pub fn resolve(&self, models: &[&ModelDescription]) -> Result<Wiring> {
        if models.len() != self.instances.len() {
            anyhow::bail!(
                "resolve: {} model descriptions for {} instances",
                models.len(),
                self.instances.len()
            );
        }
        self.check_static()?;
        let grid = self.grid()?;
        self.check_variable_step(&grid, models)?;
        let names = Names::new(self, models);
        let connections = self.resolve_connections(&names)?;
        let starts = self.resolve_starts(&names)?;
        let record = self.resolve_record(&names)?;
        let feedthrough: Vec<bool> = models.iter().map(|m| m.has_feedthrough()).collect();
        let order = self.order(&names, &feedthrough);
        if self.experiment.algorithm == Algorithm::GaussSeidel {
            self.warn_of_late_feedthrough(&order, &feedthrough, &connections);
        }
        Ok(Wiring {
            grid,
            connections,
            starts,
            record,
            order,
            feedthrough,
            algorithm: self.experiment.algorithm,
        })
    }

    /// Each connection from an output to an input of a connectable type, each input fed
    /// once.
    fn resolve_connections(&self, names: &Names<'_>) -> Result<Vec<Connection>> {
        let mut connections = Vec::new();
        let mut fed: HashMap<(usize, usize), usize> = HashMap::new();
        for k in 0..self.connections.len() {
            connections.extend(self.resolve_connection(names, k, &mut fed)?);
        }
        Ok(connections)
    }

    /// Connection `k`, one per element for a connection of two whole arrays (FMI 3.0);
    /// `fed` maps each input fed so far to its connection.
    fn resolve_connection(
        &self,
        names: &Names<'_>,
        k: usize,
        fed: &mut HashMap<(usize, usize), usize>,
    ) -> Result<Vec<Connection>> {
        let c = &self.connections[k];
        let here = [Seg::Key("connections"), Seg::Index(k)];
        let spec = parse_connection(c).unwrap_or_else(|| unreachable!("checked statically"));
        let fi = names.instance(&spec.from_instance);
        let ti = names.instance(&spec.to_instance);
        let from_array = names.array(fi, &spec.from_variable);
        let to_array = names.array(ti, &spec.to_variable);
        if from_array.is_none() && to_array.is_none() {
            return Ok(vec![self.resolve_scalar_connection(names, k, &spec, fed)?]);
        }
        let models = names.models;
        let shape_of = |inst: usize, a: &Option<Vec<usize>>, var: &str| -> String {
            match a {
                Some(els) => {
                    let ty = models[inst].variables[els[0]].ty;
                    format!(
                        "an array of {} {ty} (shape [{}])",
                        els.len(),
                        array_shape(models[inst], els).join(",")
                    )
                }
                None => match names.variable(inst, var) {
                    Ok(v) => format!("a scalar {}", models[inst].variables[v].ty),
                    Err(_) => "not a variable".to_owned(),
                },
            }
        };
        let (from_shape, to_shape) = (
            shape_of(fi, &from_array, &spec.from_variable),
            shape_of(ti, &to_array, &spec.to_variable),
        );
        let mismatch = |what: &str, fix: &str| {
            self.field_error(
                &here,
                format!(
                    "connection {c:?}: {what}: `{}.{}` is {from_shape} but `{}.{}` is {to_shape}; \
                     {fix}",
                    spec.from_instance, spec.from_variable, spec.to_instance, spec.to_variable
                ),
            )
        };
        let (Some(fa), Some(ta)) = (&from_array, &to_array) else {
            let (inst, var) = if from_array.is_some() {
                (&spec.from_instance, &spec.from_variable)
            } else {
                (&spec.to_instance, &spec.to_variable)
            };
            return Err(mismatch(
                "shape mismatch",
                &format!(
                    "connect a whole array to an array of the same shape, or one element to a \
                     scalar (e.g. `{inst}.{var}[1]`; indices are 1-based)"
                ),
            ));
        };
        let (fshape, tshape) = (array_shape(models[fi], fa), array_shape(models[ti], ta));
        if fshape != tshape {
            return Err(mismatch(
                "size mismatch",
                "connect arrays of the same size and shape, or connect elements one by one \
                 (`a.y[1] -> b.u[1]`; indices are 1-based)",
            ));
        }
        let (fty, tty) = (models[fi].variables[fa[0]].ty, models[ti].variables[ta[0]].ty);
        if !fty.connectable_to(tty) || fty == VarType::String || tty == VarType::String {
            return Err(mismatch(
                "type mismatch",
                "connect arrays of the same type (Real to Real, Integer to Integer, Boolean to \
                 Boolean; String arrays are not connected)",
            ));
        }
        let mut out = Vec::with_capacity(fa.len());
        for (&f, &t) in fa.iter().zip(ta) {
            let element = ConnectionSpec {
                from_instance: spec.from_instance.clone(),
                from_variable: models[fi].variables[f].name.clone(),
                to_instance: spec.to_instance.clone(),
                to_variable: models[ti].variables[t].name.clone(),
            };
            out.push(self.resolve_scalar_connection(names, k, &element, fed)?);
        }
        Ok(out)
    }

    /// Connection `k` between the scalars (or array elements) of `spec`.
    fn resolve_scalar_connection(
        &self,
        names: &Names<'_>,
        k: usize,
        spec: &ConnectionSpec,
        fed: &mut HashMap<(usize, usize), usize>,
    ) -> Result<Connection> {
        let models = names.models;
        let c = &self.connections[k];
        let here = [Seg::Key("connections"), Seg::Index(k)];
        let fi = names.instance(&spec.from_instance);
        let ti = names.instance(&spec.to_instance);
        let fv = names
            .variable(fi, &spec.from_variable)
            .map_err(|m| self.field_error(&here, format!("connection {c:?}: {m}")))?;
        let tv = names
            .variable(ti, &spec.to_variable)
            .map_err(|m| self.field_error(&here, format!("connection {c:?}: {m}")))?;
        let from = &models[fi].variables[fv];
        let to = &models[ti].variables[tv];
        if from.causality != Causality::Output {
            return Err(self.field_error(
                &here,
                format!(
                    "connection {c:?}: `{}.{}` is {} {}, not an output; a connection goes \
                     from an output to an input",
                    spec.from_instance,
                    spec.from_variable,
                    article(from.causality.name()),
                    from.causality
                ),
            ));
        }
        if to.causality != Causality::Input {
            return Err(self.field_error(
                &here,
                format!(
                    "connection {c:?}: `{}.{}` is {} {}, not an input; a connection goes \
                     from an output to an input (set parameters with `start` instead)",
                    spec.to_instance,
                    spec.to_variable,
                    article(to.causality.name()),
                    to.causality
                ),
            ));
        }
        if from.ty == VarType::String || to.ty == VarType::String {
            return Err(self.field_error(
                &here,
                format!("connection {c:?}: String connections are not supported"),
            ));
        }
        if !from.ty.connectable_to(to.ty) {
            return Err(self.field_error(
                &here,
                format!(
                    "connection {c:?}: type mismatch: `{}.{}` is {} but `{}.{}` is {}; connect \
                     variables of the same type (Real to Real, Integer or Enumeration to Integer \
                     or Enumeration, Boolean to Boolean)",
                    spec.from_instance,
                    spec.from_variable,
                    from.ty,
                    spec.to_instance,
                    spec.to_variable,
                    to.ty
                ),
            ));
        }
        if let Some(prev) = fed.insert((ti, tv), k) {
            let prev_line = self
                .origin
                .text
                .as_deref()
                .and_then(|t| line_of(t, &[Seg::Key("connections"), Seg::Index(prev)]))
                .map(|l| format!(" (line {l})"))
                .unwrap_or_default();
            return Err(self.field_error(
                &here,
                format!(
                    "connection {c:?}: input `{}.{}` is already fed by {:?}{prev_line}; \
                     each input can be fed by one connection only: remove one of them",
                    spec.to_instance, spec.to_variable, self.connections[prev]
                ),
            ));
        }
        Ok(Connection {
            from: (fi, fv),
            to: (ti, tv),
            ty: to.ty,
        })
    }

    /// Per instance, its start values checked against their variables, in ModelVariables
    /// order.
    fn resolve_starts(&self, names: &Names<'_>) -> Result<Vec<Vec<(usize, Value)>>> {
        let mut starts = Vec::with_capacity(self.instances.len());
        for (i, inst) in self.instances.iter().enumerate() {
            let md = names.models[i];
            let mut list: Vec<(usize, Value)> = Vec::new();
            for (name, sv) in &inst.start {
                let here = [
                    Seg::Key("instances"),
                    Seg::Index(i),
                    Seg::Key("start"),
                    Seg::Key(name),
                ];
                let vi = names.variable(i, name).map_err(|m| self.field_error(&here, m))?;
                let var = &md.variables[vi];
                let value = check_start(var, sv).map_err(|m| {
                    self.field_error(&here, format!("start value {sv} for `{}.{name}`: {m}", inst.name))
                })?;
                list.push((vi, value));
            }
            list.sort_by_key(|(vi, _)| *vi);
            starts.push(list);
        }
        Ok(starts)
    }

    /// The explicitly recorded variables: they exist, are not String, and are listed once.
    fn resolve_record(&self, names: &Names<'_>) -> Result<Vec<(usize, usize)>> {
        let mut record = Vec::new();
        let mut rec_seen = HashSet::new();
        for (k, r) in self.record.variables.iter().enumerate() {
            let here = [Seg::Key("record"), Seg::Key("variables"), Seg::Index(k)];
            let (inst, var) = split_ref(r).unwrap_or_else(|| unreachable!("checked statically"));
            let ii = names.instance(inst);
            let vi = names.variable(ii, var).map_err(|m| self.field_error(&here, m))?;
            if names.models[ii].variables[vi].ty == VarType::String {
                return Err(self.field_error(
                    &here,
                    format!("{r:?} is a String variable; only numbers and booleans are recorded"),
                ));
            }
            if !rec_seen.insert((ii, vi)) {
                return Err(self.field_error(&here, format!("{r:?} is listed twice")));
            }
            record.push((ii, vi));
        }
        Ok(record)
    }

    /// The Gauss–Seidel order: `[experiment] order`, else the instances with direct
    /// feedthrough first (so that their outputs are fresh when the others step), each group
    /// in instance order.
    fn order(&self, names: &Names<'_>, feedthrough: &[bool]) -> Vec<usize> {
        match &self.experiment.order {
            Some(o) => o.iter().map(|n| names.instance(n)).collect(),
            None => (0..self.instances.len())
                .filter(|&i| feedthrough[i])
                .chain((0..self.instances.len()).filter(|&i| !feedthrough[i]))
                .collect(),
        }
    }

    /// Warns of each connection between feedthrough instances that runs against the
    /// Gauss–Seidel order: the later instance's value is a step old there, which is not an
    /// error but may hide an algebraic loop.
    fn warn_of_late_feedthrough(&self, order: &[usize], feedthrough: &[bool], connections: &[Connection]) {
        let pos: HashMap<usize, usize> = order.iter().enumerate().map(|(p, &i)| (i, p)).collect();
        for c in connections {
            if feedthrough[c.from.0] && feedthrough[c.to.0] && pos[&c.from.0] >= pos[&c.to.0] {
                log::warn!(
                    "scenario {}: `{}` (direct feedthrough) feeds `{}`, which comes earlier \
                     in the Gauss–Seidel order: it will use the previous step's value \
                     (possible algebraic loop)",
                    self.origin.name,
                    self.instances[c.from.0].name,
                    self.instances[c.to.0].name
                );
            }
        }
    }
}

/// A scenario's instance and variable names, looked up in its model descriptions.
struct Names<'a> {
    sc: &'a Scenario,
    models: &'a [&'a ModelDescription],
    index: HashMap<&'a str, usize>,
}

impl<'a> Names<'a> {
    fn new(sc: &'a Scenario, models: &'a [&'a ModelDescription]) -> Names<'a> {
        let index = sc
            .instances
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        Names { sc, models, index }
    }

    /// The index of an instance that [`Scenario::check_static`] found.
    fn instance(&self, name: &str) -> usize {
        self.index[name]
    }

    /// The elements of array `var` of instance `inst`, in row-major order, when `var` is
    /// not a variable but `var[…]` are: an FMI 3.0 array in the view of its description
    /// (`crate::fmu`), or FMI 2.0 scalars named as the elements of an array.
    fn array(&self, inst: usize, var: &str) -> Option<Vec<usize>> {
        let md = self.models[inst];
        if md.index_of(var).is_some() {
            return None;
        }
        let prefix = format!("{var}[");
        let els: Vec<usize> = md
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| {
                v.name
                    .strip_prefix(&prefix)
                    .and_then(|r| r.strip_suffix(']'))
                    .is_some_and(|idx| {
                        !idx.is_empty()
                            && idx
                                .split(',')
                                .all(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
                    })
            })
            .map(|(i, _)| i)
            .collect();
        (!els.is_empty()).then_some(els)
    }

    /// The index of variable `var` of instance `inst`, or an error naming the near misses.
    fn variable(&self, inst: usize, var: &str) -> Result<usize, String> {
        let md = self.models[inst];
        md.index_of(var).ok_or_else(|| {
            let names = md.variables.iter().map(|v| v.name.as_str());
            format!(
                "instance {:?} (FMU {:?}) has no variable {var:?}{}",
                self.sc.instances[inst].name,
                md.model_name,
                did_you_mean(var, names)
            )
        })
    }
}

/// The shape of an array from the indices in its elements' names (the largest index in
/// each dimension).
fn array_shape(md: &ModelDescription, elements: &[usize]) -> Vec<String> {
    let mut shape: Vec<u64> = Vec::new();
    for &e in elements {
        let name = &md.variables[e].name;
        let idx = name.rsplit_once('[').map_or("", |(_, r)| r.trim_end_matches(']'));
        for (d, x) in idx.split(',').enumerate() {
            let x: u64 = x.parse().unwrap_or(0);
            if shape.len() <= d {
                shape.push(x);
            } else {
                shape[d] = shape[d].max(x);
            }
        }
    }
    shape.iter().map(u64::to_string).collect()
}

/// A connection, resolved to (instance index, variable index) pairs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Connection {
    pub(crate) from: (usize, usize),
    pub(crate) to: (usize, usize),
    pub(crate) ty: VarType,
}

/// A scenario resolved against its FMUs: everything the master needs.
#[derive(Clone, Debug)]
pub struct Wiring {
    pub(crate) grid: Grid,
    pub(crate) connections: Vec<Connection>,
    /// Per instance: (variable index, value), in ModelVariables order.
    pub(crate) starts: Vec<Vec<(usize, Value)>>,
    /// Explicitly recorded variables (empty = every output).
    pub(crate) record: Vec<(usize, usize)>,
    /// Gauss–Seidel order (instance indices).
    pub(crate) order: Vec<usize>,
    /// Per instance: has direct feedthrough.
    pub(crate) feedthrough: Vec<bool>,
    pub(crate) algorithm: Algorithm,
}

impl Wiring {
    /// The time grid the scenario resolved to.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
}
