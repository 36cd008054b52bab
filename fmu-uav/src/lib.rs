//! `uav.fmu`: the quadrotor of eq. (UAV) with its inner attitude loop and actuator
//! saturation (docs/model.md#plants-and-saturation), steered in x, y, z by the agent's
//! leader observer and VPPB formation controller (`fmu_agent::AgentModel`).
//!
//! State (30): the plant's 12 ([x, y, z, vx, vy, vz, φ, θ, ψ, φ̇, θ̇, ψ̇]) then, per
//! dimension, the channel's 6.
#![forbid(unsafe_code)]

mod plant;

use std::f64::consts::FRAC_PI_2;

use fmi2_slave::{ModelDescription, Vr};
use fmu_agent::table::{Decl, Unit};
use fmu_agent::{state_len, variables, AgentDefaults, AgentModel, AgentVars, Plant};
use formation_control::actuator::faulted;
use formation_control::saturation::{
    attitude_command_with, attitude_torques, saturate_uav_with, thrust_with, AttitudeGains, UavLimits,
};
use formation_control::trajectory::FormationOffset;
use plant::{euler_trig, uav_derivative_with, EulerTrig, UavPlantParams};

/// The UAV model: the quadrotor under the agent's observer and controller in x, y, z.
pub type Uav = AgentModel<UavPlant, 3, { state_len::<UavPlant, 3>() }>;
/// The value references of [`Uav`].
pub type UavVars = AgentVars<UavPlant, 3>;

/// The variable table and its value references.
pub fn describe() -> (ModelDescription, UavVars) {
    fmu_agent::describe()
}

/// Body of documentation/index.html.
pub fn documentation() -> String {
    fmu_agent::documentation::<UavPlant, 3>()
}

const M: Unit = Some("m");
const MS: Unit = Some("m/s");
const MS2: Unit = Some("m/s2");
const KG: Unit = Some("kg");
const KG_M2: Unit = Some("kg.m2");
const N: Unit = Some("N");
const N_M: Unit = Some("N.m");
const RAD: Unit = Some("rad");
const RAD_S: Unit = Some("rad/s");
const INF: f64 = f64::INFINITY;

variables! {
    /// The quadrotor's parameters: eq. (UAV), the saturation and the attitude loop
    /// (docs/model.md#plants-and-saturation).
    pub(crate) struct ParamVars(p: &UavPlantParams, lim: &UavLimits, att: &AttitudeGains) {
        m: parameter("m", p.mass, KG, 1e-9..=INF, "Mass m_a (eq. UAV)"),
        g: parameter("g", p.g, MS2, 0.0..=INF, "Gravity g (eq. UAV)"),
        ix: parameter("Ix", p.ix, KG_M2, 1e-12..=INF, "Roll inertia I_x (eq. UAV)"),
        iy: parameter("Iy", p.iy, KG_M2, 1e-12..=INF, "Pitch inertia I_y (eq. UAV)"),
        iz: parameter("Iz", p.iz, KG_M2, 1e-12..=INF, "Yaw inertia I_z (eq. UAV)"),
        ir: parameter("Ir", p.ir, KG_M2, 0.0..=INF,
            "Rotor inertia I_r (eq. UAV; 0 in the scenario, see the model docs: scenario)"),
        omega_bar: parameter("omega_bar", p.omega_bar, RAD_S, ..,
            "Residual rotor speed in the gyroscopic term (eq. UAV)"),
        tilt_max: parameter("tilt_max", lim.tilt_max, RAD, 0.0..=FRAC_PI_2,
            "Largest tilt of the commanded thrust vector and of phi_d, theta_d (30 deg; see the model docs: plants-and-saturation)"),
        u1_max: parameter("U1_max", lim.thrust_max, N, 0.0..=INF,
            "Largest total thrust U1max (2 m g; see the model docs: plants-and-saturation)"),
        az_min_frac: parameter("az_min_frac", lim.az_min_frac, None, 0.0..=1.0,
            "Floor of g + a_z as a fraction of g (0.2; see the model docs: plants-and-saturation)"),
        torque_max: parameter("torque_max", 0.0, N_M, 0.0..=INF,
            "Limit on |U2|, |U3|, |U4|; 0 = no limit (see the model docs: plants-and-saturation)"),
        omega_att: parameter("omega_att", att.omega_rp, RAD_S, 0.0..=INF,
            "Roll/pitch loop natural frequency (40 rad/s; see the model docs: plants-and-saturation)"),
        zeta_att: parameter("zeta_att", att.zeta_rp, None, 0.0..=INF,
            "Roll/pitch loop damping ratio (1; see the model docs: plants-and-saturation)"),
        omega_yaw: parameter("omega_yaw", att.omega_yaw, RAD_S, 0.0..=INF,
            "Yaw loop natural frequency (20 rad/s; see the model docs: plants-and-saturation)"),
        zeta_yaw: parameter("zeta_yaw", att.zeta_yaw, None, 0.0..=INF,
            "Yaw loop damping ratio (1; see the model docs: plants-and-saturation)"),
        psi_d: parameter("psi_d", 0.0, RAD, .., "Desired yaw (0; see the model docs: plants-and-saturation)"),
        bias_u1: parameter("act_bias_U1", 0.0, N, ..,
            "Actuator bias b on the total thrust U1 in the fault window: applied = act_kappa U1 + b (see the model docs: actuator-faults)"),
        bias_u2: parameter("act_bias_U2", 0.0, N_M, ..,
            "Actuator bias b on the roll torque U2 in the fault window (see the model docs: actuator-faults)"),
        bias_u3: parameter("act_bias_U3", 0.0, N_M, ..,
            "Actuator bias b on the pitch torque U3 in the fault window (see the model docs: actuator-faults)"),
        bias_u4: parameter("act_bias_U4", 0.0, N_M, ..,
            "Actuator bias b on the yaw torque U4 in the fault window (see the model docs: actuator-faults)"),
    }
}

