//! The C ABI of `libcontainer.so`, the container FMU (`orchestrator export-fmu`: the whole
//! paper scenario as one FMI 2.0 co-simulation FMU), driven like the agents in `abi.rs`:
//! instantiated on the resources of an archive exported and unpacked once per test process
//! (`common::container_fmu`), with short runs (a stop time of 0.05 s or a few dozen steps) so
//! that the suite and its valgrind run stay fast. The generic tests of `abi.rs` (NULL
//! component, calls in the wrong state, NULL arrays, bad instantiate arguments, state
//! round trips, damaged states, interleaved instances, ...) run on the container too
//! (`Kind::EVERY`); these are the container's own: its resources, its communication step
//! (a whole multiple of the inner step, 1 ms), its stop time, its parameters and its state
//! (the inner FMUs' states together).

mod common;

use std::ptr;

use common::*;
use fmi2_slave::ffi::{fmi2Error, fmi2FMUstate, fmi2OK, fmi2Warning};

const C: Kind = Kind::Container;
/// The container's default communication step: ten inner steps.
const H10: f64 = 0.01;

/// Instantiated, `params` set, set up from T0 with `stop` and initialized.
fn container(params: &[(&str, f64)], stop: Option<f64>) -> Inst {
    let i = Inst::new(C);
    assert_eq!(i.setup(T0, stop), fmi2OK, "{:?}", i.take_log());
    for (name, x) in params {
        assert_eq!(
            i.set_real(&[C.vr(name)], &[*x]),
            fmi2OK,
            "{name}: {:?}",
            i.take_log()
        );
    }
    assert_eq!(i.enter(), fmi2OK, "{:?}", i.take_log());
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    i
}

/// `n` steps of `h` from `t0`; the bits of every output after each.
fn outputs(i: &Inst, t0: f64, h: f64, n: usize) -> Vec<Vec<u64>> {
    (0..n)
        .map(|k| {
            let st = i.step(t0 + k as f64 * h, h);
            assert!(st <= fmi2Warning, "step {k}: {st} {:?}", i.take_log());
            i.bits(&C.outputs())
        })
        .collect()
}

/// The first error message logged since the last take that contains all of `needles`.
fn logged_error(log: &[LogEntry], needles: &[&str]) -> bool {
    log.iter()
        .any(|e| e.status >= fmi2Error && needles.iter().all(|n| e.message.contains(n)))
}

#[test]
fn exported_archive_carries_this_builds_library_and_its_model_description() {
    let fmu = container_fmu();
    let packed = std::fs::read(fmu.dir.join("binaries/linux64/container.so")).expect("the archive's binary");
    let built =
        std::fs::read(lib_dir().expect("libraries").join("libcontainer.so")).expect("libcontainer.so");
    assert!(
        packed == built,
        "binaries/linux64/container.so is not this build's libcontainer.so"
    );
    assert_eq!(
        fmu.xml,
        C.desc().to_xml(),
        "modelDescription.xml is describe(container.toml)"
    );
    assert!(
        C.outputs().len() > 50 && C.inputs().is_empty(),
        "the paper's container: many outputs, no inputs"
    );
}

#[test]
fn the_archives_own_binary_instantiates_and_steps_like_the_built_library() {
    static PACKED: std::sync::OnceLock<Api> = std::sync::OnceLock::new();
    let api = PACKED.get_or_init(|| {
        Api::load(&container_fmu().dir.join("binaries/linux64/container.so")).expect("loading container.so")
    });
    let packed = Inst::try_new_on(api, C, &Opts::default()).unwrap_or_else(|log| panic!("{log:#?}"));
    packed.init_with(Some(0.05));
    let built = container(&[], Some(0.05));
    let a = outputs(&packed, T0, H10, 4);
    assert!(
        a == outputs(&built, T0, H10, 4),
        "the archive's binary and libcontainer.so differ"
    );
}

