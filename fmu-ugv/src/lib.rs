//! `ugv.fmu`: the two-wheeled robot of eq. (UGV) whose offset point is feedback-linearised
//! and mapped to saturated wheel torques (docs/model.md#plants-and-saturation), steered in
//! x, y by the agent's leader observer and VPPB formation controller
//! (`fmu_agent::AgentModel`).
//!
//! State (17): the plant's 5 ([x, y, θ, v, ω], (x, y) the offset point) then, per
//! dimension, the channel's 6.
#![forbid(unsafe_code)]

mod plant;

use fmi2_slave::{ModelDescription, Vr};
use fmu_agent::table::{Decl, Unit};
use fmu_agent::{state_len, variables, AgentDefaults, AgentModel, AgentVars, Plant};
use formation_control::actuator::faulted;
use formation_control::trajectory::FormationOffset;
use formation_control::ugv::{ugv_actuation_with, UgvActuation, UgvParams};
use nalgebra::Rotation2;
use plant::{offset_point_velocity_with, ugv_derivative_with};

/// The UGV model: the robot under the agent's observer and controller in x, y.
pub type Ugv = AgentModel<UgvPlant, 2, { state_len::<UgvPlant, 2>() }>;
/// The value references of [`Ugv`].
pub type UgvVars = AgentVars<UgvPlant, 2>;

/// The variable table and its value references.
pub fn describe() -> (ModelDescription, UgvVars) {
    fmu_agent::describe()
}

/// Body of documentation/index.html.
pub fn documentation() -> String {
    fmu_agent::documentation::<UgvPlant, 2>()
}

const M: Unit = Some("m");
const MS: Unit = Some("m/s");
const MS2: Unit = Some("m/s2");
const KG: Unit = Some("kg");
const KG_M2: Unit = Some("kg.m2");
const N_M: Unit = Some("N.m");
const RAD: Unit = Some("rad");
const RAD_S: Unit = Some("rad/s");
const INF: f64 = f64::INFINITY;

variables! {
    /// The robot's parameters: eq. (UGV) and its actuator limits
    /// (docs/model.md#plants-and-saturation).
    pub(crate) struct ParamVars(p: &UgvParams) {
        m: parameter("m", p.mass, KG, 1e-9..=INF, "Mass m_g (eq. UGV)"),
        l_r: parameter("L_r", p.l_r, M, 1e-6..=INF,
            "Offset L_r of the controlled point ahead of the wheel axle (eq. UGV)"),
        d: parameter("d", p.d, M, 1e-9..=INF, "Half the distance between the wheels (eq. UGV)"),
        j: parameter("J", p.inertia, KG_M2, 1e-12..=INF, "Yaw moment of inertia J_g (eq. UGV)"),
        r: parameter("r", p.r, M, 1e-9..=INF, "Wheel radius (eq. UGV)"),
        accel_max: parameter("accel_max", p.accel_max, MS2, 0.0..=INF,
            "Limit on |u_x|, |u_y| before the torque mapping (see the model docs: plants-and-saturation)"),
        torque_max: parameter("torque_max", p.torque_max, N_M, 0.0..=INF,
            "Limit on |T1|, |T2| (see the model docs: plants-and-saturation)"),
        bias_t1: parameter("act_bias_T1", 0.0, N_M, ..,
            "Actuator bias b on the right wheel torque T1 in the fault window: applied = act_kappa T1 + b (see the model docs: actuator-faults)"),
        bias_t2: parameter("act_bias_T2", 0.0, N_M, ..,
            "Actuator bias b on the left wheel torque T2 in the fault window (see the model docs: actuator-faults)"),
    }
}

/// The initial-state parameters in state order, at the paper's UGV 6 (docs/model.md#scenario).
const INITIAL_STATE: [(&str, f64, Unit); 5] = [
    ("x0", 0.0, M),
    ("y0", 1.5, M),
    ("heading0", 0.0, RAD),
    ("speed0", 0.0, MS),
    ("yaw_rate0", 0.0, RAD_S),
];

variables! {
    /// The robot's own outputs.
    pub(crate) struct OutputVars() {
        theta: output("heading", RAD, "Heading theta"),
        v: output("speed", MS, "Forward speed v"),
        omega: output("yaw_rate", RAD_S, "Yaw rate omega"),
        t1: output("T1", N_M, "Right wheel torque T1"),
        t2: output("T2", N_M, "Left wheel torque T2"),
    }
}

variables! {
    /// The wheel torques the robot receives: T1, T2 outside an actuator fault window,
    /// act_kappa T + act_bias_T inside (locals, so that a run recording every output is
    /// unchanged; docs/model.md#actuator-faults).
    pub(crate) struct AppliedVars() {
        t1: local("T1_applied", N_M, "Right wheel torque applied (act_kappa T1 + act_bias_T1 in the actuator fault window)"),
        t2: local("T2_applied", N_M, "Left wheel torque applied (act_kappa T2 + act_bias_T2 in the actuator fault window)"),
    }
}

/// Value references of the robot's variables.
#[derive(Debug)]
pub struct UgvPlantVars {
    params: ParamVars,
    x0: [Vr; 5],
    outputs: OutputVars,
    applied: AppliedVars,
}

/// The robot with its actuator limits and the biases [b_T1, b_T2] of an actuator fault
/// (docs/model.md#actuator-faults).
#[derive(Clone, Copy, Debug)]
pub struct UgvPlant(UgvParams, [f64; 2]);