/// The initial-state parameters in state order, at the paper's UAV 1 (docs/model.md#scenario).
const INITIAL_STATE: [(&str, f64, Unit); 12] = [
    ("x0", 1.0, M),
    ("y0", 3.0, M),
    ("z0", 0.0, M),
    ("vx0", 0.0, MS),
    ("vy0", 0.0, MS),
    ("vz0", 0.0, MS),
    ("phi0", 0.0, RAD),
    ("theta0", 0.0, RAD),
    ("psi0", 0.0, RAD),
    ("p0", 0.0, RAD_S),
    ("q0", 0.0, RAD_S),
    ("r0", 0.0, RAD_S),
];

variables! {
    /// The quadrotor's own outputs.
    pub(crate) struct OutputVars() {
        phi: output("phi", RAD, "Roll angle"),
        theta: output("theta", RAD, "Pitch angle"),
        psi: output("psi", RAD, "Yaw angle"),
        u1: output("U1", N, "Total thrust U1"),
        u2: output("U2", N_M, "Roll torque U2"),
        u3: output("U3", N_M, "Pitch torque U3"),
        u4: output("U4", N_M, "Yaw torque U4"),
    }
}

variables! {
    /// The thrust and torques the quadrotor receives: U1..U4 outside an actuator fault
    /// window, act_kappa U + act_bias_U inside (locals, so that a run recording every output
    /// is unchanged; docs/model.md#actuator-faults).
    pub(crate) struct AppliedVars() {
        u1: local("U1_applied", N, "Total thrust the rotors apply (act_kappa U1 + act_bias_U1 in the actuator fault window)"),
        u2: local("U2_applied", N_M, "Roll torque applied (act_kappa U2 + act_bias_U2 in the actuator fault window)"),
        u3: local("U3_applied", N_M, "Pitch torque applied (act_kappa U3 + act_bias_U3 in the actuator fault window)"),
        u4: local("U4_applied", N_M, "Yaw torque applied (act_kappa U4 + act_bias_U4 in the actuator fault window)"),
    }
}

/// Value references of the quadrotor's variables.
#[derive(Debug)]
pub struct UavPlantVars {
    params: ParamVars,
    x0: [Vr; 12],
    outputs: OutputVars,
    applied: AppliedVars,
}

/// The quadrotor with its saturation and attitude loop.
#[derive(Clone, Copy, Debug)]
pub struct UavPlant {
    params: UavPlantParams,
    lim: UavLimits,
    att: AttitudeGains,
    psi_d: f64,
    /// b of [U1, U2, U3, U4] in the actuator fault window (docs/model.md#actuator-faults).
    bias: [f64; 4],
    /// tan(tilt_max) and (sin ψ_d, cos ψ_d): functions of the parameters, taken once per
    /// step rather than in each of its stages.
    tan_tilt: f64,
    psi_d_trig: (f64, f64),
}

