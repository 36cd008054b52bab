//! The time grid: t_k = t0 + k·h, its checks, and the steps suggested when h does not fit.

use anyhow::Result;

use fmi2_model::time::TOLERANCE;
use fmi2_model::ModelDescription;

use super::*;

/// The time grid of a run: t_k = t0 + k·h, except that when h does not divide stop − t0
/// the last step is shortened to land on stop (`last_step`), which every FMU of the run
/// must support (`canHandleVariableCommunicationStepSize`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub t0: f64,
    pub h: f64,
    /// Number of communication steps N; the last point is t0 + N·h (or stop).
    pub n_steps: u64,
    /// The shortened last step, when h does not divide stop − t0.
    pub last_step: Option<f64>,
    /// Record every this many steps.
    pub(crate) record_every: u64,
    /// Stop time as given (passed to fmi2SetupExperiment, at least t0 + N·h).
    pub(crate) stop: f64,
}

impl Grid {
    /// t_k = t0 + k·h (computed by multiplication, so no error accumulates); the last
    /// point of a shortened grid is the stop time itself.
    #[inline]
    pub fn t(&self, k: u64) -> f64 {
        if k >= self.n_steps && self.last_step.is_some() {
            return self.stop;
        }
        self.t0 + (k as f64) * self.h
    }

    /// The communication step from t_k.
    #[inline]
    pub fn step_size(&self, k: u64) -> f64 {
        match self.last_step {
            Some(last) if k + 1 >= self.n_steps => last,
            _ => self.h,
        }
    }
}

/// Whether the step may be shortened to land on stop (a scenario run) or must divide the
/// interval (the `simulate` command, which steps like fmpy).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LastStep {
    Shorten,
    MustDivide,
}

/// Checks the experiment's times and that `interval` is a multiple of `step`; returns the
/// grid. When `step` does not divide `stop - start`, the last step is shortened
/// ([`LastStep::Shorten`]) or that is an error ([`LastStep::MustDivide`]). The messages
/// start with the field they are about.
pub(crate) fn make_grid(
    start: f64,
    stop: f64,
    step: f64,
    interval: Option<f64>,
    last: LastStep,
) -> Result<Grid, String> {
    for (name, v) in [("start", start), ("stop", stop), ("step", step)] {
        if !v.is_finite() {
            return Err(format!("experiment.{name} = {v} is not a finite number"));
        }
    }
    if step <= 0.0 {
        return Err(format!(
            "experiment.step = {step} must be > 0 (the communication step in seconds)"
        ));
    }
    if stop <= start {
        return Err(format!(
            "experiment.stop = {stop} must be greater than experiment.start = {start}"
        ));
    }
    let span = stop - start;
    let mut n = (span / step).round();
    let mut last_step = None;
    if n < 1.0 || (n * step - span).abs() > TOLERANCE * span {
        if last == LastStep::MustDivide {
            return Err(format!(
                "experiment.step = {step} does not divide stop - start = {span} (it gives {} \
                 steps); choose a step such as {} or change stop",
                span / step,
                suggest_steps(span, step).join(" or ")
            ));
        }
        // whole steps of h, then one shorter step that lands on stop
        n = (span / step).floor() + 1.0;
        last_step = Some(span - (n - 1.0) * step);
    }
    if n > 9.0e15 {
        return Err(format!("experiment.step = {step} gives too many steps ({n})"));
    }
    let record_every = match interval {
        None => 1,
        Some(iv) => {
            if !iv.is_finite() || iv <= 0.0 {
                return Err(format!("record.interval = {iv} must be a positive number"));
            }
            let m = (iv / step).round();
            if m < 1.0 || (m * step - iv).abs() > TOLERANCE * iv {
                return Err(format!(
                    "record.interval = {iv} is not a multiple of experiment.step = {step}; use \
                     e.g. {}",
                    step * m.max(1.0)
                ));
            }
            m as u64
        }
    };
    Ok(Grid {
        t0: start,
        h: step,
        n_steps: n as u64,
        last_step,
        record_every,
        stop: if last_step.is_some() {
            stop
        } else {
            stop.max(start + n * step)
        },
    })
}

/// Steps a person would type that divide `span`: round numbers (1, 2, 2.5, 5 × 10^e) at or
/// below `step`, the nearest first.
pub fn suggest_steps(span: f64, step: f64) -> Vec<String> {
    let mut out = Vec::new();
    let top = step.log10().floor() as i32;
    for e in (top - 3..=top).rev() {
        for m in [5.0, 2.5, 2.0, 1.0] {
            let c = m * 10f64.powi(e);
            let k = (span / c).round();
            if c <= step * (1.0 + 1e-12) && k >= 1.0 && (k * c - span).abs() <= TOLERANCE * span {
                out.push(shortest(c));
            }
            if out.len() == 2 {
                return out;
            }
        }
    }
    if out.is_empty() {
        out.push(shortest(span / (span / step).ceil()));
    }
    out
}

/// A number with at most 12 significant digits, as a person writes it (0.002, not
/// 0.0020000000000000018).
pub fn shortest(x: f64) -> String {
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    format!("{rounded}")
}

impl Scenario {
    /// The time grid (checked).
    pub fn grid(&self) -> Result<Grid> {
        make_grid(
            self.experiment.start,
            self.experiment.stop,
            self.experiment.step,
            self.record.interval,
            LastStep::Shorten,
        )
        .map_err(|m| {
            let key = if m.starts_with("record.interval") {
                ["record", "interval"]
            } else if m.starts_with("experiment.stop") {
                ["experiment", "stop"]
            } else if m.starts_with("experiment.start") {
                ["experiment", "start"]
            } else {
                ["experiment", "step"]
            };
            self.setting_error(key, m)
        })
    }

    /// A shortened last step needs FMUs that accept a step of another size
    /// (`canHandleVariableCommunicationStepSize`); the message suggests values that divide
    /// the interval.
    pub(super) fn check_variable_step(&self, grid: &Grid, models: &[&ModelDescription]) -> Result<()> {
        let Some(last) = grid.last_step else {
            return Ok(());
        };
        let fixed: Vec<&str> = self
            .instances
            .iter()
            .zip(models)
            .filter(|(_, md)| {
                !md.co_simulation
                    .as_ref()
                    .is_some_and(|c| c.can_handle_variable_communication_step_size)
            })
            .map(|(i, _)| i.name.as_str())
            .collect();
        if fixed.is_empty() {
            return Ok(());
        }
        let (start, stop, h) = (self.experiment.start, self.experiment.stop, self.experiment.step);
        let span = stop - start;
        let whole = start + (span / h).floor() * h;
        let steps = suggest_steps(span, h);
        let (step_flag, stop_flag) = match self.overrides.is_empty() {
            true => ("experiment.step =", "experiment.stop ="),
            false => ("--step", "--stop"),
        };
        Err(self.setting_error(
            ["experiment", "step"],
            format!(
                "experiment.step = {h} does not divide stop - start = {} and the last step \
                 would be {}, but {} cannot change the communication step size \
                 (canHandleVariableCommunicationStepSize is not true); use {step_flag} {}, or \
                 {stop_flag} {} or {}",
                shortest(span),
                shortest(last),
                fixed.join(", "),
                steps.join(" or "),
                shortest(whole),
                shortest(whole + h)
            ),
        ))
    }
}
