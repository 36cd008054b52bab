//! `orchestrator`: the command-line interface (a thin layer over the library).
//!
//! Exit codes: 0 success, 1 simulation failure (an FMU failed, Ctrl-C), 2 usage or input
//! error (bad scenario, bad FMU, bad option, unwritable output folder).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;

use anyhow::Result;
use clap::{Parser, Subcommand};

use cosim::error::{input, simulation};
use cosim::{exit_code, Algorithm, RunOptions, Scenario, SimulateOptions, StartValue};
use formation_study::study;

#[derive(Parser, Debug)]
#[command(
    name = "orchestrator",
    version,
    about = "FMI 2.0 co-simulation of the fault-tolerant UAV–UGV formation (and of any FMI 2.0 \
             co-simulation FMUs)"
)]
struct Cli {
    /// Only print errors (no progress bar, no summary).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario (default: the embedded paper scenario) and write results.csv,
    /// metrics.json and scenario.toml to the output folder.
    Run(RunArgs),
    /// Redraw the figures and the report of an existing run folder; with two folders, the
    /// two runs side by side (overlaid errors and observer ratios, fault windows shaded,
    /// both runs' claims and fault metrics in compare.md/.html/.json).
    Plot {
        /// A folder written by `orchestrator run` (results.csv, metrics.json); a second one
        /// to compare the two.
        #[arg(num_args = 1..=2, required = true, value_name = "RUN_DIR")]
        dirs: Vec<PathBuf>,
        /// Output folder of a comparison (default: compare-<A>-vs-<B> next to the first run).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Simulate one FMU on its own, like `fmpy simulate` (co-simulation).
    Simulate {
        /// The .fmu file.
        fmu: PathBuf,
        /// Start time (default: the FMU's default experiment, else 0).
        #[arg(long = "start-time")]
        start_time: Option<f64>,
        /// Stop time (default: the FMU's default experiment, else start + 1).
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step (default: the FMU's default experiment, else fmpy's
        /// automatic interval).
        #[arg(long)]
        step: Option<f64>,
        /// Start values: name=value ...
        #[arg(long = "start-values", value_name = "NAME=VALUE", num_args = 1..)]
        start_values: Vec<String>,
        /// Input table: CSV with `time,<input>,...`.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Result file (default: <fmu stem>_out.csv).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Pass loggingOn to the FMU.
        #[arg(long)]
        fmu_logging: bool,
        /// Run an FMU whose modelDescription.xml has validation errors anyway (with a warning
        /// that lists the problems) instead of refusing it; problems that are only warnings
        /// never stop a run.
        #[arg(long)]
        no_validate: bool,
        /// Where the FMUs run: auto (in a child process when a scenario uses an FMU file that
        /// is not builtin; `simulate` always), always, or never (in this process: an FMU that
        /// crashes takes the orchestrator with it).
        #[arg(long, value_parser = parse_isolation, default_value = "auto")]
        isolation: cosim::Isolation,
        /// Seconds one FMI call may take in a child process before the run stops with a
        /// timeout (default 60; 0: no limit).
        #[arg(long, value_name = "SECONDS", value_parser = parse_timeout)]
        call_timeout: Option<std::time::Duration>,
    },
    /// Show an FMU's variables, capabilities, default experiment and what the validation
    /// of its modelDescription.xml finds.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
        /// Leave the validation of modelDescription.xml out.
        #[arg(long)]
        no_validate: bool,
    },
    /// Measure speed and scale: the paper scenario through the FMUs against the in-process
    /// lower bound and the fmpy master, and swarms of 9, 90 and 900 agents.
    Bench {
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Pairs of every ratio, fixed (sets --min-reps and --max-reps; --reps 1 is a
        /// smoke test without intervals).
        #[arg(long)]
        reps: Option<usize>,
        /// Pairs taken before a ratio's 95 % interval is first looked at (6 is the fewest
        /// that can give one).
        #[arg(long, default_value_t = 6)]
        min_reps: usize,
        /// The repetition budget of every ratio.
        #[arg(long, default_value_t = 20)]
        max_reps: usize,
        /// A ratio stops once its 95 % interval is within this relative distance of its
        /// median (0.05: within +-5 %).
        #[arg(long, default_value_t = 0.05)]
        tolerance: f64,
        /// Swarm sizes in agents (half UAVs, rounded up, the rest UGVs).
        #[arg(long, value_delimiter = ',', default_values_t = [9usize, 90, 900])]
        swarms: Vec<usize>,
        /// Simulated seconds per swarm run.
        #[arg(long, default_value_t = 5.0)]
        swarm_stop: f64,
        /// At most this many agent-steps per swarm run (shortens the largest swarms).
        #[arg(long, default_value_t = 5_000_000)]
        swarm_agent_steps: u64,
        /// Worker threads for the swarms (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Python with fmpy for the fmpy-master comparison (default: .venv/bin/python).
        #[arg(long, conflicts_with = "no_fmpy")]
        python: Option<PathBuf>,
        /// Skip the fmpy-master comparison.
        #[arg(long)]
        no_fmpy: bool,
        /// Scratch folder.
        #[arg(long, default_value = "out/bench")]
        work_dir: PathBuf,
    },
    /// One measured run for `bench` (prints JSON).
    #[command(hide = true)]
    BenchChild {
        scenario: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        threads: usize,
    },
    /// Write a scenario file: the paper's study, or a generated swarm.
    Scenario {
        #[command(subcommand)]
        kind: ScenarioKind,
    },
    /// Pack the project's FMUs (uav.fmu, ugv.fmu, network.fmu) from this build.
    Pack {
        /// Output folder.
        #[arg(long, default_value = "out/fmus")]
        out: PathBuf,
        /// Take the network from this scenario's [network] (default: the paper's).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// FMI version of the archives: 2 (FMI 2.0) or 3 (FMI 3.0 Co-Simulation,
        /// binaries/x86_64-linux); default: the --scenario's [builtin] fmi_version, else 2.
        #[arg(long, value_parser = ["2", "3"])]
        fmi_version: Option<String>,
        /// Also put the binaries of PLATFORM, built elsewhere, into each FMU: DIR holds
        /// cargo's output (libuav.so, uav.dll, libuav_fmi3.dylib, ...) or the FMU's names
        /// (uav.dll, ...). PLATFORM: FMI 2.0 win64, win32, linux32, darwin64, darwin32;
        /// FMI 3.0 a tuple such as x86_64-windows, aarch64-linux, aarch64-darwin. Repeatable.
        #[arg(long = "add-binaries", value_name = "PLATFORM=DIR")]
        add_binaries: Vec<String>,
    },
    /// Run a campaign: the cases of a design over a base scenario, on local worker
    /// processes; writes DIR/campaign.csv, summary.md, summary.html and cases/<id>/.
    Campaign(CampaignArgs),
    /// Export a scenario as an SSP 1.0 archive: SystemStructure.ssd and the FMUs under
    /// resources/ (`run FILE.ssp` imports one).
    ExportSsp {
        /// Scenario file (TOML); default: the embedded scenarios/paper.toml.
        scenario: Option<PathBuf>,
        /// The .ssp file to write (default: <scenario stem>.ssp).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Export a scenario as one FMI 2.0 co-simulation FMU that runs its FMUs inside (for
    /// tools that import FMUs but not SSP; interface from its [container] table,
    /// docs/container.md).
    ExportFmu {
        /// Scenario file (TOML) or SSP 1.0 archive (.ssp); default: the embedded
        /// scenarios/paper.toml.
        scenario: Option<PathBuf>,
        /// The .fmu file to write (default: <scenario stem>.fmu; formation.fmu for the
        /// paper's scenario).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// `orchestrator run`: a scenario and its overrides.
#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Scenario file (TOML) or SSP 1.0 archive (.ssp); default: the embedded
    /// scenarios/paper.toml.
    scenario: Option<PathBuf>,
    /// Output folder (overrides [output] dir).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Master algorithm: gauss-seidel or jacobi.
    #[arg(long, value_parser = parse_algorithm)]
    algorithm: Option<Algorithm>,
    /// Communication step in seconds.
    #[arg(long)]
    step: Option<f64>,
    /// Stop time in seconds.
    #[arg(long)]
    stop: Option<f64>,
    /// Start value: instance.variable=value (repeatable).
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    set: Vec<String>,
    /// Pass loggingOn to the FMUs (their messages show with RUST_LOG=info).
    #[arg(long)]
    fmu_logging: bool,
    /// Skip the figures and the report.
    #[arg(long)]
    no_plots: bool,
    /// Run FMUs whose modelDescription.xml has validation errors anyway (with a warning that
    /// lists the problems) instead of refusing them; problems that are only warnings never
    /// stop a run.
    #[arg(long)]
    no_validate: bool,
    /// Exit with code 3 when a check of the scenario's [[checks]] fails (for CI).
    #[arg(long)]
    check: bool,
    /// Stop at the communication point where a claim is first lost (the observer's
    /// prescribed performance, the variable boundary), like a failing FMU.
    #[arg(long)]
    stop_on_claim_failure: bool,
    /// Worker threads for stepping independent FMU instances (default: one per core;
    /// results are identical for any number; use 1 for FMUs that share state between
    /// instances).
    #[arg(long)]
    threads: Option<usize>,
    /// Where the FMUs run: auto (in a child process when a scenario uses an FMU file that
    /// is not builtin; `simulate` always), always, or never (in this process: an FMU that
    /// crashes takes the orchestrator with it).
    #[arg(long, value_parser = parse_isolation, default_value = "auto")]
    isolation: cosim::Isolation,
    /// Seconds one FMI call may take in a child process before the run stops with a
    /// timeout (default 60; 0: no limit).
    #[arg(long, value_name = "SECONDS", value_parser = parse_timeout)]
    call_timeout: Option<std::time::Duration>,
    /// FMI version the builtin FMUs are packed as: 2 (FMI 2.0) or 3 (FMI 3.0
    /// Co-Simulation); overrides the scenario's [builtin] fmi_version (default 2).
    #[arg(long, value_parser = ["2", "3"])]
    fmi_version: Option<String>,
}

/// `orchestrator campaign`: the local run, `--list`, a worker (`--serve`) or `--collect`.
#[derive(clap::Args, Debug)]
struct CampaignArgs {
    /// The campaign file (TOML; docs/campaigns.md).
    file: PathBuf,
    /// Output folder (default: out/campaign-<file stem>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker processes (default: one per core; each case runs single-threaded).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only the cases that have no complete row yet.
    #[arg(long)]
    resume: bool,
    /// Keep each case's results.csv (default: rows, metrics.json and scenario.toml only).
    #[arg(long)]
    keep_results: bool,
    /// Print the cases without running them.
    #[arg(long, conflicts_with_all = ["serve", "collect", "resume"])]
    list: bool,
    /// With --list: one JSON object per line.
    #[arg(long, requires = "list")]
    json: bool,
    /// Be a worker: read case ids on stdin, run each, answer `done <id>` on stdout.
    #[arg(long, conflicts_with_all = ["collect", "resume"])]
    serve: bool,
    /// Write campaign.csv and the summary from the rows written so far.
    #[arg(long, conflicts_with = "resume")]
    collect: bool,
    /// Seconds one FMI call of a case that uses a foreign FMU may take before the case
    /// fails with a timeout (default 60; 0: no limit).
    #[arg(long, value_name = "SECONDS", value_parser = parse_timeout)]
    call_timeout: Option<std::time::Duration>,
}

#[derive(Subcommand, Debug)]
enum ScenarioKind {
    /// The seed paper's study (the embedded default, scenarios/paper.toml).
    Paper {
        /// Scenario file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// A swarm: a generated directed graph with a spanning tree rooted at the leader,
    /// formation offsets on concentric rings and link faults on a fraction of the edges.
    /// The network FMU for its graph is packed next to the file.
    Swarm {
        /// Number of UAVs.
        #[arg(long)]
        uavs: usize,
        /// Number of UGVs.
        #[arg(long, default_value_t = 0)]
        ugvs: usize,
        /// Average in-degree of the graph.
        #[arg(long, default_value_t = 1.5)]
        degree: f64,
        /// Growth of the graph's layers (each layer holds this many times the agents of the
        /// one above; the depth is about log_b of the swarm size).
        #[arg(long, default_value_t = 3)]
        branching: usize,
        /// Seed of the graph, the initial positions and the faults.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Fraction of the edges with a link fault.
        #[arg(long, default_value_t = 0.1)]
        fault_fraction: f64,
        /// Stop time of the scenario, s.
        #[arg(long, default_value_t = 40.0)]
        stop: f64,
        /// Scenario file to write.
        #[arg(long)]
        out: PathBuf,
    },
}

fn write_scenario(sc: &Scenario, out: &std::path::Path) -> Result<()> {
    let text = sc.to_toml_string()?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            input(format!(
                "cannot create {}: {e}; choose another --out",
                dir.display()
            ))
        })?;
    }
    std::fs::write(out, text).map_err(|e| {
        input(format!(
            "cannot write {}: {e}; choose another --out",
            out.display()
        ))
    })?;
    Ok(())
}

fn parse_algorithm(s: &str) -> Result<Algorithm, String> {
    s.parse()
}

fn parse_isolation(s: &str) -> Result<cosim::Isolation, String> {
    s.parse()
}

fn parse_timeout(s: &str) -> Result<std::time::Duration, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(std::time::Duration::from_secs_f64(x)),
        _ => Err(format!(
            "{s:?} is no number of seconds; give one >= 0, e.g. --call-timeout 30 (0: no limit)"
        )),
    }
}