impl Plant<3> for UavPlant {
    const MODEL_IDENTIFIER: &'static str = "uav";
    const DESCRIPTION: &'static str = "Quadrotor UAV (eq. UAV) with inner attitude loop, distributed prescribed-performance leader observer and VPPB sliding-mode formation controller with saturation";
    const DIMS: [&'static str; 3] = ["x", "y", "z"];
    const DOC_HTML: &'static str = include_str!("doc.html");

    type State = [f64; 12];
    type Vars = UavPlantVars;
    /// [U1, U2, U3, U4]: total thrust and the roll, pitch, yaw torques.
    type Controls = [f64; 4];
    /// sin and cos of φ, θ, ψ: R(φ, θ, ψ) and U1 read them.
    type Pose = EulerTrig;

    fn defaults() -> AgentDefaults<3> {
        AgentDefaults {
            k_s: [5.0, 5.0, 10.0],
            offset: FormationOffset::paper_uav(1),
        }
    }

    fn declare(decl: &mut Decl<'_>) -> UavPlantVars {
        UavPlantVars {
            params: ParamVars::declare(decl, &UavPlantParams::paper(), &UavLimits::paper(), &AttitudeGains::paper()),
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

    fn read(vars: &UavPlantVars, r: &[f64]) -> Self {
        let p = &vars.params;
        // torque_max = 0 means no limit.
        let torque_max = if r[p.torque_max] > 0.0 {
            r[p.torque_max]
        } else {
            f64::INFINITY
        };
        let lim = UavLimits {
            mass: r[p.m],
            g: r[p.g],
            tilt_max: r[p.tilt_max],
            thrust_max: r[p.u1_max],
            az_min_frac: r[p.az_min_frac],
        };
        Self {
            params: UavPlantParams {
                mass: r[p.m],
                g: r[p.g],
                ix: r[p.ix],
                iy: r[p.iy],
                iz: r[p.iz],
                ir: r[p.ir],
                omega_bar: r[p.omega_bar],
            },
            lim,
            att: AttitudeGains {
                omega_rp: r[p.omega_att],
                zeta_rp: r[p.zeta_att],
                omega_yaw: r[p.omega_yaw],
                zeta_yaw: r[p.zeta_yaw],
                torque_max,
            },
            psi_d: r[p.psi_d],
            bias: [r[p.bias_u1], r[p.bias_u2], r[p.bias_u3], r[p.bias_u4]],
            tan_tilt: lim.tan_tilt(),
            psi_d_trig: r[p.psi_d].sin_cos(),
        }
    }

    fn initial_state(vars: &UavPlantVars, r: &[f64]) -> [f64; 12] {
        vars.x0.map(|vr| r[vr])
    }

    fn position(x: &[f64; 12]) -> [f64; 3] {
        [x[0], x[1], x[2]]
    }

    fn pose(x: &[f64; 12]) -> EulerTrig {
        euler_trig(x[6], x[7], x[8])
    }

    fn velocity(&self, x: &[f64; 12], _pose: &EulerTrig) -> [f64; 3] {
        [x[3], x[4], x[5]]
    }

    /// u = sat(v), then the attitude that tilts the thrust along u and the thrust and
    /// torques that reach it (docs/model.md#plants-and-saturation).
    fn actuate(&self, x: &[f64; 12], pose: &EulerTrig, v: [f64; 3]) -> ([f64; 3], [f64; 4]) {
        let [_, _, _, _, _, _, phi, theta, psi, phi_dot, theta_dot, psi_dot] = *x;
        let u = saturate_uav_with(v, &self.lim, self.tan_tilt);
        let cmd = attitude_command_with(u, self.psi_d, self.psi_d_trig, &self.lim);
        let [(_, cos_phi), (_, cos_theta), _] = *pose;
        let u1 = thrust_with(u[2], cos_phi, cos_theta, &self.lim);
        let attitude = [phi, theta, psi, phi_dot, theta_dot, psi_dot];
        let [u2, u3, u4] = attitude_torques(&attitude, &cmd, self.params.inertia(), &self.att);
        (u, [u1, u2, u3, u4])
    }

    /// κ·U + b on the thrust and the three torques (docs/model.md#actuator-faults).
    fn faulted(&self, controls: &[f64; 4], kappa: f64) -> [f64; 4] {
        faulted(*controls, kappa, self.bias)
    }

    fn derivative(&self, x: &[f64; 12], pose: &EulerTrig, controls: &[f64; 4]) -> [f64; 12] {
        uav_derivative_with(x, pose, controls, &self.params)
    }

    fn write_outputs(
        vars: &UavPlantVars,
        x: &[f64; 12],
        commanded: &[f64; 4],
        applied: &[f64; 4],
        r: &mut [f64],
    ) {
        let o = &vars.outputs;
        r[o.phi] = x[6];
        r[o.theta] = x[7];
        r[o.psi] = x[8];
        let [u1, u2, u3, u4] = *commanded;
        r[o.u1] = u1;
        r[o.u2] = u2;
        r[o.u3] = u3;
        r[o.u4] = u4;
        let a = &vars.applied;
        let [u1, u2, u3, u4] = *applied;
        r[a.u1] = u1;
        r[a.u2] = u2;
        r[a.u3] = u3;
        r[a.u4] = u4;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_slave::VarTable;

    /// The quadrotor with its parameters' start values, then `set` applied by name.
    fn plant(set: &[(&str, f64)]) -> UavPlant {
        let mut table = VarTable::new();
        let vars = UavPlant::declare(&mut Decl::new(&mut table));
        let mut v = table.start_values();
        for (name, x) in set {
            v.real[table.find(name).unwrap()] = *x;
        }
        UavPlant::read(&vars, &v.real)
    }

    #[test]
    fn a_fault_scales_every_channel_and_adds_its_own_bias() {
        let p = plant(&[
            ("act_bias_U1", 1.5),
            ("act_bias_U2", -0.01),
            ("act_bias_U3", 0.02),
            ("act_bias_U4", 0.005),
        ]);
        let c = [20.0, 0.1, -0.2, 0.04];
        let want = [
            0.6 * 20.0 + 1.5,
            0.6 * 0.1 - 0.01,
            0.6 * -0.2 + 0.02,
            0.6 * 0.04 + 0.005,
        ];
        assert_eq!(p.faulted(&c, 0.6), want);
        // The default biases are 0: κ alone.
        assert_eq!(plant(&[]).faulted(&c, 0.5), c.map(|x| 0.5 * x));
    }
}
