//! The instruction counts per agent-step and the peak heap bytes per agent stay within 2 % of
//! perf/baseline.json (callgrind and massif, deterministic: the same build counts the same
//! instructions and allocates the same bytes on any machine load). About half a minute: two
//! callgrind runs each of the paper scenario through the FMUs and in-process and of the full
//! runs of 9- and 90-agent swarms, and massif runs of 200- and 400-agent swarms.

use std::path::Path;
use std::process::Command;

fn valgrind_present() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn instructions_per_agent_step_and_heap_per_agent_stay_within_two_percent_of_the_baseline() {
    if !valgrind_present() {
        // scripts/valgrind.sh installs it (scripts/test.sh runs that after this suite).
        eprintln!("skipped: no valgrind; install it (apt-get install valgrind) to check the counts");
        return;
    }
    let harness = Path::new(env!("CARGO_BIN_EXE_perf-harness"));
    let baseline = perf::read_baseline(&perf::baseline_path()).unwrap();
    let measured = perf::measure_all(harness, &perf::checked_works()).unwrap();
    let mut figures = perf::figures(&measured);
    perf::add_memory(harness, &mut figures).unwrap();
    match perf::check(&baseline, &figures, &perf::toolchain()) {
        Ok(table) => eprintln!("{table}"),
        Err(e) => panic!(
            "{e:#}\nIf the change is meant (a feature that costs), write the baseline anew: \
             cargo run --release -p perf --bin perf-harness -- report --checked-only --write-baseline"
        ),
    }
}

#[test]
fn the_counts_of_the_stepping_are_the_same_in_two_processes() {
    if !valgrind_present() {
        return;
    }
    // Start-up allocates through randomly seeded hash maps; only the stepping is counted, and
    // that must not depend on the process.
    let harness = Path::new(env!("CARGO_BIN_EXE_perf-harness"));
    let a = perf::measure(harness, &perf::Work::PaperInProcess, 10).unwrap();
    let b = perf::measure(harness, &perf::Work::PaperInProcess, 10).unwrap();
    assert_eq!(a.profile.total, b.profile.total);
    assert!(a.profile.total > 0);
}