fn split_assignment(s: &str, option: &str, example: &str) -> Result<(String, StartValue)> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_owned(), StartValue::parse_cli(v))),
        _ => Err(input(format!(
            "{option} {s:?}: expected NAME=VALUE, e.g. {option} {example}"
        ))),
    }
}

/// Sets a flag on the first Ctrl-C; a second one ends the process at once.
fn install_interrupt() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let count = Arc::new(AtomicU32::new(0));
    let f = flag.clone();
    let handler = ctrlc::set_handler(move || {
        if count.fetch_add(1, Ordering::SeqCst) >= 1 {
            eprintln!("\ninterrupted twice: exiting without cleanup");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping at the next communication point (Ctrl-C again to abort)");
        f.store(true, Ordering::SeqCst);
    });
    if let Err(e) = handler {
        log::warn!("cannot install the Ctrl-C handler: {e}");
    }
    flag
}

fn dispatch(cli: Cli) -> Result<()> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Run(args) => run(args, quiet),
        Command::Simulate {
            fmu,
            start_time,
            stop,
            step,
            start_values,
            input: table,
            out,
            fmu_logging,
            no_validate,
            isolation,
            call_timeout,
        } => {
            let start_values = start_values
                .iter()
                .map(|s| split_assignment(s, "--start-values", "k=2.5"))
                .collect::<Result<Vec<_>>>()?;
            let opts = SimulateOptions {
                start_time,
                stop_time: stop,
                step,
                start_values,
                input: table,
                output: out,
                cancel: Some(install_interrupt()),
                fmu_logging,
                validation: if no_validate {
                    cosim::fmu::Validation::Warn
                } else {
                    cosim::fmu::Validation::Strict
                },
                isolation,
                call_timeout,
            };
            simulate(&fmu, &opts, quiet)
        }
        Command::Plot { dirs, out } => match dirs.as_slice() {
            [a, b] => plot_compare(a, b, out, quiet),
            [dir] if out.is_none() => plot(dir, quiet),
            _ => Err(input(
                "plot --out is for two runs (plot RUN_A RUN_B --out DIR); one run's figures go to RUN_DIR/figures",
            )),
        },
        Command::Info { fmu, no_validate } => {
            print!("{}", cosim::info::fmu_info_with(&fmu, !no_validate)?);
            Ok(())
        }
        Command::Bench {
            json,
            reps,
            min_reps,
            max_reps,
            tolerance,
            swarms,
            swarm_stop,
            swarm_agent_steps,
            threads,
            python,
            no_fmpy,
            work_dir,
        } => {
            let (min_pairs, max_pairs) = match reps {
                Some(r) => (r.max(1), r.max(1)),
                None => (min_reps.max(1), max_reps.max(min_reps).max(1)),
            };
            let opts = formation_study::bench::BenchOptions {
                rule: formation_study::bench::stats::StopRule {
                    min_pairs,
                    max_pairs,
                    tolerance,
                },
                swarms: swarms
                    .iter()
                    .map(|&n| (n.div_ceil(2).max(1), n - n.div_ceil(2).min(n)))
                    .collect(),
                swarm_stop,
                swarm_agent_steps,
                python,
                no_fmpy,
                work_dir,
                threads: threads.unwrap_or_else(cosim::execution::default_threads),
            };
            bench(&opts, json, quiet)
        }
        Command::BenchChild {
            scenario,
            out,
            threads,
        } => {
            let r = formation_study::bench::child_run(&scenario, &out, threads)?;
            println!("{}", serde_json::to_string(&r)?);
            Ok(())
        }
        Command::Scenario { kind } => write_generated(kind, quiet),
        Command::Pack {
            out,
            scenario,
            fmi_version,
            add_binaries,
        } => {
            let sc = scenario.as_deref().map(study::scenario_from_file).transpose()?;
            let version = match fmi_version.as_deref() {
                Some("3") => formation_study::pack::FmiVersion::V3,
                Some(_) => formation_study::pack::FmiVersion::V2,
                // the version the scenario runs its builtin FMUs as
                None => sc
                    .as_ref()
                    .map_or(formation_study::pack::FmiVersion::V2, study::fmi_version),
            };
            let add = formation_study::pack::platforms::parse_add_binaries(version, &add_binaries)?;
            pack(&out, sc.as_ref(), version, &add, quiet)
        }
        Command::ExportSsp { scenario, out } => export_ssp(scenario.as_deref(), out, quiet),
        Command::ExportFmu { scenario, out } => export_fmu(scenario.as_deref(), out, quiet),
        Command::Campaign(args) => campaign(args, quiet),
    }
}

