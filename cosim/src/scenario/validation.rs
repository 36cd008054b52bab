//! The checks that need no FMU, and the start values' checks against their variables.

use std::collections::{HashMap, HashSet};

use anyhow::Result;

use crate::error::did_you_mean;
use fmi2_model::{Causality, Value, VarType, Variability};

use super::types::{split_ref, valid_instance_name};
use super::*;

impl Scenario {
    /// Checks that need no FMU: grid, instances, FMU references, order, connection syntax,
    /// record syntax, and the resolver's own tables.
    pub(crate) fn check_static(&self) -> Result<()> {
        self.grid()?;
        let known = self.check_instances()?;
        self.check_fmus()?;
        self.check_order(&known)?;
        self.check_connection_syntax(&known)?;
        self.check_record_syntax(&known)?;
        self.check_checks()?;
        self.resolver.check(self)
    }

    /// Each `[[checks]]` entry is complete and consistent.
    fn check_checks(&self) -> Result<()> {
        for (k, c) in self.checks.iter().enumerate() {
            if let Err((field, msg)) = c.validate() {
                return Err(self.field_error(&[Seg::Key("checks"), Seg::Index(k), Seg::Key(field)], msg));
            }
        }
        Ok(())
    }

    fn instance_names(&self) -> Vec<&str> {
        self.instances.iter().map(|i| i.name.as_str()).collect()
    }

    /// At least one instance; names valid and unique; each `fmu` a key of `[fmus]`.
    /// Returns the index of each instance name.
    fn check_instances(&self) -> Result<HashMap<&str, usize>> {
        if self.instances.is_empty() {
            return Err(self.field_error(
                &[Seg::Key("instances")],
                "the scenario has no instances; add at least one [[instances]] table",
            ));
        }
        let mut seen = HashMap::new();
        for (k, inst) in self.instances.iter().enumerate() {
            let here = [Seg::Key("instances"), Seg::Index(k), Seg::Key("name")];
            if !valid_instance_name(&inst.name) {
                return Err(self.field_error(
                    &here,
                    format!(
                        "instance name {:?} may only use letters, digits, '_' and '-' (no dots \
                         or spaces)",
                        inst.name
                    ),
                ));
            }
            if let Some(prev) = seen.insert(inst.name.as_str(), k) {
                return Err(self.field_error(
                    &here,
                    format!(
                        "instance name {:?} is used twice (instances {} and {}); names must be \
                         unique",
                        inst.name,
                        prev + 1,
                        k + 1
                    ),
                ));
            }
            if !self.fmus.contains_key(&inst.fmu) {
                let keys: Vec<&str> = self.fmus.keys().map(String::as_str).collect();
                return Err(self.field_error(
                    &[Seg::Key("instances"), Seg::Index(k), Seg::Key("fmu")],
                    format!(
                        "instance {:?} uses FMU {:?}, which [fmus] does not define{}; defined: {}",
                        inst.name,
                        inst.fmu,
                        did_you_mean(&inst.fmu, keys.iter().copied()),
                        if keys.is_empty() {
                            "none".into()
                        } else {
                            keys.join(", ")
                        }
                    ),
                ));
            }
        }
        Ok(seen)
    }

    /// Every `[fmus]` entry designates an FMU; unused ones are only warned about.
    fn check_fmus(&self) -> Result<()> {
        for key in self.fmus.keys() {
            self.fmu_source(key)?;
            if !self.instances.iter().any(|i| &i.fmu == key) {
                log::warn!(
                    "scenario {}: FMU {key:?} in [fmus] is not used by any instance",
                    self.origin.name
                );
            }
        }
        Ok(())
    }

