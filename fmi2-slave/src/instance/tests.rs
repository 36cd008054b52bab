//! The FMI 2.0 co-simulation state machine (§4.2.4) of [`Instance`], its checks on values,
//! its log queue and its state snapshots, on the tiny test model.

use super::*;
use crate::tests::{vr, Tiny};

type Inst = Instance<Tiny>;

fn vr32(v: usize) -> u32 {
    v as u32
}

fn fresh(logging_on: bool) -> Inst {
    let (model, st, desc) = Tiny::instantiate(None).unwrap();
    Instance::new(model, st, desc, logging_on)
}

/// Set up at t0 = 1 with stop time 10, in initialization mode.
fn in_init() -> Inst {
    let mut i = fresh(true);
    assert_eq!(i.setup_experiment(None, 1.0, Some(10.0)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    i
}

/// Initialized at t0 = 1 (stop time 10), in stepComplete.
fn stepping() -> Inst {
    let mut i = in_init();
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::StepComplete);
    i
}

fn real(i: &mut Inst, v: usize) -> f64 {
    let mut out = [f64::NAN];
    assert_eq!(i.get_real(&[vr32(v)], &mut out), Status::Ok, "{:?}", i.log);
    out[0]
}

fn messages(i: &mut Inst) -> Vec<String> {
    i.drain_log().into_iter().map(|m| m.message).collect()
}

/// The call failed with an error naming `func` and containing `text`, and the instance is
/// now in the error state.
fn assert_refused(i: &mut Inst, st: Status, func: &str, text: &str) {
    assert_eq!(st, Status::Error);
    assert_eq!(i.cur.state, FsmState::Error);
    let msgs = messages(i);
    assert!(
        msgs.iter()
            .any(|m| m.starts_with(&format!("{func}: ")) && m.contains(text)),
        "expected {func}: …{text}… in {msgs:?}"
    );
}

// ---------------------------------------------------------------------------------------
// Allowed sequences.

#[test]
fn fresh_instance_is_instantiated_at_time_zero_with_start_values() {
    let i = fresh(false);
    assert_eq!(i.cur.state, FsmState::Instantiated);
    assert_eq!(i.cur.time, 0.0);
    assert_eq!(i.cur.values, crate::tests::tiny_vars().start_values());
}

#[test]
fn setup_initialize_step_terminate_passes_through_every_state() {
    let mut i = fresh(false);
    assert_eq!(i.setup_experiment(Some(1e-6), 1.0, Some(2.0)), Status::Ok);
    assert_eq!(i.cur.state, FsmState::Instantiated);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::InitializationMode);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::StepComplete);
    assert_eq!(i.do_step(1.0, 0.5), Status::Ok);
    assert_eq!(i.cur.state, FsmState::StepComplete);
    assert_eq!(i.cur.time, 1.5);
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::Terminated);
    assert_eq!(real(&mut i, vr::X), 0.0, "outputs stay readable after terminate");
}

#[test]
fn parameters_and_inputs_are_settable_before_initialization_and_used_by_it() {
    let mut i = fresh(false);
    assert_eq!(
        i.set_real(&[vr32(vr::GAIN), vr32(vr::U)], &[3.0, 2.0]),
        Status::Ok
    );
    assert_eq!(i.set_integer(&[vr32(vr::N)], &[5]), Status::Ok);
    assert_eq!(i.set_string(&[vr32(vr::LABEL)], &["other".into()]), Status::Ok);
    assert_eq!(i.set_boolean(&[vr32(vr::ENABLED)], &[false]), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(real(&mut i, vr::Y), 6.0, "k·gain·u + x = 1·3·2 + 0");
    assert_eq!(real(&mut i, vr::GAIN2), 6.0);
    let mut n = [0];
    assert_eq!(i.get_integer(&[vr32(vr::N)], &mut n), Status::Ok);
    assert_eq!(n, [5]);
    let mut s = Vec::new();
    assert_eq!(i.get_string(&[vr32(vr::LABEL)], &mut s), Status::Ok);
    assert_eq!(s, ["other"]);
    let mut b = [true];
    assert_eq!(i.get_boolean(&[vr32(vr::ENABLED)], &mut b), Status::Ok);
    assert_eq!(b, [false]);
}

#[test]
fn outputs_are_readable_and_current_in_initialization_mode() {
    let mut i = in_init();
    assert_eq!(real(&mut i, vr::Y), 0.0);
    assert_eq!(i.set_real(&[vr32(vr::U)], &[4.0]), Status::Ok);
    assert_eq!(real(&mut i, vr::Y), 8.0, "recomputed after the input changed");
    assert_eq!(i.cur.state, FsmState::InitializationMode);
}

#[test]
fn inputs_and_tunable_parameters_are_settable_while_stepping() {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[1.0]), Status::Ok);
    assert_eq!(
        real(&mut i, vr::Y),
        2.0,
        "direct feedthrough seen before the next step"
    );
    assert_eq!(i.set_real(&[vr32(vr::K)], &[3.0]), Status::Ok);
    assert_eq!(real(&mut i, vr::Y), 6.0);
    assert_eq!(i.set_boolean(&[vr32(vr::ENABLED)], &[false]), Status::Ok);
}

