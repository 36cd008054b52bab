//! One FMU on its own, like `fmpy simulate` (co-simulation): [`simulate_fmu`].
//!
//! # Conventions (chosen to match fmpy's `simulate_fmu` for a co-simulation FMU)
//! * Times: start = `--start-time`, else DefaultExperiment startTime, else 0; stop =
//!   `--stop`, else DefaultExperiment stopTime, else start + 1; step = `--step`, else
//!   DefaultExperiment stepSize, else fmpy's `auto_interval(stop - start)` (500–1000
//!   steps). The step must divide stop − start; t_k = start + k·h.
//! * Sequence: instantiate, `fmi2SetupExperiment(start, stop)`, enter initialization mode,
//!   start values (`--start-values name=value`), inputs at the start time, exit
//!   initialization mode; then for k = 0 … N−1: record the row of t_k, apply the inputs at
//!   t_k, `fmi2DoStep(t_k, h)`; finally record the row of t_N.
//! * A row of t_k holds the values read after the step that ended at t_k (at t0: after
//!   initialization). An output with direct feedthrough therefore shows the input applied at
//!   t_{k−1} (fmpy records before it applies the inputs of t_k).
//! * Input table (`--input FILE.csv`): a header `time,<name>,...` (the first column is the
//!   time, whatever its name) and one row per sample, times non-decreasing; a repeated time
//!   is a discontinuity. Columns must name inputs or tunable parameters. At t_k the value is
//!   computed exactly as fmpy's `Input.apply(t_k)`: continuous Real variables are linearly
//!   interpolated between the samples around t_k; discrete ones (Real with variability
//!   discrete or tunable, Integer, Enumeration, Boolean) take the sample *before* t_k (at a
//!   sample time, the previous sample's value); before the first sample the first value and
//!   after the last the last value are held; at a repeated time the value before the
//!   discontinuity is used. Booleans are written `true`/`false` or `1`/`0`.
//! * Output CSV: `time` then the outputs, bare variable names (not `instance.variable`), in
//!   fmpy's order — Real outputs, then Integer/Enumeration, then Boolean, each in
//!   ModelVariables order; String outputs are left out. Values round-trip exactly (written
//!   as in `results.csv`), Booleans as 0/1. The file is streamed like `results.csv`
//!   (complete rows only).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Result;

use crate::checks::record_line;
use crate::error::{did_you_mean, input};
use crate::fmu::{FmuFile, Validation};
use crate::master::{ColumnNames, Master, MasterSpec};
use crate::recorder::CsvRecorder;
use crate::scenario::{check_start, make_grid, Algorithm, Grid, LastStep, StartValue, Wiring};
use fmi2_model::{Causality, ModelDescription, Value, VarType, Variability};

/// Options of [`simulate_fmu`].
#[derive(Clone, Debug, Default)]
pub struct SimulateOptions {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    /// `name = value` start values.
    pub start_values: Vec<(String, StartValue)>,
    /// Input table (CSV).
    pub input: Option<PathBuf>,
    /// Result file; default `<fmu file stem>_out.csv` in the current folder.
    pub output: Option<PathBuf>,
    pub cancel: Option<Arc<AtomicBool>>,
    pub fmu_logging: bool,
    /// What to do with an FMU whose modelDescription.xml breaks FMI 2.0 (default: refuse
    /// it; the CLI's `--no-validate` gives [`Validation::Warn`]).
    pub validation: Validation,
    /// Whether the FMU runs in a child process (`Auto`, the default, and `Always`: yes;
    /// see [`crate::isolation`]).
    pub isolation: crate::Isolation,
    /// The longest one FMI call may take in a child process; `None`:
    /// [`crate::isolation::DEFAULT_CALL_TIMEOUT`], zero: no limit.
    pub call_timeout: Option<std::time::Duration>,
}

/// What [`simulate_fmu`] produced.
#[derive(Clone, Debug)]
pub struct SimulateOutcome {
    pub output: PathBuf,
    pub rows: u64,
    pub complete: bool,
    pub reason: Option<String>,
    pub t_end_reached: f64,
}

