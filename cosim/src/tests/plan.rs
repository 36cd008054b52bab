//! The plan as the mocks see it: which values are read and set in which call, and the
//! stages the Gauss–Seidel order is cut into.

use super::*;

/// The value references of `instance`'s calls of `call`, in order.
fn vrs_of(journal: &Journal, instance: &str, call: &str) -> Vec<Vec<u32>> {
    journal
        .calls()
        .into_iter()
        .filter(|c| c.instance == instance && c.call == call)
        .map(|c| c.vrs)
        .collect()
}

#[test]
fn a_column_read_only_for_recorded_rows_is_left_out_of_the_other_steps_reads() {
    // src: x (vr 0) feeds sink.u, y (vr 1) is only recorded; rows every 2 steps
    let mut s = System::new();
    s.grid.record_every = 2;
    let src = model(
        "src",
        vec![real("x", 0, Causality::Output), real("y", 1, Causality::Output)],
    );
    s.add("src", src, false, |m| {
        m.outputs(|v, t| {
            v.set_real(0, t);
            v.set_real(1, -t);
        })
    });
    s.add(
        "sink",
        model(
            "sink",
            vec![real("u", 0, Causality::Input), real("z", 1, Causality::Output)],
        ),
        false,
        |m| m.start_real(1, 0.0),
    );
    s.connect((0, "x"), (1, "u"));
    let journal = s.journal.clone();
    // columns src.x, src.y, sink.z: none read at every step but for the connection
    let mut master = s.master_reading(Algorithm::GaussSeidel, vec![0, 1], 1, vec![false; 3]);
    let (stepped, rows) = run(&mut master);
    assert_eq!(stepped.reason, None);
    // after initialization; the steps to t1 (not recorded), t2, t3 (not recorded), t4; the
    // final row
    let (both, x) = (vec![0, 1], vec![0]);
    assert_eq!(
        vrs_of(&journal, "src", "fmi2GetReal"),
        [&both, &x, &both, &x, &both, &both].map(Vec::clone)
    );
    // the connected input is set once a step, from its source
    assert_eq!(vrs_of(&journal, "sink", "fmi2SetReal"), vec![vec![0]; 4]);
    // every recorded row is complete
    let recorded: Vec<f64> = rows.completed.iter().map(|(t, _)| *t).collect();
    assert_eq!(recorded, [t(0), t(2), t(4)]);
    for (t, row) in &rows.completed {
        assert_eq!(row[..2], [*t, -*t]);
    }
}

#[test]
fn the_gauss_seidel_order_is_cut_into_a_stage_per_feedthrough_instance_and_runs_of_independent_ones() {
    let master = chain(|_, m| m).master(Algorithm::GaussSeidel, CHAIN_ORDER.to_vec(), 1);
    // clock and hold read nothing the other writes: one stage of two
    assert_eq!(
        master.stage_members(),
        [(false, vec![GAIN]), (true, vec![CLOCK, HOLD])]
    );
    let master = chain(|_, m| m).master(Algorithm::GaussSeidel, vec![CLOCK, HOLD, GAIN], 1);
    assert_eq!(
        master.stage_members(),
        [(true, vec![CLOCK, HOLD]), (false, vec![GAIN])]
    );
}

#[test]
fn a_model_instantiable_once_per_process_refuses_a_second_mock_instance() {
    let mut s = System::new();
    let mut md = (*model("solo", vec![real("y", 0, Causality::Output)])).clone();
    if let Some(cs) = md.co_simulation.as_mut() {
        cs.can_be_instantiated_only_once_per_process = true;
    }
    let md = Arc::new(md);
    s.add("a", md.clone(), false, |m| m);
    s.add("b", md, false, |m| m);
    // both instances of one model
    s.instances[1].1 = 0;
    let wiring = Wiring {
        grid: s.grid,
        connections: Vec::new(),
        starts: vec![Vec::new(); 2],
        record: Vec::new(),
        order: vec![0, 1],
        feedthrough: vec![false; 2],
        algorithm: Algorithm::GaussSeidel,
    };
    let e = Master::with_slaves(SlaveSpec {
        models: s.models.clone(),
        instances: s.instances,
        slaves: s.slaves,
        wiring: &wiring,
        columns: Vec::new(),
        every_step: Vec::new(),
        names: ColumnNames::Qualified,
        external: Vec::new(),
        threads: 1,
    })
    .err()
    .expect("refused");
    assert_eq!(
        e.to_string(),
        "model 'solo' declares canBeInstantiatedOnlyOncePerProcess=\"true\", but the scenario \
         instantiates it 2 times (a, b); use one instance of it"
    );
}
