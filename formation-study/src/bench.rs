//! `orchestrator bench`: speed and scale, measured side by side in one process run.
//!
//! * the paper scenario stepped through the FMUs (Gauss–Seidel, 1 ms, nothing recorded)
//!   against the same model code linked in-process without FMI ([`crate::inprocess`]): the
//!   ratio is the cost of the C ABI, the state machine and the wiring;
//! * the Python master on fmpy (`tests/fmpy_master.py`, same FMUs, same step) against the
//!   stepping through the FMUs, when the project's venv exists; the full `run` of the paper
//!   scenario (recording and metrics included);
//! * the paper scenario as one container FMU (`export-fmu`) simulated in this process as an
//!   importer runs it (cosim's `simulate`, fmpy's rules, every output recorded every 10 ms)
//!   against the paper's run (recording and metrics, no plots), both timed whole, loading
//!   included; and the container's size and load time;
//! * swarms (default 9, 90 and 900 agents, 5 s simulated, at most `swarm_agent_steps`
//!   agent-steps each), each run in a child process so that its peak memory is its own:
//!   start-up and stepping wall time, ns per agent-step, real-time factor, peak RSS; the
//!   largest swarm on one thread against all threads, and against the smallest on one
//!   thread (like with like: the ns per agent-step of one core).
//!
//! Every ratio is the median of paired ratios with its 95 % interval, taken until the
//! interval is within ±tolerance or the repetition budget is spent ([`stats`]); the verdict
//! against a target is "inconclusive" while the interval straddles it.

pub mod stats;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context, Result};
use serde::Serialize;

use crate::generate::{swarm, SwarmSpec};
use crate::inprocess::InProcess;
use crate::run::run_scenario;
use cosim::execution::{default_threads, load_fmus, RunOptions};
use cosim::master::{Master, MasterSpec};
use cosim::scenario::Scenario;
use fmi2_model::ModelDescription;
use stats::{median, CpuTicks, PairedRatio, StopRule, Target};

/// FMU stepping / in-process stepping of the paper scenario.
pub const TARGET_FMU_OVER_INPROCESS: Target = Target::AtMost(1.05);
/// fmpy master / FMU stepping.
pub const TARGET_FMPY_OVER_FMU: Target = Target::AtLeast(30.0);
/// Largest swarm: one thread / all threads (two on this project's machine).
pub const TARGET_ONE_OVER_TWO_THREADS: Target = Target::AtLeast(1.9);
/// ns per agent-step of the largest swarm / of the smallest (both on one thread).
pub const TARGET_SCALE: Target = Target::AtMost(1.25);
/// The paper's container FMU simulated / the paper's run (both recording, no plots).
pub const TARGET_CONTAINER_OVER_RUN: Target = Target::AtMost(1.05);

/// Options of a benchmark run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Pairs per ratio: at least `min_pairs`, at most `max_pairs`, fewer than the budget
    /// once the 95 % interval is within ±`tolerance`.
    pub rule: StopRule,
    /// Swarm sizes as (UAVs, UGVs).
    pub swarms: Vec<(usize, usize)>,
    /// Simulated seconds of each swarm run.
    pub swarm_stop: f64,
    /// At most this many agent-steps per swarm run (a 10 000-agent swarm simulates 0.5 s
    /// at the default 5·10⁶): ns per agent-step does not depend on the duration, a bench
    /// of minutes does.
    pub swarm_agent_steps: u64,
    /// Python interpreter with fmpy (default: the project's `.venv`, when present).
    pub python: Option<PathBuf>,
    /// Skip the fmpy master.
    pub no_fmpy: bool,
    /// Folder for scratch runs.
    pub work_dir: PathBuf,
    pub threads: usize,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            rule: StopRule {
                min_pairs: stats::MIN_PAIRS_FOR_95,
                max_pairs: 20,
                tolerance: 0.05,
            },
            swarms: vec![(5, 4), (50, 40), (500, 400)],
            swarm_stop: 5.0,
            swarm_agent_steps: 5_000_000,
            python: None,
            no_fmpy: false,
            work_dir: PathBuf::from("out/bench"),
            threads: default_threads(),
        }
    }
}

