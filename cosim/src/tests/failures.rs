//! An instance failing: the message, the rows kept, and the instances terminated.

use super::*;
use crate::slave::mock::FailWith;

/// Runs the chain (Gauss–Seidel) with `fail` applied to the mock called `who`.
fn chain_failing(
    who: &'static str,
    fail: impl Fn(MockSlave) -> MockSlave,
    algorithm: Algorithm,
) -> (Stepped, Rows, Journal, Vec<(String, u32)>) {
    let s = chain(|name, m| if name == who { fail(m) } else { m });
    let journal = s.journal.clone();
    let mut master = s.master(algorithm, CHAIN_ORDER.to_vec(), 1);
    let (stepped, rows) = run(&mut master);
    (stepped, rows, journal, master.warning_counts())
}

fn terminated(journal: &Journal) -> Vec<String> {
    journal
        .calls()
        .into_iter()
        .filter(|c| c.call == "fmi2Terminate")
        .map(|c| c.instance)
        .collect()
}

#[test]
fn a_failing_step_names_the_instance_the_call_and_its_time_and_keeps_the_rows_before_it() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (stepped, rows, journal, _) = chain_failing(
            "hold",
            |m| m.fail_step(2, FailWith::Error).saying("x became NaN"),
            algorithm,
        );
        assert_eq!(
            stepped.reason.as_deref(),
            Some("instance 'hold' returned fmi2Error from fmi2DoStep at t = 1.5 s (x became NaN)"),
            "{algorithm}"
        );
        // the rows of t0 and t1 are complete; the row of t2 was observed, its step failed
        let completed: Vec<f64> = rows.completed.iter().map(|(t, _)| *t).collect();
        assert_eq!(completed, [t(0), t(1)], "{algorithm}");
        assert_eq!(rows.observed.last().map(|(t, _)| *t), Some(t(2)), "{algorithm}");
        assert_eq!((stepped.steps, stepped.t_end), (2, t(1)), "{algorithm}");
        // the others are terminated, the instance that returned fmi2Error is not
        assert_eq!(terminated(&journal), ["clock", "gain"], "{algorithm}");
    }
}

#[test]
fn an_instance_that_discarded_a_step_is_still_terminated() {
    let (stepped, _, journal, _) = chain_failing(
        "hold",
        |m| m.fail_step(0, FailWith::Discard),
        Algorithm::GaussSeidel,
    );
    assert_eq!(
        stepped.reason.as_deref(),
        Some("instance 'hold' returned fmi2Discard from fmi2DoStep at t = 1 s")
    );
    assert_eq!(terminated(&journal), ["clock", "gain", "hold"]);
}

#[test]
fn a_fatal_read_of_a_feedthrough_instance_stops_the_run_at_its_time() {
    // gain's reads: after initialization, in the initial exchange, then one per step
    let (stepped, rows, journal, _) = chain_failing(
        "gain",
        |m| m.fail("fmi2GetReal", 4, FailWith::Fatal),
        Algorithm::GaussSeidel,
    );
    assert_eq!(
        stepped.reason.as_deref(),
        Some("instance 'gain' returned fmi2Fatal from fmi2GetReal at t = 1.25 s")
    );
    // gain fails before the row of t1 is complete: it is never observed
    assert_eq!(rows.observed.len(), 1);
    assert_eq!(rows.completed.len(), 1);
    assert_eq!(terminated(&journal), ["clock", "hold"]);
}

#[test]
fn a_pending_step_is_refused_as_asynchronous() {
    let (stepped, _, journal, _) =
        chain_failing("clock", |m| m.fail_step(1, FailWith::Pending), Algorithm::Jacobi);
    assert_eq!(
        stepped.reason.as_deref(),
        Some(
            "instance 'clock' returned fmi2Pending from fmi2DoStep at t = 1.25 s \
             (asynchronous stepping is not supported)"
        )
    );
    assert_eq!(terminated(&journal), ["gain", "hold"]);
}

#[test]
fn a_failure_in_initialization_says_so_and_terminates_only_the_initialized_instances() {
    let (stepped, rows, journal, _) = chain_failing(
        "gain",
        |m| m.fail("fmi2ExitInitializationMode", 1, FailWith::Error),
        Algorithm::GaussSeidel,
    );
    assert_eq!(
        stepped.reason.as_deref(),
        Some("instance 'gain' returned fmi2Error from fmi2ExitInitializationMode at t = 1 s during initialization")
    );
    assert!(rows.observed.is_empty() && rows.completed.is_empty());
    // clock left initialization mode before gain failed, hold never did
    assert_eq!(terminated(&journal), ["clock"]);
    assert_eq!(
        journal.calls_of("hold").last(),
        Some(&"fmi2EnterInitializationMode")
    );
}

#[test]
fn warnings_are_counted_and_the_run_goes_on() {
    let (stepped, rows, _, warnings) = chain_failing(
        "hold",
        |m| m.fail_step(1, FailWith::Warning).fail_step(3, FailWith::Warning),
        Algorithm::GaussSeidel,
    );
    assert_eq!(stepped.reason, None);
    assert_eq!(warnings, [("hold".to_owned(), 2)]);
    // a warning still does the step
    let (_, clean, _, _) = chain_failing("hold", |m| m, Algorithm::GaussSeidel);
    assert_eq!(rows.completed, clean.completed);
}