#[test]
fn instantiate_without_or_with_broken_resources_returns_null_and_logs_why() {
    let fail = |uri: Option<String>, needles: &[&str]| {
        let o = Opts {
            resource_uri: Some(uri.clone()),
            ..Opts::default()
        };
        match Inst::try_new(C, &o) {
            Ok(_) => panic!("{uri:?}: fmi2Instantiate must return NULL"),
            Err(log) => assert!(
                logged_error(&log, needles),
                "{uri:?}: expected {needles:?} in {log:#?}"
            ),
        }
    };
    fail(None, &["fmi2Instantiate", "resources folder", "container.toml"]);
    let dir = tempfile::Builder::new()
        .prefix("abi container res ")
        .tempdir()
        .expect("a folder");
    let uri = format!("file://{}", percent_encode(dir.path()));
    fail(
        Some(uri.clone()),
        &["fmi2Instantiate", "cannot read", "container.toml"],
    );
    fail(
        Some(format!("file://{}", percent_encode(&dir.path().join("nowhere")))),
        &["fmi2Instantiate"],
    );
    let spec = dir.path().join("container.toml");
    std::fs::write(&spec, "model_name = 3\n[[garbage").expect("writing");
    fail(
        Some(uri.clone()),
        &["fmi2Instantiate", "container.toml", "re-export"],
    );
    std::fs::copy(container_fmu().resources.join("container.toml"), &spec).expect("copying");
    fail(Some(uri.clone()), &["fmi2Instantiate", "system.ssp", "missing"]);

    // A system.ssp that is not an SSP: the instance exists, initialization fails and says why.
    std::fs::write(dir.path().join("system.ssp"), b"PK\x03\x04 not a zip").expect("writing");
    let o = Opts {
        resource_uri: Some(Some(uri)),
        ..Opts::default()
    };
    let i = Inst::try_new(C, &o).unwrap_or_else(|log| panic!("{log:#?}"));
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    assert_eq!(i.enter(), fmi2OK);
    assert_eq!(i.exit(), fmi2Error, "a garbage system.ssp cannot initialize");
    i.assert_logged(&["fmi2ExitInitializationMode", "system.ssp"]);
    assert_eq!(i.step(T0, H), fmi2Error);
}

#[test]
fn a_communication_step_not_a_multiple_of_1_ms_is_an_error_naming_the_inner_step() {
    for h in [0.0015, 0.0005, 0.0109, 1e-9] {
        let i = container(&[], Some(0.05));
        assert_eq!(i.step(T0, h), fmi2Error, "h = {h}");
        i.assert_logged(&["fmi2DoStep", "not a whole multiple of the inner step 0.001 s"]);
        assert_eq!(i.last_successful_time(), T0, "h = {h}: no time passed");
        // the error state: no step, and fmi2Reset recovers
        assert_eq!(i.step(T0, H), fmi2Error);
        assert_eq!(i.reset(), fmi2OK, "{:?}", i.take_log());
        i.init_with(Some(0.05));
        assert!(i.step(T0, H) <= fmi2Warning, "{:?}", i.take_log());
    }
}

#[test]
fn a_step_of_ten_inner_steps_equals_ten_steps_of_one() {
    let coarse = container(&[], Some(0.05));
    let fine = container(&[], Some(0.05));
    let a = outputs(&coarse, T0, H10, 3);
    let b = outputs(&fine, T0, H, 30);
    let every_tenth: Vec<Vec<u64>> = b.into_iter().skip(9).step_by(10).collect();
    assert!(a == every_tenth, "the outputs at 0.011, 0.021, 0.031 s differ");
    assert_ne!(a[0], a[2], "the outputs move");
}

