//! The campaign file (docs/campaigns.md): its TOML form, read with span-carrying errors,
//! and its checked form ([`Spec`]): the base, the design and the factors with their targets.
//!
//! Every mistake is an input error that names the file, the line, the field and the fix,
//! before anything runs.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use cosim::error::input;

/// The file as written.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    base: Spanned<String>,
    #[serde(default)]
    generator: Option<Spanned<toml::Table>>,
    #[serde(default)]
    experiment: Option<Spanned<ExperimentFile>>,
    /// Optional: without it, the full factorial of the factors, once each.
    #[serde(default)]
    design: Option<Spanned<DesignFile>>,
    #[serde(default, rename = "factor")]
    factors: Vec<Spanned<FactorFile>>,
    /// Optional: what the certified law's agents take from the declared link errors.
    #[serde(default)]
    certified: Option<Spanned<CertifiedFile>>,
}

/// `[certified]`: `rho_inf = "declared"` raises each law-2 agent's ρ∞ in every case to what
/// its declared link errors need (`study::raise_certified_rho_inf`); `"own"` (the default)
/// keeps the scenario's, which a case whose errors need more is refused with.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CertifiedFile {
    rho_inf: Spanned<String>,
}

/// `[experiment]`: changes to the base's experiment for every case (e.g. a shorter stop).
#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExperimentFile {
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub algorithm: Option<String>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct DesignFile {
    /// Optional: "factorial" when left out.
    kind: Option<Spanned<String>>,
    samples: Option<Spanned<i64>>,
    seed: Option<Spanned<i64>>,
    replicates: Option<Spanned<i64>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FactorFile {
    name: Spanned<String>,
    start: Option<Spanned<String>>,
    network: Option<Spanned<String>>,
    generator: Option<Spanned<String>>,
    experiment: Option<Spanned<String>>,
    levels: Option<Spanned<Vec<toml::Value>>>,
    labels: Option<Spanned<Vec<String>>>,
    min: Option<Spanned<toml::Value>>,
    max: Option<Spanned<toml::Value>>,
    scale: Option<Spanned<String>>,
}

/// Where the cases start from.
#[derive(Clone, Debug)]
pub(crate) enum Base {
    /// `builtin:paper`: the embedded paper scenario.
    Paper,
    /// A scenario file (relative to the campaign file).
    File(PathBuf),
    /// `generator:swarm`: a generated swarm, from `[generator]` and the generator factors.
    Swarm(toml::Table),
}

/// The design's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum DesignKind {
    /// Every combination of every factor's levels.
    Factorial,
    /// `samples` independent draws.
    Random,
    /// `samples` draws, each factor's range cut into `samples` strata hit once each.
    Lhs,
}

#[derive(Clone, Debug)]
pub(crate) struct Design {
    pub kind: DesignKind,
    pub samples: usize,
    pub seed: u64,
    /// Each design point is run this many times, with `[network] seed` = seed + r.
    pub replicates: usize,
}

/// One element of a path into `[network]` (`faults[0].amplitude`, `faults[*].end`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PathSeg {
    Key(String),
    Index(usize),
    All,
}

/// What a factor changes.
#[derive(Clone, Debug)]
pub(crate) enum Target {
    /// Start values `variable` of the instances whose names match `instances` (a glob).
    Start { instances: String, variable: String },
    /// A field of the network configuration.
    Network(Vec<PathSeg>),
    /// An option of the swarm generator (`generator:swarm` bases only).
    Generator(String),
    /// `step`, `stop`, `start` or `algorithm` of `[experiment]`.
    Experiment(String),
    /// No field of its own: other factors' levels take its value through `"${name}"`.
    Value,
}

/// The values a factor takes.
#[derive(Clone, Debug)]
pub(crate) enum Domain {
    Levels(Vec<toml::Value>),
    /// A range for the sampling designs; integer when min and max are integers.
    Range {
        min: f64,
        max: f64,
        log: bool,
        integer: bool,
    },
}

#[derive(Clone, Debug)]
pub(crate) struct Factor {
    pub name: String,
    pub target: Target,
    pub domain: Domain,
    /// Names of the levels in the results (for levels that are tables).
    pub labels: Option<Vec<String>>,
    /// Line of `[[factor]]` in the campaign file.
    pub line: usize,
    /// `factor[k]` (1-based, as a reader counts the tables).
    pub field: String,
}

