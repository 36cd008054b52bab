//! The FMI 2.0 C ABI of `libuav.so`, `libugv.so` and `libnetwork.so`, driven the way a
//! foreign importer drives it: the libraries are loaded with `libloading` and called
//! through the C signatures of `fmi2_slave::ffi`, never through Rust.
//!
//! The libraries are cdylibs, which Cargo builds only for `cargo build` (not for
//! `cargo test`, not even `cargo test --workspace`): run `cargo build --workspace` (or
//! `cargo build --release --workspace` for a release test run) before
//! `cargo test -p abi-tests`. They are looked up in the `target/<profile>` folder of this
//! test executable first, then in `target/debug` and `target/release` beside the
//! workspace; a missing or stale library (older than a source file of the FMU crates) fails
//! every test with that advice.
//!
//! The shared helpers (library loading, the logger, the instance wrapper) are in
//! `common/mod.rs`; see there for how the variadic logger is called from stable Rust.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::{c_void, CString};
use std::ptr;

use common::*;
use fmi2_slave::ffi::{
    fmi2Boolean, fmi2Byte, fmi2Component, fmi2Error, fmi2FMUstate, fmi2Fatal, fmi2Integer, fmi2OK,
    fmi2Status, fmi2String, fmi2ValueReference, fmi2Warning,
};
use fmi2_slave::{Causality, Dependencies, Variability};

// ---------------------------------------------------------------------------------------
// 1. Symbols.

#[test]
fn all_34_fmi2_functions_resolve_and_version_is_2_0_on_platform_default() {
    assert_eq!(
        SYMBOLS.len(),
        34,
        "FMI 2.0 has 25 common and 9 co-simulation functions"
    );
    assert_eq!(SYMBOLS.iter().collect::<BTreeSet<_>>().len(), 34);
    let dir = lib_dir().unwrap_or_else(|e| panic!("{e}"));
    for kind in every_kind() {
        let path = dir.join(kind.file_name());
        // SAFETY: as in `Api::load`.
        let lib = unsafe { libloading::Library::new(&path) }.expect("the library loads");
        let missing: Vec<&str> = SYMBOLS
            .iter()
            .copied()
            .filter(|name| {
                let sym = CString::new(*name).unwrap();
                // SAFETY: only the address is looked up, nothing is called.
                unsafe { lib.get::<*const c_void>(sym.as_bytes_with_nul()) }.is_err()
            })
            .collect();
        assert!(missing.is_empty(), "{} lacks {missing:?}", path.display());
        let api = kind.api();
        assert_eq!(api.path, path);
        // SAFETY: both return a static NUL-terminated string.
        let (version, platform) = unsafe { ((api.fmi2GetVersion)(), (api.fmi2GetTypesPlatform)()) };
        assert_eq!(c_text(version), "2.0", "{kind:?}");
        assert_eq!(c_text(platform), "default", "{kind:?}");
    }
}

// ---------------------------------------------------------------------------------------
// 2. Bad calls.

#[test]
fn null_component_is_rejected_by_every_function_and_free_of_null_is_a_no_op() {
    for kind in every_kind() {
        let a = kind.api();
        let n: fmi2Component = ptr::null_mut();
        let vr = [0 as fmi2ValueReference];
        let mut r = [0.0f64];
        let mut i = [0 as fmi2Integer];
        let mut b = [0 as fmi2Boolean];
        let mut s: [fmi2String; 1] = [ptr::null()];
        let cat = [c"logEvents".as_ptr()];
        let order = [1 as fmi2Integer];
        let mut state: fmi2FMUstate = ptr::null_mut();
        let mut size = 0usize;
        let mut bytes = [0 as fmi2Byte; 16];
        let mut st: fmi2Status = 0;
        // SAFETY: the NULL component is the misuse under test; every other pointer argument
        // is valid for the element count passed with it.
        let results: Vec<(&str, fmi2Status)> = unsafe {
            vec![
                (
                    "fmi2SetDebugLogging",
                    (a.fmi2SetDebugLogging)(n, 1, 1, cat.as_ptr()),
                ),
                (
                    "fmi2SetupExperiment",
                    (a.fmi2SetupExperiment)(n, 0, 0.0, T0, 0, 0.0),
                ),
                ("fmi2EnterInitializationMode", (a.fmi2EnterInitializationMode)(n)),
                ("fmi2ExitInitializationMode", (a.fmi2ExitInitializationMode)(n)),
                ("fmi2Terminate", (a.fmi2Terminate)(n)),
                ("fmi2Reset", (a.fmi2Reset)(n)),
                ("fmi2GetReal", (a.fmi2GetReal)(n, vr.as_ptr(), 1, r.as_mut_ptr())),
                (
                    "fmi2GetInteger",
                    (a.fmi2GetInteger)(n, vr.as_ptr(), 1, i.as_mut_ptr()),
                ),
                (
                    "fmi2GetBoolean",
                    (a.fmi2GetBoolean)(n, vr.as_ptr(), 1, b.as_mut_ptr()),
                ),
                (
                    "fmi2GetString",
                    (a.fmi2GetString)(n, vr.as_ptr(), 1, s.as_mut_ptr()),
                ),
                ("fmi2SetReal", (a.fmi2SetReal)(n, vr.as_ptr(), 1, r.as_ptr())),
                (
                    "fmi2SetInteger",
                    (a.fmi2SetInteger)(n, vr.as_ptr(), 1, i.as_ptr()),
                ),
                (
                    "fmi2SetBoolean",
                    (a.fmi2SetBoolean)(n, vr.as_ptr(), 1, b.as_ptr()),
                ),
                (
                    "fmi2SetString",
                    (a.fmi2SetString)(n, vr.as_ptr(), 1, cat.as_ptr()),
                ),
                ("fmi2GetFMUstate", (a.fmi2GetFMUstate)(n, &mut state)),
                ("fmi2SetFMUstate", (a.fmi2SetFMUstate)(n, state)),
                ("fmi2FreeFMUstate", (a.fmi2FreeFMUstate)(n, &mut state)),
                (
                    "fmi2SerializedFMUstateSize",
                    (a.fmi2SerializedFMUstateSize)(n, state, &mut size),
                ),
                (
                    "fmi2SerializeFMUstate",
                    (a.fmi2SerializeFMUstate)(n, state, bytes.as_mut_ptr(), bytes.len()),
                ),
                (
                    "fmi2DeSerializeFMUstate",
                    (a.fmi2DeSerializeFMUstate)(n, bytes.as_ptr(), bytes.len(), &mut state),
                ),
                (
                    "fmi2GetDirectionalDerivative",
                    (a.fmi2GetDirectionalDerivative)(
                        n,
                        vr.as_ptr(),
                        1,
                        vr.as_ptr(),
                        1,
                        r.as_ptr(),
                        r.as_mut_ptr(),
                    ),
                ),
                (
                    "fmi2SetRealInputDerivatives",
                    (a.fmi2SetRealInputDerivatives)(n, vr.as_ptr(), 1, order.as_ptr(), r.as_ptr()),
                ),
                (
                    "fmi2GetRealOutputDerivatives",
                    (a.fmi2GetRealOutputDerivatives)(n, vr.as_ptr(), 1, order.as_ptr(), r.as_mut_ptr()),
                ),
                ("fmi2DoStep", (a.fmi2DoStep)(n, T0, H, 1)),
                ("fmi2CancelStep", (a.fmi2CancelStep)(n)),
                ("fmi2GetStatus", (a.fmi2GetStatus)(n, 0, &mut st)),
                (
                    "fmi2GetRealStatus",
                    (a.fmi2GetRealStatus)(n, FMI2_LAST_SUCCESSFUL_TIME, r.as_mut_ptr()),
                ),
                (
                    "fmi2GetIntegerStatus",
                    (a.fmi2GetIntegerStatus)(n, 0, i.as_mut_ptr()),
                ),
                (
                    "fmi2GetBooleanStatus",
                    (a.fmi2GetBooleanStatus)(n, 3, b.as_mut_ptr()),
                ),
                (
                    "fmi2GetStringStatus",
                    (a.fmi2GetStringStatus)(n, 0, s.as_mut_ptr()),
                ),
            ]
        };
        // Every function but the four that take no component (GetTypesPlatform,
        // GetVersion, Instantiate, FreeInstance).
        assert_eq!(results.len(), 30);
        for (name, status) in results {
            assert_eq!(
                status, fmi2Error,
                "{kind:?} {name}(NULL, ...) must return fmi2Error"
            );
        }
        assert!(state.is_null(), "no state may be handed out for a NULL component");
        // SAFETY: NULL is the argument under test; FMI 2.0 makes it a no-op.
        unsafe { (a.fmi2FreeInstance)(ptr::null_mut()) };
    }
}