/// fmpy's `auto_interval`: a round step that divides `t` into 500–1000 steps.
fn auto_interval(t: f64) -> f64 {
    let e = t.log10().round_ties_even() - 3.0;
    let mut h = if e >= 0.0 {
        10f64.powi(e as i32)
    } else {
        1.0 / 10f64.powi((-e) as i32)
    };
    let n = t / h;
    if n >= 2500.0 {
        h *= 5.0;
    } else if n >= 2000.0 {
        h *= 4.0;
    } else if n >= 1000.0 {
        h *= 2.0;
    } else if n <= 200.0 {
        h /= 5.0;
    } else if n <= 250.0 {
        h /= 4.0;
    } else if n <= 500.0 {
        h /= 2.0;
    }
    h
}

/// An input table read from CSV.
#[derive(Clone, Debug)]
struct InputTable {
    names: Vec<String>,
    time: Vec<f64>,
    /// Per column, one value per row.
    values: Vec<Vec<f64>>,
}

impl InputTable {
    /// Reads `time,<name>,...` CSV (fields may be quoted; blank lines and lines starting
    /// with `#` are skipped).
    fn read(path: &Path) -> Result<InputTable> {
        let shown = path.display();
        let text = std::fs::read_to_string(path)
            .map_err(|e| input(format!("cannot read the input table {shown}: {e}")))?;
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let mut records = rd.records().filter(|r| {
            // an indented comment, or a line of spaces, is no row either
            r.as_ref()
                .map_or(true, |r| !r.iter().all(str::is_empty) && !r[0].starts_with('#'))
        });
        let unreadable = |e: csv::Error| {
            input(format!(
                "input table {shown}, line {}: {e}; save it as CSV (comma-separated, fields \
                 with a comma in double quotes)",
                record_line(&text, e.position(), true)
            ))
        };
        let line = |r: &csv::StringRecord| record_line(&text, r.position(), true);
        let Some(head) = records.next().transpose().map_err(unreadable)? else {
            return Err(input(format!(
                "input table {shown} is empty; it needs a header `time,<input>,...` and rows"
            )));
        };
        if head.len() < 2 {
            return Err(input(format!(
                "input table {shown}, line {}: the header has no input column; write \
                 `time,<input name>,...`",
                line(&head)
            )));
        }
        let names: Vec<String> = head.iter().skip(1).map(str::to_owned).collect();
        let mut time = Vec::new();
        let mut values = vec![Vec::new(); names.len()];
        for cells in records {
            let cells = cells.map_err(unreadable)?;
            let ln = line(&cells);
            if cells.len() != head.len() {
                return Err(input(format!(
                    "input table {shown}, line {ln}: {} values, but the header has {} columns",
                    cells.len(),
                    head.len()
                )));
            }
            let num = |s: &str, col: &str| -> Result<f64> {
                match s {
                    "true" | "True" => Ok(1.0),
                    "false" | "False" => Ok(0.0),
                    _ => s.parse::<f64>().map_err(|_| {
                        input(format!(
                            "input table {shown}, line {ln}, column {col:?}: {s:?} is not a number"
                        ))
                    }),
                }
            };
            let t = num(&cells[0], &head[0])?;
            if !t.is_finite() {
                return Err(input(format!(
                    "input table {shown}, line {ln}: time {t} is not finite"
                )));
            }
            if let Some(&prev) = time.last() {
                if t < prev {
                    return Err(input(format!(
                        "input table {shown}, line {ln}: time {t} is before the previous row's \
                         {prev}; times must not decrease"
                    )));
                }
            }
            time.push(t);
            for (j, cell) in cells.iter().skip(1).enumerate() {
                values[j].push(num(cell, &names[j])?);
            }
        }
        if time.is_empty() {
            return Err(input(format!("input table {shown} has a header but no rows")));
        }
        Ok(InputTable { names, time, values })
    }

