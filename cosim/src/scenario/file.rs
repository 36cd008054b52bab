//! Reading a scenario file, editing it from the command line, writing it back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Result;
use serde::Serialize;

use crate::error::{did_you_mean, input};
use fmi2_model::time::TOLERANCE;

use super::errors::format_toml_error;
use super::types::split_ref;
use super::*;

/// The top-level keys of the generic format, in the order the file documents them.
pub(super) const TOP_LEVEL_KEYS: [&str; 7] = [
    "connections",
    "experiment",
    "record",
    "output",
    "fmus",
    "instances",
    "checks",
];

impl Scenario {
    /// Reads a scenario file (a plain co-simulation: no extension tables).
    pub fn from_file(path: &Path) -> Result<Scenario> {
        Scenario::from_file_with(path, ResolverHandle::default())
    }

    /// Reads a scenario file whose extension tables and builtin FMUs `resolver` handles.
    pub fn from_file_with(path: &Path, resolver: ResolverHandle) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            input(format!(
                "cannot read scenario file {}: {e}; check the path",
                path.display()
            ))
        })?;
        let dir = path
            .parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    p.to_owned()
                }
            })
            .unwrap_or_else(|| PathBuf::from("."));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into());
        Scenario::from_toml_str_with(
            &text,
            Origin {
                name: path.display().to_string(),
                dir,
                stem,
                text: None,
            },
            resolver,
        )
    }

    /// Parses TOML text (a plain co-simulation); `origin` says where it came from.
    pub fn from_toml_str(text: &str, origin: Origin) -> Result<Scenario> {
        Scenario::from_toml_str_with(text, origin, ResolverHandle::default())
    }

    /// Parses TOML text whose extension tables and builtin FMUs `resolver` handles.
    pub fn from_toml_str_with(text: &str, mut origin: Origin, resolver: ResolverHandle) -> Result<Scenario> {
        origin.text = Some(Arc::from(text));
        let mut sc: Scenario = toml::from_str(text).map_err(|e| toml_error(&origin, text, &e))?;
        sc.extensions = extension_tables(text, &origin, &*resolver)?;
        sc.origin = origin;
        sc.resolver = resolver;
        sc.check_static()?;
        Ok(sc)
    }

    /// The folder results go to: `--out`, else `[output] dir`, else `out/<stem>`.
    pub(crate) fn output_dir(&self) -> PathBuf {
        match &self.output.dir {
            Some(d) => PathBuf::from(d),
            None => PathBuf::from("out").join(if self.origin.stem.is_empty() {
                "scenario"
            } else {
                &self.origin.stem
            }),
        }
    }

    /// The index of each instance by its name (the first, should names repeat): for
    /// finding many instances, where a search per name is quadratic in a swarm.
    pub fn instance_indices(&self) -> std::collections::HashMap<&str, usize> {
        let mut index = std::collections::HashMap::with_capacity(self.instances.len());
        for (k, i) in self.instances.iter().enumerate() {
            index.entry(i.name.as_str()).or_insert(k);
        }
        index
    }

    /// Index of the instance called `name`.
    fn instance_index(&self, name: &str) -> Option<usize> {
        self.instances.iter().position(|i| i.name == name)
    }

    /// Where the `[fmus]` entry `key` points.
    pub fn fmu_source(&self, key: &str) -> Result<FmuSource> {
        let Some(v) = self.fmus.get(key) else {
            return Err(self.field_error(&[Seg::Key("fmus")], format!("no FMU named {key:?}")));
        };
        if let Some(b) = v.strip_prefix("builtin:") {
            let builtins = self.resolver.builtins();
            if builtins.contains(&b) {
                return Ok(FmuSource::Builtin(b.to_owned()));
            }
            let choice = match builtins.split_last() {
                None => "this scenario has no builtin FMUs; give the path of a .fmu file".to_owned(),
                Some((last, [])) => format!("use builtin:{last}"),
                Some((last, rest)) => format!(
                    "use {} or builtin:{last}",
                    rest.iter()
                        .map(|b| format!("builtin:{b}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            return Err(self.field_error(
                &[Seg::Key("fmus"), Seg::Key(key)],
                format!(
                    "unknown builtin FMU {b:?}; {choice}{}",
                    did_you_mean(b, builtins.iter().copied())
                ),
            ));
        }
        let p = Path::new(v);
        Ok(FmuSource::Path(if p.is_absolute() {
            p.to_owned()
        } else {
            self.origin.dir.join(p)
        }))
    }

    /// Whether some `[fmus]` entry is `builtin:<name>`.
    pub fn uses_builtin(&self, name: &str) -> bool {
        self.fmus
            .values()
            .any(|v| v.trim().strip_prefix("builtin:") == Some(name))
    }

    /// Sets the communication step (the `--step` option), keeping the record interval when
    /// it is a multiple of the new step and recording every step otherwise (with a warning).
    pub fn set_step(&mut self, h: f64) {
        self.experiment.step = h;
        self.overrides.insert("experiment.step", "--step");
        if let Some(iv) = self.record.interval {
            let m = (iv / h).round();
            if m < 1.0 || (m * h - iv).abs() > TOLERANCE * iv {
                log::warn!("--step {h}: record.interval {iv} is not a multiple of it; recording every step");
                self.record.interval = None;
            }
        }
    }

    /// Sets the stop time (the `--stop` option).
    pub fn set_stop(&mut self, t: f64) {
        self.experiment.stop = t;
        self.overrides.insert("experiment.stop", "--stop");
    }

    /// Sets a start value from `instance.variable` (the `--set` option).
    pub fn set_start(&mut self, reference: &str, value: StartValue) -> Result<()> {
        let Some((inst, var)) = split_ref(reference) else {
            return Err(input(format!(
                "--set {reference:?}: expected instance.variable=value, e.g. --set uav1.k1=2.5"
            )));
        };
        let names: Vec<&str> = self.instances.iter().map(|i| i.name.as_str()).collect();
        let hint = did_you_mean(inst, names.iter().copied());
        let Some(i) = self.instance_index(inst) else {
            return Err(input(format!(
                "--set {reference:?}: the scenario has no instance {inst:?}{hint}; instances: {}",
                names.join(", ")
            )));
        };
        self.instances[i].start.insert(var.to_owned(), value);
        Ok(())
    }

    /// The scenario as TOML (the effective scenario written next to the results): FMU paths
    /// are made absolute so that the file works from anywhere.
    pub fn to_toml_string(&self) -> Result<String> {
        self.clone().into_toml_string()
    }

    /// [`Scenario::to_toml_string`] of a scenario the caller no longer needs (no copy: the
    /// effective scenario of a 10 000-agent swarm is 17 MB of TOML).
    pub fn into_toml_string(self) -> Result<String> {
        let mut sc = self;
        let absolute: Vec<(String, String)> = sc
            .fmus
            .keys()
            .filter_map(|key| match sc.fmu_source(key) {
                Ok(FmuSource::Path(p)) => {
                    let abs = std::path::absolute(&p).unwrap_or(p);
                    Some((key.clone(), abs.display().to_string()))
                }
                _ => None,
            })
            .collect();
        for (key, path) in absolute {
            sc.fmus.insert(key, path);
        }
        match toml_in_pieces(&sc) {
            Some(text) => text,
            None => toml_whole(&sc),
        }
    }
}

/// One piece of the scenario's TOML.
fn pretty<T: Serialize>(piece: &T) -> Result<String> {
    toml::to_string_pretty(piece).map_err(|e| anyhow::anyhow!("cannot write the scenario as TOML: {e}"))
}

/// The scenario as one TOML document, serialised at once.
pub(super) fn toml_whole(sc: &Scenario) -> Result<String> {
    #[derive(Serialize)]
    struct File<'a> {
        #[serde(flatten)]
        generic: &'a Scenario,
        #[serde(flatten)]
        extensions: &'a BTreeMap<String, toml::Value>,
    }
    toml::to_string_pretty(&File {
        generic: sc,
        extensions: &sc.extensions,
    })
    .map_err(|e| anyhow::anyhow!("cannot write the scenario as TOML: {e}"))
}