#[test]
fn instantiate_returns_null_and_logs_why_for_bad_arguments() {
    for kind in every_kind() {
        let fail = |o: Opts, needles: &[&str]| {
            let log = match Inst::try_new(kind, &o) {
                Ok(_) => panic!("{kind:?}: fmi2Instantiate with {o:?} must return NULL"),
                Err(log) => log,
            };
            if o.functions && o.logger {
                assert!(
                    log.iter().any(|e| e.status == fmi2Error
                        && e.category == "logStatusError"
                        && needles.iter().all(|n| e.message.contains(n))),
                    "{kind:?} {o:?}: expected a logged error containing {needles:?}, got {log:#?}"
                );
            } else {
                assert!(log.is_empty());
            }
        };
        let o = Opts::default();
        fail(
            Opts {
                guid: Some("{00000000-0000-0000-0000-000000000000}".into()),
                ..o.clone()
            },
            &[
                "GUID",
                "{00000000-0000-0000-0000-000000000000}",
                &kind.desc().guid,
            ],
        );
        fail(
            Opts {
                guid: Some(String::new()),
                ..o.clone()
            },
            &["GUID"],
        );
        fail(
            Opts {
                fmu_type: FMI2_MODEL_EXCHANGE,
                ..o.clone()
            },
            &["fmuType", "Co-Simulation"],
        );
        fail(
            Opts {
                fmu_type: 7,
                ..o.clone()
            },
            &["fmuType 7"],
        );
        fail(
            Opts {
                name: None,
                ..o.clone()
            },
            &["instanceName is NULL"],
        );
        // NULL functions: nobody to log to, but still NULL and no crash.
        fail(
            Opts {
                functions: false,
                ..o.clone()
            },
            &[],
        );
        // A callbacks struct without a logger.
        fail(
            Opts {
                logger: false,
                fmu_type: FMI2_MODEL_EXCHANGE,
                ..o.clone()
            },
            &[],
        );
        fail(
            Opts {
                resource_uri: Some(Some("http://example.invalid/resources".into())),
                ..o.clone()
            },
            &["not a file: URI"],
        );
        // The instance name of a failed instantiation reaches the logger.
        let log = Inst::try_new(
            kind,
            &Opts {
                fmu_type: FMI2_MODEL_EXCHANGE,
                ..o.clone()
            },
        )
        .err()
        .expect("NULL");
        assert!(log.iter().all(|e| e.instance == "inst"), "{log:#?}");
        // The right arguments succeed.
        let _ok = Inst::new(kind);
    }
    // The network cannot run without its graph.
    let net = |uri: Option<String>, needles: &[&str]| {
        let o = Opts {
            resource_uri: Some(uri.clone()),
            ..Opts::default()
        };
        match Inst::try_new(Kind::Network, &o) {
            Ok(_) => panic!("network with resources {uri:?} must not instantiate"),
            Err(log) => assert!(
                log.iter()
                    .any(|e| e.status == fmi2Error && needles.iter().all(|n| e.message.contains(n))),
                "{uri:?}: expected {needles:?} in {log:#?}"
            ),
        }
    };
    net(None, &["resources"]);
    net(Some(String::new()), &["resources"]);
    let empty = tempfile::Builder::new().prefix("no graph ").tempdir().unwrap();
    net(
        Some(format!("file://{}", percent_encode(empty.path()))),
        &["cannot read", "network.toml", "no graph "],
    );
}

#[test]
fn network_resource_uri_is_percent_decoded_in_both_file_forms() {
    let res = Resources::paper();
    assert!(
        res.path().to_str().unwrap().contains(' '),
        "the path must need decoding"
    );
    for uri in [
        res.uri(),
        res.uri_single_slash(),
        format!("file://localhost{}", percent_encode(res.path())),
    ] {
        assert!(uri.contains("%20") && !uri.contains(' '), "{uri}");
        let o = Opts {
            resource_uri: Some(Some(uri.clone())),
            ..Opts::default()
        };
        let inst = Inst::try_new(Kind::Network, &o).unwrap_or_else(|log| panic!("{uri}: {log:#?}"));
        inst.init();
        assert!(inst.step(T0, H) <= fmi2Warning, "{uri}: {:?}", inst.take_log());
    }
}

#[test]
fn calls_in_the_wrong_state_return_error_and_log_the_function() {
    for kind in every_kind() {
        let i = Inst::new(kind);
        assert_eq!(i.step(T0, H), fmi2Error, "{kind:?}: DoStep before initialization");
        i.assert_logged(&["fmi2DoStep", "illegal call"]);

        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, None), fmi2OK);
        assert_eq!(
            i.exit(),
            fmi2Error,
            "{kind:?}: ExitInitializationMode before Enter"
        );
        i.assert_logged(&["fmi2ExitInitializationMode", "illegal call"]);

        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, None), fmi2OK);
        assert_eq!(i.enter(), fmi2OK);
        assert_eq!(
            i.setup(T0, None),
            fmi2Error,
            "{kind:?}: SetupExperiment after Enter"
        );
        i.assert_logged(&["fmi2SetupExperiment", "illegal call"]);

        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, None), fmi2OK);
        assert_eq!(i.enter(), fmi2OK);
        assert_eq!(
            i.step(T0, H),
            fmi2Error,
            "{kind:?}: DoStep in initialization mode"
        );
        i.assert_logged(&["fmi2DoStep"]);

        let i = Inst::new(kind);
        let (st, _) = i.get_real(&[kind.some_output()]);
        assert_eq!(st, fmi2Error, "{kind:?}: GetReal before EnterInitializationMode");
        i.assert_logged(&["fmi2GetReal", "illegal call"]);

        let i = Inst::initialized(kind);
        assert_eq!(i.enter(), fmi2Error, "{kind:?}: EnterInitializationMode twice");
        i.assert_logged(&["fmi2EnterInitializationMode"]);

        let i = Inst::initialized(kind);
        assert!(i.step(T0, H) <= fmi2Warning);
        assert_eq!(i.terminate(), fmi2OK);
        assert_eq!(i.terminate(), fmi2Error, "{kind:?}: Terminate twice");
        i.assert_logged(&["fmi2Terminate", "illegal call"]);

        let i = Inst::initialized(kind);
        assert_eq!(i.terminate(), fmi2OK);
        assert_eq!(i.step(T0, H), fmi2Error, "{kind:?}: DoStep after Terminate");
        i.assert_logged(&["fmi2DoStep"]);
    }
}

#[test]
fn after_an_error_getters_work_steps_fail_and_reset_recovers() {
    for kind in every_kind() {
        let fresh = Inst::initialized(kind);
        let fresh_run = fresh.run(0, 5, 0.3);

        let i = Inst::initialized(kind);
        let before = i.run(0, 3, 0.3);
        assert_eq!(i.step(tk(3), -H), fmi2Error);
        i.assert_logged(&["fmi2DoStep", "communicationStepSize"]);
        // Getters are allowed in the error state and see the last good values.
        assert_eq!(&i.bits(&kind.reals()), before.last().unwrap(), "{kind:?}");
        assert_eq!(i.last_successful_time(), tk(3));
        assert_eq!(i.step(tk(3), H), fmi2Error, "{kind:?}: DoStep in the error state");
        i.assert_logged(&["fmi2DoStep", "Error"]);
        assert_eq!(
            i.set_real(&[kind.some_real_to_set()], &[0.1]),
            fmi2Error,
            "{kind:?}: SetReal in the error state"
        );
        assert_eq!(i.terminate(), fmi2Error, "{kind:?}: Terminate in the error state");
        // Reset gives a usable instance that behaves like a fresh one.
        assert_eq!(i.reset(), fmi2OK, "{:?}", i.take_log());
        i.init();
        assert_eq!(
            i.run(0, 5, 0.3),
            fresh_run,
            "{kind:?}: a reset instance must replay a fresh run"
        );
    }
}

