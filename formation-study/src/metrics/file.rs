//! `metrics.json` itself (docs/model.md#metrics-json): the top-level `kind` that says which
//! report the file holds, writing the study's report with it, and reading a run folder's
//! file back by it.
//!
//! Files written before `kind` existed are still read: without the field, the kind is
//! told by the keys, as it was then (a study's report parses as a [`MetricsReport`], a plain
//! run's has `steps`, `rows_written` and `instances`, which a study's never has).

use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::MetricsReport;

/// The `kind` of the study's metrics ([`MetricsReport`]).
pub(crate) const STUDY_KIND: &str = "formation-study";
/// The `kind` of cosim's report of a plain co-simulation (`cosim::execution::RunReport`,
/// whose `kind` field writes it).
pub(crate) const PLAIN_KIND: &str = "co-simulation";

/// What a run folder's `metrics.json` holds.
#[derive(Debug)]
pub(crate) enum MetricsFile {
    /// The study's metrics.
    Study(Box<MetricsReport>),
    /// cosim's report of a plain co-simulation: the run had no formation agents.
    Plain,
}

/// The study's report as written: `kind` first, then the report's own keys.
#[derive(Serialize)]
struct Tagged<'r> {
    kind: &'static str,
    #[serde(flatten)]
    report: &'r MetricsReport,
}

/// The one key read before the rest: the whole file is parsed by what it names.
#[derive(Deserialize)]
struct KindField {
    kind: Option<serde_json::Value>,
}

/// The keys by which cosim's `RunReport` is recognised in a file without `kind`: the
/// study's metrics have none of them.
#[derive(Deserialize)]
#[allow(dead_code)] // only their presence is checked
struct PlainRunKeys {
    steps: u64,
    rows_written: u64,
    instances: Vec<String>,
}

impl MetricsReport {
    /// Pretty-printed JSON (`metrics.json`), with its `kind`.
    pub(crate) fn to_json(&self) -> String {
        serde_json::to_string_pretty(&Tagged {
            kind: STUDY_KIND,
            report: self,
        })
        .expect("metrics report serialises")
    }
}

impl MetricsFile {
    /// Reads `RUN_DIR/metrics.json`; `None` when the run folder has none.
    pub(crate) fn read(run_dir: &Path) -> Result<Option<MetricsFile>> {
        let path = run_dir.join("metrics.json");
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        MetricsFile::parse(&text, &path).map(Some)
    }

    /// The file's report, by its `kind` (by its keys when it has none).
    fn parse(text: &str, path: &Path) -> Result<MetricsFile> {
        let parsing = || format!("parsing {}", path.display());
        let KindField { kind } = serde_json::from_str(text).with_context(parsing)?;
        match kind {
            None => MetricsFile::parse_by_keys(text, path),
            Some(serde_json::Value::String(kind)) => match kind.as_str() {
                STUDY_KIND => Ok(MetricsFile::Study(Box::new(
                    serde_json::from_str(text).with_context(parsing)?,
                ))),
                PLAIN_KIND => Ok(MetricsFile::Plain),
                other => bail!("{}", unknown_kind(path, &format!("{other:?}"), Some(other))),
            },
            Some(other) => bail!("{}", unknown_kind(path, &other.to_string(), None)),
        }
    }

    /// A file written before `kind` existed: a study's report parses as one, a plain run's
    /// is known by its keys.
    fn parse_by_keys(text: &str, path: &Path) -> Result<MetricsFile> {
        match serde_json::from_str::<MetricsReport>(text) {
            Ok(m) => Ok(MetricsFile::Study(Box::new(m))),
            Err(_) if serde_json::from_str::<PlainRunKeys>(text).is_ok() => Ok(MetricsFile::Plain),
            Err(e) => Err(e).with_context(|| format!("parsing {}", path.display())),
        }
    }
}