/// One swarm measurement.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct SwarmResult {
    pub agents: usize,
    pub threads: usize,
    /// Stepping, recording and metrics (the run's own wall time, without start-up).
    pub wall_s: f64,
    pub ns_per_agent_step: f64,
    pub real_time_factor: f64,
    pub peak_rss_mb: f64,
    pub observer_max_ratio: Option<f64>,
    /// Wall time of every repetition (the other figures are of the median one, peak memory
    /// the largest).
    #[serde(default)]
    pub wall_all_s: Vec<f64>,
    /// Start-up: parsing the scenario file, loading (packing, unpacking, parsing the model
    /// descriptions), wiring, instantiating, planning.
    #[serde(default)]
    pub startup_s: f64,
    #[serde(default)]
    pub steps: u64,
    /// Of `wall_s`: the stages of one instance (the network's; nothing runs beside them,
    /// so they bound what more threads gain) and the parallel stages (the agents').
    /// (`None`: the run's master was not in the bench's child process.)
    #[serde(default)]
    pub serial_s: Option<f64>,
    #[serde(default)]
    pub parallel_s: Option<f64>,
}

impl SwarmResult {
    /// The repetition with the median wall time, with the largest peak memory of all.
    fn median_of(runs: &[SwarmResult]) -> SwarmResult {
        let mut sorted: Vec<&SwarmResult> = runs.iter().collect();
        sorted.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
        let mut m = sorted[(sorted.len() - 1) / 2].clone();
        m.peak_rss_mb = runs.iter().map(|r| r.peak_rss_mb).fold(0.0, f64::max);
        m.wall_all_s = runs.iter().map(|r| r.wall_s).collect();
        m.startup_s = median(&runs.iter().map(|r| r.startup_s).collect::<Vec<_>>());
        let median_of = |x: Vec<Option<f64>>| x.into_iter().collect::<Option<Vec<f64>>>().map(|v| median(&v));
        m.serial_s = median_of(runs.iter().map(|r| r.serial_s).collect());
        m.parallel_s = median_of(runs.iter().map(|r| r.parallel_s).collect());
        m
    }
}

/// A ratio with its name and what it divides.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    pub name: String,
    pub what: String,
    #[serde(flatten)]
    pub ratio: PairedRatio,
}

/// What `bench --json` prints (the keys of docs/model.md#bench-json first).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub paper_fmu_s: f64,
    pub paper_inprocess_s: f64,
    pub ratio_fmu_over_inprocess: f64,
    /// Median of the per-pair ratios (each FMU run against the in-process run next to
    /// it): less sensitive to a machine whose speed drifts during the benchmark.
    pub ratio_fmu_over_inprocess_paired: f64,
    pub paper_run_s: f64,
    /// Size of the paper's container FMU (formation.fmu).
    pub container_fmu_bytes: u64,
    /// Loading the container FMU and one 10 ms step (imports its SSP, loads and
    /// instantiates its ten FMUs).
    pub container_load_s: f64,
    /// The container FMU simulated to 40 s (median).
    pub container_s: f64,
    pub paper_fmpy_s: Option<f64>,
    /// fmpy master / stepping through the FMUs, paired (both on the same FMUs and step;
    /// the fmpy master also writes its CSV, so this flatters the orchestrator a little).
    pub ratio_fmpy_over_fmu: Option<f64>,
    /// fmpy master / the orchestrator's full run (recording and metrics included).
    pub ratio_fmpy_over_run: Option<f64>,
    pub swarm: Vec<SwarmResult>,
    /// Pairs of the FMU / in-process figure.
    pub reps: usize,
    pub paper_fmu_all_s: Vec<f64>,
    pub paper_inprocess_all_s: Vec<f64>,
    pub paper_run_all_s: Vec<f64>,
    pub paper_fmpy_all_s: Vec<f64>,
    pub cpus: usize,
    /// Every ratio with its 95 % interval, pairs, steal and verdict.
    pub figures: Vec<Figure>,
    /// CPU steal over the whole bench (fraction of all CPU time; None: no /proc/stat).
    pub steal: Option<f64>,
    pub min_pairs: usize,
    pub max_pairs: usize,
    pub tolerance: f64,
}

