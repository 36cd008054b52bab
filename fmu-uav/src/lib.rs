//! `uav.fmu`: quadrotor of eq. (UAV) with the inner attitude loop, the distributed
//! prescribed-performance leader observer and the VPPB sliding-mode formation controller
//! with actuator saturation (SPEC §3–§5).
//!
//! State (30): the plant's 12 ([x, y, z, vx, vy, vz, φ, θ, ψ, φ̇, θ̇, ψ̇]) then, per dimension
//! x, y, z, the channel's 6 ([ζp, ζv, ᾱ1, ᾱ2, q1, q2]). Everything is integrated together
//! with fixed-step RK4, the network inputs held over the communication step.
#![forbid(unsafe_code)]

pub mod plant;

use std::path::Path;
use std::sync::Arc;

use fmi2_slave::{Ctx, Model, ModelDescription, ModelInfo, Values, VarTable, Vr};
use fmu_agent::{AgentDefaults, AgentParams, AgentVars};
use formation_control::channel::{
    channel_derivative, channel_eval, ChannelEval, ChannelInputs, ChannelState,
};
use formation_control::observer::ReferenceMode;
use formation_control::saturation::{
    attitude_command, attitude_torques, saturate_uav, thrust, AttitudeGains, UavLimits,
};
use formation_control::trajectory::FormationOffset;
use plant::{uav_derivative, UavPlantParams};
use serde::{Deserialize, Serialize};

pub const MODEL_IDENTIFIER: &str = "uav";
const DIMS: [&str; 3] = ["x", "y", "z"];
const N: usize = 12 + 3 * ChannelState::LEN;

/// Value references of the UAV-specific variables.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct UavVars {
    pub agent: AgentVars,
    pub mass: Vr,
    pub g: Vr,
    pub ix: Vr,
    pub iy: Vr,
    pub iz: Vr,
    pub ir: Vr,
    pub omega_bar: Vr,
    pub tilt_max: Vr,
    pub thrust_max: Vr,
    pub az_min_frac: Vr,
    pub torque_max: Vr,
    pub omega_att: Vr,
    pub zeta_att: Vr,
    pub omega_yaw: Vr,
    pub zeta_yaw: Vr,
    pub psi_d: Vr,
    /// Initial plant state, in state order.
    pub x0: [Vr; 12],
    pub phi: Vr,
    pub theta: Vr,
    pub psi: Vr,
    pub u_out: [Vr; 4],
}