#[test]
fn stepping_past_the_stop_time_is_an_error_and_keeps_the_last_good_outputs() {
    let i = container(&[], Some(0.05));
    // 0.001 + 4 x 0.01 = 0.041; a fifth step of 0.01 would end at 0.051 > 0.05
    let rows = outputs(&i, T0, H10, 4);
    assert_eq!(i.step(T0 + 4.0 * H10, H10), fmi2Error);
    i.assert_logged(&["fmi2DoStep", "past the stop time"]);
    assert_eq!(&i.bits(&C.outputs()), rows.last().unwrap());
    assert_eq!(i.last_successful_time(), T0 + 4.0 * H10);

    // up to the stop time exactly is fine
    let j = container(&[], Some(0.05));
    outputs(&j, T0, H, 49);
    assert_eq!(j.step(tk(49), H), fmi2Error, "0.05 + 0.001 is past 0.05");
    j.assert_logged(&["fmi2DoStep", "past the stop time"]);
}

#[test]
fn reset_then_reinitializing_gives_the_same_outputs_bit_for_bit() {
    let params = [("leader_z", 1.5), ("fault1_amplitude", 0.25)];
    let i = container(&params, Some(0.05));
    let first = outputs(&i, T0, H10, 4);
    assert_eq!(i.reset(), fmi2OK, "{:?}", i.take_log());
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    for (name, x) in params {
        assert_eq!(i.set_real(&[C.vr(name)], &[x]), fmi2OK);
    }
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    assert!(first == outputs(&i, T0, H10, 4), "the re-initialized run differs");

    // and a reset brings back the start values: it runs like a fresh default instance
    assert_eq!(i.terminate(), fmi2OK);
    assert_eq!(i.reset(), fmi2OK);
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    assert_eq!(i.enter(), fmi2OK);
    assert_eq!(
        i.real(C.vr("leader_z")).to_bits(),
        container(&[], None).real(C.vr("leader_z")).to_bits()
    );
    assert!(i.exit() <= fmi2Warning);
    let default = outputs(&container(&[], Some(0.05)), T0, H10, 4);
    assert!(
        default == outputs(&i, T0, H10, 4),
        "a reset instance runs like a fresh one"
    );
    assert_ne!(
        default, first,
        "the parameters must change the run for the test to mean anything"
    );
}

#[test]
fn fmu_state_get_set_replays_the_inner_fmus_and_the_reductions_bit_for_bit() {
    let i = container(&[("leader_z", 2.0)], Some(0.1));
    outputs(&i, T0, H10, 2);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(i.get_state(&mut s), fmi2OK);
    let t1 = i.last_successful_time();
    let first = outputs(&i, t1, H10, 5);
    for _ in 0..2 {
        assert_eq!(i.set_state(s), fmi2OK, "{:?}", i.take_log());
        assert_eq!(i.last_successful_time(), t1);
        assert!(first == outputs(&i, t1, H10, 5), "the replay differs");
    }
    // the claims reduce every inner step since the start: restored with the state
    let claims = [C.vr("observer_max_ratio"), C.vr("vppb_violations")];
    assert_eq!(i.set_state(s), fmi2OK);
    let (_, at_t1) = i.get_real(&claims);
    assert!(at_t1.iter().all(|x| x.is_finite()));
    assert_eq!(i.free_state(&mut s), fmi2OK);
    assert!(s.is_null());
}

