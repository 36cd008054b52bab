//! Checks: what must hold in a run, stated in the scenario (`[[checks]]`) and evaluated
//! while it runs, so that a CI job can fail on a regression (`orchestrator run --check`).
//!
//! A check looks at one recorded variable (`variable = "instance.variable"`) or at one
//! number a study reports (`metric = "<key of metrics.json>"`, evaluated by the study) and
//! compares one value with a bound:
//!
//! ```toml
//! [[checks]]
//! variable = "b.x"        # or metric = "observer_max_ratio"
//! kind = "max_abs"        # at | final | max | min | max_abs | reference
//! from = 0.5              # time range of max/min/max_abs/reference (default: the run)
//! to = 1.0
//! below = 0.8             # and/or above = ...; or equals = ... with tolerance = ...
//! ```
//!
//! `kind = "at"` takes the value at `at` (the first communication point at or after it);
//! `kind = "reference"` is the largest |value − reference| over the range, where the
//! reference is the column `column` of the CSV file `reference` (a `time` column first,
//! linearly interpolated; relative to the scenario file), compared with `tolerance`.
//! A check whose time lies outside what the run covered is `n/a`, not a failure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use serde::{Deserialize, Serialize};

use fmi2_model::time::TOLERANCE;

use crate::observer::Observer;
use crate::table::{Column, Table};

/// What a check computes from a variable's time series.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckKind {
    /// The value at `at`.
    At,
    /// The value at the last communication point.
    Final,
    /// The largest value over the range.
    Max,
    /// The smallest value over the range.
    Min,
    /// The largest |value| over the range.
    MaxAbs,
    /// The largest |value − reference(t)| over the range.
    Reference,
}

impl CheckKind {
    fn name(self) -> &'static str {
        match self {
            CheckKind::At => "at",
            CheckKind::Final => "final",
            CheckKind::Max => "max",
            CheckKind::Min => "min",
            CheckKind::MaxAbs => "max_abs",
            CheckKind::Reference => "reference",
        }
    }
}

/// One `[[checks]]` entry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// How the check is shown (default: derived from what it checks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `instance.variable`: a column of the run (an output, or a recorded variable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variable: Option<String>,
    /// A number the study reports (a key of metrics.json), evaluated by the study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metric: Option<String>,
    /// What to compute from the variable (default: `final`). Not used with `metric`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<CheckKind>,
    /// Time of `kind = "at"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<f64>,
    /// Start of the range (default: the start of the run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// End of the range (default: the end of the run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// The value must be < below.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub below: Option<f64>,
    /// The value must be > above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub above: Option<f64>,
    /// The value must be within `tolerance` of `equals`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub equals: Option<f64>,
    /// Tolerance of `equals` and of `kind = "reference"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Reference CSV file of `kind = "reference"` (relative to the scenario file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    /// Column of the reference file (default: the variable's name, then `instance.variable`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
}

