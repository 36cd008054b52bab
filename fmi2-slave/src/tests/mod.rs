//! Unit tests of the export layer on its own, with a tiny model defined here instead of the
//! project's model crates. The state machine, logging and state serialisation are tested in
//! `instance/tests.rs` (they look at the instance's private state), the C functions in
//! `ffi/tests.rs`; this module holds the variable table, modelDescription.xml and
//! packaging tests.

mod package;
mod variables;
mod xml;

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::{
    Causality, Ctx, Dependencies, Initial, Model, ModelDescription, ModelInfo, Start, Values, VarTable,
    VarType, Variability, Variable,
};

#[test]
fn all_finite_finds_any_nan_or_infinity_at_any_position_and_never_overflows() {
    assert!(crate::all_finite(&[]));
    assert!(
        crate::all_finite(&[f64::MAX, f64::MAX, -f64::MAX]),
        "sums of huge values do not count"
    );
    for n in 1..=7 {
        for k in 0..n {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut xs = vec![1.5; n];
                xs[k] = bad;
                assert!(!crate::all_finite(&xs), "{bad} at {k} of {n}");
            }
        }
    }
}

/// Value references of [`Tiny`], in declaration order.
pub(crate) mod vr {
    use crate::Vr;
    /// Real parameter in [0, 10], start 2.
    pub(crate) const GAIN: Vr = 0;
    /// Tunable Real parameter, start 1.
    pub(crate) const K: Vr = 1;
    /// Integer parameter, min 1, start 3.
    pub(crate) const N: Vr = 2;
    /// String parameter, start "tiny"; "fail" makes initialisation fail, "step-fail" a step.
    pub(crate) const LABEL: Vr = 3;
    /// Real input, start 0; 13 makes the model panic.
    pub(crate) const U: Vr = 4;
    /// Boolean input, start true; false holds the state.
    pub(crate) const ENABLED: Vr = 5;
    /// Real output x = ∫ n·u dt, no direct feedthrough.
    pub(crate) const X: Vr = 6;
    /// Real output y = k·gain·u + x, direct feedthrough from u.
    pub(crate) const Y: Vr = 7;
    /// Calculated parameter 2·gain.
    pub(crate) const GAIN2: Vr = 8;
    /// Integer output: steps taken.
    pub(crate) const STEPS: Vr = 9;
    /// Real local, not settable.
    pub(crate) const SCRATCH: Vr = 10;
}

/// Dynamic state of the tiny model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Tiny {
    pub(crate) x: f64,
    pub(crate) steps: i32,
}

/// The variable table of [`Tiny`].
pub(crate) fn tiny_vars() -> VarTable {
    let mut t = VarTable::new();
    assert_eq!(
        t.parameter_in("gain", 2.0, None, 0.0, 10.0, "output gain"),
        vr::GAIN
    );
    let k = t.push(Variable {
        name: "k".into(),
        ty: VarType::Real,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        initial: Some(Initial::Exact),
        start: Some(Start::Real(1.0)),
        unit: None,
        description: "tunable factor".into(),
        min: None,
        max: None,
        dependencies: Dependencies::None,
    });
    assert_eq!(k, vr::K);
    assert_eq!(t.parameter_int("n", 3, Some(1), "rate multiplier"), vr::N);
    assert_eq!(t.parameter_string("label", "tiny", "a label"), vr::LABEL);
    assert_eq!(t.input("u", Some("m/s"), "rate"), vr::U);
    let enabled = t.push(Variable {
        name: "enabled".into(),
        ty: VarType::Boolean,
        causality: Causality::Input,
        variability: Variability::Discrete,
        initial: None,
        start: Some(Start::Boolean(true)),
        unit: None,
        description: "integrate u".into(),
        min: None,
        max: None,
        dependencies: Dependencies::None,
    });
    assert_eq!(enabled, vr::ENABLED);
    assert_eq!(t.output("x", Some("m"), "integral of n u"), vr::X);
    let y = t.output_depending("y", Some("m"), "k gain u + x", Dependencies::Inputs(vec![vr::U]));
    assert_eq!(y, vr::Y);
    let gain2 = t.push(Variable {
        name: "gain2".into(),
        ty: VarType::Real,
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Calculated),
        start: None,
        unit: None,
        description: "2 gain".into(),
        min: None,
        max: None,
        dependencies: Dependencies::None,
    });
    assert_eq!(gain2, vr::GAIN2);
    let steps = t.push(Variable {
        name: "steps".into(),
        ty: VarType::Integer,
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        start: None,
        unit: None,
        description: "steps taken".into(),
        min: None,
        max: None,
        dependencies: Dependencies::None,
    });
    assert_eq!(steps, vr::STEPS);
    let scratch = t.push(Variable {
        name: "scratch".into(),
        ty: VarType::Real,
        causality: Causality::Local,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        start: None,
        unit: None,
        description: "internal".into(),
        min: None,
        max: None,
        dependencies: Dependencies::None,
    });
    assert_eq!(scratch, vr::SCRATCH);
    t
}