#[test]
fn a_serialized_state_replays_bit_for_bit_in_a_fresh_uninitialized_instance() {
    let i = container(&[("leader_z", 2.0), ("fault1_start", 0.02)], Some(0.1));
    outputs(&i, T0, H10, 3);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(i.get_state(&mut s), fmi2OK);
    let bytes = i.serialize(s);
    let t1 = i.last_successful_time();
    let expected = outputs(&i, t1, H10, 4);
    assert_eq!(i.free_state(&mut s), fmi2OK);

    // only instantiated: no fmi2SetupExperiment, no initialization, other parameters
    let fresh = Inst::new(C);
    let mut f: fmi2FMUstate = ptr::null_mut();
    assert_eq!(
        fresh.deserialize(&bytes, &mut f),
        fmi2OK,
        "{:?}",
        fresh.take_log()
    );
    assert_eq!(fresh.set_state(f), fmi2OK, "{:?}", fresh.take_log());
    assert_eq!(fresh.last_successful_time(), t1);
    assert_eq!(
        fresh.real(C.vr("leader_z")),
        2.0,
        "the parameters travel with the state"
    );
    assert!(
        expected == outputs(&fresh, t1, H10, 4),
        "the replay in a fresh instance differs"
    );
    // the fresh instance serializes what it was given back, after the same steps
    assert_eq!(fresh.set_state(f), fmi2OK);
    assert_eq!(fresh.serialize(f), bytes, "the state round-trips byte for byte");
    assert_eq!(fresh.free_state(&mut f), fmi2OK);

    // and into an initialized instance with other parameters and another stop time
    let other = container(&[("leader_z", 7.0)], Some(0.3));
    outputs(&other, T0, H10, 1);
    let mut o: fmi2FMUstate = ptr::null_mut();
    assert_eq!(other.deserialize(&bytes, &mut o), fmi2OK);
    assert_eq!(other.set_state(o), fmi2OK, "{:?}", other.take_log());
    assert!(
        expected == outputs(&other, t1, H10, 4),
        "the replay in a used instance differs"
    );
    // the state's stop time came with it
    assert_eq!(other.step(T0 + 7.0 * H10, 0.04), fmi2Error);
    other.assert_logged(&["past the stop time"]);
    assert_eq!(other.free_state(&mut o), fmi2OK);
}

#[test]
fn a_corrupted_or_truncated_container_state_is_refused_and_logged() {
    let i = container(&[], Some(0.05));
    outputs(&i, T0, H10, 1);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(i.get_state(&mut s), fmi2OK);
    let bytes = i.serialize(s);
    assert_eq!(i.free_state(&mut s), fmi2OK);
    let j = Inst::new(C);
    for bad in [
        bytes[..bytes.len() / 2].to_vec(),
        bytes[..bytes.len() - 1].to_vec(),
        vec![0xa5; bytes.len()],
        {
            let mut b = bytes.clone();
            b[0] ^= 0xff;
            b
        },
    ] {
        let mut t: fmi2FMUstate = ptr::null_mut();
        assert_eq!(j.deserialize(&bad, &mut t), fmi2Error);
        assert!(t.is_null(), "no state made from a bad buffer");
        j.assert_logged(&["fmi2DeSerializeFMUstate"]);
    }
    // a UAV's state is not a container's
    let uav = Inst::initialized(Kind::Uav);
    let mut u: fmi2FMUstate = ptr::null_mut();
    assert_eq!(uav.get_state(&mut u), fmi2OK);
    let foreign = uav.serialize(u);
    let mut t: fmi2FMUstate = ptr::null_mut();
    assert_eq!(j.deserialize(&foreign, &mut t), fmi2Error);
    j.assert_logged(&["fmi2DeSerializeFMUstate"]);
    assert_eq!(uav.free_state(&mut u), fmi2OK);
}

#[test]
fn parameters_reject_non_finite_out_of_range_and_mistyped_values_and_keep_theirs() {
    let i = Inst::new(C);
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    let z = C.vr("leader_z");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(i.set_real(&[z], &[bad]), fmi2Error, "leader_z = {bad}");
        i.assert_logged(&["fmi2SetReal", "leader_z"]);
        assert_eq!(i.reset(), fmi2OK);
    }
    let law = C.vr("law");
    assert_eq!(
        i.set_integer(&[law], &[3]),
        fmi2Error,
        "law = 3 is above its max 2"
    );
    i.assert_logged(&["fmi2SetInteger", "law"]);
    assert_eq!(i.reset(), fmi2OK);
    assert_eq!(i.set_real(&[law], &[1.0]), fmi2Error, "law is an Integer");
    i.assert_logged(&["fmi2SetReal", "is a Integer, not a Real"]);
    assert_eq!(i.reset(), fmi2OK);
    assert_eq!(i.set_real(&[z, 1_000_000], &[4.0, 1.0]), fmi2Error);
    i.assert_logged(&["fmi2SetReal", "unknown value reference 1000000"]);
    assert_eq!(i.reset(), fmi2OK);
    assert_eq!(i.set_real(&[C.some_output()], &[1.0]), fmi2Error, "an output");
    i.assert_logged(&["fmi2SetReal"]);
    assert_eq!(i.reset(), fmi2OK);
    // none of the refused values stuck: the run is the default one
    i.init_with(Some(0.05));
    assert_eq!(i.real(z).to_bits(), container(&[], None).real(z).to_bits());
    let default = outputs(&container(&[], Some(0.05)), T0, H10, 2);
    assert!(default == outputs(&i, T0, H10, 2));
    // and after initialization a fixed parameter cannot change
    assert_eq!(i.set_real(&[z], &[4.0]), fmi2Error);
    i.assert_logged(&["fmi2SetReal", "leader_z"]);
}