/// The variable table and its value references; the same function feeds the binary and
/// the packager, so modelDescription.xml cannot drift from the code.
pub fn describe() -> (ModelDescription, UavVars) {
    let mut t = VarTable::new();
    let p = UavPlantParams::paper();
    let lim = UavLimits::paper();
    let att = AttitudeGains::paper();
    let d = FormationOffset::paper_uav(1);
    let agent = fmu_agent::declare(
        &mut t,
        &DIMS,
        &AgentDefaults {
            k_s: [5.0, 5.0, 10.0],
            radius: d.radius,
            omega: d.omega,
            phase: d.phase,
        },
    );
    let inf = f64::INFINITY;
    let kg = Some("kg");
    let mass = t.parameter_in("m", p.mass, kg, 1e-9, inf, "Mass m_a (eq. UAV)");
    let g = t.parameter_in("g", p.g, Some("m/s2"), 0.0, inf, "Gravity g (eq. UAV)");
    let ix = t.parameter_in(
        "Ix",
        p.ix,
        Some("kg.m2"),
        1e-12,
        inf,
        "Roll inertia I_x (eq. UAV)",
    );
    let iy = t.parameter_in(
        "Iy",
        p.iy,
        Some("kg.m2"),
        1e-12,
        inf,
        "Pitch inertia I_y (eq. UAV)",
    );
    let iz = t.parameter_in("Iz", p.iz, Some("kg.m2"), 1e-12, inf, "Yaw inertia I_z (eq. UAV)");
    let ir = t.parameter_in(
        "Ir",
        p.ir,
        Some("kg.m2"),
        0.0,
        inf,
        "Rotor inertia I_r (eq. UAV; SPEC 1 chooses 0)",
    );
    let omega_bar = t.parameter(
        "omega_bar",
        p.omega_bar,
        Some("rad/s"),
        "Residual rotor speed in the gyroscopic term (eq. UAV)",
    );
    let tilt_max = t.parameter_in(
        "tilt_max",
        lim.tilt_max,
        Some("rad"),
        0.0,
        std::f64::consts::FRAC_PI_2,
        "Largest tilt of the commanded thrust vector and of phi_d, theta_d (SPEC 5: 30 deg)",
    );
    let thrust_max = t.parameter_in(
        "U1_max",
        lim.thrust_max,
        Some("N"),
        0.0,
        inf,
        "Largest total thrust U1max (SPEC 5: 2 m g)",
    );
    let az_min_frac = t.parameter_in(
        "az_min_frac",
        lim.az_min_frac,
        None,
        0.0,
        1.0,
        "Floor of g + a_z as a fraction of g (SPEC 5: 0.2)",
    );
    let torque_max = t.parameter_in(
        "torque_max",
        0.0,
        Some("N.m"),
        0.0,
        inf,
        "Limit on |U2|, |U3|, |U4|; 0 = no limit (SPEC 5)",
    );
    let omega_att = t.parameter_in(
        "omega_att",
        att.omega_rp,
        Some("rad/s"),
        0.0,
        inf,
        "Roll/pitch loop natural frequency (SPEC 5: 40 rad/s)",
    );
    let zeta_att = t.parameter_in(
        "zeta_att",
        att.zeta_rp,
        None,
        0.0,
        inf,
        "Roll/pitch loop damping ratio (SPEC 5: 1)",
    );
    let omega_yaw = t.parameter_in(
        "omega_yaw",
        att.omega_yaw,
        Some("rad/s"),
        0.0,
        inf,
        "Yaw loop natural frequency (SPEC 5: 20 rad/s)",
    );
    let zeta_yaw = t.parameter_in(
        "zeta_yaw",
        att.zeta_yaw,
        None,
        0.0,
        inf,
        "Yaw loop damping ratio (SPEC 5: 1)",
    );
    let psi_d = t.parameter("psi_d", 0.0, Some("rad"), "Desired yaw (SPEC 5: 0)");
    let names = [
        "x0", "y0", "z0", "vx0", "vy0", "vz0", "phi0", "theta0", "psi0", "p0", "q0", "r0",
    ];
    let units = [
        "m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s",
    ];
    let start = [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut x0 = [0; 12];
    for i in 0..12 {
        x0[i] = t.parameter(
            names[i],
            start[i],
            Some(units[i]),
            &format!(
                "Initial plant state {} (SPEC 1; the observer starts at the initial position)",
                names[i]
            ),
        );
    }
    let phi = t.output("phi", Some("rad"), "Roll angle");
    let theta = t.output("theta", Some("rad"), "Pitch angle");
    let psi = t.output("psi", Some("rad"), "Yaw angle");
    let u_out = [
        t.output("U1", Some("N"), "Total thrust U1"),
        t.output("U2", Some("N.m"), "Roll torque U2"),
        t.output("U3", Some("N.m"), "Pitch torque U3"),
        t.output("U4", Some("N.m"), "Yaw torque U4"),
    ];
    let info = ModelInfo {
        model_name: "uav".into(),
        model_identifier: MODEL_IDENTIFIER,
        description: "Quadrotor UAV (eq. UAV) with inner attitude loop, distributed prescribed-performance leader observer and VPPB sliding-mode formation controller with saturation".into(),
        version: env!("CARGO_PKG_VERSION"),
    };
    let vars = UavVars {
        agent,
        mass,
        g,
        ix,
        iy,
        iz,
        ir,
        omega_bar,
        tilt_max,
        thrust_max,
        az_min_frac,
        torque_max,
        omega_att,
        zeta_att,
        omega_yaw,
        zeta_yaw,
        psi_d,
        x0,
        phi,
        theta,
        psi,
        u_out,
    };
    (ModelDescription::new(info, t, Some((0.001, 40.0, 0.001))), vars)
}

/// Parameters of one call, read from the values.
struct Params {
    agent: AgentParams,
    plant: UavPlantParams,
    lim: UavLimits,
    att: AttitudeGains,
    psi_d: f64,
}

/// What the right-hand side produces besides the derivative (for the outputs).
struct Signals {
    ch: [ChannelEval; 3],
    u: [f64; 3],
    controls: [f64; 4],
}

impl UavVars {
    fn params(&self, v: &Values, mode: ReferenceMode) -> Params {
        let r = &v.real;
        let torque_max = if r[self.torque_max] > 0.0 {
            r[self.torque_max]
        } else {
            f64::INFINITY
        };
        Params {
            agent: self.agent.params(v, mode),
            plant: UavPlantParams {
                mass: r[self.mass],
                g: r[self.g],
                ix: r[self.ix],
                iy: r[self.iy],
                iz: r[self.iz],
                ir: r[self.ir],
                omega_bar: r[self.omega_bar],
            },
            lim: UavLimits {
                mass: r[self.mass],
                g: r[self.g],
                tilt_max: r[self.tilt_max],
                thrust_max: r[self.thrust_max],
                az_min_frac: r[self.az_min_frac],
            },
            att: AttitudeGains {
                omega_rp: r[self.omega_att],
                zeta_rp: r[self.zeta_att],
                omega_yaw: r[self.omega_yaw],
                zeta_yaw: r[self.zeta_yaw],
                torque_max,
            },
            psi_d: r[self.psi_d],
        }
    }
}

fn channel_state(x: &[f64; N], l: usize) -> ChannelState {
    let o = 12 + l * ChannelState::LEN;
    let mut a = [0.0; ChannelState::LEN];
    a.copy_from_slice(&x[o..o + ChannelState::LEN]);
    ChannelState::from_array(&a)
}

/// ẋ of the whole agent at (t, x); `branch_t` picks the branch of piecewise signals.
fn rhs(
    p: &Params,
    inp: &[ChannelInputs; 3],
    t: f64,
    branch_t: f64,
    x: &[f64; N],
    dx: &mut [f64; N],
) -> Signals {
    let offset = p.agent.offset.eval(t);
    let ch: [ChannelEval; 3] = std::array::from_fn(|l| {
        channel_eval(
            &p.agent.channels[l],
            &channel_state(x, l),
            &inp[l],
            x[l],
            x[3 + l],
            offset.h_p[l],
            offset.h_v[l],
            offset.h_a[l],
            t,
            branch_t,
        )
    });
    let v = [ch[0].vppb.v, ch[1].vppb.v, ch[2].vppb.v];
    let u = saturate_uav(v, &p.lim);
    let cmd = attitude_command(u, p.psi_d, &p.lim);
    let u1 = thrust(u[2], x[6], x[7], &p.lim);
    let att = [x[6], x[7], x[8], x[9], x[10], x[11]];
    let [u2, u3, u4] = attitude_torques(&att, &cmd, p.plant.inertia(), &p.att);
    let controls = [u1, u2, u3, u4];
    let mut xp = [0.0; 12];
    xp.copy_from_slice(&x[..12]);
    dx[..12].copy_from_slice(&uav_derivative(&xp, &controls, &p.plant));
    for l in 0..3 {
        let d = channel_derivative(&p.agent.channels[l], &channel_state(x, l), &ch[l], u[l] - v[l]);
        let o = 12 + l * ChannelState::LEN;
        dx[o..o + ChannelState::LEN].copy_from_slice(&d.to_array());
    }
    Signals { ch, u, controls }
}

/// The UAV's dynamic state (what an FMU state snapshot holds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Uav {
    x: [f64; N],
    mode: ReferenceMode,
    clamps: u64,
}