/// The scenario's FMUs loaded into `dir` and wired by a master that records nothing: its row
/// is empty, or every output (read at every step) with `every_output`. For measurements and
/// tests that drive the master directly.
pub fn plain_master(sc: &Scenario, dir: &Path, every_output: bool, threads: usize) -> Result<Master> {
    let loaded = load_fmus(sc, dir)?;
    let models: Vec<&ModelDescription> = loaded
        .instance_file
        .iter()
        .map(|&f| loaded.files[f].desc())
        .collect();
    let adapted = sc.resolver.adapt(sc, &models)?;
    let wiring = adapted.as_ref().unwrap_or(sc).resolve(&models)?;
    let columns = if every_output {
        cosim::master::all_outputs(&models)
    } else {
        Vec::new()
    };
    let instances = sc
        .instances
        .iter()
        .zip(&loaded.instance_file)
        .map(|(i, f)| (i.name.clone(), *f))
        .collect();
    Master::new(MasterSpec {
        fmus: loaded.files,
        instances,
        wiring: &wiring,
        columns,
        every_step: Vec::new(),
        names: cosim::master::ColumnNames::Qualified,
        external: Vec::new(),
        logging_on: false,
        threads,
    })
}

/// Stepping the scenario through its FMUs with nothing recorded: seconds for
/// initialization and every step.
pub fn time_fmu_stepping(sc: &Scenario, dir: &Path, threads: usize) -> Result<f64> {
    let mut master = plain_master(sc, dir, false, threads)?;
    let n_steps = master.grid().n_steps;
    let t = Instant::now();
    master.initialize().map_err(|f| anyhow!("{f}"))?;
    for k in 0..n_steps {
        master.step(k).map_err(|f| anyhow!("{f}"))?;
    }
    let s = t.elapsed().as_secs_f64();
    master.shutdown();
    Ok(s)
}

/// The paper's container FMU, exported into `dir` (as `orchestrator export-fmu` does).
pub fn export_container(sc: &Scenario, dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let out = dir.join("formation.fmu");
    let binary = crate::pack::library_dir()?.join("libcontainer.so");
    fmu_container::export::export_fmu(
        sc,
        |back, models| crate::container::container_table(sc, back, models),
        &binary,
        &out,
    )?;
    Ok(out)
}

/// Seconds of `simulate` of the container FMU `fmu` to `stop` (None: its DefaultExperiment),
/// in this process (as fmpy or another importer runs it), from loading it to its last row.
pub fn time_container(fmu: &Path, dir: &Path, stop: Option<f64>) -> Result<f64> {
    let t = Instant::now();
    let out = cosim::simulate_fmu(
        fmu,
        &cosim::SimulateOptions {
            stop_time: stop,
            output: Some(dir.join("container.csv")),
            isolation: cosim::Isolation::Never,
            ..Default::default()
        },
    )?;
    let s = t.elapsed().as_secs_f64();
    anyhow::ensure!(out.complete, "the container stopped early: {:?}", out.reason);
    Ok(s)
}

/// Seconds of the paper's run (`orchestrator run --no-plots`: recording and metrics), from
/// loading its FMUs to its last row.
pub fn time_run(sc: &Scenario, dir: &Path) -> Result<f64> {
    let t = Instant::now();
    let o = run_scenario(
        sc,
        &RunOptions {
            out_dir: Some(dir.to_path_buf()),
            threads: Some(1),
            ..Default::default()
        },
    )?;
    anyhow::ensure!(o.complete, "the run stopped early: {:?}", o.reason);
    Ok(t.elapsed().as_secs_f64())
}

/// The in-process lower bound: seconds for initialization and every step.
pub fn time_inprocess(sc: &Scenario) -> Result<f64> {
    let mut ip = InProcess::new(sc)?;
    let t = Instant::now();
    ip.initialize()?;
    ip.run()?;
    Ok(t.elapsed().as_secs_f64())
}