    /// `[experiment] order`, if given, lists every instance exactly once.
    fn check_order(&self, known: &HashMap<&str, usize>) -> Result<()> {
        let Some(order) = &self.experiment.order else {
            return Ok(());
        };
        let names = self.instance_names();
        let mut listed = HashSet::new();
        for (k, n) in order.iter().enumerate() {
            let here = [Seg::Key("experiment"), Seg::Key("order"), Seg::Index(k)];
            if !known.contains_key(n.as_str()) {
                return Err(self.field_error(
                    &here,
                    format!(
                        "{n:?} is not an instance{}; instances: {}",
                        did_you_mean(n, names.iter().copied()),
                        names.join(", ")
                    ),
                ));
            }
            if !listed.insert(n.as_str()) {
                return Err(self.field_error(&here, format!("{n:?} is listed twice")));
            }
        }
        let missing: Vec<&str> = names.iter().copied().filter(|n| !listed.contains(n)).collect();
        if !missing.is_empty() {
            return Err(self.field_error(
                &[Seg::Key("experiment"), Seg::Key("order")],
                format!(
                    "the order must list every instance exactly once; missing: {}",
                    missing.join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// Each connection is `"a.x -> b.y"` between instances that exist.
    fn check_connection_syntax(&self, known: &HashMap<&str, usize>) -> Result<()> {
        let names = self.instance_names();
        for (k, c) in self.connections.iter().enumerate() {
            let Some(spec) = parse_connection(c) else {
                return Err(self.field_error(
                    &[Seg::Key("connections"), Seg::Index(k)],
                    format!(
                        "connection {c:?} is not of the form \"instance.variable -> \
                         instance.variable\""
                    ),
                ));
            };
            for inst in [&spec.from_instance, &spec.to_instance] {
                if !known.contains_key(inst.as_str()) {
                    return Err(self.field_error(
                        &[Seg::Key("connections"), Seg::Index(k)],
                        format!(
                            "connection {c:?}: there is no instance {inst:?}{}; instances: {}",
                            did_you_mean(inst, names.iter().copied()),
                            names.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Each recorded variable is `"instance.variable"` of an instance that exists.
    fn check_record_syntax(&self, known: &HashMap<&str, usize>) -> Result<()> {
        let names = self.instance_names();
        for (k, r) in self.record.variables.iter().enumerate() {
            let here = [Seg::Key("record"), Seg::Key("variables"), Seg::Index(k)];
            let Some((inst, _)) = split_ref(r) else {
                return Err(
                    self.field_error(&here, format!("{r:?} is not of the form \"instance.variable\""))
                );
            };
            if !known.contains_key(inst) {
                return Err(self.field_error(
                    &here,
                    format!(
                        "{r:?}: there is no instance {inst:?}{}",
                        did_you_mean(inst, names.iter().copied())
                    ),
                ));
            }
        }
        Ok(())
    }
}

pub(super) fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

/// Checks a start value against the variable and converts it.
pub(crate) fn check_start(var: &fmi2_model::Variable, sv: &StartValue) -> Result<Value, String> {
    match var.causality {
        Causality::Parameter | Causality::Input => {}
        other => {
            return Err(format!(
                "the variable is {} {other}; only parameters and inputs take start values",
                article(other.name())
            ))
        }
    }
    if var.variability == Variability::Constant {
        return Err("the variable is a constant and cannot be set".into());
    }
    let wrong = |want: &str| {
        format!(
            "the variable is {} {}, but the value is {}; write {want}",
            article(var.ty.name()),
            var.ty,
            sv.kind()
        )
    };
    let value = match (var.ty, sv) {
        (VarType::Real, StartValue::Float(f)) => Value::Real(*f),
        (VarType::Real, StartValue::Int(i)) => Value::Real(*i as f64),
        (VarType::Real, _) => return Err(wrong("a number, e.g. 1.5")),
        (VarType::Integer | VarType::Enumeration, StartValue::Int(i)) => {
            Value::Integer(i32::try_from(*i).map_err(|_| format!("{i} does not fit a 32-bit Integer"))?)
        }
        (VarType::Integer | VarType::Enumeration, _) => {
            return Err(wrong("an integer without a decimal point, e.g. 3"))
        }
        (VarType::Boolean, StartValue::Bool(b)) => Value::Boolean(*b),
        (VarType::Boolean, _) => return Err(wrong("true or false")),
        (VarType::String, StartValue::Str(s)) => Value::String(s.clone()),
        (VarType::String, _) => return Err(wrong("a quoted string")),
    };
    let num = match &value {
        Value::Real(f) => Some(*f),
        Value::Integer(i) => Some(f64::from(*i)),
        _ => None,
    };
    if let Some(x) = num {
        if x.is_nan() {
            return Err("NaN is not a valid start value".into());
        }
        if let Some(min) = var.min {
            if x < min {
                return Err(format!(
                    "it is below the variable's min = {min}{}",
                    var.max
                        .map(|m| format!(" (range [{min}, {m}])"))
                        .unwrap_or_default()
                ));
            }
        }
        if let Some(max) = var.max {
            if x > max {
                return Err(format!(
                    "it is above the variable's max = {max}{}",
                    var.min
                        .map(|m| format!(" (range [{m}, {max}])"))
                        .unwrap_or_default()
                ));
            }
        }
    }
    Ok(value)
}