#[test]
fn unknown_and_mistyped_value_references_are_errors() {
    for kind in Kind::ALL {
        let i = Inst::initialized(kind);
        assert_eq!(i.get_real(&[1_000_000]).0, fmi2Error);
        i.assert_logged(&["fmi2GetReal", "unknown value reference 1000000"]);

        let i = Inst::initialized(kind);
        let before = i.real(kind.some_input());
        assert_eq!(
            i.set_real(&[kind.some_input(), 1_000_000], &[0.25, 0.5]),
            fmi2Error
        );
        i.assert_logged(&["fmi2SetReal", "unknown value reference 1000000"]);
        assert_eq!(
            i.real(kind.some_input()),
            before,
            "{kind:?}: a rejected SetReal must change nothing"
        );

        let i = Inst::initialized(kind);
        assert_eq!(
            i.get_integer(&[kind.some_output()]).0,
            fmi2Error,
            "{kind:?}: Real vr to GetInteger"
        );
        i.assert_logged(&["fmi2GetInteger", "is a Real, not a Integer"]);

        let i = Inst::initialized(kind);
        assert_eq!(
            i.set_integer(&[kind.some_input()], &[1]),
            fmi2Error,
            "{kind:?}: Real vr to SetInteger"
        );
        i.assert_logged(&["fmi2SetInteger"]);
    }
    // A mistyped Integer / String the other way round.
    let net = Inst::initialized(Kind::Network);
    assert_eq!(net.get_real(&[Kind::Network.vr("seed")]).0, fmi2Error);
    net.assert_logged(&["is a Integer, not a Real"]);
    let uav = Inst::initialized(Kind::Uav);
    assert_eq!(
        uav.get_string(Kind::Uav.vr("reference")),
        (fmi2OK, Some("observer".into()))
    );
    assert_eq!(uav.get_real(&[Kind::Uav.vr("reference")]).0, fmi2Error);
    uav.assert_logged(&["is a String, not a Real"]);
}

#[test]
fn zero_length_calls_accept_null_arrays_and_nonzero_lengths_reject_them() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        let a = i.api;
        let n = ptr::null_mut::<c_void>();
        // SAFETY: nvr = 0, so no array is read or written (docs/fmi-notes.md#exporting);
        // `c` is live.
        let zero: Vec<fmi2Status> = unsafe {
            vec![
                (a.fmi2GetReal)(i.c, ptr::null(), 0, n.cast()),
                (a.fmi2GetInteger)(i.c, ptr::null(), 0, n.cast()),
                (a.fmi2GetBoolean)(i.c, ptr::null(), 0, n.cast()),
                (a.fmi2GetString)(i.c, ptr::null(), 0, n.cast()),
                (a.fmi2SetReal)(i.c, ptr::null(), 0, ptr::null()),
                (a.fmi2SetInteger)(i.c, ptr::null(), 0, ptr::null()),
                (a.fmi2SetBoolean)(i.c, ptr::null(), 0, ptr::null()),
                (a.fmi2SetString)(i.c, ptr::null(), 0, ptr::null()),
                (a.fmi2SetDebugLogging)(i.c, 1, 0, ptr::null()),
            ]
        };
        assert_eq!(
            zero,
            vec![fmi2OK; 9],
            "{kind:?}: nvr = 0 with NULL arrays is legal"
        );
        assert!(
            i.step(T0, H) <= fmi2Warning,
            "{kind:?}: still usable: {:?}",
            i.take_log()
        );

        let vr = [kind.some_real_to_set()];
        let mut r = [0.0];
        type Call = fn(&Inst, &[fmi2ValueReference; 1], &mut [f64; 1]) -> fmi2Status;
        let calls: [(&str, Call); 6] = [
            // SAFETY (all six): exactly one of the two arrays is NULL with nvr = 1, the misuse
            // under test; the other holds one element.
            ("fmi2GetReal", |i, _, r| unsafe {
                (i.api.fmi2GetReal)(i.c, ptr::null(), 1, r.as_mut_ptr())
            }),
            ("fmi2GetReal", |i, vr, _| unsafe {
                (i.api.fmi2GetReal)(i.c, vr.as_ptr(), 1, ptr::null_mut())
            }),
            ("fmi2SetReal", |i, _, r| unsafe {
                (i.api.fmi2SetReal)(i.c, ptr::null(), 1, r.as_ptr())
            }),
            ("fmi2SetReal", |i, vr, _| unsafe {
                (i.api.fmi2SetReal)(i.c, vr.as_ptr(), 1, ptr::null())
            }),
            ("fmi2GetInteger", |i, vr, _| unsafe {
                (i.api.fmi2GetInteger)(i.c, vr.as_ptr(), 1, ptr::null_mut())
            }),
            ("fmi2SetDebugLogging", |i, _, _| unsafe {
                (i.api.fmi2SetDebugLogging)(i.c, 1, 1, ptr::null())
            }),
        ];
        for (name, call) in calls {
            let i = Inst::initialized(kind);
            assert_eq!(
                call(&i, &vr, &mut r),
                fmi2Error,
                "{kind:?}: {name} with a NULL array and n = 1"
            );
            i.assert_logged(&[name, "NULL"]);
        }
    }
}

#[test]
fn non_finite_values_for_an_input_are_rejected_and_leave_it_unchanged() {
    for kind in Kind::ALL {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let i = Inst::initialized(kind);
            let vr = kind.some_input();
            assert_eq!(i.set_real(&[vr], &[0.5]), fmi2OK);
            assert_eq!(i.set_real(&[vr], &[bad]), fmi2Error, "{kind:?}: SetReal {bad}");
            i.assert_logged(&["fmi2SetReal", "is not finite"]);
            assert_eq!(i.real(vr), 0.5, "{kind:?}: the rejected {bad} must not be stored");
        }
        // In a batch the good values before the bad one are not written either.
        let i = Inst::initialized(kind);
        let ins = kind.inputs();
        let (a, b) = (ins[0], ins[1]);
        assert_eq!(i.set_real(&[a, b], &[0.125, f64::NAN]), fmi2Error);
        assert_eq!(
            i.get_real(&[a, b]).1,
            vec![0.0, 0.0],
            "{kind:?}: the batch must be rejected whole"
        );
        // Also before initialization.
        let i = Inst::new(kind);
        assert_eq!(
            i.set_real(&[kind.some_input()], &[f64::NAN]),
            fmi2Error,
            "{kind:?}"
        );
    }
}

#[test]
fn outputs_and_fixed_parameters_cannot_be_set_after_initialization() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        let out = kind.some_output();
        let before = i.real(out);
        assert_eq!(
            i.set_real(&[out], &[1.0]),
            fmi2Error,
            "{kind:?}: setting an output"
        );
        i.assert_logged(&["fmi2SetReal", "causality output"]);
        assert_eq!(i.real(out).to_bits(), before.to_bits());

        let i = Inst::initialized(kind);
        let p = kind.some_fixed_parameter();
        assert_eq!(
            kind.desc().vars.get(p as usize).unwrap().variability,
            Variability::Fixed
        );
        let before = i.real(p);
        assert_eq!(
            i.set_real(&[p], &[before + 1.0]),
            fmi2Error,
            "{kind:?}: fixed parameter after init"
        );
        i.assert_logged(&["fmi2SetReal", "variability fixed", "StepComplete"]);
        assert_eq!(i.real(p), before);

        // Outputs are not settable in initialization mode either, parameters are.
        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, None), fmi2OK);
        assert_eq!(
            i.set_real(&[p], &[before + 1.0]),
            fmi2OK,
            "{kind:?}: parameter before init"
        );
        assert_eq!(i.enter(), fmi2OK);
        assert_eq!(
            i.set_real(&[p], &[before + 2.0]),
            fmi2OK,
            "{kind:?}: parameter in init mode"
        );
        assert_eq!(
            i.set_real(&[out], &[1.0]),
            fmi2Error,
            "{kind:?}: output in init mode"
        );
    }
    // String parameter after init.
    let uav = Inst::initialized(Kind::Uav);
    assert_eq!(uav.set_string(Kind::Uav.vr("reference"), "leader"), fmi2Error);
    uav.assert_logged(&["fmi2SetString", "reference"]);
    // Out-of-range parameter before init.
    let uav = Inst::new(Kind::Uav);
    assert_eq!(uav.set_real(&[Kind::Uav.vr("m")], &[-1.0]), fmi2Error);
    uav.assert_logged(&["m = -1 is outside"]);
}