/// `campaign`: see [`CampaignArgs`].
fn campaign(args: CampaignArgs, quiet: bool) -> Result<()> {
    use formation_study::campaign;
    let c = campaign::Campaign::load(&args.file)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("campaign-{}", c.stem())));
    if args.list {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        if args.json {
            campaign::list_json(&c, &out, &mut w)?;
        } else {
            campaign::list_text(&c, &mut w)?;
        }
        return Ok(());
    }
    if args.serve {
        let stdin = std::io::stdin();
        let stdout = std::io::stdout();
        return campaign::serve(
            &c,
            &out,
            args.keep_results,
            args.call_timeout,
            &mut stdin.lock(),
            &mut stdout.lock(),
        );
    }
    if args.collect {
        let col = campaign::collect(&c, &out)?;
        println!(
            "{} of {} cases have a row, {} have none yet; wrote {}, {}, {}",
            col.rows,
            col.cases,
            col.missing,
            col.csv.display(),
            col.summary_md.display(),
            col.summary_html.display()
        );
        return Ok(());
    }
    let exe = std::env::current_exe()?;
    let (file, dir, keep) = (args.file.clone(), out.clone(), args.keep_results);
    let timeout = args.call_timeout;
    let opts = campaign::LocalOptions {
        out: out.clone(),
        jobs: args.jobs.unwrap_or_else(cosim::execution::default_threads).max(1),
        resume: args.resume,
        keep_results: keep,
        quiet,
        cancel: install_interrupt(),
        worker: Box::new(move || {
            let mut cmd = std::process::Command::new(&exe);
            cmd.arg("-q")
                .arg("campaign")
                .arg(&file)
                .arg("--out")
                .arg(&dir)
                .arg("--serve");
            if keep {
                cmd.arg("--keep-results");
            }
            if let Some(t) = timeout {
                cmd.arg("--call-timeout").arg(t.as_secs_f64().to_string());
            }
            cmd
        }),
    };
    let o = campaign::run_local(&c, &opts)?;
    let Some(col) = o.collected else {
        return Err(simulation(format!(
            "the campaign was interrupted after {} cases ({} had rows before); every row written is \
             complete: `orchestrator campaign {} --out {} --resume` runs the rest",
            o.ran,
            o.skipped,
            args.file.display(),
            out.display()
        )));
    };
    if !quiet {
        println!(
            "{} cases run, {} found done; {} of {} cases failed; wrote {}, {}",
            o.ran,
            o.skipped,
            col.failed,
            col.rows,
            col.csv.display(),
            col.summary_html.display()
        );
    }
    if !o.errors.is_empty() {
        return Err(simulation(format!(
            "{} cases have no row: {}; `--resume` retries them",
            o.errors.len(),
            o.errors.join("; ")
        )));
    }
    Ok(())
}