/// A checked campaign file.
#[derive(Clone, Debug)]
pub(crate) struct Spec {
    /// The campaign file.
    pub path: PathBuf,
    pub text: String,
    pub base: Base,
    pub base_line: usize,
    pub experiment: ExperimentFile,
    pub design: Design,
    pub factors: Vec<Factor>,
    /// `[certified] rho_inf = "declared"`: every case's law-2 agents get the ρ∞ their
    /// declared link errors need.
    pub rho_inf_declared: bool,
}

/// The 1-based line of a byte offset.
pub(crate) fn line_at(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl Spec {
    /// An input error about `field` at `line` of the campaign file.
    pub(crate) fn error(&self, line: usize, field: &str, msg: impl std::fmt::Display) -> anyhow::Error {
        located(&self.path, &self.text, line, field, msg)
    }

    /// An input error about a factor.
    pub(crate) fn factor_error(&self, f: &Factor, key: &str, msg: impl std::fmt::Display) -> anyhow::Error {
        self.error(f.line, &format!("{}.{key}", f.field), msg)
    }
}

fn located(path: &Path, text: &str, line: usize, field: &str, msg: impl std::fmt::Display) -> anyhow::Error {
    let src = text
        .lines()
        .nth(line.saturating_sub(1))
        .map(|l| format!("\n  {line} | {l}"))
        .unwrap_or_default();
    input(format!(
        "campaign {}, line {line}, field `{field}`: {msg}{src}",
        path.display()
    ))
}

/// Reads and checks a campaign file (everything that needs no scenario).
pub(crate) fn read(path: &Path) -> anyhow::Result<Spec> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        input(format!(
            "cannot read the campaign file {}: {e}; check the path",
            path.display()
        ))
    })?;
    parse(path, text)
}

/// Parses and checks campaign text (`path` names it in errors and anchors relative paths).
pub(crate) fn parse(path: &Path, text: String) -> anyhow::Result<Spec> {
    let file: CampaignFile = match toml::from_str(&text) {
        Ok(f) => f,
        Err(e) => {
            let line = e.span().map_or(1, |s| line_at(&text, s.start));
            let msg = e.message().trim().to_owned();
            let fix = if msg.starts_with("unknown field") {
                "remove the field or fix its spelling (docs/campaigns.md lists the fields)"
            } else if msg.starts_with("missing field") {
                "add it (docs/campaigns.md shows a complete file)"
            } else {
                "fix the TOML at that line (https://toml.io)"
            };
            let field = field_near(&text, e.span());
            return Err(located(path, &text, line, &field, format!("{msg}; {fix}")));
        }
    };
    let at = |s: Range<usize>| line_at(&text, s.start);
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let base_line = at(file.base.span());
    let mut spec = Spec {
        path: path.to_owned(),
        text: text.clone(),
        base: Base::Paper,
        base_line,
        experiment: file
            .experiment
            .as_ref()
            .map(|e| e.get_ref().clone())
            .unwrap_or_default(),
        design: Design {
            kind: DesignKind::Factorial,
            samples: 0,
            seed: 1,
            replicates: 1,
        },
        factors: Vec::new(),
        rho_inf_declared: false,
    };
    if let Some(c) = &file.certified {
        let r = &c.get_ref().rho_inf;
        spec.rho_inf_declared = match r.get_ref().as_str() {
            "declared" => true,
            "own" => false,
            other => {
                return Err(spec.error(
                    at(r.span()),
                    "certified.rho_inf",
                    format!("unknown value {other:?}; use \"declared\" (each law-2 agent's rho_inf raised to what its declared link errors need) or \"own\" (the scenario's, the default)"),
                ))
            }
        };
    }
    let base = file.base.get_ref().trim();
    spec.base = match base {
        "builtin:paper" => Base::Paper,
        "generator:swarm" => Base::Swarm(file.generator.as_ref().map(|g| g.get_ref().clone()).unwrap_or_default()),
        b if b.starts_with("builtin:") || b.starts_with("generator:") => {
            return Err(spec.error(
                base_line,
                "base",
                format!("unknown base {b:?}; use \"builtin:paper\", \"generator:swarm\" or the path of a scenario file"),
            ))
        }
        b => {
            let p = dir.join(b);
            if !p.is_file() {
                return Err(spec.error(
                    base_line,
                    "base",
                    format!(
                        "the scenario file {} does not exist; give a path relative to the campaign file, or \"builtin:paper\"",
                        p.display()
                    ),
                ));
            }
            // absolute, so that messages naming it (in rows' reasons) do not depend on how
            // the campaign file was named on the command line
            Base::File(std::path::absolute(&p).unwrap_or(p))
        }
    };
    if let (Some(g), false) = (&file.generator, matches!(spec.base, Base::Swarm(_))) {
        return Err(spec.error(
            at(g.span()),
            "generator",
            "a [generator] table only applies to base = \"generator:swarm\"; remove it or change the base",
        ));
    }
    spec.design = design(&spec, file.design.as_ref())?;
    for (k, f) in file.factors.iter().enumerate() {
        let factor = factor(&spec, k, f)?;
        if spec.factors.iter().any(|g| g.name == factor.name) {
            return Err(spec.factor_error(
                &factor,
                "name",
                format!(
                    "the name {:?} is used twice; factor names must be unique",
                    factor.name
                ),
            ));
        }
        spec.factors.push(factor);
    }
    check_design_domains(&spec)?;
    check_value_factors(&spec)?;
    Ok(spec)
}