/// The outcome of one check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckResult {
    pub name: String,
    /// The value compared (None: not available).
    pub value: Option<f64>,
    /// The condition, e.g. `< 1`.
    pub condition: String,
    /// true / false; None: not evaluated (n/a), e.g. its time lies beyond the stop time.
    pub pass: Option<bool>,
    /// Why it is n/a or failed, when that is not obvious from the value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl CheckSpec {
    /// Checks that need no run: exactly one of variable/metric, a bound, consistent
    /// fields. The message names the field and the fix.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        match (&self.variable, &self.metric) {
            (None, None) => return Err((
                "variable",
                "a check needs `variable = \"instance.variable\"` or `metric = \"<key of metrics.json>\"`"
                    .into(),
            )),
            (Some(_), Some(_)) => {
                return Err((
                    "metric",
                    "a check has either `variable` or `metric`, not both; split it into two checks".into(),
                ))
            }
            _ => {}
        }
        let kind = self.kind();
        if self.metric.is_some() && self.kind.is_some() {
            return Err((
                "kind",
                "`kind` applies to a variable; a metric is one number already: remove `kind`".into(),
            ));
        }
        if kind == CheckKind::Reference {
            if self.reference.is_none() {
                return Err((
                    "reference",
                    "kind = \"reference\" needs `reference = \"FILE.csv\"`".into(),
                ));
            }
            if self.tolerance.is_none() {
                return Err((
                    "tolerance",
                    "kind = \"reference\" needs `tolerance = <largest allowed |value - reference|>`".into(),
                ));
            }
        } else if self.below.is_none() && self.above.is_none() && self.equals.is_none() {
            return Err((
                "below",
                "a check needs a bound: `below = ...`, `above = ...` or `equals = ...` (with `tolerance`)"
                    .into(),
            ));
        }
        if self.equals.is_some() && self.tolerance.is_none() {
            return Err(("tolerance", "`equals` needs `tolerance = ...`".into()));
        }
        if kind == CheckKind::At && self.at.is_none() {
            return Err(("at", "kind = \"at\" needs `at = <time in s>`".into()));
        }
        if self.at.is_some() && kind != CheckKind::At {
            return Err((
                "at",
                "`at` is the time of kind = \"at\"; use from/to for a range".into(),
            ));
        }
        for (field, v) in [
            ("at", self.at),
            ("from", self.from),
            ("to", self.to),
            ("below", self.below),
            ("above", self.above),
            ("equals", self.equals),
            ("tolerance", self.tolerance),
        ] {
            if v.is_some_and(|v| !v.is_finite()) {
                return Err((field, format!("{field} must be a finite number")));
            }
        }
        if self.tolerance.is_some_and(|t| t < 0.0) {
            return Err(("tolerance", "tolerance must be >= 0".into()));
        }
        if let (Some(a), Some(b)) = (self.from, self.to) {
            if b < a {
                return Err(("to", format!("to = {b} is before from = {a}; swap them")));
            }
        }
        Ok(())
    }

    /// The kind, `final` by default.
    pub fn kind(&self) -> CheckKind {
        self.kind.unwrap_or(CheckKind::Final)
    }

    /// The name shown in tables.
    pub fn display_name(&self) -> String {
        if let Some(n) = &self.name {
            return n.clone();
        }
        if let Some(m) = &self.metric {
            return m.clone();
        }
        let var = self.variable.as_deref().unwrap_or("?");
        let range = match (self.from, self.to) {
            (None, None) => String::new(),
            (a, b) => format!(
                " over [{}, {}]",
                a.map_or("start".into(), |v| v.to_string()),
                b.map_or("end".into(), |v| v.to_string())
            ),
        };
        match self.kind() {
            CheckKind::At => format!("{var} at {} s", self.at.unwrap_or(f64::NAN)),
            CheckKind::Final => format!("{var} final"),
            CheckKind::Reference => format!("|{var} - reference|{range}"),
            k => format!("{} {var}{range}", k.name()),
        }
    }

    /// The condition, e.g. `< 1`, `> 0 and < 2`, `= 3 ± 0.1`.
    pub fn condition(&self) -> String {
        if self.kind() == CheckKind::Reference {
            return format!("<= {}", self.tolerance.unwrap_or(0.0));
        }
        let mut parts = Vec::new();
        if let Some(a) = self.above {
            parts.push(format!("> {a}"));
        }
        if let Some(b) = self.below {
            parts.push(format!("< {b}"));
        }
        if let Some(e) = self.equals {
            parts.push(format!("= {e} ± {}", self.tolerance.unwrap_or(0.0)));
        }
        parts.join(" and ")
    }

    /// Whether `value` meets the bound.
    pub fn holds(&self, value: f64) -> bool {
        if self.kind() == CheckKind::Reference {
            return value <= self.tolerance.unwrap_or(0.0);
        }
        self.above.is_none_or(|a| value > a)
            && self.below.is_none_or(|b| value < b)
            && self
                .equals
                .is_none_or(|e| (value - e).abs() <= self.tolerance.unwrap_or(0.0))
    }

    /// The result of a check on `value` (None: not available, `note` says why).
    pub fn result(&self, value: Option<f64>, note: Option<String>) -> CheckResult {
        let pass = value.map(|v| !v.is_nan() && self.holds(v));
        CheckResult {
            name: self.display_name(),
            value,
            condition: self.condition(),
            pass,
            note: if pass == Some(true) { None } else { note },
        }
    }
}