/// `run`: the scenario with the command line's overrides; the study's metrics, figures and
/// report when it has formation agents, the plain run's summary otherwise.
fn run(args: RunArgs, quiet: bool) -> Result<()> {
    let RunArgs {
        scenario,
        out,
        algorithm,
        step,
        stop,
        set,
        fmu_logging,
        no_plots,
        check,
        stop_on_claim_failure,
        threads,
        no_validate,
        isolation,
        call_timeout,
        fmi_version,
        ..
    } = args;
    let mut sc = study::load_for_run(scenario.as_deref(), out.as_deref(), step, stop)?;
    if let Some(v) = fmi_version {
        if !study::uses_builtins(&sc) {
            return Err(input(format!(
                "--fmi-version {v} chooses the FMI version of the builtin FMUs \
                 (builtin:uav|ugv|network), and this scenario uses none; its FMU files run \
                 as the version they are: drop --fmi-version"
            )));
        }
        let version = match v.as_str() {
            "3" => formation_study::pack::FmiVersion::V3,
            _ => formation_study::pack::FmiVersion::V2,
        };
        study::set_fmi_version(&mut sc, version);
    }
    if let Some(a) = algorithm {
        sc.experiment.algorithm = a;
    }
    if let Some(h) = step {
        sc.set_step(h);
    }
    if let Some(t) = stop {
        sc.set_stop(t);
    }
    for s in &set {
        let (k, v) = split_assignment(s, "--set", "uav1.k1=2.5")?;
        sc.set_start(&k, v)?;
    }
    let opts = RunOptions {
        out_dir: out,
        progress: !quiet,
        cancel: Some(install_interrupt()),
        fmu_logging,
        threads,
        validation: if no_validate {
            cosim::fmu::Validation::Warn
        } else {
            cosim::fmu::Validation::Strict
        },
        fmu_cache: None,
        isolation,
        call_timeout,
        time_stages: false,
    };
    let study = formation_study::StudyOptions {
        stop_on_claim_failure,
    };
    let outcome = formation_study::run_scenario_with(&sc, &opts, &study)?;
    if !no_plots && outcome.is_study() && outcome.rows_written > 0 {
        let name = scenario
            .as_ref()
            .and_then(|p| p.file_stem())
            .map_or("paper".into(), |s| s.to_string_lossy().into_owned());
        match formation_study::plots::plot_run(&outcome.out_dir, &name, Some(outcome.wall_time_s)) {
            Ok(s) if !quiet => println!("figures and report in {:.2} s", s),
            Ok(_) => {}
            Err(e) => log::warn!("the figures could not be drawn: {e:#}"),
        }
    }
    if !quiet {
        println!("{}", outcome.summary());
        if !outcome.is_study() && !outcome.checks().is_empty() {
            print!("{}", cosim::checks::table(outcome.checks()));
        }
        println!(
            "results: {} ({} rows), metrics: {}, scenario: {}",
            outcome.results_csv.display(),
            outcome.rows_written,
            outcome.metrics_json.display(),
            outcome.scenario_toml.display()
        );
    }
    if let Some(r) = &outcome.reason {
        return Err(simulation(format!(
            "the run stopped early: {r}; the results up to t = {} s are in {}",
            outcome.t_end_reached,
            outcome.out_dir.display()
        )));
    }
    let failed: Vec<&str> = outcome
        .checks()
        .iter()
        .filter(|c| c.pass == Some(false))
        .map(|c| c.name.as_str())
        .collect();
    if check && !failed.is_empty() {
        return Err(cosim::error::check_failure(format!(
            "{} of {} checks failed: {}; the values are in {}",
            failed.len(),
            outcome.checks().len(),
            failed.join(", "),
            outcome.metrics_json.display()
        )));
    }
    Ok(())
}

