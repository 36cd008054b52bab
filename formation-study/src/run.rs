//! A run of a scenario with the study's metrics observing it, when it has formation
//! agents ([`crate::study`]); a plain co-simulation otherwise.

use std::ops::Deref;
use std::path::PathBuf;

use anyhow::{Context, Result};
use cosim::checks::{self, CheckResult};
use cosim::{Observer, RunOptions, Scenario};

use crate::metrics::{MetricsAccumulator, MetricsReport, RunInfo};

/// What a run produced: the co-simulation's outcome and, for a study run, the metrics.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub run: cosim::RunOutcome,
    /// `metrics.json`: the study's metrics, or the plain run's report.
    pub metrics_json: PathBuf,
    /// The study's metrics (None: the scenario has no formation agents).
    pub report: Option<MetricsReport>,
}

impl Deref for RunOutcome {
    type Target = cosim::RunOutcome;
    fn deref(&self) -> &cosim::RunOutcome {
        &self.run
    }
}

impl RunOutcome {
    /// The study's metrics summary, or the plain run's summary.
    pub fn summary(&self) -> String {
        match &self.report {
            Some(r) => r.summary(),
            None => self.run.summary(),
        }
    }

    /// Whether this was a study run (it has formation agents and their metrics).
    pub fn is_study(&self) -> bool {
        self.report.is_some()
    }

    /// The scenario's checks: variable checks and, for a study run, metric checks.
    pub fn checks(&self) -> &[CheckResult] {
        match &self.report {
            Some(r) => &r.checks,
            None => &self.run.checks,
        }
    }
}

/// What a study run adds to cosim's options.
#[derive(Clone, Debug, Default)]
pub struct StudyOptions {
    /// Stop at the communication point where a claim is first lost (the observer's
    /// prescribed performance, the variable boundary), like a failing FMU.
    pub stop_on_claim_failure: bool,
}

/// The study's metrics as cosim's observer.
struct MetricsObserver {
    metrics: MetricsAccumulator,
    stop_on_claim_failure: bool,
}

/// The metrics accumulator observes every communication point.
impl Observer for MetricsObserver {
    fn every_step_columns(&self) -> Vec<usize> {
        self.metrics.used_columns()
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        self.metrics.observe(t, row);
    }

    fn stop_reason(&self) -> Option<String> {
        if !self.stop_on_claim_failure {
            return None;
        }
        self.metrics
            .first_claim_lost()
            .map(|what| format!("{what} (--stop-on-claim-failure)"))
    }
}

/// Faults that can cut agents off from the leader break the paper's Assumption 3: the run
/// is a stress test of the scheme, not an input error, so it goes on after a warning.
fn warn_of_cutoffs(sc: &Scenario) {
    if sc.extensions.contains_key("network") || sc.uses_builtin("network") {
        for c in crate::study::network_config(sc).leader_cutoffs() {
            log::warn!(
                "scenario {}: {c}; the run goes on as a stress test",
                sc.origin.name
            );
        }
    }
}

/// What to try when a claim is lost in a run of `sc`.
fn divergence_hint(sc: &Scenario) -> String {
    let h = sc.experiment.step;
    let span = sc.experiment.stop - sc.experiment.start;
    let smaller = cosim::scenario::suggest_steps(span, h / 2.0)
        .first()
        .cloned()
        .unwrap_or_else(|| cosim::scenario::shortest(h / 2.0));
    match sc.experiment.algorithm {
        cosim::Algorithm::Jacobi => format!(
            "the Jacobi master delays every connection by one step (h = {h} s): try \
             --algorithm gauss-seidel or a smaller step such as --step {smaller}"
        ),
        cosim::Algorithm::GaussSeidel => format!("try a smaller step such as --step {smaller} (h = {h} s)"),
    }
}

/// Runs a scenario: see [`cosim::execution`]; the study's metrics observe it when it has
/// formation agents, and `metrics.json` holds them (else the plain run's report).
pub fn run_scenario(sc: &Scenario, opts: &RunOptions) -> Result<RunOutcome> {
    run_scenario_with(sc, opts, &StudyOptions::default())
}

/// [`run_scenario`] with the study's options.
pub fn run_scenario_with(sc: &Scenario, opts: &RunOptions, study: &StudyOptions) -> Result<RunOutcome> {
    let (mut run, metrics) = cosim::run_scenario_with(sc, opts, |setup| {
        warn_of_cutoffs(setup.scenario);
        for w in crate::study::thrust_shortfalls(setup.scenario, setup.models) {
            log::warn!("{w}");
        }
        let refused = crate::study::certified_refusals(setup.scenario, setup.models);
        if !refused.is_empty() {
            return Err(cosim::error::input(refused.join("\n")));
        }
        let info = crate::study::metrics_info(setup.scenario, setup.models);
        Ok((!info.agents.is_empty()).then(|| {
            // the study's names: `uav1.pos_x` for the `uav1.pos[1]` of an FMI 3.0 run
            // (copied only then: a swarm has hundreds of thousands of columns)
            let columns: std::borrow::Cow<'_, [String]> = if setup.columns.iter().any(|c| c.ends_with(']')) {
                let names = setup.columns.iter();
                names
                    .map(|c| crate::elements::study_form(c).into_owned())
                    .collect()
            } else {
                std::borrow::Cow::Borrowed(setup.columns)
            };
            let mut metrics = MetricsAccumulator::new(&columns, &info);
            metrics.set_hint(divergence_hint(setup.scenario));
            MetricsObserver {
                metrics,
                stop_on_claim_failure: study.stop_on_claim_failure,
            }
        }))
    })?;
    let metrics_json = run.out_dir.join("metrics.json");
    let (report, text) = match metrics {
        Some(m) => {
            let mut report = m.metrics.finish(&RunInfo {
                complete: run.complete,
                reason: run.reason.clone(),
                t_end_reached: run.t_end_reached,
                wall_time_s: run.wall_time_s,
                sim_duration_s: run.sim_duration_s,
            });
            if !sc.checks.is_empty() {
                let values = serde_json::to_value(&report)?;
                report.checks = checks::in_scenario_order(
                    &sc.checks,
                    &run.checks,
                    &checks::metric_results(&sc.checks, &values),
                );
                report.checks_pass = Some(checks::all_pass(&report.checks));
            }
            let text = report.to_json();
            (Some(report), text)
        }
        None => {
            cosim::execution::add_metric_checks(sc, &mut run);
            (None, serde_json::to_string_pretty(&run.report())? + "\n")
        }
    };
    std::fs::write(&metrics_json, text).with_context(|| format!("writing {}", metrics_json.display()))?;
    Ok(RunOutcome {
        run,
        metrics_json,
        report,
    })
}