    /// fmpy's `Input.interpolate(time, t, table, discrete, after_event)` for column j
    /// (fmpy 0.3): `after_event` takes the right-hand value at a repeated time (fmpy applies
    /// inputs that way before every step, and with `after_event = False` in initialization).
    fn value_at(&self, j: usize, time: f64, discrete: bool, after_event: bool) -> f64 {
        // Python's math.isclose with its defaults.
        let isclose = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        let t = &self.time;
        let v = &self.values[j];
        let n = t.len();
        if n < 2 {
            return v[0];
        }
        let i0 = t.partition_point(|&x| x < time);
        if i0 == 0 {
            return v[0];
        }
        if i0 == n {
            return v[n - 1];
        }
        if discrete {
            let mut i = i0 - 1;
            if after_event {
                while i + 1 < n && (t[i + 1] < time || isclose(time, t[i + 1])) {
                    i += 1;
                }
            }
            return v[i];
        }
        if isclose(time, t[i0]) && i0 < n - 1 && isclose(t[i0], t[i0 + 1]) {
            let mut i = i0;
            if after_event {
                while i < n - 1 && isclose(t[i], t[i + 1]) {
                    i += 1;
                }
            }
            return v[i];
        }
        let (i0, i1) = (i0 - 1, i0);
        let w0 = (t[i1] - time) / (t[i1] - t[i0]);
        let w1 = 1.0 - w0;
        w0 * v[i0] + w1 * v[i1]
    }
}

/// Columns of a single-FMU result in fmpy's order.
fn fmpy_output_columns(md: &ModelDescription) -> Vec<usize> {
    let outs = |pred: &dyn Fn(VarType) -> bool| -> Vec<usize> {
        md.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output && pred(v.ty))
            .map(|(i, _)| i)
            .collect()
    };
    let mut cols = outs(&|t| t == VarType::Real);
    cols.extend(outs(&|t| t.is_integer_like()));
    cols.extend(outs(&|t| t == VarType::Boolean));
    cols
}

/// Simulates one FMU (see the module documentation).
pub fn simulate_fmu(fmu: &Path, opts: &SimulateOptions) -> Result<SimulateOutcome> {
    let file = FmuFile::load_with(fmu, opts.validation)?;
    let md = file.desc().clone();
    let grid = time_grid(&md, opts)?;
    let starts = start_values(fmu, &md, opts)?;
    let (inputs, external) = match &opts.input {
        Some(p) => {
            let (inputs, external) = Inputs::read(p, fmu, &md)?;
            (Some(inputs), external)
        }
        None => (None, Vec::new()),
    };
    let file = std::sync::Arc::new(file);
    if opts.isolation != crate::Isolation::Never {
        return simulate_isolated(fmu, file, &md, grid, starts, external, inputs.as_ref(), opts);
    }
    let mut master = single_master(file, &md, grid, starts, external, opts.fmu_logging, None)?;
    let output = output_file(fmu, opts)?;
    let names: Vec<&str> = master.columns().iter().map(String::as_str).collect();
    let mut recorder = CsvRecorder::create(&output, &names, None)?;
    let cancel = || opts.cancel.as_deref().is_some_and(|c| c.load(Ordering::Relaxed));
    let (reason, t_end, io_error) = run(
        &mut master,
        &mut |_, t, row| recorder.write_row(t, row),
        &grid,
        inputs.as_ref(),
        &cancel,
    );
    master.shutdown();
    drop(master);
    finish(recorder, io_error, output, reason, t_end)
}

/// Closes the recorder and the outcome of a run that stopped for `reason` (None: at the stop
/// time) at `t_end`; an error of the writing or of an observer comes first.
fn finish(
    recorder: CsvRecorder,
    error: Option<anyhow::Error>,
    output: PathBuf,
    reason: Option<String>,
    t_end: f64,
) -> Result<SimulateOutcome> {
    let rows = recorder.rows();
    let flushed = recorder.finish();
    if let Some(e) = error {
        return Err(e);
    }
    flushed?;
    Ok(SimulateOutcome {
        output,
        rows,
        complete: reason.is_none(),
        reason,
        t_end_reached: t_end,
    })
}

