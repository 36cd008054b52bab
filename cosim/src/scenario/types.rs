//! The scenario's types, as read from and written to its TOML file.

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::error::did_you_mean;

use super::*;

/// A scenario, as read from a TOML file (see the module documentation for the format).
///
/// Top-level keys are checked by hand rather than by `deny_unknown_fields`: the tables a
/// [`Resolver`] claims (e.g. the study's `[network]`) are kept as [`Scenario::extensions`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// `"instance.variable -> instance.variable"`, output to input.
    #[serde(default)]
    pub connections: Vec<String>,
    pub experiment: Experiment,
    #[serde(default)]
    pub record: Record,
    #[serde(default)]
    pub output: Output,
    /// FMU name → `builtin:<name>` (an FMU the resolver provides) or a path relative to the
    /// scenario file.
    pub fmus: BTreeMap<String, String>,
    pub instances: Vec<InstanceSpec>,
    /// `[[checks]]`: what must hold in the run (see [`crate::checks`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub checks: Vec<crate::checks::CheckSpec>,
    /// The top-level tables the resolver claims, as read (written back after the others).
    #[serde(skip)]
    pub extensions: BTreeMap<String, toml::Value>,
    /// Where the scenario came from (not part of the file).
    #[serde(skip)]
    pub origin: Origin,
    /// Who handles the extension tables and the builtin FMUs (not part of the file).
    #[serde(skip)]
    pub resolver: ResolverHandle,
    /// Fields set on the command line (`experiment.step` → `--step`): their errors name
    /// the flag, not a line of a file the user did not write.
    #[serde(skip)]
    pub overrides: BTreeMap<&'static str, &'static str>,
}

/// `[experiment]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    #[serde(default)]
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    #[serde(default)]
    pub algorithm: Algorithm,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<Vec<String>>,
}

/// `[record]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    #[serde(default)]
    pub variables: Vec<String>,
}

/// `[output]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
}

/// One `[[instances]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceSpec {
    pub name: String,
    pub fmu: String,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub start: BTreeMap<String, StartValue>,
}

/// Master algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Sequential: feedthrough FMUs first, each FMU uses the newest values.
    #[default]
    GaussSeidel,
    /// Parallel: every FMU steps with the values of t_k, then values are exchanged.
    Jacobi,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        }
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "gauss-seidel" => Ok(Algorithm::GaussSeidel),
            "jacobi" => Ok(Algorithm::Jacobi),
            other => Err(format!(
                "unknown algorithm {other:?}; use \"gauss-seidel\" or \"jacobi\"{}",
                did_you_mean(other, ["gauss-seidel", "jacobi"])
            )),
        }
    }
}

/// A start value as written in TOML.
#[derive(Clone, Debug, PartialEq)]
pub enum StartValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
}

impl StartValue {
    /// Parses a command-line value: `true`/`false`, an integer, a float, else a string
    /// (surrounding double quotes force a string).
    pub fn parse_cli(s: &str) -> StartValue {
        let t = s.trim();
        if t.len() >= 2 && t.starts_with('"') && t.ends_with('"') {
            return StartValue::Str(t[1..t.len() - 1].to_owned());
        }
        match t {
            "true" => return StartValue::Bool(true),
            "false" => return StartValue::Bool(false),
            _ => {}
        }
        if let Ok(i) = t.parse::<i64>() {
            return StartValue::Int(i);
        }
        let special = match t {
            "inf" | "+inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            "nan" => Some(f64::NAN),
            _ => None,
        };
        if let Some(f) = fmi2_model::parse_xs_double(t).or(special) {
            return StartValue::Float(f);
        }
        StartValue::Str(s.to_owned())
    }

    pub(super) fn kind(&self) -> &'static str {
        match self {
            StartValue::Bool(_) => "a boolean",
            StartValue::Int(_) => "an integer",
            StartValue::Float(_) => "a float",
            StartValue::Str(_) => "a string",
        }
    }
}

impl fmt::Display for StartValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StartValue::Bool(v) => write!(f, "{v}"),
            StartValue::Int(v) => write!(f, "{v}"),
            StartValue::Float(v) => write!(f, "{v}"),
            StartValue::Str(v) => write!(f, "{v:?}"),
        }
    }
}

impl Serialize for StartValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            StartValue::Bool(v) => s.serialize_bool(*v),
            StartValue::Int(v) => s.serialize_i64(*v),
            StartValue::Float(v) => s.serialize_f64(*v),
            StartValue::Str(v) => s.serialize_str(v),
        }
    }
}

impl<'de> Deserialize<'de> for StartValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = StartValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a start value: a number, a boolean or a string")
            }
            fn visit_bool<E>(self, v: bool) -> Result<StartValue, E> {
                Ok(StartValue::Bool(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<StartValue, E> {
                Ok(StartValue::Int(v))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<StartValue, E> {
                i64::try_from(v)
                    .map(StartValue::Int)
                    .map_err(|_| E::custom("integer out of range"))
            }
            fn visit_f64<E>(self, v: f64) -> Result<StartValue, E> {
                Ok(StartValue::Float(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<StartValue, E> {
                Ok(StartValue::Str(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// Where a scenario came from: for error messages and relative paths.
#[derive(Clone, Debug, Default)]
pub struct Origin {
    /// How to name the scenario in messages, e.g. `scenarios/paper.toml`.
    pub name: String,
    /// Folder that relative FMU paths are resolved against.
    pub dir: PathBuf,
    /// Stem for the default output folder.
    pub stem: String,
    /// The TOML text, to find the line of a field in semantic errors.
    pub text: Option<Arc<str>>,
}

impl PartialEq for Origin {
    fn eq(&self, _: &Origin) -> bool {
        true
    }
}

/// A step of a path into the TOML document, for locating fields.
#[derive(Clone, Copy, Debug)]
pub enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// Which FMU an `[fmus]` entry designates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FmuSource {
    /// `builtin:<name>`, packed by the scenario's [`Resolver`].
    Builtin(String),
    Path(PathBuf),
}

/// A connection, parsed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConnectionSpec {
    pub from_instance: String,
    pub from_variable: String,
    pub to_instance: String,
    pub to_variable: String,
}

/// Splits `instance.variable` at the first dot (variable names may contain dots).
pub(super) fn split_ref(s: &str) -> Option<(&str, &str)> {
    let s = s.trim();
    let (i, v) = s.split_once('.')?;
    if i.is_empty() || v.is_empty() {
        None
    } else {
        Some((i, v))
    }
}

/// Parses `"a.x -> b.y"`.
pub fn parse_connection(s: &str) -> Option<ConnectionSpec> {
    let (from, to) = s.split_once("->")?;
    let (fi, fv) = split_ref(from)?;
    let (ti, tv) = split_ref(to)?;
    Some(ConnectionSpec {
        from_instance: fi.to_owned(),
        from_variable: fv.to_owned(),
        to_instance: ti.to_owned(),
        to_variable: tv.to_owned(),
    })
}

pub(super) fn valid_instance_name(n: &str) -> bool {
    !n.is_empty()
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}