#[test]
fn do_step_rejects_bad_sizes_mismatched_points_and_steps_past_the_stop_time() {
    for kind in every_kind() {
        let cases: [(&str, f64, f64, &str); 7] = [
            ("h = 0", T0, 0.0, "communicationStepSize"),
            ("h < 0", T0, -H, "communicationStepSize"),
            ("h = NaN", T0, f64::NAN, "communicationStepSize"),
            ("h = inf", T0, f64::INFINITY, "communicationStepSize"),
            ("t = NaN", f64::NAN, H, "communicationStepSize"),
            ("t ahead", T0 + 0.5, H, "does not match the instance time"),
            ("t behind", T0 - H, H, "does not match the instance time"),
        ];
        for (what, t, h, needle) in cases {
            let i = Inst::initialized(kind);
            assert_eq!(i.step(t, h), fmi2Error, "{kind:?}: DoStep with {what}");
            i.assert_logged(&["fmi2DoStep", needle]);
            assert_eq!(
                i.last_successful_time(),
                T0,
                "{kind:?}: {what} must not advance time"
            );
        }
        // A mismatch after some steps (the instance's time is t0 + k h).
        let i = Inst::initialized(kind);
        i.run(0, 10, 0.0);
        assert_eq!(
            i.step(tk(9), H),
            fmi2Error,
            "{kind:?}: repeating a communication point"
        );
        i.assert_logged(&["does not match"]);

        // Stop time: stepping exactly onto it is fine, past it is not.
        let stop = tk(5);
        let i = Inst::new(kind);
        i.init_with(Some(stop));
        i.run(0, 5, 0.0);
        assert_eq!(i.last_successful_time(), stop);
        assert_eq!(i.step(stop, H), fmi2Error, "{kind:?}: step past the stop time");
        i.assert_logged(&["past the stop time"]);
        let i = Inst::new(kind);
        i.init_with(Some(stop));
        assert_eq!(
            i.step(T0, 10.0 * H),
            fmi2Error,
            "{kind:?}: one big step past the stop time"
        );
        // A stop time before the start time is refused at setup.
        let i = Inst::new(kind);
        assert_eq!(i.setup(T0, Some(0.0)), fmi2Error);
        i.assert_logged(&["stopTime"]);
    }
}

#[test]
fn debug_logging_rejects_unknown_categories_and_honours_known_ones() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        assert_eq!(i.set_debug_logging(true, &["logNoSuchThing"]), fmi2Error);
        i.assert_logged(&[
            "fmi2SetDebugLogging",
            "unknown log category",
            "logNoSuchThing",
            "logCalls",
        ]);

        let i = Inst::initialized(kind);
        for (name, _) in fmi2_slave::LOG_CATEGORIES {
            assert_eq!(i.set_debug_logging(true, &[name]), fmi2OK, "{kind:?} {name}");
        }
        // Only logCalls on: a DoStep is logged under that category.
        assert_eq!(i.set_debug_logging(false, &[]), fmi2OK);
        assert_eq!(i.set_debug_logging(true, &["logCalls"]), fmi2OK);
        i.take_log();
        assert!(i.step(T0, H) <= fmi2Warning);
        let log = i.take_log();
        assert!(
            log.iter()
                .any(|e| e.category == "logCalls" && e.message == "fmi2DoStep" && e.status == fmi2OK),
            "{kind:?}: {log:#?}"
        );
        // Logging off: OK calls are silent, errors are still reported.
        assert_eq!(i.set_debug_logging(false, &[]), fmi2OK);
        assert!(i.step(tk(1), H) <= fmi2Warning);
        assert!(i.take_log().iter().all(|e| e.status >= fmi2Warning), "{kind:?}");
        assert_eq!(i.step(tk(1), H), fmi2Error);
        i.assert_logged(&["does not match"]);
    }
}

#[test]
fn logger_gets_percent_s_format_even_for_messages_with_percent_signs() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        let evil = "log%s%n%x%d%%";
        assert_eq!(i.set_debug_logging(true, &[evil]), fmi2Error);
        // `take` asserts the "%s" format of every message.
        let log = i.take_log();
        assert!(log.iter().any(|e| e.message.contains(evil)), "{kind:?}: {log:#?}");
    }
}

// ---------------------------------------------------------------------------------------
// 3. Several instances.

/// What distinguishes the scenario runs: parameters set before initialization and the
/// salt of the inputs.
fn scenario(kind: Kind, n: usize) -> (Vec<(fmi2ValueReference, f64)>, f64) {
    match (kind, n) {
        (Kind::Uav, 0) => (vec![], 0.1),
        (Kind::Uav, _) => (vec![(kind.vr("x0"), -2.0), (kind.vr("k_s_z"), 8.0)], 1.7),
        (Kind::Network, 0) => (vec![], 0.4),
        (Kind::Network, _) => (vec![(kind.vr("leader_vx"), 2.0)], 2.9),
        (Kind::Ugv, _) => (vec![(kind.vr("y0"), 0.5 * n as f64)], 0.9 + n as f64),
        // no inputs; the leader is at rest at [0, 0, leader_z] until leader_t0 = 5 s
        (Kind::Container, 0) => (vec![], 0.0),
        (Kind::Container, _) => (vec![(kind.vr("leader_z"), 1.0 + n as f64)], 0.0),
    }
}

fn start_scenario(kind: Kind, n: usize) -> Inst {
    let (params, _) = scenario(kind, n);
    let i = Inst::new(kind);
    assert_eq!(i.setup(T0, None), fmi2OK);
    for (vr, x) in params {
        assert_eq!(i.set_real(&[vr], &[x]), fmi2OK, "{:?}", i.take_log());
    }
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    i
}

const STEPS: usize = 150;

fn run_alone(kind: Kind, n: usize) -> Vec<Vec<u64>> {
    let i = start_scenario(kind, n);
    let mut rows = vec![i.bits(&kind.reals())];
    rows.extend(i.run(0, STEPS, scenario(kind, n).1));
    rows
}

#[test]
fn interleaved_instances_match_the_same_runs_alone_bit_for_bit() {
    let setups = [
        (Kind::Uav, 0),
        (Kind::Uav, 1),
        (Kind::Network, 0),
        (Kind::Network, 1),
        (Kind::Container, 0),
        (Kind::Container, 1),
    ];
    let insts: Vec<Inst> = setups.iter().map(|(k, n)| start_scenario(*k, *n)).collect();
    let mut rows: Vec<Vec<Vec<u64>>> = insts.iter().map(|i| vec![i.bits(&i.kind.reals())]).collect();
    for k in 0..STEPS {
        for (j, i) in insts.iter().enumerate() {
            rows[j].extend(i.run(k, 1, scenario(setups[j].0, setups[j].1).1));
        }
    }
    drop(insts);
    assert_ne!(
        rows[0], rows[1],
        "the two UAV scenarios must differ for the test to mean anything"
    );
    assert_ne!(rows[2], rows[3], "the two network scenarios must differ");
    assert_ne!(rows[4], rows[5], "the two container scenarios must differ");
    for (j, (kind, n)) in setups.iter().enumerate() {
        assert!(
            rows[j] == run_alone(*kind, *n),
            "{kind:?} #{n}: interleaved run differs from the lone run"
        );
    }
}

#[test]
fn instances_on_parallel_threads_match_sequential_runs() {
    let setups = [
        (Kind::Uav, 0),
        (Kind::Uav, 1),
        (Kind::Ugv, 0),
        (Kind::Ugv, 1),
        (Kind::Network, 0),
        (Kind::Network, 1),
    ];
    let parallel: Vec<Vec<Vec<u64>>> = std::thread::scope(|s| {
        let hs: Vec<_> = setups
            .iter()
            .map(|(k, n)| s.spawn(move || run_alone(*k, *n)))
            .collect();
        hs.into_iter().map(|h| h.join().expect("no panic")).collect()
    });
    for (j, (kind, n)) in setups.iter().enumerate() {
        assert!(
            parallel[j] == run_alone(*kind, *n),
            "{kind:?} #{n}: threaded run differs"
        );
    }
}