/// [`simulate_fmu`] with the FMU in a child process (`crate::isolation`): the child
/// instantiates and steps it, the result file is written here from the rows it streams.
#[allow(clippy::too_many_arguments)]
fn simulate_isolated(
    fmu: &Path,
    file: std::sync::Arc<FmuFile>,
    md: &ModelDescription,
    grid: Grid,
    starts: Vec<(usize, Value)>,
    external: Vec<(usize, usize)>,
    inputs: Option<&Inputs>,
    opts: &SimulateOptions,
) -> Result<SimulateOutcome> {
    use crate::isolation::{self, RingWriter, Setup, Shared, Summary};
    let columns: Vec<String> = fmpy_output_columns(md)
        .into_iter()
        .map(|vi| md.variables[vi].name.clone())
        .collect();
    let shared = Shared::new(1, columns.len())?;
    let who = vec![format!(
        "instance '{}' ({})",
        md.model_name,
        crate::execution::file_name(fmu)
    )];
    let n = grid.n_steps;
    let timeout = isolation::effective_timeout(opts.call_timeout);
    // The parent keeps the file, and with it the unpacked folder the child loads from.
    let _kept = file.clone();
    if opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
        shared.cancel();
    }
    let mut child = isolation::spawn(&shared, who, timeout, |shared, tx| {
        let master = single_master(file, md, grid, starts, external, opts.fmu_logging, Some(shared));
        let mut master = match master {
            Ok(m) if m.columns() == &columns[..] => m,
            Ok(_) => {
                let e = anyhow::anyhow!("internal error: the result columns differ from the master's");
                return tx.send(&Summary::setup(&e));
            }
            Err(e) => return tx.send(&Summary::setup(&e)),
        };
        let mut ring = RingWriter::new(shared, Vec::new());
        ring.ready();
        let started = std::time::Instant::now();
        let write = &mut |k: u64, t: f64, row: &[f64]| {
            ring.complete(k, t, Some(row), true, k == n);
            Ok(())
        };
        let (reason, _, _) = run(&mut master, write, &grid, inputs, &|| {
            shared.cancelled() || shared.stopped()
        });
        master.shutdown();
        tx.send(&Summary {
            setup_error: None,
            reason,
            wall_time_s: started.elapsed().as_secs_f64(),
            warnings: master.warning_counts(),
        });
        master.free_instances();
    })?;
    let failed = match child.wait_ready() {
        Setup::Ready => None,
        Setup::Error(e) => return Err(e),
        Setup::Died(r) => Some(r),
    };
    let output = output_file(fmu, opts)?;
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut recorder = CsvRecorder::create(&output, &names, None)?;
    let cancel = || opts.cancel.as_deref().is_some_and(|c| c.load(Ordering::Relaxed));
    let (reason, t_end, observer_error) = match failed {
        None => {
            let s = child.stream(&mut recorder, columns.len(), &[], &cancel, None, 1);
            (
                s.reason,
                if s.observed_any { s.t_end } else { grid.t0 },
                s.observer_error,
            )
        }
        Some(r) => (Some(r), grid.t0, None),
    };
    drop(child);
    finish(recorder, observer_error, output, reason, t_end)
}

/// The time grid from the options, else the FMU's DefaultExperiment, else fmpy's defaults;
/// errors name the options rather than scenario fields.
fn time_grid(md: &ModelDescription, opts: &SimulateOptions) -> Result<Grid> {
    let de = md.default_experiment.clone().unwrap_or_default();
    let start = opts.start_time.or(de.start_time).unwrap_or(0.0);
    let stop = opts.stop_time.or(de.stop_time).unwrap_or(start + 1.0);
    let step = match opts.step.or(de.step_size) {
        Some(h) => h,
        None => auto_interval(stop - start),
    };
    make_grid(start, stop, step, None, LastStep::MustDivide).map_err(|m| {
        input(
            m.replace("experiment.start", "--start-time")
                .replace("experiment.stop", "--stop")
                .replace("experiment.step", "--step")
                .replace("change stop", "change --stop"),
        )
    })
}

/// The `--start-values`, checked against their variables, in ModelVariables order.
fn start_values(fmu: &Path, md: &ModelDescription, opts: &SimulateOptions) -> Result<Vec<(usize, Value)>> {
    let mut starts = Vec::new();
    for (name, sv) in &opts.start_values {
        let Some(vi) = md.index_of(name) else {
            return Err(input(format!(
                "--start-values {name}={sv}: {} has no variable {name:?}{}",
                fmu.display(),
                did_you_mean(name, md.variables.iter().map(|v| v.name.as_str()))
            )));
        };
        let value = check_start(&md.variables[vi], sv)
            .map_err(|m| input(format!("--start-values {name}={sv}: {m}")))?;
        starts.push((vi, value));
    }
    starts.sort_by_key(|(vi, _)| *vi);
    Ok(starts)
}

/// The input table and how each of its columns is applied.
struct Inputs {
    table: InputTable,
    /// Per column: takes the previous sample rather than interpolating.
    discrete: Vec<bool>,
}