/// `simulate`: one FMU on its own, like `fmpy simulate`.
fn simulate(fmu: &std::path::Path, opts: &SimulateOptions, quiet: bool) -> Result<()> {
    let o = cosim::simulate_fmu(fmu, opts)?;
    if !quiet {
        println!("wrote {} ({} rows)", o.output.display(), o.rows);
    }
    match o.reason {
        None => Ok(()),
        Some(r) => Err(simulation(format!(
            "the simulation stopped early: {r}; the rows up to t = {} s are in {}",
            o.t_end_reached,
            o.output.display()
        ))),
    }
}

/// `plot`: the figures and the report of a run folder.
fn plot(dir: &std::path::Path, quiet: bool) -> Result<()> {
    let name = dir
        .file_name()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    let s = formation_study::plots::plot_run(dir, &name, None)?;
    if !quiet {
        println!(
            "figures in {}, report {} ({s:.2} s)",
            dir.join("figures").display(),
            dir.join("report.html").display()
        );
    }
    Ok(())
}

/// `plot RUN_A RUN_B`: the two runs side by side.
fn plot_compare(a: &std::path::Path, b: &std::path::Path, out: Option<PathBuf>, quiet: bool) -> Result<()> {
    let name = |d: &std::path::Path| {
        d.file_name()
            .map_or("run".into(), |s| s.to_string_lossy().into_owned())
    };
    let out = out.unwrap_or_else(|| {
        a.parent()
            .unwrap_or(std::path::Path::new("."))
            .join(format!("compare-{}-vs-{}", name(a), name(b)))
    });
    let o = formation_study::plots::plot_compare(a, b, &out)?;
    if !quiet {
        println!(
            "comparison in {} ({}, {}; figure {})",
            o.html.display(),
            o.markdown.display(),
            o.json.display(),
            o.figure.files[0].display()
        );
    }
    Ok(())
}