impl Uav {
    /// Writes every output at time t from the state and the held inputs.
    fn write_outputs(&mut self, vars: &UavVars, p: &Params, v: &mut Values, ctx: &mut Ctx, t: f64) {
        let inp = inputs(vars, v);
        let x = self.x;
        let mut dx = [0.0; N];
        let s = rhs(p, &inp, t, t, &x, &mut dx);
        if s.ch.iter().any(|c| c.obs.clamped) {
            if self.clamps == 0 {
                ctx.warning(format!(
                    "t = {t}: |xi_p/rho| >= 1, prescribed performance of the observer lost; clamped to keep going (reported once)"
                ));
            }
            self.clamps += 1;
        }
        let offset = p.agent.offset.eval(t);
        for l in 0..3 {
            vars.agent.write_channel(
                v,
                l,
                &p.agent,
                &channel_state(&x, l),
                &s.ch[l],
                s.u[l],
                x[l],
                x[3 + l],
                &offset,
                t,
            );
        }
        let r = &mut v.real;
        r[vars.phi] = x[6];
        r[vars.theta] = x[7];
        r[vars.psi] = x[8];
        for (vr, c) in vars.u_out.iter().zip(s.controls) {
            r[*vr] = c;
        }
        r[vars.agent.observer_clamps] = self.clamps as f64;
    }
}