/// Peak resident memory of this process (Linux VmHWM), MB.
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The body of the hidden `bench-child` command: one full run, measured.
pub fn child_run(scenario: &Path, out: &Path, threads: usize) -> Result<SwarmResult> {
    let parse = Instant::now();
    let sc = crate::study::scenario_from_file(scenario)?;
    let parse_s = parse.elapsed().as_secs_f64();
    let agents = sc.instances.iter().filter(|i| i.fmu != "network").count();
    let o = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(out.to_path_buf()),
            threads: Some(threads),
            time_stages: true,
            ..Default::default()
        },
    )?;
    if !o.complete {
        return Err(anyhow!("the swarm run stopped early: {:?}", o.reason));
    }
    let sim = sc.experiment.stop - sc.experiment.start;
    Ok(SwarmResult {
        agents,
        threads,
        wall_s: o.wall_time_s,
        ns_per_agent_step: o.wall_time_s * 1e9 / (agents as f64 * o.steps as f64),
        real_time_factor: sim / o.wall_time_s,
        peak_rss_mb: peak_rss_mb().unwrap_or(f64::NAN),
        observer_max_ratio: o.report.as_ref().and_then(|r| r.observer_max_ratio),
        wall_all_s: vec![o.wall_time_s],
        startup_s: parse_s + o.startup_s,
        steps: o.steps,
        serial_s: o.stage_times.map(|t| t.serial_s),
        parallel_s: o.stage_times.map(|t| t.parallel_s),
    })
}

fn spawn_child(exe: &Path, scenario: &Path, out: &Path, threads: usize) -> Result<SwarmResult> {
    let o = std::process::Command::new(exe)
        .arg("bench-child")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("--threads")
        .arg(threads.to_string())
        .output()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    if !o.status.success() {
        return Err(anyhow!(
            "the benchmark run of {} failed: {}",
            scenario.display(),
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    let text = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(text.trim()).with_context(|| format!("unexpected child output {text:?}"))
}

fn fmpy_master_seconds(python: &Path, dir: &Path) -> Result<f64> {
    let fmus = dir.join("fmpy-fmus");
    crate::pack::pack_builtin(&fmus, &fmu_network::topology::NetworkConfig::paper())?;
    let scenario = dir.join("paper.toml");
    std::fs::write(&scenario, include_str!("../../scenarios/paper.toml"))?;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fmpy_master.py");
    let t = Instant::now();
    let o = std::process::Command::new(python)
        .arg(&script)
        .arg(&scenario)
        .arg("--fmus")
        .arg(&fmus)
        .arg("--out")
        .arg(dir.join("fmpy.csv"))
        .output()
        .with_context(|| format!("cannot start {}", python.display()))?;
    let s = t.elapsed().as_secs_f64();
    if !o.status.success() {
        return Err(anyhow!(
            "the fmpy master failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    Ok(s)
}

/// The project's venv Python, unless fmpy is skipped.
fn python_for(opts: &BenchOptions) -> Option<PathBuf> {
    if opts.no_fmpy {
        return None;
    }
    opts.python.clone().or_else(|| {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
        p.is_file().then_some(p)
    })
}

/// Communication steps of a swarm run of `agents` agents: the bench's duration, capped at
/// the agent-step budget (1 ms steps).
fn swarm_steps(opts: &BenchOptions, agents: usize) -> u64 {
    let by_time = (opts.swarm_stop / 0.001).round().max(1.0) as u64;
    by_time.min((opts.swarm_agent_steps / agents.max(1) as u64).max(1))
}

/// One swarm size's runs: the scenario file, and a closure measuring a run on some threads.
struct SwarmBench<'a> {
    exe: &'a Path,
    dir: &'a Path,
    file: PathBuf,
    agents: usize,
    runs: std::collections::BTreeMap<usize, Vec<SwarmResult>>,
}

impl SwarmBench<'_> {
    fn new<'a>(
        exe: &'a Path,
        dir: &'a Path,
        opts: &BenchOptions,
        (uavs, ugvs): (usize, usize),
    ) -> Result<SwarmBench<'a>> {
        let agents = uavs + ugvs;
        let steps = swarm_steps(opts, agents);
        let spec = SwarmSpec {
            uavs,
            ugvs,
            degree: 2.0,
            stop: 0.001 + steps as f64 * 0.001,
            ..Default::default()
        };
        let sc = swarm(&spec).map_err(|e| anyhow!(e))?;
        let file = dir.join(format!("swarm-{agents}.toml"));
        std::fs::write(&file, sc.to_toml_string()?)?;
        Ok(SwarmBench {
            exe,
            dir,
            file,
            agents,
            runs: Default::default(),
        })
    }

    /// One run on `threads` threads: its ns per agent-step.
    fn run(&mut self, threads: usize, progress: &mut dyn FnMut(&str)) -> Result<f64> {
        let done = self.runs.get(&threads).map_or(0, Vec::len);
        progress(&format!(
            "swarm of {} agents on {threads} thread(s), repetition {}",
            self.agents,
            done + 1
        ));
        let out = self.dir.join(format!("swarm-{}-{threads}", self.agents));
        let r = spawn_child(self.exe, &self.file, &out, threads)?;
        let ns = r.ns_per_agent_step;
        self.runs.entry(threads).or_default().push(r);
        Ok(ns)
    }

    fn results(&self) -> Vec<SwarmResult> {
        self.runs.values().map(|r| SwarmResult::median_of(r)).collect()
    }
}

/// Measures `n_sides` sides in rounds (forward order in even rounds, backward in odd ones)
/// until every figure's rule is satisfied; `side(i)` measures side i once, a figure is
/// (numerator side, denominator side, target).
fn measure_rounds(
    rule: &StopRule,
    n_sides: usize,
    side: &mut dyn FnMut(usize) -> Result<f64>,
    figures: &[(usize, usize, Option<Target>)],
) -> Result<Vec<PairedRatio>> {
    let before = CpuTicks::now();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); n_sides];
    let ratios = |values: &[Vec<f64>], a: usize, b: usize| -> Vec<f64> {
        values[a].iter().zip(&values[b]).map(|(x, y)| x / y).collect()
    };
    let mut round = 0;
    while !figures.iter().all(|&(a, b, _)| rule.done(&ratios(&values, a, b))) {
        for j in 0..n_sides {
            let i = if round % 2 == 0 { j } else { n_sides - 1 - j };
            values[i].push(side(i)?);
        }
        round += 1;
    }
    let steal = before.steal_fraction(&CpuTicks::now());
    Ok(figures
        .iter()
        .map(|&(a, b, target)| {
            PairedRatio::from_pairs(values[a].clone(), values[b].clone(), rule, target, steal)
        })
        .collect())
}