pub(crate) fn tiny_description() -> ModelDescription {
    let info = ModelInfo {
        model_name: "Tiny & <small>".into(),
        model_identifier: Tiny::MODEL_IDENTIFIER,
        description: "A test model of the export layer".into(),
        version: "1.2.3",
    };
    ModelDescription::new(info, tiny_vars(), Some((0.0, 10.0, 0.1)))
}

impl Tiny {
    fn write_outputs(&self, v: &mut Values) {
        v.real[vr::X] = self.x;
        v.real[vr::Y] = v.real[vr::K] * v.real[vr::GAIN] * v.real[vr::U] + self.x;
        v.real[vr::GAIN2] = 2.0 * v.real[vr::GAIN];
        v.int[vr::STEPS] = self.steps;
    }
}

impl Model for Tiny {
    const MODEL_IDENTIFIER: &'static str = "tiny";
    type Static = ();

    fn instantiate(resources: Option<&Path>) -> Result<(Self, Arc<()>, Arc<ModelDescription>), String> {
        if let Some(dir) = resources {
            if !dir.is_dir() {
                return Err(format!("resources folder {} does not exist", dir.display()));
            }
        }
        Ok((
            Tiny { x: 0.0, steps: 0 },
            Arc::new(()),
            Arc::new(tiny_description()),
        ))
    }

    fn initialize(&mut self, _st: &(), v: &mut Values, _ctx: &mut Ctx, _t0: f64) -> Result<(), String> {
        if v.string[vr::LABEL] == "fail" {
            return Err("label says fail".into());
        }
        self.x = 0.0;
        self.steps = 0;
        self.write_outputs(v);
        Ok(())
    }

    fn do_step(&mut self, _st: &(), v: &mut Values, ctx: &mut Ctx, _t: f64, h: f64) -> Result<(), String> {
        let u = v.real[vr::U];
        if u == 13.0 {
            panic!("thirteen");
        }
        if v.string[vr::LABEL] == "step-fail" {
            return Err("label says step-fail".into());
        }
        if u < 0.0 {
            ctx.warning("u is negative");
        }
        if v.boolean[vr::ENABLED] {
            self.x += f64::from(v.int[vr::N]) * u * h;
        }
        self.steps += 1;
        self.write_outputs(v);
        Ok(())
    }

    fn update_outputs(&mut self, _st: &(), v: &mut Values, _ctx: &mut Ctx, _t: f64) -> Result<(), String> {
        self.write_outputs(v);
        Ok(())
    }

    fn check_state(&self, _st: &()) -> Result<(), String> {
        if self.x.is_finite() {
            Ok(())
        } else {
            Err(format!("x = {}", self.x))
        }
    }
}

/// A fresh empty folder under the system's temporary folder, removed on drop (the crate has
/// no dependency for that, and one is not worth adding for the tests).
pub(crate) struct TempDir(std::path::PathBuf);

impl TempDir {
    pub(crate) fn new() -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("fmi2-slave-test-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }

    pub(crate) fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