#[test]
fn an_inner_fmu_refusing_a_parameter_fails_initialization_with_its_message() {
    // fault1_end before fault1_start: each is finite, but the network refuses the window
    // when it initializes, and the container's fmi2ExitInitializationMode passes it on
    let i = Inst::new(C);
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    assert_eq!(i.set_real(&[C.vr("fault1_end")], &[1.0]), fmi2OK);
    assert_eq!(i.enter(), fmi2OK);
    assert_eq!(i.exit(), fmi2Error);
    i.assert_logged(&[
        "fmi2ExitInitializationMode",
        "fault1_start = 10 must be before fault1_end = 1",
    ]);
    assert_eq!(i.step(T0, H), fmi2Error, "no step after a failed initialization");
    assert_eq!(i.reset(), fmi2OK, "{:?}", i.take_log());
    i.init_with(Some(0.05));
    assert!(i.step(T0, H) <= fmi2Warning, "{:?}", i.take_log());
}

/// Initialized with `threads` = `n`, set up to 0.05 s.
fn with_threads(n: i32) -> Inst {
    let i = Inst::new(C);
    assert_eq!(i.setup(T0, Some(0.05)), fmi2OK);
    assert_eq!(
        i.set_integer(&[C.vr("threads")], &[n]),
        fmi2OK,
        "{:?}",
        i.take_log()
    );
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "threads = {n}: {:?}", i.take_log());
    i
}

#[test]
fn two_worker_threads_give_the_same_outputs_as_one() {
    let one = container(&[], Some(0.05));
    let two = with_threads(2);
    assert!(outputs(&one, T0, H10, 3) == outputs(&two, T0, H10, 3));
}

#[test]
fn a_huge_threads_count_initializes_promptly_and_runs_like_one_thread() {
    // threads has min 1 and no max: i32::MAX used to start rayon's 65535 workers (the call
    // ran for minutes); the workers are capped at the inner instances (10)
    let started = std::time::Instant::now();
    let huge = with_threads(i32::MAX);
    assert!(
        started.elapsed().as_secs() < 20,
        "threads = i32::MAX took {:?} to initialize",
        started.elapsed()
    );
    let one = container(&[], Some(0.05));
    assert!(outputs(&one, T0, H10, 2) == outputs(&huge, T0, H10, 2));
}

#[test]
fn freeing_containers_with_states_allocated_in_any_mode_is_clean() {
    // valgrind (scripts/valgrind.sh) reports what these leave behind
    let i = container(&[], Some(0.05));
    outputs(&i, T0, H10, 1);
    let mut states = [ptr::null_mut(); 3];
    for s in &mut states {
        assert_eq!(i.get_state(s), fmi2OK);
    }
    let bytes = i.serialize(states[1]);
    drop(i);
    let j = Inst::new(C);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(
        j.get_state(&mut s),
        fmi2OK,
        "a state of an instance not initialized"
    );
    let mut t: fmi2FMUstate = ptr::null_mut();
    assert_eq!(j.deserialize(&bytes, &mut t), fmi2OK);
    drop(j);
    let k = container(&[], Some(0.05));
    assert_eq!(k.terminate(), fmi2OK);
    let mut u: fmi2FMUstate = ptr::null_mut();
    assert_eq!(k.get_state(&mut u), fmi2OK);
    drop(k);
}
