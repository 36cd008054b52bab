//! Gauss–Seidel and Jacobi, the initial and the final exchange.

use super::*;

/// The completed rows of the chain, each `[clock.y, gain.y, hold.y]` with its time.
fn chain_rows(algorithm: Algorithm) -> (TimedRows, Journal) {
    let s = chain(|_, m| m);
    let journal = s.journal.clone();
    let mut master = s.master(algorithm, CHAIN_ORDER.to_vec(), 1);
    assert_eq!(master.columns(), ["clock.y", "gain.y", "hold.y"]);
    let (stepped, rows) = run(&mut master);
    assert_eq!(stepped.reason, None);
    (rows.completed, journal)
}

#[test]
fn gauss_seidel_takes_the_feedthrough_instances_outputs_of_t_k_in_the_same_step() {
    let (rows, _) = chain_rows(Algorithm::GaussSeidel);
    let expected: TimedRows = (0..=4)
        .map(|k| {
            // hold stepped from t_k-1 with gain's output of t_k-1
            let held = if k == 0 { 0.0 } else { 2.0 * t(k - 1) };
            (t(k), vec![t(k), 2.0 * t(k), held])
        })
        .collect();
    assert_eq!(rows, expected);
}

#[test]
fn jacobi_takes_every_connection_one_step_late() {
    let (rows, _) = chain_rows(Algorithm::Jacobi);
    let expected: TimedRows = (0..=4)
        .map(|k| {
            // gain's input of the step from t_k-1 was clock's output of t_k-1, and hold's was
            // gain's output of t_k-1, computed from clock's of t_k-2 (t0 for the first: the
            // initial exchange)
            let gained = if k == 0 { 2.0 * t(0) } else { 2.0 * t(k - 1) };
            let held = match k {
                0 => 0.0,
                1 => 2.0 * t(0),
                _ => 2.0 * t(k - 2),
            };
            (t(k), vec![t(k), gained, held])
        })
        .collect();
    assert_eq!(rows, expected);
}

#[test]
fn the_initial_exchange_gives_the_feedthrough_instance_its_inputs_of_t0_before_any_step() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (rows, journal) = chain_rows(algorithm);
        assert_eq!(rows[0], (t(0), vec![t(0), 2.0 * t(0), 0.0]), "{algorithm}");
        let calls = journal.calls_of("gain");
        let first_step = calls.iter().position(|&c| c == "fmi2DoStep").unwrap();
        // its outputs after initialization, then its inputs of t0 and its outputs for them
        let init = [
            "fmi2SetupExperiment",
            "fmi2EnterInitializationMode",
            "fmi2ExitInitializationMode",
            "fmi2GetReal",
            "fmi2SetReal",
            "fmi2GetReal",
        ];
        assert_eq!(calls[..init.len()], init, "{algorithm}");
        assert!(first_step > init.len(), "{algorithm}");
    }
}

#[test]
fn the_final_row_of_gauss_seidel_follows_a_final_exchange_and_jacobis_the_last_step() {
    let (gs, journal) = chain_rows(Algorithm::GaussSeidel);
    assert_eq!(gs.last(), Some(&(t(4), vec![t(4), 2.0 * t(4), 2.0 * t(3)])));
    let calls = journal.calls_of("gain");
    assert_eq!(
        calls[calls.len() - 4..],
        ["fmi2DoStep", "fmi2SetReal", "fmi2GetReal", "fmi2Terminate"]
    );
    let (jacobi, journal) = chain_rows(Algorithm::Jacobi);
    assert_eq!(jacobi.last(), Some(&(t(4), vec![t(4), 2.0 * t(3), 2.0 * t(2)])));
    let calls = journal.calls_of("gain");
    assert_eq!(
        calls[calls.len() - 4..],
        ["fmi2DoStep", "fmi2GetReal", "fmi2GetReal", "fmi2Terminate"]
    );
}

#[test]
fn every_step_starts_at_its_communication_point_t0_plus_k_h() {
    let (_, journal) = chain_rows(Algorithm::GaussSeidel);
    let steps: Vec<f64> = journal
        .calls()
        .into_iter()
        .filter(|c| c.instance == "hold" && c.call == "fmi2DoStep")
        .map(|c| c.time)
        .collect();
    assert_eq!(steps, (0..4).map(t).collect::<Vec<_>>());
}

/// clock → hold directly, in that order: both without feedthrough.
fn clock_into_hold(algorithm: Algorithm) -> (Stages, TimedRows) {
    let mut s = System::new();
    s.add(
        "clock",
        model("clock", vec![real("y", 0, Causality::Output)]),
        false,
        |m| m.outputs(|v, t| v.set_real(0, t)),
    );
    s.add(
        "hold",
        model(
            "hold",
            vec![real("u", 0, Causality::Input), real("y", 1, Causality::Output)],
        ),
        false,
        |m| m.start_real(1, 0.0).step(|v, _, _| v.set_real(1, v.real(0))),
    );
    s.connect((0, "y"), (1, "u"));
    let mut master = s.master(algorithm, vec![0, 1], 1);
    let stages = master.stage_members();
    let (stepped, rows) = run(&mut master);
    assert_eq!(stepped.reason, None);
    (stages, rows.completed)
}

#[test]
fn gauss_seidel_gives_a_later_instance_the_outputs_an_earlier_one_has_after_its_step() {
    let (stages, rows) = clock_into_hold(Algorithm::GaussSeidel);
    // hold reads what clock writes: they cannot be stepped side by side
    assert_eq!(stages, [(false, vec![0]), (false, vec![1])]);
    for (k, (_, row)) in rows.iter().enumerate().skip(1) {
        // hold stepped from t_k-1 with clock's output after its step, of t_k
        assert_eq!(row[1], t(k as u64), "row {k}");
    }
    let (_, rows) = clock_into_hold(Algorithm::Jacobi);
    for (k, (_, row)) in rows.iter().enumerate().skip(1) {
        assert_eq!(row[1], t(k as u64 - 1), "row {k}");
    }
}