impl Inputs {
    /// Reads the `--input` table and checks its columns against the FMU; returns it with
    /// the (instance, variable) each column drives.
    fn read(path: &Path, fmu: &Path, md: &ModelDescription) -> Result<(Inputs, Vec<(usize, usize)>)> {
        let t = InputTable::read(path)?;
        let shown = path.display().to_string();
        let mut external = Vec::new();
        let mut discrete = Vec::new();
        for name in &t.names {
            let Some(vi) = md.index_of(name) else {
                return Err(input(format!(
                    "input table {shown}: column {name:?} is not a variable of {}{}",
                    fmu.display(),
                    did_you_mean(
                        name,
                        md.variables
                            .iter()
                            .filter(|v| v.causality == Causality::Input)
                            .map(|v| v.name.as_str())
                    )
                )));
            };
            let v = &md.variables[vi];
            if v.causality != Causality::Input && v.variability != Variability::Tunable {
                return Err(input(format!(
                    "input table {shown}: column {name:?} is {} {} variable; only inputs and \
                     tunable parameters can be driven by the table",
                    v.variability, v.causality
                )));
            }
            if v.ty == VarType::String {
                return Err(input(format!(
                    "input table {shown}: column {name:?} is a String variable; only numbers \
                     and booleans can be driven"
                )));
            }
            if external.contains(&(0, vi)) {
                return Err(input(format!(
                    "input table {shown}: column {name:?} appears twice"
                )));
            }
            external.push((0, vi));
            discrete.push(
                v.ty != VarType::Real
                    || matches!(v.variability, Variability::Discrete | Variability::Tunable),
            );
        }
        for v in md.variables.iter().filter(|v| v.causality == Causality::Input) {
            if !t.names.contains(&v.name) {
                log::warn!("input table {shown} has no column for input {:?}", v.name);
            }
        }
        Ok((Inputs { table: t, discrete }, external))
    }

    /// Sets the driven variables to the table's values at `t`.
    fn apply(&self, master: &mut Master, t: f64, after_event: bool) {
        let n = self.discrete.len();
        master.set_external(
            n,
            (0..n).map(|j| self.table.value_at(j, t, self.discrete[j], after_event)),
        );
    }
}

/// A master of the one FMU, recording its outputs in fmpy's order under bare names.
fn single_master(
    file: std::sync::Arc<FmuFile>,
    md: &ModelDescription,
    grid: Grid,
    starts: Vec<(usize, Value)>,
    external: Vec<(usize, usize)>,
    logging_on: bool,
    flight: Option<&'static crate::isolation::Shared>,
) -> Result<Master> {
    let wiring = Wiring {
        grid,
        connections: Vec::new(),
        starts: vec![starts],
        record: Vec::new(),
        order: vec![0],
        feedthrough: vec![md.has_feedthrough()],
        algorithm: Algorithm::GaussSeidel,
    };
    let columns: Vec<(usize, usize)> = fmpy_output_columns(md).into_iter().map(|vi| (0, vi)).collect();
    Master::new_traced(
        MasterSpec {
            fmus: vec![file],
            instances: vec![(md.model_name.clone(), 0)],
            wiring: &wiring,
            columns,
            every_step: Vec::new(),
            names: ColumnNames::Bare,
            external,
            logging_on,
            threads: 1,
        },
        flight,
    )
}

/// `--out`, else `<fmu file stem>_out.csv`; its folder is created.
fn output_file(fmu: &Path, opts: &SimulateOptions) -> Result<PathBuf> {
    let output = opts.output.clone().unwrap_or_else(|| {
        let stem = fmu
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "fmu".into());
        PathBuf::from(format!("{stem}_out.csv"))
    });
    if let Some(parent) = output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| {
            input(format!(
                "cannot create the folder {} for --out: {e}",
                parent.display()
            ))
        })?;
    }
    Ok(output)
}

/// Where [`run`] writes the row of t_k: (k, t_k, row).
type RowSink<'a> = &'a mut dyn FnMut(u64, f64, &[f64]) -> Result<()>;