/// `bench`: speed and scale.
fn bench(opts: &formation_study::bench::BenchOptions, json: bool, quiet: bool) -> Result<()> {
    let quiet = quiet || json;
    let report = formation_study::bench::run(opts, &mut |what| {
        if !quiet {
            eprintln!("bench: {what}");
        }
    })?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.summary());
    }
    Ok(())
}

/// `scenario paper|swarm`: writes a scenario (and the network FMU of a generated graph).
fn write_generated(kind: ScenarioKind, quiet: bool) -> Result<()> {
    let (sc, out) = match kind {
        ScenarioKind::Paper { out } => (formation_study::generate::paper(), out),
        ScenarioKind::Swarm {
            uavs,
            ugvs,
            degree,
            branching,
            seed,
            fault_fraction,
            stop,
            out,
        } => {
            let spec = formation_study::generate::SwarmSpec {
                uavs,
                ugvs,
                degree,
                branching,
                seed,
                fault_fraction,
                stop,
                ..Default::default()
            };
            let sc = formation_study::generate::swarm(&spec).map_err(input)?;
            (sc, out)
        }
    };
    write_scenario(&sc, &out)?;
    if let Some(net) = study::network_table(&sc) {
        let dir = out
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("swarm");
        let fmus = dir.join(format!("{stem}-fmus"));
        let p = formation_study::pack::pack_builtin(&fmus, &net)?;
        if !quiet {
            println!("network FMU for this graph: {}", p.network.display());
        }
    }
    if !quiet {
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// `pack`: the project's FMUs from this build.
fn pack(
    out: &std::path::Path,
    scenario: Option<&cosim::Scenario>,
    version: formation_study::pack::FmiVersion,
    add: &[formation_study::pack::platforms::AddBinaries],
    quiet: bool,
) -> Result<()> {
    let net = match scenario {
        Some(sc) => study::network_config(sc),
        None => fmu_network_paper(),
    };
    std::fs::create_dir_all(out).map_err(|e| {
        input(format!(
            "cannot create the folder {}: {e}; choose another with --out",
            out.display()
        ))
    })?;
    let p = formation_study::pack::pack_builtin_with(out, &net, version, add)?;
    if !quiet {
        println!(
            "{}\n{}\n{}",
            p.uav.display(),
            p.ugv.display(),
            p.network.display()
        );
    }
    Ok(())
}

/// The paper's network (the default of `builtin:network`).
fn fmu_network_paper() -> formation_study::pack::NetworkConfig {
    formation_study::pack::NetworkConfig::paper()
}

/// `export-ssp`: the scenario as an SSP 1.0 archive.
fn export_ssp(scenario: Option<&std::path::Path>, out: Option<PathBuf>, quiet: bool) -> Result<()> {
    let sc = match scenario {
        Some(p) => study::scenario_from_file(p)?,
        None => study::paper()?,
    };
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{}.ssp", sc.origin.stem)));
    let summary = cosim::ssp::export_ssp(&sc, &out)?;
    if !quiet {
        println!("{}", summary.summary());
    }
    Ok(())
}

fn export_fmu(scenario: Option<&std::path::Path>, out: Option<PathBuf>, quiet: bool) -> Result<()> {
    // an SSP's FMUs are extracted for the export only
    let extracted = tempfile::Builder::new()
        .prefix("orchestrator-export-fmu-")
        .tempdir()?;
    let sc = match scenario {
        Some(p) if cosim::ssp::is_ssp(p) => cosim::ssp::import_ssp(
            p,
            &cosim::ssp::ImportOptions {
                extract_dir: extracted.path().to_owned(),
                resolver: study::resolver(),
                ..Default::default()
            },
        )?,
        Some(p) => study::scenario_from_file(p)?,
        None => study::paper()?,
    };
    let stem = match scenario {
        None => "formation".to_owned(),
        Some(_) => sc.origin.stem.clone(),
    };
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{stem}.fmu")));
    let binary = formation_study::pack::library_dir()?.join("libcontainer.so");
    let done = fmu_container::export::export_fmu(
        &sc,
        |back, models| formation_study::container::container_table(&sc, back, models),
        &binary,
        &out,
    )?;
    if !quiet {
        println!("{}", done.summary());
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let default_level = if cli.quiet { "error" } else { "warn" };
    let logger = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(default_level))
        .format(|buf, record| {
            use std::io::Write as _;
            let level = record.level().as_str().to_lowercase();
            // The FMUs' log messages come through cosim's logger callback, with module path
            // "logger" and the instance name as target.
            if record.module_path() == Some("logger") {
                writeln!(buf, "{level}: [{}] {}", record.target(), record.args())
            } else {
                writeln!(buf, "{level}: {}", record.args())
            }
        })
        .build();
    // FMU error messages also go into failure reasons (results' metrics.json).
    let max_level = logger.filter();
    cosim::fmu::install_logger(logger, max_level);
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        log::debug!("panic{at}: {msg}");
        eprintln!("orchestrator: internal error: {msg}{at}");
    }));
    let code = match dispatch(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            exit_code(&e)
        }
    };
    std::process::exit(code);
}