#[test]
fn do_step_integrates_the_inputs_held_over_the_step() {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[2.0]), Status::Ok);
    assert_eq!(i.do_step(1.0, 0.25), Status::Ok);
    assert_eq!(real(&mut i, vr::X), 1.5, "x += n·u·h = 3·2·0.25");
    let mut steps = [0];
    assert_eq!(i.get_integer(&[vr32(vr::STEPS)], &mut steps), Status::Ok);
    assert_eq!(steps, [1]);
}

#[test]
fn steps_at_t0_plus_k_h_are_accepted_for_many_steps() {
    let mut i = stepping();
    let (t0, h) = (1.0, 0.001);
    for k in 0..5000 {
        let t = t0 + k as f64 * h;
        assert_eq!(i.do_step(t, h), Status::Ok, "k = {k}: {:?}", i.log);
    }
    assert!((i.cur.time - (t0 + 5000.0 * h)).abs() < 1e-12);
    assert_eq!(i.last_successful_time(), i.cur.time);
}

#[test]
fn step_ending_exactly_at_the_stop_time_is_accepted() {
    let mut i = stepping();
    assert_eq!(i.do_step(1.0, 9.0), Status::Ok);
    assert_eq!(i.cur.time, 10.0);
}

#[test]
fn enter_initialization_without_setup_experiment_warns_and_starts_at_zero() {
    let mut i = fresh(true);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::InitializationMode);
    assert_eq!(i.cur.time, 0.0);
    let log = i.drain_log();
    assert!(log.iter().any(|m| m.status == Status::Warning
        && m.category == "logStatusWarning"
        && m.message.contains("fmi2SetupExperiment was not called")));
}

#[test]
fn reset_restores_start_values_time_and_the_instantiated_state() {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[2.0]), Status::Ok);
    assert_eq!(i.do_step(1.0, 1.0), Status::Ok);
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::Instantiated);
    assert_eq!(i.cur.time, 0.0);
    assert_eq!(i.cur.values, crate::tests::tiny_vars().start_values());
    assert_eq!(i.cur.model, Tiny { x: 0.0, steps: 0 });
    // and the instance can be used again from the start
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.do_step(0.0, 1.0), Status::Ok);
}

#[test]
fn reset_leaves_the_error_state() {
    let mut i = stepping();
    let st = i.do_step(5.0, 1.0);
    assert_refused(&mut i, st, "fmi2DoStep", "does not match");
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.cur.state, FsmState::Instantiated);
}

// ---------------------------------------------------------------------------------------
// Refused sequences: each is an error, logged, and leaves the instance in the error state.

#[test]
fn get_real_before_initialization_mode_is_refused() {
    let mut i = fresh(false);
    let st = i.get_real(&[vr32(vr::Y)], &mut [0.0]);
    assert_refused(&mut i, st, "fmi2GetReal", "illegal call in state Instantiated");
}

#[test]
fn do_step_before_initialization_is_refused() {
    let mut i = fresh(false);
    let st = i.do_step(0.0, 0.1);
    assert_refused(&mut i, st, "fmi2DoStep", "illegal call in state Instantiated");
    let mut i = in_init();
    let st = i.do_step(1.0, 0.1);
    assert_refused(
        &mut i,
        st,
        "fmi2DoStep",
        "illegal call in state InitializationMode",
    );
}