/// Initializes the FMU and steps it over the grid, recording the row of every point.
/// Returns why it stopped early (`None`: it reached the stop time), the time of the last
/// row and the error of a failed write (the run stops at it).
fn run(
    master: &mut Master,
    write: RowSink<'_>,
    grid: &Grid,
    inputs: Option<&Inputs>,
    cancel: &dyn Fn() -> bool,
) -> (Option<String>, f64, Option<anyhow::Error>) {
    let apply = |master: &mut Master, t: f64, after_event: bool| {
        if let Some(inputs) = inputs {
            inputs.apply(master, t, after_event);
        }
    };
    let n = grid.n_steps;
    let mut t_end = grid.t0;
    let mut io_error = None;
    let result = crate::fmu::guarded(|| -> Result<(), String> {
        master.initialize_begin().map_err(|f| f.to_string())?;
        apply(master, grid.t0, false);
        master.initialize_end(true).map_err(|f| f.to_string())?;
        for k in 0..=n {
            master.snapshot_all();
            let t = grid.t(k);
            if let Err(e) = write(k, t, master.row()) {
                io_error = Some(e);
                return Err("writing the result file failed".into());
            }
            t_end = t;
            if k == n {
                break;
            }
            if cancel() {
                return Err(format!("interrupted by the user (Ctrl-C) at t = {t} s"));
            }
            apply(master, t, true);
            master.step_simple(k).map_err(|f| f.to_string())?;
        }
        Ok(())
    });
    let reason = match result {
        Ok(Ok(())) => None,
        Ok(Err(r)) => Some(r),
        Err(p) => Some(format!("an FMU call failed unexpectedly ({p})")),
    };
    (reason, t_end, io_error)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> InputTable {
        InputTable {
            names: vec!["u".into()],
            time: vec![0.0, 1.0, 2.0, 2.0, 3.0],
            values: vec![vec![0.0, 1.0, 1.0, 5.0, 6.0]],
        }
    }

    #[test]
    fn interpolation_matches_fmpy() {
        let t = table();
        let at = |x, d, e| t.value_at(0, x, d, e);
        assert_eq!(at(-1.0, false, false), 0.0); // hold first
        assert_eq!(at(0.5, false, false), 0.5); // linear
        assert_eq!(at(1.0, false, false), 1.0); // at a sample
        assert_eq!(at(2.0, false, false), 1.0); // before the discontinuity
        assert_eq!(at(2.0, false, true), 5.0); // after it, as fmpy applies inputs before a step
        assert_eq!(at(2.0 - 1e-12, false, true), 5.0); // times compared with math.isclose
        assert_eq!(at(2.5, false, false), 5.5);
        assert_eq!(at(9.0, false, false), 6.0); // hold last
                                                // discrete: previous sample, also at a sample time, unless after the event
        assert_eq!(at(0.5, true, false), 0.0);
        assert_eq!(at(1.0, true, false), 0.0);
        assert_eq!(at(1.0, true, true), 1.0);
        assert_eq!(at(1.5, true, false), 1.0);
        assert_eq!(at(2.0, true, true), 5.0);
        assert_eq!(at(2.5, true, false), 5.0);
    }

    #[test]
    fn auto_interval_like_fmpy() {
        assert_eq!(auto_interval(1.0), 0.002);
        assert_eq!(auto_interval(10.0), 0.02);
        assert_eq!(auto_interval(3.0), 0.005);
    }

    fn read(text: &str) -> Result<InputTable> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("in.csv");
        std::fs::write(&path, text).unwrap();
        InputTable::read(&path)
    }

    #[test]
    fn an_input_table_reads_quoted_names_and_skips_comments_and_blank_lines() {
        let t = read("# inputs\ntime,\"a,b\", c \n\n0,1,true\n  # later\n1.5,\"2\",0\n").unwrap();
        assert_eq!(t.names, ["a,b", "c"]);
        assert_eq!(t.time, [0.0, 1.5]);
        assert_eq!(t.values, [vec![1.0, 2.0], vec![1.0, 0.0]]);
    }

    #[test]
    fn a_bad_input_row_is_named_by_its_line_and_column() {
        let e = read("time,u\n0,1\n\n# a comment\n1,x\n").unwrap_err().to_string();
        assert!(e.contains("line 5, column \"u\": \"x\" is not a number"), "{e}");
        let e = read("time,u\n0,1,2\n").unwrap_err().to_string();
        assert!(
            e.contains("line 2: 3 values, but the header has 2 columns"),
            "{e}"
        );
        let e = read("time,u\n1,0\n0,0\n").unwrap_err().to_string();
        assert!(e.contains("line 3: time 0 is before"), "{e}");
    }
}