fn inputs(vars: &UavVars, v: &Values) -> [ChannelInputs; 3] {
    std::array::from_fn(|l| vars.agent.inputs(v, l))
}

impl Model for Uav {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    type Static = UavVars;

    fn instantiate(_resources: Option<&Path>) -> Result<(Self, Arc<UavVars>, Arc<ModelDescription>), String> {
        let (desc, vars) = describe();
        let model = Uav {
            x: [0.0; N],
            mode: ReferenceMode::Observer,
            clamps: 0,
        };
        Ok((model, Arc::new(vars), Arc::new(desc)))
    }

    fn initialize(&mut self, vars: &UavVars, v: &mut Values, ctx: &mut Ctx, t0: f64) -> Result<(), String> {
        fmu_agent::check_start_time(t0)?;
        self.mode = vars.agent.mode(v)?;
        self.clamps = 0;
        let mut x = [0.0; N];
        for (xi, vr) in x.iter_mut().zip(vars.x0) {
            *xi = v.real[vr];
        }
        for l in 0..3 {
            let mut c = ChannelState::default();
            c.obs.zeta_p = x[l] + v.real[vars.agent.dims[l].zeta_p0_offset];
            let o = 12 + l * ChannelState::LEN;
            x[o..o + ChannelState::LEN].copy_from_slice(&c.to_array());
        }
        self.x = x;
        let p = vars.params(v, self.mode);
        self.write_outputs(vars, &p, v, ctx, t0);
        Ok(())
    }

    fn do_step(
        &mut self,
        vars: &UavVars,
        v: &mut Values,
        ctx: &mut Ctx,
        t: f64,
        h: f64,
    ) -> Result<(), String> {
        let p = vars.params(v, self.mode);
        let inp = inputs(vars, v);
        fmu_agent::integrate(
            &mut self.x,
            t,
            h,
            p.agent.max_internal_step,
            |tt, branch_t, xx, dx| {
                rhs(&p, &inp, tt, branch_t, xx, dx);
            },
        )?;
        self.write_outputs(vars, &p, v, ctx, t + h);
        Ok(())
    }

    fn check_state(&self, _vars: &UavVars) -> Result<(), String> {
        fmu_agent::check_finite_state(&self.x)
    }
}

/// Body of documentation/index.html.
pub fn documentation() -> String {
    format!(
        r#"<h2>Plant (eq. UAV)</h2>
<pre>
ẍ = (cφ sθ cψ + sφ sψ) U1/m     ÿ = (cφ sθ sψ − sφ cψ) U1/m     z̈ = cφ cθ U1/m − g
φ̈ = θ̇ψ̇ (Iy − Iz)/Ix − (Ir/Ix) θ̇ ω̄ + U2/Ix    θ̈ = φ̇ψ̇ (Iz − Ix)/Iy − (Ir/Iy) φ̇ ω̄ + U3/Iy    ψ̈ = φ̇θ̇ (Ix − Iy)/Iz + U4/Iz
</pre>
<h2>Saturation and inner attitude loop (SPEC §5)</h2>
<p>The virtual control v = (a_x, a_y, a_z) is saturated: g + a_z ∈ [0.2 g, U1max/m], then the tilt cone (30°), then total thrust ≤ U1max = 2mg.
From u: φ_d = asin((a_x sinψ_d − a_y cosψ_d)/|a|), θ_d = atan2(a_x cosψ_d + a_y sinψ_d, g + a_z), each clamped to ±30°; U1 = m(g + a_z)/(cosφ cosθ) clamped to [0, U1max];
U2 = Ix(ω²(φ_d − φ) − 2ζωφ̇ − θ̇ψ̇(Iy − Iz)/Ix) and likewise U3, U4 (ω = 40 rad/s roll/pitch, 20 rad/s yaw), optionally clipped to ±torque_max.</p>
{}"#,
        fmu_agent::CONTROLLER_DOC_HTML
    )
}