/// Runs every measurement; `progress` is told what runs.
pub fn run(opts: &BenchOptions, progress: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    let dir = &opts.work_dir;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let bench_start = CpuTicks::now();
    let paper = crate::study::paper()?;
    let mut figures = Vec::new();

    let mut k = 0;
    let fmu_inproc = stats::measure_pairs(
        &opts.rule,
        Some(TARGET_FMU_OVER_INPROCESS),
        |i| {
            k = i + 1;
            progress(&format!("paper scenario through the FMUs / in-process, pair {k}"));
            time_fmu_stepping(&paper, &dir.join("paper-fmu"), 1)
        },
        |_| time_inprocess(&paper),
    )?;
    let (paper_fmu_s, paper_inprocess_s) = (median(&fmu_inproc.a_s), median(&fmu_inproc.b_s));

    let mut full = Vec::new();
    for r in 0..opts.rule.min_pairs.max(1) {
        progress(&format!("paper scenario, full run {}", r + 1));
        let o = run_scenario(
            &paper,
            &RunOptions {
                out_dir: Some(dir.join("paper-run")),
                threads: Some(1),
                ..Default::default()
            },
        )?;
        full.push(o.wall_time_s);
    }
    let paper_run_s = median(&full);

    let container = export_container(&paper, &dir.join("container"))?;
    // The paper's 0.001 to 40 s is not a whole number of 10 ms container steps (fmpy
    // shortens the last one, cosim's simulate does not): both sides stop at the last whole
    // step, 39.991 s.
    let mut paper_whole = paper.clone();
    paper_whole.experiment.stop = paper.experiment.start + 3999.0 * 0.01;
    let container_fmu_bytes = std::fs::metadata(&container)?.len();
    let start = paper.experiment.start;
    let mut loads = Vec::new();
    for r in 0..opts.rule.min_pairs.max(1) {
        progress(&format!("paper container FMU, load and one step {}", r + 1));
        loads.push(time_container(
            &container,
            &dir.join("container"),
            Some(start + 0.01),
        )?);
    }
    let container_load_s = median(&loads);
    let container_run = stats::measure_pairs(
        &opts.rule,
        Some(TARGET_CONTAINER_OVER_RUN),
        |i| {
            progress(&format!("paper container FMU / paper run, pair {}", i + 1));
            time_container(
                &container,
                &dir.join("container"),
                Some(paper_whole.experiment.stop),
            )
        },
        |_| time_run(&paper_whole, &dir.join("paper-run-total")),
    )?;

    let fmpy = match python_for(opts) {
        Some(p) => Some(stats::measure_pairs(
            &opts.rule,
            Some(TARGET_FMPY_OVER_FMU),
            |i| {
                progress(&format!(
                    "paper scenario on the fmpy master / through the FMUs, pair {}",
                    i + 1
                ));
                fmpy_master_seconds(&p, dir)
            },
            |_| time_fmu_stepping(&paper, &dir.join("paper-fmu"), 1),
        )?),
        None => None,
    };
    let paper_fmpy_s = fmpy.as_ref().map(|f| median(&f.a_s));
    let paper_fmpy_all_s = fmpy.as_ref().map_or(Vec::new(), |f| f.a_s.clone());

    figures.push(Figure {
        name: "fmu_over_inprocess".into(),
        what: "paper scenario: stepping through the FMUs / the same models in-process".into(),
        ratio: fmu_inproc.clone(),
    });
    figures.push(Figure {
        name: "container_over_run".into(),
        what: "paper scenario: its container FMU simulated in-process / its run, both whole".into(),
        ratio: container_run.clone(),
    });
    if let Some(f) = &fmpy {
        figures.push(Figure {
            name: "fmpy_over_fmu".into(),
            what: "paper scenario: the fmpy master / stepping through the FMUs".into(),
            ratio: f.clone(),
        });
    }

    let exe = std::env::current_exe()?;
    let mut sizes: Vec<(usize, usize)> = opts.swarms.clone();
    sizes.sort_by_key(|&(a, b)| a + b);
    sizes.dedup();
    let mut swarm_results = Vec::new();
    if let (Some(&smallest), Some(&largest)) = (sizes.first(), sizes.last()) {
        // The smallest and the largest size are measured in rounds (largest on one thread,
        // on all threads, smallest): they make the scale and the threads figures.
        let mut big = SwarmBench::new(&exe, dir, opts, largest)?;
        let mut small = (smallest != largest)
            .then(|| SwarmBench::new(&exe, dir, opts, smallest))
            .transpose()?;
        let two = opts.threads > 1;
        // Sides: 0 the largest on one thread, then the largest on all threads, then the
        // smallest on one thread: the scale figure compares like with like.
        let mut specs = Vec::new();
        let mut names = Vec::new();
        let agents = largest.0 + largest.1;
        let mut n_sides = 1;
        if two {
            specs.push((0, n_sides, Some(TARGET_ONE_OVER_TWO_THREADS)));
            names.push((
                "one_over_two_threads".to_string(),
                format!(
                    "swarm of {agents}: wall on one thread / on {} threads",
                    opts.threads
                ),
            ));
            n_sides += 1;
        }
        if small.is_some() {
            specs.push((0, n_sides, Some(TARGET_SCALE)));
            names.push((
                "scale_largest_over_smallest".to_string(),
                format!(
                    "ns per agent-step: swarm of {agents} / swarm of {}, both on one thread",
                    smallest.0 + smallest.1,
                ),
            ));
            n_sides += 1;
        }
        let mut side = |i: usize| -> Result<f64> {
            match (i, two) {
                (0, _) => big.run(1, progress),
                (1, true) => big.run(opts.threads, progress),
                _ => small
                    .as_mut()
                    .expect("the smallest swarm's side")
                    .run(1, progress),
            }
        };
        if specs.is_empty() {
            // One size on one thread: its runs alone.
            for _ in 0..opts.rule.min_pairs.max(1) {
                side(0)?;
            }
        } else {
            let ratios = measure_rounds(&opts.rule, n_sides, &mut side, &specs)?;
            for ((name, what), ratio) in names.into_iter().zip(ratios) {
                figures.push(Figure { name, what, ratio });
            }
        }
        let middle: Vec<(usize, usize)> = sizes[1..sizes.len().saturating_sub(1).max(1)].to_vec();
        if let Some(s) = &small {
            swarm_results.extend(s.results());
        }
        for size in middle {
            let mut m = SwarmBench::new(&exe, dir, opts, size)?;
            for _ in 0..opts.rule.min_pairs.max(1) {
                m.run(opts.threads, progress)?;
            }
            swarm_results.extend(m.results());
        }
        swarm_results.extend(big.results());
    }

    Ok(BenchReport {
        paper_fmu_s,
        paper_inprocess_s,
        ratio_fmu_over_inprocess: paper_fmu_s / paper_inprocess_s,
        ratio_fmu_over_inprocess_paired: fmu_inproc.median,
        paper_run_s,
        container_fmu_bytes,
        container_load_s,
        container_s: median(&container_run.a_s),
        ratio_fmpy_over_fmu: fmpy.as_ref().map(|f| f.median),
        ratio_fmpy_over_run: paper_fmpy_s.map(|p| p / paper_run_s),
        paper_fmpy_s,
        swarm: swarm_results,
        reps: fmu_inproc.pairs,
        paper_fmu_all_s: fmu_inproc.a_s.clone(),
        paper_inprocess_all_s: fmu_inproc.b_s.clone(),
        paper_run_all_s: full,
        paper_fmpy_all_s,
        cpus: default_threads(),
        figures,
        steal: bench_start.steal_fraction(&CpuTicks::now()),
        min_pairs: opts.rule.min_pairs,
        max_pairs: opts.rule.max_pairs,
        tolerance: opts.rule.tolerance,
    })
}

