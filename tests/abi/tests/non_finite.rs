//! The non-finite guard of the export layer (issue 6 §3): when an FMU's state or outputs
//! become NaN or infinite, `fmi2DoStep` (or the getter that would hand the value out)
//! returns `fmi2Error` and logs which variable and when; the instance keeps the last good
//! time, allows only what FMI 2.0 allows after an error, and recovers with `fmi2Reset`.
//! See `common/mod.rs` for how the libraries are loaded (build them first).

mod common;

use common::*;
use fmi2_slave::ffi::{fmi2Error, fmi2OK, fmi2Warning};

/// Steps with `drive` before each step until a step fails; returns the failing k and the
/// error message.
fn step_until_error(i: &Inst, n: usize, drive: impl Fn(&Inst)) -> (usize, String) {
    for k in 0..n {
        drive(i);
        let st = i.step(tk(k), H);
        if st >= fmi2Error {
            assert_eq!(st, fmi2Error, "{:?}: fmi2Error, not fmi2Fatal", i.kind);
            let log = i.take_log();
            let msg = log
                .iter()
                .find(|e| e.status >= fmi2Error && e.message.starts_with("fmi2DoStep: "))
                .unwrap_or_else(|| panic!("{:?}: fmi2DoStep failed without saying why: {log:#?}", i.kind))
                .message
                .clone();
            return (k, msg);
        }
        assert!(st <= fmi2Warning, "{:?} step {k}: {st}", i.kind);
    }
    panic!("{:?}: no step failed in {n} steps", i.kind);
}

/// The message names an output of the FMU and the step's time interval.
fn assert_names_output_and_time(kind: Kind, msg: &str, k: usize) {
    let name = msg
        .strip_prefix("fmi2DoStep: output ")
        .and_then(|s| s.split(' ').next())
        .unwrap_or_else(|| panic!("{kind:?}: no variable in {msg:?}"));
    assert!(
        kind.outputs().contains(&kind.vr(name)),
        "{kind:?}: {name} is not an output"
    );
    assert!(
        msg.contains(&format!("became non-finite in the step from t = {}", tk(k))),
        "{kind:?}: {msg:?} must name the time of the step"
    );
}

/// After the failure: the time stays at the start of the failed step, only the calls FMI 2.0
/// allows after an error succeed, and a reset gives a working instance.
fn assert_error_state_and_recovery(i: &Inst, k: usize) {
    let kind = i.kind;
    // the instance's time is the last communication point plus the step size it was given
    let done = if k == 0 { T0 } else { tk(k - 1) + H };
    assert_eq!(
        i.last_successful_time(),
        done,
        "{kind:?}: the failed step is not done"
    );
    assert_eq!(i.step(tk(k), H), fmi2Error, "{kind:?}: no step after the error");
    assert_eq!(i.set_real(&[kind.some_input()], &[0.0]), fmi2Error);
    assert_eq!(i.terminate(), fmi2Error);
    i.take_log();
    let (st, _) = i.get_real(&kind.reals());
    assert_eq!(st, fmi2OK, "{kind:?}: getters work in the error state");
    assert_eq!(i.reset(), fmi2OK);
    i.init();
    assert!(i.step(T0, H) <= fmi2Warning, "{kind:?}: {:?}", i.take_log());
    assert!(
        i.get_real(&kind.outputs()).1.iter().all(|x| x.is_finite()),
        "{kind:?}: finite after the reset"
    );
}

#[test]
fn uav_parameters_that_make_the_attitude_loop_blow_up_fail_do_step_naming_the_output_and_time() {
    // omega_att has no upper bound; at 1e4 rad/s, RK4 with the 1 ms internal step is unstable
    // (|R(-10)| ~ 300): from phi0 = 0.1 rad the state overflows within some 60 steps.
    let kind = Kind::Uav;
    let i = Inst::new(kind);
    assert_eq!(i.setup(T0, None), fmi2OK);
    assert_eq!(
        i.set_real(&[kind.vr("omega_att"), kind.vr("phi0")], &[1e4, 0.1]),
        fmi2OK,
        "{:?}",
        i.take_log()
    );
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    let (k, msg) = step_until_error(&i, 1000, |_| {});
    assert!((10..200).contains(&k), "k = {k}: {msg}");
    assert_names_output_and_time(kind, &msg, k);
    assert_error_state_and_recovery(&i, k);
}

#[test]
fn held_huge_inputs_drive_uav_and_ugv_to_non_finite_and_do_step_says_so() {
    for kind in [Kind::Uav, Kind::Ugv] {
        let i = Inst::initialized(kind);
        let vr = kind.vr("xi_v_x");
        // 1e300 is finite, so fmi2SetReal takes it; the observer integrates it to overflow
        let (k, msg) = step_until_error(&i, 1000, |i| assert_eq!(i.set_real(&[vr], &[1e300]), fmi2OK));
        assert!(k >= 1, "{kind:?}: the first steps are still finite: {msg}");
        assert_names_output_and_time(kind, &msg, k);
        assert_error_state_and_recovery(&i, k);
    }
}

#[test]
fn network_outputs_that_overflow_are_refused_by_the_getter_and_by_do_step() {
    let kind = Kind::Network;
    let ins = kind.inputs();
    let huge: Vec<f64> = (0..ins.len())
        .map(|j| if j % 2 == 0 { 1.7e308 } else { -1.7e308 })
        .collect();
    // the outputs have direct feedthrough: reading them after the inputs changed computes
    // them, and an overflow there is refused at the source
    let i = Inst::initialized(kind);
    assert_eq!(i.set_real(&ins, &huge), fmi2OK);
    let (st, _) = i.get_real(&kind.outputs());
    assert_eq!(st, fmi2Error, "a non-finite output must not be handed out");
    i.assert_logged(&["fmi2GetReal: output", "is not finite at t = 0.001"]);
    // and in a step
    let i = Inst::initialized(kind);
    assert_eq!(i.set_real(&ins, &huge), fmi2OK);
    assert_eq!(i.step(T0, H), fmi2Error);
    i.assert_logged(&["fmi2DoStep: output", "is not finite at t = 0.001"]);
    assert_error_state_and_recovery(&i, 0);
}

#[test]
fn a_non_finite_initial_state_is_refused_at_exit_initialization_mode() {
    for (kind, speed) in [(Kind::Uav, "vx0"), (Kind::Ugv, "speed0")] {
        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, None), fmi2OK);
        // finite, accepted, but the controller's output overflows at once
        assert_eq!(i.set_real(&[kind.vr(speed)], &[1e300]), fmi2OK);
        assert_eq!(i.enter(), fmi2OK);
        assert_eq!(i.exit(), fmi2Error, "{kind:?}");
        i.assert_logged(&["fmi2ExitInitializationMode: output", "is not finite at t = 0.001"]);
        assert_eq!(
            i.step(T0, H),
            fmi2Error,
            "{kind:?}: no step after a failed initialization"
        );
        assert_eq!(i.reset(), fmi2OK);
        i.init();
        assert!(i.step(T0, H) <= fmi2Warning);
    }
}