// ---------------------------------------------------------------------------------------
// 4. FMU state.

const K1: usize = 40;
const N_AFTER: usize = 60;

#[test]
fn fmu_state_get_set_replays_bit_identical_outputs() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        i.run(0, K1, 0.6);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(i.get_state(&mut s), fmi2OK);
        assert!(!s.is_null());
        let first = i.run(K1, N_AFTER, 0.6);
        assert_eq!(i.set_state(s), fmi2OK, "{:?}", i.take_log());
        assert_eq!(
            i.last_successful_time(),
            tk(K1),
            "{kind:?}: the state's time is restored"
        );
        assert!(
            first == i.run(K1, N_AFTER, 0.6),
            "{kind:?}: replay after fmi2SetFMUstate differs"
        );
        // Updating an existing state in place, then restoring it again.
        assert_eq!(i.get_state(&mut s), fmi2OK);
        let second = i.run(K1 + N_AFTER, 20, 0.6);
        assert_eq!(i.set_state(s), fmi2OK);
        assert!(
            second == i.run(K1 + N_AFTER, 20, 0.6),
            "{kind:?}: replay of an updated state differs"
        );
        let kept = s;
        assert_eq!(i.free_state(&mut s), fmi2OK);
        assert!(
            s.is_null(),
            "{kind:?}: fmi2FreeFMUstate must set the pointer to NULL"
        );
        assert_eq!(i.free_state(&mut s), fmi2OK, "{kind:?}: freeing NULL is a no-op");
        // The freed pointer is no longer accepted (no use after free).
        assert_eq!(i.set_state(kept), fmi2Error, "{kind:?}: a freed state");
        i.assert_logged(&["fmi2SetFMUstate", "not a live state"]);
    }
}

#[test]
fn serialized_fmu_state_replays_in_the_same_and_in_a_fresh_instance() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        i.run(0, K1, 1.1);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(i.get_state(&mut s), fmi2OK);
        let bytes = i.serialize(s);
        assert_eq!(i.serialize(s), bytes, "{kind:?}: serialisation is deterministic");
        let expected = i.run(K1, N_AFTER, 1.1);
        assert_eq!(i.free_state(&mut s), fmi2OK);
        assert!(s.is_null());

        // Into the same instance.
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            i.deserialize(&bytes, &mut s2),
            fmi2OK,
            "{kind:?}: {:?}",
            i.take_log().last()
        );
        assert!(!s2.is_null());
        assert_eq!(i.set_state(s2), fmi2OK);
        assert!(
            expected == i.run(K1, N_AFTER, 1.1),
            "{kind:?}: deserialised replay differs (same instance)"
        );
        // Deserialising into an existing state overwrites it.
        let before = s2;
        assert_eq!(i.deserialize(&bytes, &mut s2), fmi2OK);
        assert_eq!(s2, before, "{kind:?}: a live state is reused");
        assert_eq!(i.set_state(s2), fmi2OK);
        assert!(
            expected == i.run(K1, N_AFTER, 1.1),
            "{kind:?}: overwritten state replay differs"
        );
        assert_eq!(i.free_state(&mut s2), fmi2OK);

        // Into a second, fresh instance that went through initialization.
        let j = Inst::initialized(kind);
        let mut s3: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            j.deserialize(&bytes, &mut s3),
            fmi2OK,
            "{kind:?}: {:?}",
            j.take_log().last()
        );
        assert_eq!(j.set_state(s3), fmi2OK);
        assert_eq!(j.last_successful_time(), tk(K1));
        assert!(
            expected == j.run(K1, N_AFTER, 1.1),
            "{kind:?}: deserialised replay differs (fresh instance)"
        );
        // A state of one instance is not a state of another.
        let mut own: fmi2FMUstate = ptr::null_mut();
        assert_eq!(i.get_state(&mut own), fmi2OK);
        assert_eq!(j.set_state(own), fmi2Error, "{kind:?}: another instance's state");
        j.assert_logged(&["not a live state"]);
        assert_eq!(i.free_state(&mut own), fmi2OK);
        assert_eq!(j.free_state(&mut s3), fmi2OK);
    }
}

/// An agent with an actuator fault over [tk(20), tk(70)), the remedy on and `law`, whose
/// inputs push ξp far outside ρ at steps 15 and 55: ρ and ρε restart (state beyond the
/// integrated vector: the restarted clocks and the counters) before and after step K1.
fn faulted_agent(kind: Kind, law: i32) -> Inst {
    let i = Inst::new(kind);
    assert_eq!(i.setup(T0, None), fmi2OK);
    let mut reals = vec![
        ("act_fault_start", tk(20)),
        ("act_fault_end", tk(70)),
        ("act_kappa", 0.5),
    ];
    reals.extend(match kind {
        Kind::Uav => vec![("act_bias_U1", 1.5), ("act_bias_U3", -0.01)],
        _ => vec![("act_bias_T1", 0.02), ("act_bias_T2", -0.01)],
    });
    for (name, x) in reals {
        assert_eq!(
            i.set_real(&[kind.vr(name)], &[x]),
            fmi2OK,
            "{name}: {:?}",
            i.take_log()
        );
    }
    assert_eq!(i.set_integer(&[kind.vr("law")], &[law]), fmi2OK);
    assert_eq!(i.set_boolean(&[kind.vr("rho_reinit")], &[true]), fmi2OK);
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    i
}

/// Steps k0..k0+n of [`faulted_agent`]: driven inputs, ξp = 500 m at steps 15 and 55.
fn run_faulted(i: &Inst, k0: usize, n: usize) -> Vec<Vec<u64>> {
    let reals = i.kind.reals();
    let xi = i.kind.vr("xi_p_x");
    (k0..k0 + n)
        .map(|k| {
            i.drive(k, 0.3);
            if k == 15 || k == 55 {
                assert_eq!(i.set_real(&[xi], &[500.0]), fmi2OK);
            }
            assert!(i.step(tk(k), H) <= fmi2Warning, "step {k}: {:?}", i.take_log());
            i.bits(&reals)
        })
        .collect()
}

#[test]
fn fmu_state_round_trips_keep_the_actuator_fault_the_law_and_the_restarted_bounds() {
    for kind in [Kind::Uav, Kind::Ugv] {
        for law in [0, 1] {
            let what = format!("{kind:?} law {law}");
            let i = faulted_agent(kind, law);
            run_faulted(&i, 0, K1);
            let reinits = i.real(kind.vr("rho_reinits"));
            assert_eq!(reinits, 1.0, "{what}: the snapshot has a restarted rho");
            let mut s: fmi2FMUstate = ptr::null_mut();
            assert_eq!(i.get_state(&mut s), fmi2OK);
            let bytes = i.serialize(s);
            let first = run_faulted(&i, K1, N_AFTER);
            assert_eq!(
                i.real(kind.vr("rho_reinits")),
                2.0,
                "{what}: a restart after the snapshot"
            );
            let applied = i.real(kind.vr(if kind == Kind::Uav {
                "U1_applied"
            } else {
                "T1_applied"
            }));
            let commanded = i.real(kind.vr(if kind == Kind::Uav { "U1" } else { "T1" }));
            assert_eq!(
                applied, commanded,
                "{what}: after the window the command is applied"
            );

            // Get/set in the same instance.
            assert_eq!(i.set_state(s), fmi2OK, "{what}: {:?}", i.take_log());
            assert!(
                first == run_faulted(&i, K1, N_AFTER),
                "{what}: replay after fmi2SetFMUstate differs"
            );
            assert_eq!(i.free_state(&mut s), fmi2OK);

            // Serialised, into a fresh instance with default parameters: the state carries
            // the parameters, the restarted clocks and the counters.
            let j = Inst::initialized(kind);
            let mut s2: fmi2FMUstate = ptr::null_mut();
            assert_eq!(
                j.deserialize(&bytes, &mut s2),
                fmi2OK,
                "{what}: {:?}",
                j.take_log()
            );
            assert_eq!(j.set_state(s2), fmi2OK);
            assert_eq!(j.real(kind.vr("rho_reinits")), reinits);
            assert!(
                first == run_faulted(&j, K1, N_AFTER),
                "{what}: deserialised replay differs"
            );
            assert_eq!(j.free_state(&mut s2), fmi2OK);
        }
    }
}