/// The error for a `kind` this version does not read: the file, the field, the kinds there
/// are, and the fix.
fn unknown_kind(path: &Path, shown: &str, word: Option<&str>) -> String {
    let kinds = [STUDY_KIND, PLAIN_KIND];
    let hint = word
        .and_then(|w| fmi2_model::hint::did_you_mean(w, kinds))
        .map_or(String::new(), |k| format!(" (did you mean {k:?}?)"));
    format!(
        "{}: field `kind` is {shown}{hint}, which is no kind of metrics.json this version \
         reads: {STUDY_KIND:?} (the study's metrics) or {PLAIN_KIND:?} (a plain \
         co-simulation's report); correct the field, or run the scenario again \
         (`orchestrator run`) to write the file anew",
        path.display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A genuine `metrics.json` of the paper scenario stopped at 12 s, written by
    /// `orchestrator run` before `kind` existed.
    const STUDY_BEFORE_KIND: &str = include_str!("../../tests/fixtures/paper-12s-before-kind.metrics.json");
    /// What cosim's `RunReport` was before `kind` existed, key for key.
    const PLAIN_BEFORE_KIND: &str = r#"{"complete": true, "t_end_reached": 1.0, "sim_duration_s": 1.0,
        "wall_time_s": 0.5, "real_time_factor": 2.0, "steps": 1000, "rows_written": 11,
        "instances": ["a"], "warnings": {}}"#;

    fn read(text: &str) -> Result<Option<MetricsFile>> {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("metrics.json"), text).unwrap();
        MetricsFile::read(dir.path())
    }

    fn study(text: &str) -> MetricsReport {
        match read(text).unwrap() {
            Some(MetricsFile::Study(m)) => *m,
            other => panic!("not a study's metrics.json: {other:?}"),
        }
    }

    #[test]
    fn a_run_folder_without_metrics_json_has_none() {
        let dir = tempfile::tempdir().unwrap();
        assert!(MetricsFile::read(dir.path()).unwrap().is_none());
    }

    #[test]
    fn the_study_writes_its_kind_first_and_every_key_of_the_report_unchanged() {
        let report = study(STUDY_BEFORE_KIND);
        let text = report.to_json();
        assert!(
            text.starts_with("{\n  \"kind\": \"formation-study\",\n"),
            "{text}"
        );
        let mut written: serde_json::Value = serde_json::from_str(&text).unwrap();
        written.as_object_mut().unwrap().remove("kind");
        assert_eq!(written, serde_json::to_value(&report).unwrap());
        assert_eq!(study(&text), report);
    }

    #[test]
    fn a_file_of_kind_co_simulation_is_a_plain_run() {
        let text = PLAIN_BEFORE_KIND.replacen('{', r#"{"kind": "co-simulation", "#, 1);
        assert!(matches!(read(&text).unwrap(), Some(MetricsFile::Plain)));
    }

    #[test]
    fn the_kind_decides_even_when_the_keys_would_say_otherwise() {
        // A plain run's keys, but the study's kind: read as the study's (and refused, since
        // it lacks the study's claims), not guessed to be a plain run.
        let text = PLAIN_BEFORE_KIND.replacen('{', r#"{"kind": "formation-study", "#, 1);
        let e = read(&text).unwrap_err();
        assert!(
            format!("{e:#}").contains("parsing") && format!("{e:#}").contains("claims"),
            "{e:#}"
        );
    }

    #[test]
    fn an_unknown_kind_is_refused_naming_the_file_the_field_and_the_fix() {
        let text = STUDY_BEFORE_KIND.replacen('{', r#"{"kind": "formation-studdy","#, 1);
        let e = format!("{:#}", read(&text).unwrap_err());
        for part in [
            "metrics.json: field `kind` is \"formation-studdy\"",
            "(did you mean \"formation-study\"?)",
            "correct the field, or run the scenario again",
        ] {
            assert!(e.contains(part), "{part:?} not in {e}");
        }
        let e = format!("{:#}", read(r#"{"kind": 3}"#).unwrap_err());
        assert!(e.contains("field `kind` is 3,"), "{e}");
        assert!(!e.contains("did you mean"), "{e}");
    }

    #[test]
    fn files_written_before_kind_existed_are_told_apart_by_their_keys() {
        assert!(!STUDY_BEFORE_KIND.contains("\"kind\""));
        let m = study(STUDY_BEFORE_KIND);
        assert_eq!(m.t_end_reached, 12.0);
        assert_eq!(m.observer_max_ratio, Some(0.23261286367484177));
        assert!(m
            .claims
            .iter()
            .any(|c| c.name == "formation_peak_after_10s_m" && c.evaluated));
        assert!(matches!(
            read(PLAIN_BEFORE_KIND).unwrap(),
            Some(MetricsFile::Plain)
        ));
    }

    #[test]
    fn a_study_file_with_fewer_keys_loads_and_one_without_claims_is_refused() {
        let m = study(
            r#"{"complete": true, "t_end_reached": 1.0, "sim_duration_s": 1.0, "wall_time_s": 0.5,
                "claims": [], "claims_pass": false}"#,
        );
        assert_eq!(m.observer_max_ratio, None);
        assert!(m.fault_windows.is_empty() && m.saturation_fraction.is_empty());
        let e = read(r#"{"complete": true}"#).unwrap_err();
        assert!(format!("{e:#}").contains("parsing"), "{e:#}");
    }
}
