//! The number of worker threads does not change results.

use super::*;

/// More than 8 per thread for 3 threads, so that the pool steps them.
const AGENTS: usize = 24;

/// A leader (y = sin t), a feedthrough mean of the agents, and `AGENTS` agents following
/// the leader and the mean at their own rates; order: mean, leader, agents.
fn swarm() -> System {
    swarm_pausing(|_, _| false)
}

/// [`swarm`], whose agent `i` sleeps a while in its step from t_k when `pause(i, k)`: work
/// that the partition of the last steps cannot foresee.
fn swarm_pausing(pause: fn(usize, u64) -> bool) -> System {
    let mut s = System::new();
    s.grid.n_steps = 40;
    s.grid.stop = s.grid.t(40);
    s.grid.record_every = 3;
    let mut mean_vars: Vec<Variable> = (0..AGENTS as u32)
        .map(|i| real(&format!("u{i}"), i, Causality::Input))
        .collect();
    mean_vars.push(real("y", 100, Causality::Output));
    let mean = s.add("mean", model("mean", mean_vars), true, |m| {
        m.outputs(|v, _| {
            let sum: f64 = (0..AGENTS as u32).map(|i| v.real(i)).sum();
            v.set_real(100, sum / AGENTS as f64);
        })
    });
    let leader = s.add(
        "leader",
        model("leader", vec![real("y", 0, Causality::Output)]),
        false,
        |m| m.outputs(|v, t| v.set_real(0, t.sin())),
    );
    let agent = model(
        "agent",
        vec![
            real("lead", 0, Causality::Input),
            real("mean", 1, Causality::Input),
            real("x", 2, Causality::Output),
        ],
    );
    for i in 0..AGENTS {
        let rate = 1.0 + i as f64 / 7.0;
        let a = s.add(&format!("a{i}"), agent.clone(), false, |m| {
            m.start_real(2, i as f64).step(move |v, t, h| {
                if pause(i, (t / h).round() as u64) {
                    std::thread::sleep(std::time::Duration::from_micros(300));
                }
                let x = v.real(2);
                v.set_real(2, x + h * rate * (v.real(0) + 0.5 * v.real(1) - x));
            })
        });
        s.connect((leader, "y"), (a, "lead"));
        s.connect((mean, "y"), (a, "mean"));
        s.connect((a, "x"), (mean, &format!("u{i}")));
    }
    s
}

fn swarm_rows(algorithm: Algorithm, threads: usize) -> (Stages, Rows) {
    let order = (0..AGENTS + 2).collect();
    let mut master = swarm().master(algorithm, order, threads);
    let stages = master.stage_members();
    let (stepped, rows) = run(&mut master);
    assert_eq!(stepped.reason, None, "{algorithm}, {threads} threads");
    (stages, rows)
}

/// Rows as bits, so that equal means identical.
fn bits(rows: &[(f64, Vec<f64>)]) -> Vec<(u64, Vec<u64>)> {
    rows.iter()
        .map(|(t, r)| (t.to_bits(), r.iter().map(|x| x.to_bits()).collect()))
        .collect()
}

#[test]
fn the_number_of_threads_does_not_change_a_single_bit_of_the_rows() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (stages, one) = swarm_rows(algorithm, 1);
        // the agents are one stage, large enough for the pool of 2 and 3 threads
        assert_eq!(stages.len(), 3);
        assert_eq!(stages[2], (true, (2..AGENTS + 2).collect::<Vec<_>>()));
        assert_eq!(one.completed.len(), 15, "every third of 40 steps, and the last");
        for threads in [2, 3] {
            let (_, many) = swarm_rows(algorithm, threads);
            assert_eq!(
                bits(&many.observed),
                bits(&one.observed),
                "{algorithm}, {threads} threads"
            );
            assert_eq!(
                bits(&many.completed),
                bits(&one.completed),
                "{algorithm}, {threads} threads"
            );
        }
    }
}

#[test]
fn with_uneven_steps_each_instance_steps_once_per_step_and_the_rows_stay_bit_identical() {
    // The first agents (the first thread's block) pause at steps that change from step to
    // step, so that the other thread finishes first and takes chunks of their block.
    let pause: fn(usize, u64) -> bool = |i, k| i < AGENTS / 2 && (i as u64 + k).is_multiple_of(3);
    let (_, one) = {
        let mut master = swarm().master(Algorithm::GaussSeidel, (0..AGENTS + 2).collect(), 1);
        let (stepped, rows) = run(&mut master);
        assert_eq!(stepped.reason, None);
        ((), rows)
    };
    for threads in [2, 3] {
        let s = swarm_pausing(pause);
        let journal = s.journal.clone();
        let mut master = s.master(Algorithm::GaussSeidel, (0..AGENTS + 2).collect(), threads);
        let (stepped, rows) = run(&mut master);
        assert_eq!(stepped.reason, None, "{threads} threads");
        assert_eq!(bits(&rows.observed), bits(&one.observed), "{threads} threads");
        assert_eq!(bits(&rows.completed), bits(&one.completed), "{threads} threads");
        for i in 0..AGENTS {
            let steps = journal
                .calls_of(&format!("a{i}"))
                .into_iter()
                .filter(|c| *c == "fmi2DoStep")
                .count();
            assert_eq!(steps, 40, "a{i}, {threads} threads");
        }
    }
}

#[test]
fn a_failure_on_a_worker_thread_is_reported_as_on_one_thread() {
    let failing = |threads| {
        let mut s = swarm();
        s.adapt("a17", |m| m.fail_step(5, crate::slave::mock::FailWith::Error));
        let mut master = s.master(Algorithm::GaussSeidel, (0..AGENTS + 2).collect(), threads);
        let (stepped, rows) = run(&mut master);
        (stepped.reason, bits(&rows.completed))
    };
    let one = failing(1);
    assert_eq!(
        one.0.as_deref(),
        Some("instance 'a17' returned fmi2Error from fmi2DoStep at t = 2.25 s")
    );
    assert_eq!(failing(2), one);
}