/// Whether `v` holds the string `"${name}"` somewhere.
fn mentions(v: &toml::Value, name: &str) -> bool {
    match v {
        toml::Value::String(s) => s.strip_prefix("${").and_then(|s| s.strip_suffix('}')) == Some(name),
        toml::Value::Table(t) => t.values().any(|x| mentions(x, name)),
        toml::Value::Array(a) => a.iter().any(|x| mentions(x, name)),
        _ => false,
    }
}

/// A factor without a target must be used by another factor's levels.
fn check_value_factors(spec: &Spec) -> anyhow::Result<()> {
    for f in spec.factors.iter().filter(|f| matches!(f.target, Target::Value)) {
        let used = spec.factors.iter().any(|g| match &g.domain {
            Domain::Levels(l) => g.name != f.name && l.iter().any(|v| mentions(v, &f.name)),
            Domain::Range { .. } => false,
        });
        if !used {
            return Err(spec.factor_error(
                f,
                "start",
                format!(
                    "the factor has no target; add one of start = \"uav*.k1\", network = \"faults[0].amplitude\", generator = \"uavs\" or experiment = \"step\" (a factor without one must be used as \"${{{}}}\" in another factor's levels)",
                    f.name
                ),
            ));
        }
    }
    Ok(())
}

/// The dotted field a TOML error points into, for the message (`design.kind`), from the
/// nearest table header above the span and the key on its line.
fn field_near(text: &str, span: Option<Range<usize>>) -> String {
    let Some(span) = span else {
        return "(file)".into();
    };
    let start = span.start.min(text.len());
    let before = &text[..start];
    let table = before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| {
            l.trim_matches(|c| c == '[' || c == ']')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_owned()
        });
    let line = text[start..].lines().next().unwrap_or("");
    let key = line
        .split('=')
        .next()
        .map(str::trim)
        .filter(|k| !k.is_empty() && !k.starts_with('['))
        .map(str::to_owned);
    match (table, key) {
        (Some(t), Some(k)) => format!("{t}.{k}"),
        (Some(t), None) => t,
        (None, Some(k)) => k,
        (None, None) => "(file)".into(),
    }
}