impl Plant<2> for UgvPlant {
    const MODEL_IDENTIFIER: &'static str = "ugv";
    const DESCRIPTION: &'static str = "Two-wheeled UGV (eq. UGV) with feedback-linearised offset point and saturated wheel torques, distributed prescribed-performance leader observer and VPPB sliding-mode formation controller";
    const DIMS: [&'static str; 2] = ["x", "y"];
    const DOC_HTML: &'static str = include_str!("doc.html");

    type State = [f64; 5];
    type Vars = UgvPlantVars;
    type Controls = UgvActuation;
    /// R(θ): the kinematics and the feedback linearisation read it.
    type Pose = Rotation2<f64>;

    fn defaults() -> AgentDefaults<2> {
        AgentDefaults {
            k_s: [5.0, 5.0],
            offset: FormationOffset::paper_ugv(6),
        }
    }

    fn declare(decl: &mut Decl<'_>) -> UgvPlantVars {
        UgvPlantVars {
            params: ParamVars::declare(decl, &UgvParams::paper()),
            x0: INITIAL_STATE.map(|(name, start, unit)| {
                let description = format!(
                    "Initial plant state {name} (the observer starts at the initial position; see the model docs: scenario)"
                );
                decl.parameter(name, start, unit, .., &description)
            }),
            outputs: OutputVars::declare(decl),
            applied: AppliedVars::declare(decl),
        }
    }

    fn read(vars: &UgvPlantVars, r: &[f64]) -> Self {
        let p = &vars.params;
        let params = UgvParams {
            mass: r[p.m],
            l_r: r[p.l_r],
            d: r[p.d],
            inertia: r[p.j],
            r: r[p.r],
            accel_max: r[p.accel_max],
            torque_max: r[p.torque_max],
        };
        Self(params, [r[p.bias_t1], r[p.bias_t2]])
    }

    fn initial_state(vars: &UgvPlantVars, r: &[f64]) -> [f64; 5] {
        vars.x0.map(|vr| r[vr])
    }

    fn position(x: &[f64; 5]) -> [f64; 2] {
        [x[0], x[1]]
    }

    fn pose(x: &[f64; 5]) -> Rotation2<f64> {
        Rotation2::new(x[2])
    }

    fn velocity(&self, x: &[f64; 5], heading: &Rotation2<f64>) -> [f64; 2] {
        offset_point_velocity_with(x, heading, self.0.l_r)
    }

    /// Feedback linearisation of the offset point, with the per-axis and the torque limits
    /// (docs/model.md#plants-and-saturation).
    fn actuate(&self, x: &[f64; 5], heading: &Rotation2<f64>, v: [f64; 2]) -> ([f64; 2], UgvActuation) {
        let [_, _, _, speed, omega] = *x;
        let act = ugv_actuation_with(v, heading, speed, omega, &self.0);
        (act.u, act)
    }

    /// κ·T + b on both wheel torques (docs/model.md#actuator-faults); the other fields keep
    /// what the commanded torques realise, which is what the controller believes.
    fn faulted(&self, act: &UgvActuation, kappa: f64) -> UgvActuation {
        let [t1, t2] = faulted([act.t1, act.t2], kappa, self.1);
        UgvActuation { t1, t2, ..*act }
    }

    fn derivative(&self, x: &[f64; 5], heading: &Rotation2<f64>, act: &UgvActuation) -> [f64; 5] {
        ugv_derivative_with(x, heading, act.t1, act.t2, &self.0)
    }

    fn write_outputs(
        vars: &UgvPlantVars,
        x: &[f64; 5],
        commanded: &UgvActuation,
        applied: &UgvActuation,
        r: &mut [f64],
    ) {
        let o = &vars.outputs;
        r[o.theta] = x[2];
        r[o.v] = x[3];
        r[o.omega] = x[4];
        r[o.t1] = commanded.t1;
        r[o.t2] = commanded.t2;
        r[vars.applied.t1] = applied.t1;
        r[vars.applied.t2] = applied.t2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_slave::VarTable;

    /// The robot with its parameters' start values, then `set` applied by name.
    fn plant(set: &[(&str, f64)]) -> UgvPlant {
        let mut table = VarTable::new();
        let vars = UgvPlant::declare(&mut Decl::new(&mut table));
        let mut v = table.start_values();
        for (name, x) in set {
            v.real[table.find(name).unwrap()] = *x;
        }
        UgvPlant::read(&vars, &v.real)
    }

    #[test]
    fn a_fault_scales_both_wheel_torques_adds_their_biases_and_keeps_the_commanded_u() {
        let p = plant(&[("act_bias_T1", 0.02), ("act_bias_T2", -0.01)]);
        let x0 = [0.0, 0.0, 0.3, 0.5, 0.1];
        let act = p.actuate(&x0, &UgvPlant::pose(&x0), [1.0, -0.5]).1;
        let f = p.faulted(&act, 0.25);
        assert_eq!((f.t1, f.t2), (0.25 * act.t1 + 0.02, 0.25 * act.t2 - 0.01));
        // What the controller believes it realised is the command's.
        assert_eq!(f.u, act.u);
        // The plant moves under the faulted torques.
        let x = [0.0, 0.0, 0.3, 0.5, 0.1];
        let pose = UgvPlant::pose(&x);
        assert_ne!(p.derivative(&x, &pose, &f), p.derivative(&x, &pose, &act));
    }
}