impl BenchReport {
    /// A human-readable table.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "paper scenario (40 s, 1 ms, Gauss-Seidel), medians on {} CPU(s):\n",
            self.cpus
        ));
        s.push_str(&format!(
            "  through the FMUs, nothing recorded   {:8.3} s\n",
            self.paper_fmu_s
        ));
        s.push_str(&format!(
            "  in-process lower bound (no FMI)      {:8.3} s\n",
            self.paper_inprocess_s
        ));
        s.push_str(&format!(
            "  full run (recording + metrics)       {:8.3} s\n",
            self.paper_run_s
        ));
        s.push_str(&format!(
            "  container FMU simulated (load incl.)  {:8.3} s ({:.1} MB, {:.3} s to load and step once)\n",
            self.container_s,
            self.container_fmu_bytes as f64 / 1e6,
            self.container_load_s
        ));
        match self.paper_fmpy_s {
            Some(p) => s.push_str(&format!("  fmpy master (Python, records too)    {p:8.3} s\n")),
            None => s.push_str("  fmpy master: skipped (no .venv with fmpy; run scripts/test.sh once)\n"),
        }
        s.push_str("swarms (1 ms steps):\n  agents threads  steps  start-up [s]  stepping [s]  (serial / parallel stages)  ns/agent-step   RTF   peak RSS [MB]  max |xi/rho|\n");
        for r in &self.swarm {
            s.push_str(&format!(
                "  {:6} {:7} {:6} {:12.3} {:13.3}  ({:>7} / {:>7}) {:14.0} {:7.2} {:13.1}  {}\n",
                r.agents,
                r.threads,
                r.steps,
                r.startup_s,
                r.wall_s,
                r.serial_s.map_or("n/a".into(), |x| format!("{x:.3}")),
                r.parallel_s.map_or("n/a".into(), |x| format!("{x:.3}")),
                r.ns_per_agent_step,
                r.real_time_factor,
                r.peak_rss_mb,
                r.observer_max_ratio.map_or("n/a".into(), |x| format!("{x:.3}"))
            ));
        }
        s.push_str(&format!(
            "ratios: median of paired ratios [95 % interval] (pairs until within +-{:.0} %, {} to {}):\n",
            100.0 * self.tolerance,
            self.min_pairs,
            self.max_pairs
        ));
        for f in &self.figures {
            s.push_str(&format!("  {}\n    {}\n", f.what, f.ratio.describe()));
        }
        if let Some(st) = self.steal {
            s.push_str(&format!("CPU steal over the bench: {:.1} %\n", 100.0 * st));
        }
        s
    }
}
