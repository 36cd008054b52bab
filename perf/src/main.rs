//! `perf-harness`: the work that callgrind counts, and the report of the counts.
//!
//! ```sh
//! cargo build --release -p perf
//! target/release/perf-harness report                   # every figure (a few minutes)
//! target/release/perf-harness report --write-baseline  # …and perf/baseline.json
//! target/release/perf-harness check                    # what the test suite runs
//! target/release/perf-harness work paper-fmu 60 --dir /tmp/x   # one run (under valgrind)
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use cosim::execution::RunOptions;
use cosim::scenario::Scenario;
use cosim::table::{Column, Table};
use formation_study::generate::{swarm, SwarmSpec};
use perf::WorkMeta;

fn usage() -> anyhow::Error {
    anyhow!(
        "usage: perf-harness work (paper-fmu|paper-inprocess|paper-run|swarm AGENTS) STEPS --dir DIR\n\
         \x20      perf-harness report [--json] [--write-baseline] [--checked-only] [--only paper_fmu,swarm_90,…]\n\
         \x20      perf-harness check"
    )
}

/// The scenario cut to `steps` communication steps.
fn shortened(mut sc: Scenario, steps: u64) -> Scenario {
    sc.experiment.stop = sc.experiment.start + steps as f64 * sc.experiment.step;
    sc
}

fn meta_of(sc: &Scenario, steps: u64) -> WorkMeta {
    let mut per_fmu = BTreeMap::new();
    for i in &sc.instances {
        *per_fmu.entry(i.fmu.clone()).or_insert(0) += 1;
    }
    WorkMeta {
        agents: sc.instances.iter().filter(|i| i.fmu != "network").count(),
        instances: sc.instances.len(),
        per_fmu,
        edges: formation_study::study::network_config(sc).edges.len(),
        steps,
        rows: 0,
        columns: 0,
    }
}

/// The stepping that callgrind counts (`--toggle-collect=perf_harness::measured_*`): the
/// start-up before it allocates through hash maps with random seeds and so differs by some
/// thousand instructions from one process to the next.
#[inline(never)]
fn measured_master_steps(master: &mut cosim::master::Master, steps: u64) -> Result<()> {
    for k in 0..steps {
        master.step(k).map_err(|f| anyhow!("{f}"))?;
    }
    Ok(())
}

/// The in-process stepping that callgrind counts.
#[inline(never)]
fn measured_inprocess_run(ip: &mut formation_study::inprocess::InProcess) -> Result<()> {
    ip.run()
}

/// One full run (recording, metrics), on one thread: a second worker would spin.
fn full_run(sc: &Scenario, dir: &Path, steps: u64) -> Result<WorkMeta> {
    let o = formation_study::run_scenario(
        sc,
        &RunOptions {
            out_dir: Some(dir.join("run")),
            threads: Some(1),
            ..Default::default()
        },
    )?;
    if !o.complete || o.steps != steps {
        bail!(
            "the run stopped after {} of {steps} steps: {:?}",
            o.steps,
            o.reason
        );
    }
    Ok(WorkMeta {
        rows: o.rows_written,
        columns: o.columns.len(),
        ..meta_of(sc, steps)
    })
}

fn work(args: &[String]) -> Result<()> {
    let dir = args
        .iter()
        .position(|a| a == "--dir")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from)
        .ok_or_else(usage)?;
    let num = |i: usize| -> Result<u64> {
        args.get(i)
            .ok_or_else(usage)?
            .parse()
            .with_context(|| format!("argument {} must be a number", i + 1))
    };
    let paper = || formation_study::study::paper();
    let meta = match args.first().map(String::as_str) {
        Some("paper-fmu") => {
            let steps = num(1)?;
            let sc = shortened(paper()?, steps);
            let mut master = formation_study::bench::plain_master(&sc, &dir, false, 1)?;
            master.initialize().map_err(|f| anyhow!("{f}"))?;
            measured_master_steps(&mut master, steps)?;
            master.shutdown();
            meta_of(&sc, steps)
        }
        Some("paper-inprocess") => {
            let steps = num(1)?;
            let sc = shortened(paper()?, steps);
            let mut ip = formation_study::inprocess::InProcess::new(&sc)?;
            if ip.steps() != steps {
                bail!("the in-process run has {} steps, not {steps}", ip.steps());
            }
            ip.initialize()?;
            measured_inprocess_run(&mut ip)?;
            meta_of(&sc, steps)
        }
        Some("paper-run") => {
            let steps = num(1)?;
            full_run(&shortened(paper()?, steps), &dir, steps)?
        }
        Some("swarm") => {
            let agents = num(1)? as usize;
            let steps = num(2)?;
            let sc = swarm(&SwarmSpec {
                uavs: agents.div_ceil(2),
                ugvs: agents / 2,
                degree: 2.0,
                stop: 1.0,
                ..Default::default()
            })
            .map_err(|e| anyhow!(e))?;
            full_run(&shortened(sc, steps), &dir, steps)?
        }
        _ => return Err(usage()),
    };
    println!("{}", serde_json::to_string(&meta)?);
    Ok(())
}

/// The figures, one a line: name, then the count (a ratio with four decimals).
fn table(f: &perf::Figures) -> String {
    let mut t = Table::new(&[]);
    for (k, v) in &f.figures {
        let value = if k.starts_with("ratio") {
            format!("{v:.4}")
        } else {
            format!("{v:.0}")
        };
        t.pair(k, value);
    }
    t.text(&[Column::left(44), Column::right(12)], "", " ")
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let harness = std::env::current_exe()?;
    match args.first().map(String::as_str) {
        Some("work") => work(&args[1..]),
        Some("report") => {
            let mut works = if args.iter().any(|a| a == "--checked-only") {
                perf::checked_works()
            } else {
                perf::report_works()
            };
            if let Some(only) = args
                .iter()
                .position(|a| a == "--only")
                .and_then(|i| args.get(i + 1))
            {
                let names: Vec<&str> = only.split(',').collect();
                works.retain(|w| names.contains(&w.name().as_str()));
            }
            let measured = perf::measure_all(&harness, &works)?;
            let mut figures = perf::figures(&measured);
            let only_some = args.iter().any(|a| a == "--only");
            if !only_some {
                perf::add_memory(&harness, &mut figures)?;
            }
            if args.iter().any(|a| a == "--write-baseline") {
                let b = perf::Baseline {
                    toolchain: perf::toolchain(),
                    figures: perf::CHECKED
                        .iter()
                        .filter_map(|&n| Some((n.to_string(), *figures.figures.get(n)?)))
                        .collect(),
                };
                let path = perf::baseline_path();
                std::fs::write(&path, serde_json::to_string_pretty(&b)? + "\n")?;
                eprintln!("wrote {}", path.display());
            }
            if args.iter().any(|a| a == "--json") {
                println!("{}", serde_json::to_string_pretty(&figures)?);
            } else {
                print!("{}", table(&figures));
            }
            Ok(())
        }
        Some("check") => {
            let baseline = perf::read_baseline(&perf::baseline_path())?;
            let measured = perf::measure_all(&harness, &perf::checked_works())?;
            let mut figures = perf::figures(&measured);
            perf::add_memory(&harness, &mut figures)?;
            let t = perf::check(&baseline, &figures, &perf::toolchain())?;
            print!("{t}");
            Ok(())
        }
        _ => Err(usage()),
    }
}