/// The design of `[design]`; without the table, that of an empty one (every field has its
/// default: the full factorial, once each).
fn design(spec: &Spec, d: Option<&Spanned<DesignFile>>) -> anyhow::Result<Design> {
    let text = &spec.text;
    let at = |s: Range<usize>| line_at(text, s.start);
    let empty = DesignFile::default();
    let (d, d_line) = match d {
        Some(d) => (d.get_ref(), at(d.span())),
        None => (&empty, 1),
    };
    let kind = match d.kind.as_ref().map(|k| (k.get_ref().as_str(), k.span())) {
        None | Some(("factorial", _)) => DesignKind::Factorial,
        Some(("random", _)) => DesignKind::Random,
        Some(("lhs", _)) => DesignKind::Lhs,
        Some((other, span)) => {
            return Err(spec.error(
                at(span),
                "design.kind",
                format!("unknown design {other:?}; use \"factorial\", \"random\" or \"lhs\""),
            ))
        }
    };
    let positive = |v: &Option<Spanned<i64>>, field: &str, what: &str| -> anyhow::Result<Option<usize>> {
        match v {
            None => Ok(None),
            Some(s) if *s.get_ref() >= 1 => Ok(Some(*s.get_ref() as usize)),
            Some(s) => Err(spec.error(
                at(s.span()),
                field,
                format!("{field} = {} must be at least 1 ({what})", s.get_ref()),
            )),
        }
    };
    let samples = positive(&d.samples, "design.samples", "the number of draws")?;
    let replicates = positive(
        &d.replicates,
        "design.replicates",
        "runs of each design point over network seeds",
    )?
    .unwrap_or(1);
    let seed = match &d.seed {
        None => 1,
        Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
        Some(s) => return Err(spec.error(at(s.span()), "design.seed", "the seed must be >= 0")),
    };
    let samples = match (kind, samples) {
        (DesignKind::Factorial, Some(_)) => {
            return Err(spec.error(
                d_line,
                "design.samples",
                "a factorial design runs every combination of the levels; remove samples, or use kind = \"random\" or \"lhs\"",
            ))
        }
        (DesignKind::Factorial, None) => 0,
        (_, Some(n)) => n,
        (_, None) => {
            return Err(spec.error(
                d_line,
                "design.samples",
                "a sampling design needs the number of draws; add e.g. samples = 20",
            ))
        }
    };
    Ok(Design {
        kind,
        samples,
        seed,
        replicates,
    })
}