/// Whether every evaluated check passed (n/a checks count as neither).
pub fn all_pass(results: &[CheckResult]) -> bool {
    results.iter().all(|r| r.pass != Some(false))
}

/// A pass/fail table of check results: name, value, condition, verdict and, when there
/// is one, the note.
pub fn table(results: &[CheckResult]) -> String {
    let mut t = Table::new(&[]);
    for r in results {
        let verdict = match r.pass {
            Some(true) => "PASS",
            Some(false) => "FAIL",
            None => "n/a",
        };
        t.row(vec![
            r.name.as_str().into(),
            r.value.map_or("-".into(), |v| format!("{v:.6e}")).into(),
            r.condition.as_str().into(),
            verdict.into(),
            r.note.as_ref().map_or(String::new(), |n| format!("({n})")).into(),
        ]);
    }
    let columns = [Column::left(0), Column::right(13), Column::left(14)];
    format!("checks:\n{}", t.text(&columns, "  ", "  "))
}

/// The line of `text` a CSV record starts on. csv's [`csv::Position`] is where the reader
/// stood when it began the record, before the blank lines (and, with `comments`, the lines
/// starting with `#`) that it skips; those are counted here.
pub(crate) fn record_line(text: &str, pos: Option<&csv::Position>, comments: bool) -> u64 {
    let Some(p) = pos else { return 0 };
    let text = text.as_bytes();
    let from = (p.byte() as usize).min(text.len());
    let mut i = from;
    while i < text.len() {
        let end = text[i..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(text.len(), |k| i + k + 1);
        let l = text[i..end].trim_ascii();
        if !(l.is_empty() || comments && l.starts_with(b"#")) {
            break;
        }
        i = end;
    }
    p.line() + text[from..i].iter().filter(|&&b| b == b'\n').count() as u64
}

/// A reference time series: `time` and one column of a CSV file.
#[derive(Clone, Debug)]
struct Reference {
    t: Vec<f64>,
    v: Vec<f64>,
}

impl Reference {
    fn load(path: &Path, column: &[String]) -> Result<Reference, String> {
        let shown = path.display();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the reference {shown}: {e}; check the path"))?;
        let line = |p: Option<&csv::Position>| record_line(&text, p, false);
        let unreadable = |e: csv::Error| {
            format!(
                "the reference {shown}, line {}: {e}; it must be a CSV file with a header line",
                line(e.position())
            )
        };
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let header: Vec<String> = rd
            .headers()
            .map_err(unreadable)?
            .iter()
            .map(str::to_owned)
            .collect();
        let Some(c) = column.iter().find_map(|n| header.iter().position(|h| h == n)) else {
            return Err(format!(
                "the reference {shown} has no column {}; its columns: {}",
                column.join(" or "),
                header.join(", ")
            ));
        };
        let (mut t, mut v) = (Vec::new(), Vec::new());
        let mut rec = csv::StringRecord::new();
        while rd.read_record(&mut rec).map_err(unreadable)? {
            if rec.iter().all(str::is_empty) {
                continue;
            }
            let num = |i: usize| rec.get(i).and_then(|s| s.parse::<f64>().ok());
            let (Some(a), Some(b)) = (num(0), num(c)) else {
                return Err(format!(
                    "the reference {shown}, line {}: not a number in the time or the {} column",
                    line(rec.position()),
                    header[c]
                ));
            };
            t.push(a);
            v.push(b);
        }
        if t.windows(2).any(|w| w[1] < w[0]) || t.is_empty() {
            return Err(format!(
                "the reference {shown}: its time column must be non-empty and non-decreasing"
            ));
        }
        Ok(Reference { t, v })
    }

    /// Linear interpolation; None outside the reference's time span.
    fn at(&self, t: f64) -> Option<f64> {
        let (first, last) = (self.t[0], *self.t.last()?);
        if t < first - TOLERANCE || t > last + TOLERANCE {
            return None;
        }
        let i = self.t.partition_point(|&x| x < t);
        if i == 0 {
            return Some(self.v[0]);
        }
        if i >= self.t.len() {
            return self.v.last().copied();
        }
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        if t1 - t0 <= 0.0 {
            return Some(self.v[i]);
        }
        let w = (t - t0) / (t1 - t0);
        Some(self.v[i - 1] + w * (self.v[i] - self.v[i - 1]))
    }
}

/// One variable check while it runs.
#[derive(Clone, Debug)]
struct Running {
    spec: CheckSpec,
    column: usize,
    reference: Option<Reference>,
    value: Option<f64>,
    /// A value at/after `from` was seen (the range was entered).
    covered: bool,
    t_last: f64,
    note: Option<String>,
}

/// The variable checks of a scenario as an observer (every communication point).
#[derive(Clone, Debug, Default)]
pub struct VariableChecks {
    checks: Vec<Running>,
}

impl VariableChecks {
    /// Resolves each variable check's column among `columns` (`instance.variable`) and
    /// loads its reference file (relative to `dir`). Errors name the check's index.
    pub fn new(
        specs: &[CheckSpec],
        columns: &[String],
        dir: &Path,
    ) -> Result<VariableChecks, (usize, &'static str, String)> {
        let mut checks = Vec::new();
        for (k, spec) in specs.iter().enumerate() {
            let Some(var) = &spec.variable else { continue };
            let Some(column) = columns.iter().position(|c| c == var.trim()) else {
                return Err((
                    k,
                    "variable",
                    format!(
                        "{var:?} is not a column of the run; a check can read any output, or a variable listed in [record] variables"
                    ),
                ));
            };
            let reference = match (&spec.reference, spec.kind()) {
                (Some(file), CheckKind::Reference) => {
                    let path = PathBuf::from(file);
                    let path = if path.is_absolute() { path } else { dir.join(path) };
                    let bare = var.split_once('.').map_or(var.as_str(), |(_, v)| v).to_owned();
                    let names = match &spec.column {
                        Some(c) => vec![c.clone()],
                        None => vec![bare, var.clone()],
                    };
                    Some(Reference::load(&path, &names).map_err(|m| (k, "reference", m))?)
                }
                _ => None,
            };
            checks.push(Running {
                spec: spec.clone(),
                column,
                reference,
                value: None,
                covered: false,
                t_last: f64::NEG_INFINITY,
                note: None,
            });
        }
        Ok(VariableChecks { checks })
    }

    /// The results, once the run ended at `t_end`.
    pub fn results(&self) -> Vec<CheckResult> {
        self.checks
            .iter()
            .map(|c| {
                let spec = &c.spec;
                let beyond = |t: f64| format!("the run ended at t = {} s, before {t} s", c.t_last);
                let (value, note) = match spec.kind() {
                    CheckKind::At => {
                        let at = spec.at.unwrap_or(f64::NAN);
                        (c.value, c.value.is_none().then(|| beyond(at)))
                    }
                    CheckKind::Final => (c.value, None),
                    _ => match spec.to {
                        // the range is checked only when the run covered it
                        Some(to) if c.t_last < to - TOLERANCE => (None, Some(beyond(to))),
                        _ if !c.covered => (None, Some("the run did not reach the range".into())),
                        _ => (c.value, c.note.clone()),
                    },
                };
                spec.result(value, note)
            })
            .collect()
    }
}

impl Observer for VariableChecks {
    fn every_step_columns(&self) -> Vec<usize> {
        self.checks.iter().map(|c| c.column).collect()
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        for c in &mut self.checks {
            let x = row[c.column];
            c.t_last = t;
            let spec = &c.spec;
            let kind = spec.kind();
            match kind {
                CheckKind::At => {
                    if c.value.is_none() && t >= spec.at.unwrap_or(f64::INFINITY) - TOLERANCE {
                        c.value = Some(x);
                    }
                    continue;
                }
                CheckKind::Final => {
                    c.value = Some(x);
                    continue;
                }
                _ => {}
            }
            if spec.from.is_some_and(|a| t < a - TOLERANCE) || spec.to.is_some_and(|b| t > b + TOLERANCE) {
                continue;
            }
            let y = match (kind, &c.reference) {
                (CheckKind::Reference, Some(r)) => match r.at(t) {
                    Some(ref_value) => (x - ref_value).abs(),
                    None => {
                        c.note
                            .get_or_insert_with(|| format!("the reference does not cover t = {t} s"));
                        continue;
                    }
                },
                (CheckKind::MaxAbs, _) => x.abs(),
                _ => x,
            };
            c.covered = true;
            // NaN wins: a non-finite value fails the check rather than hiding in a max
            let better = |old: f64| match kind {
                CheckKind::Min => y < old || y.is_nan(),
                _ => y > old || y.is_nan(),
            };
            if c.value.is_none_or(|old| !old.is_nan() && better(old)) {
                c.value = Some(y);
            }
        }
    }
}

/// Evaluates metric checks against a study's report (`metrics.json` as JSON): the key's
/// number; for a list or an object of numbers (per agent, per window, per UGV) the bound
/// must hold for every element that was evaluated (nulls are n/a), and the value shown is
/// the first element that breaks it, else the largest (the smallest for an `above` bound).
pub fn metric_results(specs: &[CheckSpec], metrics: &serde_json::Value) -> Vec<CheckResult> {
    specs
        .iter()
        .filter_map(|spec| {
            let key = spec.metric.as_ref()?;
            let (value, note) = match metrics.get(key) {
                None => (None, Some(format!("the run reports no metric {key:?}"))),
                Some(v) => {
                    let mut all = Vec::new();
                    numbers(v, &mut all);
                    let only_above = spec.above.is_some() && spec.below.is_none() && spec.equals.is_none();
                    let shown = all
                        .iter()
                        .copied()
                        .find(|&x| x.is_nan() || !spec.holds(x))
                        .or_else(|| {
                            all.iter()
                                .copied()
                                .reduce(if only_above { f64::min } else { f64::max })
                        });
                    match shown {
                        Some(x) => (Some(x), None),
                        None => (None, Some(format!("{key} was not evaluated in this run"))),
                    }
                }
            };
            Some(spec.result(value, note))
        })
        .collect()
}

/// The numbers of a value, nested lists and objects flattened (true = 1, false = 0).
fn numbers(v: &serde_json::Value, out: &mut Vec<f64>) {
    match v {
        serde_json::Value::Number(n) => out.extend(n.as_f64()),
        serde_json::Value::Bool(b) => out.push(f64::from(u8::from(*b))),
        serde_json::Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        serde_json::Value::Object(m) => m.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

/// The results of the variable checks and of the metric checks, in the order of the
/// scenario's `[[checks]]`.
pub fn in_scenario_order(
    specs: &[CheckSpec],
    variable: &[CheckResult],
    metric: &[CheckResult],
) -> Vec<CheckResult> {
    let (mut v, mut m) = (variable.iter(), metric.iter());
    specs
        .iter()
        .filter_map(|s| if s.variable.is_some() { v.next() } else { m.next() })
        .cloned()
        .collect()
}

/// Check results by name, for metrics.json.
pub fn by_name(results: &[CheckResult]) -> BTreeMap<String, CheckResult> {
    results.iter().map(|r| (r.name.clone(), r.clone())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(toml_text: &str) -> CheckSpec {
        toml::from_str(toml_text).unwrap()
    }

    fn run(specs: &[CheckSpec], series: &[(f64, f64)]) -> Vec<CheckResult> {
        let mut c = VariableChecks::new(specs, &["a.x".into()], Path::new(".")).unwrap();
        for &(t, x) in series {
            c.observe(t, &[x]);
        }
        c.results()
    }

    const SERIES: [(f64, f64); 5] = [(0.0, 1.0), (0.5, -3.0), (1.0, 2.0), (1.5, 0.5), (2.0, 0.25)];

    #[test]
    fn max_abs_over_a_range_takes_only_the_points_inside_it() {
        let s = spec("variable = \"a.x\"\nkind = \"max_abs\"\nfrom = 0.9\nto = 2.0\nbelow = 2.5");
        let r = &run(&[s], &SERIES)[0];
        assert_eq!(r.value, Some(2.0));
        assert_eq!(r.pass, Some(true));
    }

    #[test]
    fn min_and_max_over_the_whole_run() {
        let lo = spec("variable = \"a.x\"\nkind = \"min\"\nabove = -2.0");
        let hi = spec("variable = \"a.x\"\nkind = \"max\"\nbelow = 3.0");
        let r = run(&[lo, hi], &SERIES);
        assert_eq!((r[0].value, r[0].pass), (Some(-3.0), Some(false)));
        assert_eq!((r[1].value, r[1].pass), (Some(2.0), Some(true)));
    }

    #[test]
    fn value_at_a_time_is_the_first_point_at_or_after_it() {
        let s = spec("variable = \"a.x\"\nkind = \"at\"\nat = 1.2\nequals = 0.5\ntolerance = 1e-12");
        let r = &run(&[s], &SERIES)[0];
        assert_eq!((r.value, r.pass), (Some(0.5), Some(true)));
    }

    #[test]
    fn a_check_beyond_the_stop_time_is_not_applicable_rather_than_failed() {
        let at = spec("variable = \"a.x\"\nkind = \"at\"\nat = 5.0\nbelow = 0.0");
        let range = spec("variable = \"a.x\"\nkind = \"max\"\nfrom = 1.0\nto = 10.0\nbelow = 0.0");
        let r = run(&[at, range], &SERIES);
        assert!(r.iter().all(|r| r.pass.is_none()), "{r:?}");
        assert!(all_pass(&r));
        assert!(r[0].note.as_deref().unwrap().contains("before 5 s"), "{r:?}");
    }

    #[test]
    fn a_non_finite_value_fails_a_max_check() {
        let s = spec("variable = \"a.x\"\nkind = \"max_abs\"\nbelow = 1e9");
        let r = &run(&[s], &[(0.0, 1.0), (0.5, f64::NAN), (1.0, 2.0)])[0];
        assert_eq!(r.pass, Some(false), "{r:?}");
    }

    #[test]
    fn final_is_the_last_value() {
        let s = spec("variable = \"a.x\"\nabove = 0.2\nbelow = 0.3");
        let r = &run(&[s], &SERIES)[0];
        assert_eq!((r.value, r.pass), (Some(0.25), Some(true)));
    }

    #[test]
    fn reference_compares_with_an_interpolated_csv_column() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("ref.csv"), "time,x\n0,1\n1,2\n2,0.25\n").unwrap();
        let s = spec(
            "variable = \"a.x\"\nkind = \"reference\"\nreference = \"ref.csv\"\nfrom = 1.0\ntolerance = 0.7",
        );
        let mut c = VariableChecks::new(&[s], &["a.x".into()], dir.path()).unwrap();
        for &(t, x) in &SERIES {
            c.observe(t, &[x]);
        }
        let r = &c.results()[0];
        // at t = 1.5 the reference is 1.125: |0.5 - 1.125| = 0.625
        assert!((r.value.unwrap() - 0.625).abs() < 1e-12, "{r:?}");
        assert_eq!(r.pass, Some(true));
    }

    #[test]
    fn a_quoted_header_is_read_as_its_name() {
        // The recorder quotes a name with a comma or a quote (instance `a,b`, an array
        // element `x[1,2]`): a results.csv is a reference file of its own columns.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ref.csv");
        let mut rec =
            crate::recorder::CsvRecorder::create(&path, &["a,b.x", "m.q\"", "m.x[1,2]"], None).unwrap();
        rec.write_row(0.0, &[1.0, 5.0, 7.0]).unwrap();
        rec.write_row(1.0, &[3.0, 6.0, 8.0]).unwrap();
        rec.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("time,\"a,b.x\",\"m.q\"\"\",\"m.x[1,2]\"\n"),
            "{text}"
        );
        for (name, want) in [
            ("a,b.x", [1.0, 3.0]),
            ("m.q\"", [5.0, 6.0]),
            ("m.x[1,2]", [7.0, 8.0]),
        ] {
            let r = Reference::load(&path, &[name.into()]).unwrap();
            assert_eq!(
                (r.t.as_slice(), r.v.as_slice()),
                (&[0.0, 1.0][..], &want[..]),
                "{name}"
            );
        }
    }

    #[test]
    fn a_bad_reference_line_is_named_by_its_number() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ref.csv");
        std::fs::write(&path, "time,x\n0,1\n\n \n1,oops\n").unwrap();
        let e = Reference::load(&path, &["x".into()]).unwrap_err();
        assert!(
            e.contains("line 5: not a number") && e.contains("x column"),
            "{e}"
        );
        let e = Reference::load(&path, &["y".into()]).unwrap_err();
        assert!(e.contains("no column y; its columns: time, x"), "{e}");
    }

    #[test]
    fn metric_checks_read_numbers_lists_and_missing_keys() {
        let m = serde_json::json!({"ratio": 0.23, "per_window": [0.1, null, 0.4], "never": null,
            "hull": {"10": [true, true], "20": [true, false], "30": null}});
        let specs = [
            spec("metric = \"ratio\"\nbelow = 1.0"),
            spec("metric = \"per_window\"\nbelow = 0.3"),
            spec("metric = \"never\"\nbelow = 1.0"),
            spec("metric = \"absent\"\nbelow = 1.0"),
            spec("metric = \"hull\"\nabove = 0.5"),
        ];
        let r = metric_results(&specs, &m);
        assert_eq!(
            r.iter().map(|r| r.pass).collect::<Vec<_>>(),
            [Some(true), Some(false), None, None, Some(false)]
        );
        assert_eq!(
            (r[1].value, r[4].value),
            (Some(0.4), Some(0.0)),
            "the element that breaks the bound"
        );
        assert!(r[3].note.as_deref().unwrap().contains("absent"));
    }

    #[test]
    fn a_check_without_a_bound_or_with_both_targets_is_refused() {
        assert_eq!(spec("variable = \"a.x\"").validate().unwrap_err().0, "below");
        assert_eq!(
            spec("variable = \"a.x\"\nmetric = \"m\"\nbelow = 1")
                .validate()
                .unwrap_err()
                .0,
            "metric"
        );
        assert_eq!(spec("below = 1").validate().unwrap_err().0, "variable");
        assert_eq!(
            spec("variable = \"a.x\"\nkind = \"at\"\nbelow = 1")
                .validate()
                .unwrap_err()
                .0,
            "at"
        );
        assert_eq!(
            spec("variable = \"a.x\"\nfrom = 2\nto = 1\nbelow = 1")
                .validate()
                .unwrap_err()
                .0,
            "to"
        );
        assert!(spec("variable = \"a.x\"\nkind = \"max\"\nbelow = 1")
            .validate()
            .is_ok());
    }

    #[test]
    fn the_check_table_lines_up_names_values_conditions_and_verdicts() {
        let pass = spec("variable = \"a.x\"\nbelow = 1").result(Some(0.25), None);
        let na = CheckResult {
            name: "max a.x".into(),
            value: None,
            condition: "< 0".into(),
            pass: None,
            note: Some("why".into()),
        };
        assert_eq!(
            table(&[pass, na]),
            "checks:\n  a.x final    2.500000e-1  < 1             PASS\n  max a.x                -  < 0             n/a   (why)\n"
        );
    }

    #[test]
    fn an_unknown_column_is_named_with_the_fix() {
        let s = spec("variable = \"a.y\"\nbelow = 1");
        let e = VariableChecks::new(&[s], &["a.x".into()], Path::new(".")).unwrap_err();
        assert_eq!(e.1, "variable");
        assert!(e.2.contains("[record] variables"), "{}", e.2);
    }
}