/// [`toml_whole`]'s text, serialised a piece at a time: the connections line by line, the
/// instances some hundred at a time. toml builds a document of about twelve times its text
/// before it writes it, which made writing a 10 000-agent swarm's effective scenario (17 MB,
/// 70 % of it connections) the run's peak of memory. `None` where the pieces might not join
/// into the same text (then [`toml_whole`] writes it): a connection that is not plain ASCII
/// or needs escaping, no instances, or an extension that is not a table. The tests compare
/// both on the scenarios of the project.
pub(super) fn toml_in_pieces(sc: &Scenario) -> Option<Result<String>> {
    let plain = |s: &str| {
        s.bytes()
            .all(|b| (b' '..=b'~').contains(&b) && b != b'"' && b != b'\\')
    };
    if sc.instances.is_empty()
        || !sc.connections.iter().all(|c| plain(c))
        || !sc.extensions.values().all(toml::Value::is_table)
    {
        return None;
    }
    #[derive(Serialize)]
    struct Tables<'a> {
        experiment: &'a Experiment,
        record: &'a Record,
        output: &'a Output,
        fmus: &'a BTreeMap<String, String>,
    }
    #[derive(Serialize)]
    struct Instances<'a> {
        instances: &'a [InstanceSpec],
    }
    #[derive(Serialize)]
    struct Rest<'a> {
        #[serde(skip_serializing_if = "<[_]>::is_empty")]
        checks: &'a [crate::checks::CheckSpec],
        #[serde(flatten)]
        extensions: &'a BTreeMap<String, toml::Value>,
    }
    let mut text = String::from("connections = [");
    if !sc.connections.is_empty() {
        text.push('\n');
        for c in &sc.connections {
            text.push_str("    \"");
            text.push_str(c);
            text.push_str("\",\n");
        }
    }
    text.push_str("]\n");
    let mut push = |piece: Result<String>| -> Result<()> {
        text.push('\n');
        text.push_str(&piece?);
        Ok(())
    };
    let written = (|| {
        push(pretty(&Tables {
            experiment: &sc.experiment,
            record: &sc.record,
            output: &sc.output,
            fmus: &sc.fmus,
        }))?;
        for chunk in sc.instances.chunks(256) {
            push(pretty(&Instances { instances: chunk }))?;
        }
        if !sc.checks.is_empty() || !sc.extensions.is_empty() {
            push(pretty(&Rest {
                checks: &sc.checks,
                extensions: &sc.extensions,
            }))?;
        }
        Ok(())
    })();
    Some(written.map(|()| text))
}

/// The top-level tables `resolver` claims; any other key outside the generic format is an
/// input error in the words `deny_unknown_fields` would use, with the line of the key.
fn extension_tables(
    text: &str,
    origin: &Origin,
    resolver: &dyn Resolver,
) -> Result<BTreeMap<String, toml::Value>> {
    let claimed = resolver.tables();
    let mut out = BTreeMap::new();
    let table: toml::Table = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    for (key, value) in table {
        if TOP_LEVEL_KEYS.contains(&key.as_str()) {
            continue;
        }
        if claimed.contains(&key.as_str()) {
            out.insert(key, value);
            continue;
        }
        let expected: Vec<String> = TOP_LEVEL_KEYS
            .iter()
            .chain(claimed)
            .map(|k| format!("`{k}`"))
            .collect();
        let msg = format!("unknown field `{key}`, expected one of {}", expected.join(", "));
        let span = toml_edit::ImDocument::parse(text)
            .ok()
            .and_then(|d| d.as_table().get_key_value(&key).and_then(|(k, _)| k.span()));
        return Err(format_toml_error(origin, text, &msg, span));
    }
    Ok(out)
}