#[test]
fn setup_experiment_after_entering_initialization_is_refused() {
    let mut i = in_init();
    let st = i.setup_experiment(None, 0.0, None);
    assert_refused(
        &mut i,
        st,
        "fmi2SetupExperiment",
        "illegal call in state InitializationMode",
    );
}

#[test]
fn entering_initialization_twice_is_refused() {
    let mut i = in_init();
    let st = i.enter_initialization_mode();
    assert_refused(&mut i, st, "fmi2EnterInitializationMode", "illegal call");
}

#[test]
fn exit_initialization_without_entering_it_is_refused() {
    let mut i = fresh(false);
    let st = i.exit_initialization_mode();
    assert_refused(
        &mut i,
        st,
        "fmi2ExitInitializationMode",
        "illegal call in state Instantiated",
    );
}

#[test]
fn terminate_outside_step_complete_is_refused() {
    let mut i = in_init();
    let st = i.terminate();
    assert_refused(
        &mut i,
        st,
        "fmi2Terminate",
        "illegal call in state InitializationMode",
    );
    let mut i = stepping();
    assert_eq!(i.terminate(), Status::Ok);
    let st = i.terminate();
    assert_refused(&mut i, st, "fmi2Terminate", "illegal call in state Terminated");
}

#[test]
fn set_after_terminate_is_refused() {
    let mut i = stepping();
    assert_eq!(i.terminate(), Status::Ok);
    let st = i.set_real(&[vr32(vr::U)], &[1.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "illegal call in state Terminated");
}

#[test]
fn do_step_after_terminate_is_refused() {
    let mut i = stepping();
    assert_eq!(i.terminate(), Status::Ok);
    let st = i.do_step(1.0, 0.1);
    assert_refused(&mut i, st, "fmi2DoStep", "illegal call in state Terminated");
}

#[test]
fn fixed_parameter_set_after_initialization_is_refused() {
    let mut i = stepping();
    let st = i.set_real(&[vr32(vr::GAIN)], &[1.0]);
    assert_refused(
        &mut i,
        st,
        "fmi2SetReal",
        "gain (causality parameter, variability fixed) cannot be set",
    );
    let mut i = stepping();
    let st = i.set_integer(&[vr32(vr::N)], &[2]);
    assert_refused(&mut i, st, "fmi2SetInteger", "n (causality parameter");
    let mut i = stepping();
    let st = i.set_string(&[vr32(vr::LABEL)], &["x".into()]);
    assert_refused(&mut i, st, "fmi2SetString", "label (causality parameter");
}

#[test]
fn calculated_outputs_locals_and_calculated_parameters_cannot_be_set() {
    for v in [vr::X, vr::Y, vr::GAIN2, vr::SCRATCH] {
        let mut i = fresh(false);
        let st = i.set_real(&[vr32(v)], &[1.0]);
        assert_refused(&mut i, st, "fmi2SetReal", "cannot be set in state Instantiated");
    }
    let mut i = fresh(false);
    let st = i.set_integer(&[vr32(vr::STEPS)], &[1]);
    assert_refused(&mut i, st, "fmi2SetInteger", "steps (causality output");
}

#[test]
fn unknown_value_reference_is_refused_naming_it() {
    let mut i = stepping();
    let st = i.get_real(&[99], &mut [0.0]);
    assert_refused(
        &mut i,
        st,
        "fmi2GetReal",
        "unknown value reference 99 (the model has 11 variables)",
    );
    let mut i = stepping();
    let st = i.set_real(&[vr32(vr::U), 11], &[1.0, 1.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "unknown value reference 11");
    assert_eq!(
        i.cur.values.real[vr::U],
        0.0,
        "nothing of a refused call is written"
    );
}

#[test]
fn value_reference_of_another_type_is_refused() {
    let mut i = stepping();
    let st = i.get_integer(&[vr32(vr::X)], &mut [0]);
    assert_refused(
        &mut i,
        st,
        "fmi2GetInteger",
        "value reference 6 (x) is a Real, not a Integer",
    );
    let mut i = stepping();
    let st = i.set_real(&[vr32(vr::ENABLED)], &[1.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "(enabled) is a Boolean, not a Real");
    let mut i = stepping();
    let st = i.set_boolean(&[vr32(vr::U)], &[true]);
    assert_refused(&mut i, st, "fmi2SetBoolean", "(u) is a Real, not a Boolean");
    let mut i = stepping();
    let mut s = Vec::new();
    let st = i.get_string(&[vr32(vr::N)], &mut s);
    assert_refused(&mut i, st, "fmi2GetString", "(n) is a Integer, not a String");
}

#[test]
fn non_finite_real_is_refused_and_nothing_of_the_call_is_written() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut i = stepping();
        let st = i.set_real(&[vr32(vr::U), vr32(vr::K)], &[1.0, bad]);
        assert_refused(&mut i, st, "fmi2SetReal", &format!("k = {bad} is not finite"));
        assert_eq!(i.cur.values.real[vr::U], 0.0, "u was not written either");
    }
}

#[test]
fn a_call_mixing_unbounded_and_bounded_reals_checks_every_value_and_writes_all_or_none() {
    // The bounded gain takes the call off the fast path (flags of unbounded Reals): the
    // full check must still refuse a non-finite unbounded value and an out-of-range bounded
    // one, write nothing of a refused call, and write everything of an accepted one.
    let mut i = fresh(false);
    let st = i.set_real(&[vr32(vr::U), vr32(vr::GAIN)], &[f64::NAN, 5.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "u = NaN is not finite");
    assert_eq!(i.cur.values.real[vr::GAIN], 2.0, "the gain was not written");
    let mut i = fresh(false);
    let st = i.set_real(&[vr32(vr::U), vr32(vr::GAIN)], &[1.0, 11.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "gain = 11 is outside [0, 10]");
    assert_eq!(i.cur.values.real[vr::U], 0.0, "u was not written");
    let mut i = fresh(false);
    assert_eq!(
        i.set_real(&[vr32(vr::U), vr32(vr::GAIN)], &[-3.0, 10.0]),
        Status::Ok
    );
    assert_eq!(
        (i.cur.values.real[vr::U], i.cur.values.real[vr::GAIN]),
        (-3.0, 10.0)
    );
}

#[test]
fn real_outside_its_bounds_is_refused() {
    let mut i = fresh(false);
    let st = i.set_real(&[vr32(vr::GAIN)], &[10.5]);
    assert_refused(&mut i, st, "fmi2SetReal", "gain = 10.5 is outside [0, 10]");
    let mut i = fresh(false);
    assert_eq!(
        i.set_real(&[vr32(vr::GAIN)], &[10.0]),
        Status::Ok,
        "the bounds are inclusive"
    );
}

#[test]
fn integer_below_its_minimum_is_refused() {
    let mut i = fresh(false);
    let st = i.set_integer(&[vr32(vr::N)], &[0]);
    assert_refused(
        &mut i,
        st,
        "fmi2SetInteger",
        "n = 0 is out of range: it takes integers of at least 1 (rate multiplier)",
    );
    assert_eq!(i.cur.values.int[vr::N], 3);
}

#[test]
fn setup_experiment_with_a_stop_before_the_start_or_non_finite_times_is_refused() {
    let mut i = fresh(false);
    let st = i.setup_experiment(None, 2.0, Some(1.0));
    assert_refused(&mut i, st, "fmi2SetupExperiment", "not before startTime 2");
    let mut i = fresh(false);
    let st = i.setup_experiment(None, f64::NAN, None);
    assert_refused(&mut i, st, "fmi2SetupExperiment", "startTime NaN is not finite");
    let mut i = fresh(false);
    let st = i.setup_experiment(None, 0.0, Some(f64::INFINITY));
    assert_refused(&mut i, st, "fmi2SetupExperiment", "must be finite");
}

#[test]
fn do_step_at_another_communication_point_than_the_instance_time_is_refused() {
    let mut i = stepping();
    let st = i.do_step(1.5, 0.1);
    assert_refused(
        &mut i,
        st,
        "fmi2DoStep",
        "currentCommunicationPoint 1.5 does not match the instance time 1",
    );
}

#[test]
fn do_step_with_a_non_positive_or_non_finite_step_size_is_refused() {
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let mut i = stepping();
        let st = i.do_step(1.0, h);
        assert_refused(&mut i, st, "fmi2DoStep", "must be finite and > 0");
        assert_eq!(i.cur.time, 1.0);
    }
}

#[test]
fn do_step_past_the_stop_time_is_refused() {
    let mut i = stepping();
    let st = i.do_step(1.0, 9.5);
    assert_refused(
        &mut i,
        st,
        "fmi2DoStep",
        "step to 10.5 goes past the stop time 10",
    );
    assert_eq!(i.cur.time, 1.0, "time unchanged");
}

#[test]
fn error_state_allows_getters_state_calls_and_reset_but_not_steps_or_sets() {
    let mut i = stepping();
    let st = i.do_step(3.0, 1.0);
    assert_refused(&mut i, st, "fmi2DoStep", "does not match");
    assert_eq!(real(&mut i, vr::X), 0.0, "getters are allowed in the error state");
    assert!(i.check_state_call("fmi2GetFMUstate").is_ok());
    assert!(i.check_status_call("fmi2GetRealStatus").is_ok());
    let st = i.do_step(1.0, 1.0);
    assert_refused(&mut i, st, "fmi2DoStep", "illegal call in state Error");
    let st = i.set_real(&[vr32(vr::U)], &[1.0]);
    assert_refused(&mut i, st, "fmi2SetReal", "illegal call in state Error");
    let st = i.terminate();
    assert_refused(&mut i, st, "fmi2Terminate", "illegal call in state Error");
}

#[test]
fn fatal_state_refuses_every_call_and_stays_fatal() {
    let mut i = stepping();
    i.drain_log();
    assert_eq!(i.fatal("fmi2DoStep", "boom"), Status::Fatal);
    assert_eq!(i.cur.state, FsmState::Fatal);
    assert_eq!(i.get_real(&[vr32(vr::X)], &mut [0.0]), Status::Error);
    assert_eq!(i.reset(), Status::Error);
    assert_eq!(i.set_debug_logging(true, &[]), Status::Error);
    assert!(i.check_state_call("fmi2GetFMUstate").is_err());
    assert_eq!(
        i.cur.state,
        FsmState::Fatal,
        "not even reset leaves the fatal state"
    );
    let msgs = messages(&mut i);
    assert!(msgs[0] == "fmi2DoStep: boom", "{msgs:?}");
    assert!(
        msgs[1..]
            .iter()
            .all(|m| m.contains("only fmi2FreeInstance is allowed")),
        "{msgs:?}"
    );
}

#[test]
fn status_queries_before_initialization_is_done_are_refused() {
    let mut i = in_init();
    let st = i.check_status_call("fmi2GetRealStatus").unwrap_err();
    assert_refused(
        &mut i,
        st,
        "fmi2GetRealStatus",
        "illegal call in state InitializationMode",
    );
    let mut i = stepping();
    assert!(i.check_status_call("fmi2GetRealStatus").is_ok());
}

// ---------------------------------------------------------------------------------------
// What the model reports.

#[test]
fn model_error_in_initialization_fails_exit_initialization_mode() {
    let mut i = fresh(false);
    assert_eq!(i.set_string(&[vr32(vr::LABEL)], &["fail".into()]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let st = i.exit_initialization_mode();
    assert_refused(&mut i, st, "fmi2ExitInitializationMode", "label says fail");
}

#[test]
fn model_error_in_a_step_fails_do_step_with_the_time() {
    let mut i = fresh(false);
    assert_eq!(
        i.set_string(&[vr32(vr::LABEL)], &["step-fail".into()]),
        Status::Ok
    );
    assert_eq!(i.setup_experiment(None, 1.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let st = i.do_step(1.0, 0.5);
    assert_refused(&mut i, st, "fmi2DoStep", "at t = 1: label says step-fail");
    assert_eq!(i.cur.time, 1.0);
}

#[test]
fn model_warning_makes_do_step_return_warning_and_is_logged() {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[-1.0]), Status::Ok);
    assert_eq!(i.do_step(1.0, 0.5), Status::Warning);
    assert_eq!(i.cur.state, FsmState::StepComplete, "a warning is no error");
    assert_eq!(i.cur.time, 1.5);
    let log = i.drain_log();
    assert!(log.iter().any(|m| m.status == Status::Warning
        && m.category == "logStatusWarning"
        && m.message == "u is negative"));
}

#[test]
fn non_finite_output_from_finite_inputs_is_refused_where_it_is_computed() {
    let mut i = stepping();
    assert_eq!(
        i.set_real(&[vr32(vr::U), vr32(vr::K)], &[1e308, 10.0]),
        Status::Ok
    );
    let st = i.get_real(&[vr32(vr::Y)], &mut [0.0]);
    assert_refused(&mut i, st, "fmi2GetReal", "output y is not finite at t = 1");
}

#[test]
fn output_going_non_finite_in_a_step_fails_the_step() {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[1e307]), Status::Ok);
    assert_eq!(
        i.do_step(1.0, 5.0),
        Status::Ok,
        "x = 3·1e307·5 = 1.5e308 is still finite"
    );
    let st = i.do_step(6.0, 4.0);
    assert_refused(
        &mut i,
        st,
        "fmi2DoStep",
        "output x became non-finite in the step from t = 6 to 10",
    );
    assert_eq!(i.cur.time, 6.0);
}

// ---------------------------------------------------------------------------------------
// The log queue.

#[test]
fn with_logging_off_only_errors_reach_the_queue() {
    let mut i = fresh(false);
    assert_eq!(i.enter_initialization_mode(), Status::Ok, "would warn: no setup");
    assert!(i.drain_log().is_empty(), "the warning is filtered");
    let _ = i.terminate();
    let log = i.drain_log();
    assert_eq!(log.len(), 1);
    assert_eq!(
        (log[0].status, log[0].category),
        (Status::Error, "logStatusError")
    );
}

#[test]
fn drain_log_empties_the_queue() {
    let mut i = fresh(true);
    let _ = i.terminate();
    assert_eq!(i.drain_log().len(), 1);
    assert!(i.drain_log().is_empty());
}

#[test]
fn log_calls_category_records_each_legal_call_by_name() {
    let mut i = fresh(true);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let calls: Vec<String> = i
        .drain_log()
        .into_iter()
        .filter(|m| m.category == "logCalls")
        .map(|m| m.message)
        .collect();
    assert_eq!(calls, ["fmi2SetupExperiment", "fmi2EnterInitializationMode"]);
}

#[test]
fn set_debug_logging_with_categories_switches_only_those_categories() {
    let mut i = fresh(true);
    // loggingOn = false switches logging off (FMI 2.0 §2.1.5), and logCalls with it
    assert_eq!(i.set_debug_logging(false, &["logCalls".into()]), Status::Ok);
    // loggingOn = true for one category switches logging on again, logCalls staying off
    assert_eq!(
        i.set_debug_logging(true, &["logStatusWarning".into()]),
        Status::Ok
    );
    i.drain_log();
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let log = i.drain_log();
    assert!(log.iter().all(|m| m.category != "logCalls"), "{log:?}");
    assert!(log.iter().any(|m| m.category == "logStatusWarning"), "{log:?}");
    assert_eq!(i.set_debug_logging(true, &["logCalls".into()]), Status::Ok);
    i.drain_log();
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let calls: Vec<_> = i
        .drain_log()
        .into_iter()
        .filter(|m| m.category == "logCalls")
        .collect();
    assert_eq!(calls.len(), 1, "back on");
}

#[test]
fn set_debug_logging_off_without_categories_silences_everything_but_errors() {
    let mut i = fresh(true);
    assert_eq!(i.set_debug_logging(false, &[]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert!(i.drain_log().is_empty());
    let _ = i.enter_initialization_mode();
    assert_eq!(i.drain_log().len(), 1, "the error still passes");
}

#[test]
fn set_debug_logging_with_an_unknown_category_is_refused_listing_the_known_ones() {
    let mut i = fresh(true);
    let st = i.set_debug_logging(true, &["logEverything".into()]);
    assert_refused(
        &mut i,
        st,
        "fmi2SetDebugLogging",
        "unknown log category \"logEverything\"; known: logEvents, logStatusWarning",
    );
}

// ---------------------------------------------------------------------------------------
// FMU state snapshots and their serialisation.

/// Stepping with u = 1 for `k` steps of 0.5 from t = 1.
fn stepped(k: usize) -> Inst {
    let mut i = stepping();
    assert_eq!(i.set_real(&[vr32(vr::U)], &[1.0]), Status::Ok);
    for s in 0..k {
        assert_eq!(i.do_step(1.0 + 0.5 * s as f64, 0.5), Status::Ok);
    }
    i
}

#[test]
fn restoring_a_snapshot_returns_to_its_time_values_and_model_state() {
    let mut i = stepped(2);
    let snap = i.snapshot().unwrap();
    let (t, x) = (i.cur.time, real(&mut i, vr::X));
    assert_eq!(i.do_step(2.0, 0.5), Status::Ok);
    assert_eq!(i.set_real(&[vr32(vr::U)], &[5.0]), Status::Ok);
    i.restore(&snap);
    assert_eq!(i.cur.time, t);
    assert_eq!(real(&mut i, vr::X), x);
    assert_eq!(i.cur.values.real[vr::U], 1.0);
    assert_eq!(i.cur.model.steps, 2);
    assert!(messages(&mut i)
        .iter()
        .any(|m| m == "FMU state restored at t = 2"));
    assert_eq!(
        i.do_step(2.0, 0.5),
        Status::Ok,
        "stepping goes on from the restored time"
    );
}

#[test]
fn serialized_state_round_trips_into_another_instance() {
    let mut a = stepped(3);
    let snap = a.snapshot().unwrap();
    let bytes = a.serialize(&snap).unwrap();
    assert!(bytes.starts_with(b"FMI2RSST"));
    let mut b = fresh(true);
    let snap = b.deserialize(&bytes).unwrap();
    b.restore(&snap);
    assert_eq!(b.cur.state, FsmState::StepComplete);
    assert_eq!(b.cur.time, a.cur.time);
    assert_eq!(b.cur.values, a.cur.values);
    assert_eq!(b.cur.model, a.cur.model);
    assert_eq!(b.cur.stop_time, Some(10.0));
    assert_eq!(a.do_step(2.5, 0.5), Status::Ok);
    assert_eq!(b.do_step(2.5, 0.5), Status::Ok);
    assert_eq!(real(&mut a, vr::X), real(&mut b, vr::X), "both continue alike");
}

#[test]
fn deserializing_a_state_of_another_model_is_refused() {
    let mut i = stepped(1);
    let snap = i.snapshot().unwrap();
    let mut bytes = i.serialize(&snap).unwrap();
    let g = 12; // after the magic and the GUID length
    bytes[g + 1] ^= 1;
    let err = i.deserialize(&bytes).unwrap_err();
    assert!(err.contains("another model (GUID differs)"), "{err}");
}

#[test]
fn deserializing_a_truncated_or_foreign_buffer_is_refused() {
    let mut i = stepped(1);
    let snap = i.snapshot().unwrap();
    let bytes = i.serialize(&snap).unwrap();
    assert!(i
        .deserialize(&bytes[..bytes.len() - 3])
        .unwrap_err()
        .contains("corrupt"));
    assert!(i
        .deserialize(&bytes[..10])
        .unwrap_err()
        .contains("not a serialised state"));
    assert!(i
        .deserialize(b"something else entirely")
        .unwrap_err()
        .contains("not a serialised state"));
}

#[test]
fn deserializing_a_state_with_another_variable_count_is_refused() {
    let mut i = stepped(1);
    let mut snap = i.snapshot().unwrap();
    snap.values.real.pop();
    let bytes = i.serialize(&snap).unwrap();
    let err = i.deserialize(&bytes).unwrap_err();
    assert!(err.contains("different number of variables"), "{err}");
}

#[test]
fn deserializing_a_state_the_model_rejects_is_refused() {
    let mut i = stepped(1);
    let mut snap = i.snapshot().unwrap();
    snap.model.x = f64::NAN;
    let err = i.deserialize(&i.serialize(&snap).unwrap()).unwrap_err();
    assert_eq!(err, "x = NaN", "the model's check_state decides");
    let mut snap = i.snapshot().unwrap();
    snap.time = f64::INFINITY;
    let err = i.deserialize(&i.serialize(&snap).unwrap()).unwrap_err();
    assert!(err.contains("non-finite time"), "{err}");
}