/// Parses `faults[0].amplitude`, `faults[*].end`, `seed`, `leader.vx`.
pub(crate) fn parse_path(s: &str) -> Result<Vec<PathSeg>, String> {
    let mut out = Vec::new();
    for part in s.split('.') {
        let (key, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("{s:?} is not a field path; write e.g. \"seed\", \"faults[0].amplitude\" or \"faults[*].end\""));
        }
        out.push(PathSeg::Key(key.to_owned()));
        let mut rest = rest;
        while !rest.is_empty() {
            let Some(close) = rest.find(']').filter(|_| rest.starts_with('[')) else {
                return Err(format!(
                    "{s:?}: unbalanced brackets; write e.g. \"faults[0].amplitude\""
                ));
            };
            let inner = &rest[1..close];
            out.push(if inner == "*" {
                PathSeg::All
            } else {
                PathSeg::Index(inner.parse().map_err(|_| {
                    format!("{s:?}: [{inner}] is not an index; use a number from 0 or [*] for every element")
                })?)
            });
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

const EXPERIMENT_FIELDS: [&str; 4] = ["step", "stop", "start", "algorithm"];

fn factor(spec: &Spec, k: usize, f: &Spanned<FactorFile>) -> anyhow::Result<Factor> {
    let line = line_at(&spec.text, f.span().start);
    let field = format!("factor[{}]", k + 1);
    let f = f.get_ref();
    let name = f.name.get_ref().trim().to_owned();
    let mut factor = Factor {
        name: name.clone(),
        target: Target::Experiment(String::new()),
        domain: Domain::Levels(Vec::new()),
        labels: None,
        line,
        field: field.clone(),
    };
    if name.is_empty()
        || name.contains(['"', '\n', ','])
        || matches!(name.as_str(), "index" | "id" | "complete" | "reason")
    {
        return Err(spec.factor_error(
            &factor,
            "name",
            format!("{name:?} cannot name a factor (it names a column of campaign.csv); use letters, digits, '_', '-', '.' or spaces"),
        ));
    }
    let targets: Vec<(&str, &Spanned<String>)> = [
        ("start", &f.start),
        ("network", &f.network),
        ("generator", &f.generator),
        ("experiment", &f.experiment),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.as_ref().map(|v| (k, v)))
    .collect();
    let (kind, value) = match targets.as_slice() {
        [one] => *one,
        [] => ("value", &f.name),
        more => {
            return Err(spec.factor_error(
                &factor,
                more[1].0,
                format!(
                    "a factor has one target, this one has {}; split it into several [[factor]] tables",
                    more.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(" and ")
                ),
            ))
        }
    };
    let v = value.get_ref().trim();
    factor.target = match kind {
        "start" => match v.split_once('.') {
            Some((inst, var)) if !inst.is_empty() && !var.is_empty() => Target::Start {
                instances: inst.to_owned(),
                variable: var.to_owned(),
            },
            _ => {
                return Err(spec.factor_error(
                    &factor,
                    "start",
                    format!("{v:?} is not instance.variable; write e.g. start = \"uav*.k1\" (the instance part is a glob)"),
                ))
            }
        },
        "value" => Target::Value,
        "network" => Target::Network(parse_path(v).map_err(|m| spec.factor_error(&factor, "network", m))?),
        "generator" => {
            if !matches!(spec.base, Base::Swarm(_)) {
                return Err(spec.factor_error(
                    &factor,
                    "generator",
                    "generator options only apply to base = \"generator:swarm\"; change the base or the target",
                ));
            }
            Target::Generator(v.to_owned())
        }
        _ => {
            if !EXPERIMENT_FIELDS.contains(&v) {
                return Err(spec.factor_error(
                    &factor,
                    "experiment",
                    format!("unknown experiment field {v:?}; use one of {}", EXPERIMENT_FIELDS.join(", ")),
                ));
            }
            Target::Experiment(v.to_owned())
        }
    };
    factor.domain = match (&f.levels, &f.min, &f.max) {
        (Some(l), None, None) => {
            if l.get_ref().is_empty() {
                return Err(spec.factor_error(&factor, "levels", "levels is empty; give at least one value"));
            }
            if f.scale.is_some() {
                return Err(spec.factor_error(
                    &factor,
                    "scale",
                    "scale applies to a min/max range, not to levels; remove it",
                ));
            }
            Domain::Levels(l.get_ref().clone())
        }
        (None, Some(lo), Some(hi)) => {
            let num = |v: &Spanned<toml::Value>, key: &str| -> anyhow::Result<(f64, bool)> {
                match v.get_ref() {
                    toml::Value::Integer(i) => Ok((*i as f64, true)),
                    toml::Value::Float(x) if x.is_finite() => Ok((*x, false)),
                    other => Err(spec.factor_error(
                        &factor,
                        key,
                        format!("{key} = {other} must be a finite number"),
                    )),
                }
            };
            let (min, int_lo) = num(lo, "min")?;
            let (max, int_hi) = num(hi, "max")?;
            if min > max {
                return Err(spec.factor_error(
                    &factor,
                    "max",
                    format!("max = {max} is below min = {min}; swap them"),
                ));
            }
            let log = match f.scale.as_ref().map(|s| s.get_ref().as_str()) {
                None | Some("linear") => false,
                Some("log") => {
                    if min <= 0.0 {
                        return Err(spec.factor_error(
                            &factor,
                            "min",
                            format!("scale = \"log\" needs min > 0 (min = {min})"),
                        ));
                    }
                    true
                }
                Some(other) => {
                    return Err(spec.factor_error(
                        &factor,
                        "scale",
                        format!("unknown scale {other:?}; use \"linear\" or \"log\""),
                    ))
                }
            };
            Domain::Range {
                min,
                max,
                log,
                integer: int_lo && int_hi,
            }
        }
        (Some(_), _, _) => {
            return Err(spec.factor_error(&factor, "min", "give either levels or a min/max range, not both"))
        }
        (None, Some(_), None) => {
            return Err(spec.factor_error(&factor, "max", "a range needs max as well as min"))
        }
        (None, None, Some(_)) => {
            return Err(spec.factor_error(&factor, "min", "a range needs min as well as max"))
        }
        (None, None, None) => {
            return Err(spec.factor_error(
                &factor,
                "levels",
                "the factor has no values; add levels = [...] or a range min = ..., max = ...",
            ))
        }
    };
    if let Some(labels) = &f.labels {
        let n = match &factor.domain {
            Domain::Levels(l) => l.len(),
            Domain::Range { .. } => {
                return Err(spec.factor_error(
                    &factor,
                    "labels",
                    "labels name levels; a range has none: remove labels",
                ))
            }
        };
        if labels.get_ref().len() != n {
            return Err(spec.factor_error(
                &factor,
                "labels",
                format!(
                    "{} labels for {n} levels; give one label per level",
                    labels.get_ref().len()
                ),
            ));
        }
        factor.labels = Some(labels.get_ref().clone());
    }
    Ok(factor)
}

/// A factorial design needs levels; the sampling designs take levels or ranges.
fn check_design_domains(spec: &Spec) -> anyhow::Result<()> {
    if spec.design.kind == DesignKind::Factorial {
        if let Some(f) = spec
            .factors
            .iter()
            .find(|f| matches!(f.domain, Domain::Range { .. }))
        {
            return Err(spec.factor_error(
                f,
                "min",
                "a factorial design needs levels = [...]; a min/max range is for kind = \"random\" or \"lhs\"",
            ));
        }
    }
    Ok(())
}