/// A law-2 agent (docs/model.md#certified-bound) whose network inputs cut it off in x over
/// steps [20, 50) (`in_degree_x` 1 → 0: it predicts) and reconnect it at 50
/// (`reconnects_x` 0 → 1: ρ and ρε restart once), under a floor of ρ that rises every step.
fn certified_agent(kind: Kind) -> Inst {
    let i = Inst::new(kind);
    assert_eq!(i.setup(T0, None), fmi2OK);
    assert_eq!(i.set_integer(&[kind.vr("law")], &[2]), fmi2OK);
    assert_eq!(i.enter(), fmi2OK);
    assert!(i.exit() <= fmi2Warning, "{:?}", i.take_log());
    i
}

/// Steps k0..k0+n of [`certified_agent`]: the driven inputs, then the certified law's own.
fn run_certified(i: &Inst, k0: usize, n: usize) -> Vec<Vec<u64>> {
    let kind = i.kind;
    let reals = kind.reals();
    let named = |prefix: &str| kind.vrs_where(|v| v.name.starts_with(prefix));
    let (degrees, floors, reconnects) = (named("in_degree_"), named("rho_floor_"), named("reconnects_"));
    let x = (kind.vr("in_degree_x"), kind.vr("reconnects_x"));
    (k0..k0 + n)
        .map(|k| {
            i.drive(k, 0.3);
            let degree = |vr| {
                if vr == x.0 && (20..50).contains(&k) {
                    0.0
                } else {
                    1.0
                }
            };
            let count = |vr| if vr == x.1 && k >= 50 { 1.0 } else { 0.0 };
            let d: Vec<f64> = degrees.iter().map(|&vr| degree(vr)).collect();
            let r: Vec<f64> = reconnects.iter().map(|&vr| count(vr)).collect();
            let f = vec![0.2 + 0.001 * k as f64; floors.len()];
            assert_eq!(i.set_real(&degrees, &d), fmi2OK);
            assert_eq!(i.set_real(&reconnects, &r), fmi2OK);
            assert_eq!(i.set_real(&floors, &f), fmi2OK);
            let st = i.step(tk(k), H);
            assert!(st <= fmi2Warning, "step {k}: {:?}", i.take_log());
            i.bits(&reals)
        })
        .collect()
}

#[test]
fn fmu_state_round_trips_keep_the_certified_laws_outage_and_its_reconnection_restart() {
    for kind in [Kind::Uav, Kind::Ugv] {
        let i = certified_agent(kind);
        run_certified(&i, 0, K1);
        let restarts = kind.vr("event_restarts");
        assert_eq!(
            i.real(restarts),
            0.0,
            "{kind:?}: the snapshot is taken mid-outage"
        );
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(i.get_state(&mut s), fmi2OK);
        let bytes = i.serialize(s);
        let first = run_certified(&i, K1, N_AFTER);
        assert_eq!(i.real(restarts), 1.0, "{kind:?}: one restart at the reconnection");

        assert_eq!(i.set_state(s), fmi2OK, "{kind:?}: {:?}", i.take_log());
        assert!(
            first == run_certified(&i, K1, N_AFTER),
            "{kind:?}: replay after fmi2SetFMUstate differs"
        );
        assert_eq!(i.real(restarts), 1.0, "{kind:?}: the replay restarts once too");
        assert_eq!(i.free_state(&mut s), fmi2OK);

        // Into a fresh instance of law 0: the state carries the law, the reconnection count
        // it has seen and the prediction.
        let j = Inst::initialized(kind);
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            j.deserialize(&bytes, &mut s2),
            fmi2OK,
            "{kind:?}: {:?}",
            j.take_log()
        );
        assert_eq!(j.set_state(s2), fmi2OK);
        assert!(
            first == run_certified(&j, K1, N_AFTER),
            "{kind:?}: deserialised replay differs"
        );
        assert_eq!(j.free_state(&mut s2), fmi2OK);
    }
}

#[test]
fn corrupted_truncated_or_foreign_serialized_states_are_rejected() {
    for kind in every_kind() {
        let i = Inst::initialized(kind);
        i.run(0, 5, 0.2);
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(i.get_state(&mut s), fmi2OK);
        let bytes = i.serialize(s);
        let header = 8 + 4 + kind.desc().guid.len();
        let mut bad_magic = bytes.clone();
        bad_magic[0] ^= 0xff;
        let mut bad_guid = bytes.clone();
        bad_guid[13] ^= 0x01;
        let mut bad_enum = bytes.clone();
        bad_enum[header] = 0x7f; // FsmState has six variants
        let cases: Vec<(&str, Vec<u8>)> = vec![
            ("empty", vec![]),
            ("magic only", bytes[..8].to_vec()),
            ("header only", bytes[..header].to_vec()),
            ("half", bytes[..bytes.len() / 2].to_vec()),
            ("one byte short", bytes[..bytes.len() - 1].to_vec()),
            ("bad magic", bad_magic),
            ("bad GUID", bad_guid),
            ("bad enum tag", bad_enum),
        ];
        for (what, buf) in cases {
            let j = Inst::initialized(kind);
            let mut t: fmi2FMUstate = ptr::null_mut();
            let st = j.deserialize(&buf, &mut t);
            assert_eq!(st, fmi2Error, "{kind:?}: DeSerialize of a {what} buffer");
            assert!(t.is_null(), "{kind:?}: no state for a {what} buffer");
            j.assert_logged(&["fmi2DeSerializeFMUstate"]);
        }
        // NULL buffer with a size.
        let j = Inst::initialized(kind);
        let mut t: fmi2FMUstate = ptr::null_mut();
        // SAFETY: the NULL buffer with size 10 is the misuse under test.
        let st = unsafe { (j.api.fmi2DeSerializeFMUstate)(j.c, ptr::null(), 10, &mut t) };
        assert_eq!(st, fmi2Error);
        // Too small a buffer for Serialize.
        let mut small = vec![0u8; bytes.len() - 1];
        // SAFETY: `small` has small.len() writable bytes, one fewer than the state needs.
        let st = unsafe { (i.api.fmi2SerializeFMUstate)(i.c, s, small.as_mut_ptr().cast(), small.len()) };
        assert_eq!(st, fmi2Error, "{kind:?}: Serialize into too small a buffer");
        i.assert_logged(&["smaller than"]);
    }
    // A UAV state into a UGV: the GUID tells them apart.
    let uav = Inst::initialized(Kind::Uav);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(uav.get_state(&mut s), fmi2OK);
    let bytes = uav.serialize(s);
    let ugv = Inst::initialized(Kind::Ugv);
    let mut t: fmi2FMUstate = ptr::null_mut();
    assert_eq!(ugv.deserialize(&bytes, &mut t), fmi2Error);
    ugv.assert_logged(&["another model"]);
}

#[test]
fn bogus_fmu_state_pointers_are_rejected() {
    for kind in every_kind() {
        let mut dummy = [0u64; 64];
        let bogus: Vec<fmi2FMUstate> = vec![
            ptr::null_mut(),
            0x1234 as fmi2FMUstate,
            dummy.as_mut_ptr().cast(),
            usize::MAX as fmi2FMUstate,
        ];
        for b in bogus {
            let i = Inst::initialized(kind);
            assert_eq!(i.set_state(b), fmi2Error, "{kind:?}: SetFMUstate({b:?})");
            i.assert_logged(&["fmi2SetFMUstate", "not a live state"]);
            let i = Inst::initialized(kind);
            let mut size = 0usize;
            // SAFETY: `b` is checked by the FMU before use; `size` is writable.
            let st = unsafe { (i.api.fmi2SerializedFMUstateSize)(i.c, b, &mut size) };
            assert_eq!(st, fmi2Error, "{kind:?}: SerializedFMUstateSize({b:?})");
            if !b.is_null() {
                let i = Inst::initialized(kind);
                let mut slot = b;
                assert_eq!(
                    i.free_state(&mut slot),
                    fmi2Error,
                    "{kind:?}: FreeFMUstate({b:?})"
                );
                assert_eq!(slot, b, "a rejected pointer is left alone");
                let i = Inst::initialized(kind);
                let mut slot = b;
                assert_eq!(
                    i.get_state(&mut slot),
                    fmi2Error,
                    "{kind:?}: GetFMUstate into {b:?}"
                );
            }
        }
        // GetFMUstate with a NULL slot pointer.
        let i = Inst::initialized(kind);
        // SAFETY: the NULL slot is the misuse under test.
        assert_eq!(
            unsafe { (i.api.fmi2GetFMUstate)(i.c, ptr::null_mut()) },
            fmi2Error
        );
    }
}

/// Whether scripts/valgrind.sh runs this binary (it sets `ABI_UNDER_VALGRIND=1`).
fn under_valgrind() -> bool {
    std::env::var_os("ABI_UNDER_VALGRIND").is_some_and(|v| v == "1")
}

/// The FMUs the tests here run on: all four, but the three models only under valgrind.sh,
/// which checks the container under memcheck with container.rs and the fuzzer already, and
/// where the container's ten inner FMUs make each of these tests some 50 times slower.
fn every_kind() -> Vec<Kind> {
    if under_valgrind() {
        Kind::ALL.to_vec()
    } else {
        Kind::EVERY.to_vec()
    }
}

/// One kind's damaged-state run; the (DeSerialize, DoStep) statuses and their counts.
fn damaged_states(kind: Kind) -> BTreeMap<(fmi2Status, fmi2Status), usize> {
    let i = Inst::initialized(kind);
    i.run(0, 3, 0.5);
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(i.get_state(&mut s), fmi2OK);
    let bytes = i.serialize(s);
    let header = 8 + 4 + kind.desc().guid.len();
    // the container rebuilds its inner master (30 ms) after a refused state: fewer tries
    let tries = if kind == Kind::Container { 40 } else { 200 };
    let every = ((bytes.len() - header) / tries).max(1);
    let mut outcomes = BTreeMap::new();
    let mut j = Inst::initialized(kind);
    for p in (header..bytes.len()).step_by(every) {
        let mut buf = bytes.clone();
        buf[p] ^= 0xa5;
        let mut t: fmi2FMUstate = ptr::null_mut();
        let d = j.deserialize(&buf, &mut t);
        assert!((fmi2OK..=fmi2Fatal).contains(&d));
        let step = if d == fmi2OK {
            assert!(!t.is_null());
            let set = j.set_state(t);
            // The agents check a state whole when it is deserialised; the container checks
            // its own part, and the inner FMUs theirs when it is set into them.
            if kind == Kind::Container && set == fmi2Error {
                let log = j.take_log();
                assert!(
                    log.iter()
                        .any(|e| e.status == fmi2Error && e.message.starts_with("fmi2SetFMUstate")),
                    "a refused state is logged: {log:#?}"
                );
                assert_eq!(j.step(tk(3), H), fmi2Error, "no step from a half-restored state");
            } else {
                assert_eq!(set, fmi2OK, "{kind:?}: {:?}", j.take_log());
            }
            let st = j.step(tk(3), H);
            assert!((fmi2OK..=fmi2Fatal).contains(&st));
            let _ = j.get_real(&kind.outputs());
            assert_eq!(j.free_state(&mut t), fmi2OK);
            st
        } else {
            assert!(t.is_null());
            -1
        };
        *outcomes.entry((d, step)).or_default() += 1;
        j.take_log();
        // Back to a clean instance for the next try; a fatal one is replaced.
        if j.reset() == fmi2OK {
            j.init();
        } else {
            j = Inst::initialized(kind);
        }
    }
    outcomes
}

#[test]
fn damaged_but_decodable_serialized_states_never_crash_or_hang() {
    // Flip about 200 bytes after the header in turn: whatever the FMU makes of the state,
    // every call must return a status (no abort, no crash) within a minute per FMU (ten
    // under valgrind.sh, whose memcheck runs the same calls some 50 times slower).
    let limit = std::time::Duration::from_secs(if under_valgrind() { 600 } else { 60 });
    for kind in every_kind() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(damaged_states(kind));
        });
        match rx.recv_timeout(limit) {
            Ok(outcomes) => eprintln!("{kind:?}: (DeSerialize, DoStep) -> count: {outcomes:?}"),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                panic!("{kind:?}: a damaged FMU state made a call run for more than {limit:?}")
            }
            Err(e) => panic!("{kind:?}: the damaged-state run failed: {e}"),
        }
    }
}

#[test]
fn reset_restores_start_values_and_the_initial_outputs() {
    for kind in every_kind() {
        let fresh = Inst::initialized(kind);
        let initial = fresh.bits(&kind.reals());

        let i = Inst::new(kind);
        let (params, salt) = scenario(kind, 1);
        assert_eq!(i.setup(T0, None), fmi2OK);
        for (vr, x) in &params {
            assert_eq!(i.set_real(&[*vr], &[*x]), fmi2OK);
        }
        assert_eq!(i.enter(), fmi2OK);
        assert!(i.exit() <= fmi2Warning);
        i.run(0, 20, salt);
        assert_ne!(i.bits(&kind.reals()), initial);
        assert_eq!(i.reset(), fmi2OK, "{:?}", i.take_log());
        // Back in the instantiated state: initialization is needed again.
        assert_eq!(i.step(tk(20), H), fmi2Error);
        assert_eq!(i.reset(), fmi2OK);
        i.init();
        assert!(
            i.bits(&kind.reals()) == initial,
            "{kind:?}: after Reset the values must equal a fresh instance's"
        );
        for (vr, _) in &params {
            let start = match &kind.desc().vars.get(*vr as usize).unwrap().start {
                Some(fmi2_slave::Start::Real(x)) => *x,
                other => panic!("{other:?}"),
            };
            assert_eq!(i.real(*vr), start, "{kind:?}: parameter back at its start value");
        }
        // Reset from the terminated state too.
        assert_eq!(i.terminate(), fmi2OK);
        assert_eq!(i.reset(), fmi2OK);
        i.init();
        assert!(i.bits(&kind.reals()) == initial);
    }
}

// ---------------------------------------------------------------------------------------
// 5. Limits.

#[test]
fn uav_at_its_initial_position_with_zero_inputs_stays_finite_within_30_degrees_tilt() {
    let kind = Kind::Uav;
    let i = Inst::initialized(kind);
    let tilt_max = 30f64.to_radians();
    assert!((i.real(kind.vr("tilt_max")) - tilt_max).abs() < 1e-15);
    let (phi, theta) = (kind.vr("phi"), kind.vr("theta"));
    let outs = kind.outputs();
    let steps = (2.0 / H).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let st = i.step(tk(k), H);
        assert!(st <= fmi2Warning, "step {k}: {:?}", i.take_log());
        let (st, v) = i.get_real(&outs);
        assert_eq!(st, fmi2OK);
        assert!(
            v.iter().all(|x| x.is_finite()),
            "non-finite output at t = {}",
            tk(k + 1)
        );
        let (st, a) = i.get_real(&[phi, theta]);
        assert_eq!(st, fmi2OK);
        for x in a {
            worst = worst.max(x.abs());
            assert!(
                x.abs() <= tilt_max + 1e-9,
                "tilt {} deg at t = {}",
                x.to_degrees(),
                tk(k + 1)
            );
        }
    }
    eprintln!("UAV: largest |phi|, |theta| over 2 s: {} deg", worst.to_degrees());
    assert!(
        worst > 0.0,
        "the UAV must actually move (or the test proves nothing)"
    );
}

#[test]
fn ugv_wheel_torques_never_exceed_0_1_n_m_over_5_s() {
    let kind = Kind::Ugv;
    let i = Inst::initialized(kind);
    assert_eq!(i.real(kind.vr("torque_max")), 0.1);
    let (t1, t2) = (kind.vr("T1"), kind.vr("T2"));
    let outs = kind.outputs();
    let steps = (5.0 / H).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let st = i.step(tk(k), H);
        assert!(st <= fmi2Warning, "step {k}: {:?}", i.take_log());
        let (st, v) = i.get_real(&outs);
        assert_eq!(st, fmi2OK);
        assert!(
            v.iter().all(|x| x.is_finite()),
            "non-finite output at t = {}",
            tk(k + 1)
        );
        let (_, tq) = i.get_real(&[t1, t2]);
        for x in tq {
            worst = worst.max(x.abs());
            assert!(x.abs() <= 0.1 + 1e-12, "|T| = {x} N·m at t = {}", tk(k + 1));
        }
    }
    eprintln!("UGV: largest |T1|, |T2| over 5 s: {worst} N·m");
    assert!(worst > 0.0, "the wheels must actually be driven");
}

// ---------------------------------------------------------------------------------------
// 6. modelDescription.xml, read back with the importer's parser (fmi2-model).

#[test]
fn model_description_names_refs_and_structure_are_consistent() {
    use fmi2_model::Value;
    for kind in every_kind() {
        let desc = kind.desc();
        let md = fmi2_model::parse(&desc.to_xml()).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        let table = desc.vars.vars();
        let cs = md.co_simulation.as_ref().expect("a CoSimulation element");
        assert_eq!(cs.model_identifier, kind.identifier());
        assert!(!cs.can_be_instantiated_only_once_per_process, "{kind:?}");
        assert_eq!(md.variables.len(), table.len());
        let names: BTreeSet<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names.len(),
            md.variables.len(),
            "{kind:?}: variable names must be unique"
        );
        let vrs: BTreeSet<u32> = md.variables.iter().map(|v| v.vr).collect();
        assert_eq!(
            vrs.len(),
            md.variables.len(),
            "{kind:?}: value references must be unique"
        );
        for (pos, v) in md.variables.iter().enumerate() {
            let vr = v.vr as usize;
            assert_eq!(
                desc.vars.find(&v.name),
                Some(vr),
                "{kind:?}: {} has the binary's vr",
                v.name
            );
            assert_eq!(v.ty, table[vr].ty, "{kind:?}: {}", v.name);
            assert_eq!(v.causality, table[vr].causality, "{kind:?}: {}", v.name);
            // This layer writes variables in value-reference order.
            assert_eq!(vr, pos, "{kind:?}: {}", v.name);
        }
        // Outputs: every output variable, exactly once, in order (written as 1-based
        // indices: any other numbering would name other variables here).
        let expected: Vec<usize> = (0..md.variables.len())
            .filter(|p| md.variables[*p].causality == Causality::Output)
            .collect();
        let listed: Vec<usize> = md.outputs.iter().map(|o| o.variable).collect();
        assert!(!listed.is_empty());
        assert_eq!(
            listed, expected,
            "{kind:?}: ModelStructure/Outputs must list the outputs by 1-based index"
        );
        for o in &md.outputs {
            let v = &md.variables[o.variable];
            let declared = &table[o.variable].dependencies;
            match (declared, &o.dependencies) {
                (Dependencies::None, Some(d)) => assert!(d.is_empty(), "{kind:?}: {}", v.name),
                (Dependencies::All, None) => {}
                (Dependencies::Inputs(list), Some(d)) => assert_eq!(d, list, "{kind:?}: {}", v.name),
                other => panic!("{kind:?}: {}: table and XML disagree: {other:?}", v.name),
            }
            for &dep in o.dependencies.iter().flatten() {
                assert!(
                    md.variables[dep].causality == Causality::Input,
                    "{kind:?}: {} depends on index {}, which is not an input",
                    v.name,
                    dep + 1
                );
            }
        }
        // InitialUnknowns name outputs (no calculated parameters here).
        assert!(!md.initial_unknowns.is_empty(), "{kind:?}");
        for u in &md.initial_unknowns {
            assert_eq!(
                md.variables[u.variable].causality,
                Causality::Output,
                "{kind:?}: InitialUnknown {}",
                u.variable + 1
            );
        }
        // The network's xi outputs have feedthrough from inputs.
        if kind == Kind::Network {
            let xi: Vec<_> = md
                .outputs
                .iter()
                .filter(|o| {
                    ["_xi_p_", "_xi_v_"]
                        .iter()
                        .any(|x| md.variables[o.variable].name.contains(x))
                })
                .collect();
            assert_eq!(
                xi.len(),
                2 * (9 + 9 + 5),
                "xi_p and xi_v of 9 agents in x, y and 5 in z"
            );
            for o in xi {
                assert!(
                    o.dependencies.as_ref().is_some_and(|d| !d.is_empty()),
                    "{} must list its inputs",
                    md.variables[o.variable].name
                );
            }
        }
        // The GUID in the XML is the one the binary expects.
        assert_eq!(md.guid, desc.guid);
        let inst = Inst::try_new(
            kind,
            &Opts {
                guid: Some(md.guid.clone()),
                ..Opts::default()
            },
        )
        .unwrap_or_else(|log| panic!("{kind:?}: instantiate with the XML's GUID: {log:#?}"));
        // Start values in the XML are what the instance holds in initialization mode.
        assert_eq!(inst.setup(T0, None), fmi2OK);
        assert_eq!(inst.enter(), fmi2OK);
        for v in md.variables.iter().filter(|v| v.causality != Causality::Output) {
            let Some(start) = &v.start else { continue };
            let vr = v.vr as fmi2ValueReference;
            match start {
                Value::Real(want) => assert_eq!(
                    inst.real(vr).to_bits(),
                    want.to_bits(),
                    "{kind:?}: start of {}",
                    v.name
                ),
                Value::Integer(want) => assert_eq!(inst.get_integer(&[vr]), (fmi2OK, vec![*want])),
                Value::String(want) => assert_eq!(inst.get_string(vr), (fmi2OK, Some(want.clone()))),
                Value::Boolean(want) => assert_eq!(inst.get_boolean(&[vr]), (fmi2OK, vec![*want])),
            }
        }
    }
}

#[test]
fn declared_dependencies_match_the_observed_feedthrough() {
    // After a step, change one input at a time and see which outputs move before the next
    // step. An output may move only if it declares that input; the network's xi and L^T w
    // outputs must move for every input they declare, and the agents (dependencies="")
    // must not move at all.
    for kind in every_kind() {
        let desc = kind.desc();
        let table = desc.vars.vars();
        let i = Inst::initialized(kind);
        i.run(0, 3, 0.8);
        let outs = kind.outputs();
        let ins = kind.inputs();
        let base_in = i.get_real(&ins).1;
        let base = i.bits(&outs);
        let mut observed: BTreeMap<fmi2ValueReference, BTreeSet<usize>> = BTreeMap::new();
        for (k, vr) in ins.iter().enumerate() {
            assert_eq!(i.set_real(&[*vr], &[base_in[k] + 0.75]), fmi2OK);
            let now = i.bits(&outs);
            for (o, (a, b)) in outs.iter().zip(base.iter().zip(&now)) {
                if a != b {
                    observed.entry(*o).or_default().insert(*vr as usize);
                }
            }
            assert_eq!(i.set_real(&[*vr], &[base_in[k]]), fmi2OK);
        }
        assert!(
            i.bits(&outs) == base,
            "{kind:?}: restoring the inputs restores the outputs"
        );
        for o in &outs {
            let v = &table[*o as usize];
            let seen = observed.remove(o).unwrap_or_default();
            match &v.dependencies {
                Dependencies::None => {
                    assert!(
                        seen.is_empty(),
                        "{kind:?}: {} declares dependencies=\"\" but follows {seen:?}",
                        v.name
                    )
                }
                Dependencies::All => {}
                Dependencies::Inputs(list) => {
                    let declared: BTreeSet<usize> = list.iter().copied().collect();
                    assert!(
                        seen.is_subset(&declared),
                        "{kind:?}: {} follows undeclared inputs {:?}",
                        v.name,
                        seen.difference(&declared).collect::<Vec<_>>()
                    );
                    if ["_xi_p_", "_xi_v_", "_lt_w_"].iter().any(|x| v.name.contains(x)) {
                        assert_eq!(
                            seen, declared,
                            "{kind:?}: {} must follow every declared input",
                            v.name
                        );
                    }
                }
            }
        }
        if kind == Kind::Network {
            assert!(
                outs.iter()
                    .filter(|o| !matches!(table[**o as usize].dependencies, Dependencies::None))
                    .count()
                    > 0
            );
        }
    }
}
