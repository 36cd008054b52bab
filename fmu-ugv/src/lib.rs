//! `ugv.fmu`: two-wheeled robot of eq. (UGV) whose offset point is feedback-linearised and
//! mapped to saturated wheel torques, with the same leader observer and VPPB controller as
//! the UAV (SPEC §3–§5).
//!
//! State (17): the plant's 5 ([x, y, θ, v, ω], (x, y) the offset point) then, per dimension
//! x, y, the channel's 6 ([ζp, ζv, ᾱ1, ᾱ2, q1, q2]).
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
use formation_control::trajectory::FormationOffset;
use formation_control::ugv::{ugv_actuation, UgvActuation, UgvParams};
use plant::ugv_derivative;
use serde::{Deserialize, Serialize};

pub const MODEL_IDENTIFIER: &str = "ugv";
const DIMS: [&str; 2] = ["x", "y"];
const N: usize = 5 + 2 * ChannelState::LEN;

/// Value references of the UGV-specific variables.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct UgvVars {
    pub agent: AgentVars,
    pub mass: Vr,
    pub l_r: Vr,
    pub d: Vr,
    pub inertia: Vr,
    pub r: Vr,
    pub accel_max: Vr,
    pub torque_max: Vr,
    /// Initial plant state, in state order.
    pub x0: [Vr; 5],
    pub heading: Vr,
    pub speed: Vr,
    pub yaw_rate: Vr,
    pub t1: Vr,
    pub t2: Vr,
}

/// The variable table and its value references (see `fmu_uav::describe`).
pub fn describe() -> (ModelDescription, UgvVars) {
    let mut t = VarTable::new();
    let p = UgvParams::paper();
    let d = FormationOffset::paper_ugv(6);
    let agent = fmu_agent::declare(
        &mut t,
        &DIMS,
        &AgentDefaults {
            k_s: [5.0, 5.0, 0.0],
            radius: d.radius,
            omega: d.omega,
            phase: d.phase,
        },
    );
    let inf = f64::INFINITY;
    let mass = t.parameter_in("m", p.mass, Some("kg"), 1e-9, inf, "Mass m_g (eq. UGV)");
    let l_r = t.parameter_in(
        "L_r",
        p.l_r,
        Some("m"),
        1e-6,
        inf,
        "Offset L_r of the controlled point ahead of the wheel axle (eq. UGV)",
    );
    let dd = t.parameter_in(
        "d",
        p.d,
        Some("m"),
        1e-9,
        inf,
        "Half the distance between the wheels (eq. UGV)",
    );
    let inertia = t.parameter_in(
        "J",
        p.inertia,
        Some("kg.m2"),
        1e-12,
        inf,
        "Yaw moment of inertia J_g (eq. UGV)",
    );
    let r = t.parameter_in("r", p.r, Some("m"), 1e-9, inf, "Wheel radius (eq. UGV)");
    let accel_max = t.parameter_in(
        "accel_max",
        p.accel_max,
        Some("m/s2"),
        0.0,
        inf,
        "Limit on |u_x|, |u_y| before the torque mapping (SPEC 5)",
    );
    let torque_max = t.parameter_in(
        "torque_max",
        p.torque_max,
        Some("N.m"),
        0.0,
        inf,
        "Limit on |T1|, |T2| (SPEC 5)",
    );
    let names = ["x0", "y0", "heading0", "speed0", "yaw_rate0"];
    let units = ["m", "m", "rad", "m/s", "rad/s"];
    let start = [0.0, 1.5, 0.0, 0.0, 0.0];
    let mut x0 = [0; 5];
    for i in 0..5 {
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
    let heading = t.output("heading", Some("rad"), "Heading theta");
    let speed = t.output("speed", Some("m/s"), "Forward speed v");
    let yaw_rate = t.output("yaw_rate", Some("rad/s"), "Yaw rate omega");
    let t1 = t.output("T1", Some("N.m"), "Right wheel torque T1");
    let t2 = t.output("T2", Some("N.m"), "Left wheel torque T2");
    let info = ModelInfo {
        model_name: "ugv".into(),
        model_identifier: MODEL_IDENTIFIER,
        description: "Two-wheeled UGV (eq. UGV) with feedback-linearised offset point and saturated wheel torques, distributed prescribed-performance leader observer and VPPB sliding-mode formation controller".into(),
        version: env!("CARGO_PKG_VERSION"),
    };
    let vars = UgvVars {
        agent,
        mass,
        l_r,
        d: dd,
        inertia,
        r,
        accel_max,
        torque_max,
        x0,
        heading,
        speed,
        yaw_rate,
        t1,
        t2,
    };
    (ModelDescription::new(info, t, Some((0.001, 40.0, 0.001))), vars)
}

struct Params {
    agent: AgentParams,
    ugv: UgvParams,
}

struct Signals {
    ch: [ChannelEval; 2],
    act: UgvActuation,
}

impl UgvVars {
    fn params(&self, v: &Values, mode: ReferenceMode) -> Params {
        let r = &v.real;
        Params {
            agent: self.agent.params(v, mode),
            ugv: UgvParams {
                mass: r[self.mass],
                l_r: r[self.l_r],
                d: r[self.d],
                inertia: r[self.inertia],
                r: r[self.r],
                accel_max: r[self.accel_max],
                torque_max: r[self.torque_max],
            },
        }
    }
}

fn channel_state(x: &[f64; N], l: usize) -> ChannelState {
    let o = 5 + l * ChannelState::LEN;
    let mut a = [0.0; ChannelState::LEN];
    a.copy_from_slice(&x[o..o + ChannelState::LEN]);
    ChannelState::from_array(&a)
}

/// Offset-point velocity of eq. (UGV).
fn offset_velocity(x: &[f64; N], l_r: f64) -> [f64; 2] {
    let (s, c) = x[2].sin_cos();
    [x[3] * c - l_r * x[4] * s, x[3] * s + l_r * x[4] * c]
}

fn rhs(
    p: &Params,
    inp: &[ChannelInputs; 2],
    t: f64,
    branch_t: f64,
    x: &[f64; N],
    dx: &mut [f64; N],
) -> Signals {
    let offset = p.agent.offset.eval(t);
    let vel = offset_velocity(x, p.ugv.l_r);
    let ch: [ChannelEval; 2] = std::array::from_fn(|l| {
        channel_eval(
            &p.agent.channels[l],
            &channel_state(x, l),
            &inp[l],
            x[l],
            vel[l],
            offset.h_p[l],
            offset.h_v[l],
            offset.h_a[l],
            t,
            branch_t,
        )
    });
    let v = [ch[0].vppb.v, ch[1].vppb.v];
    let act = ugv_actuation(v, x[2], x[3], x[4], &p.ugv);
    let mut xp = [0.0; 5];
    xp.copy_from_slice(&x[..5]);
    dx[..5].copy_from_slice(&ugv_derivative(&xp, act.t1, act.t2, &p.ugv));
    for l in 0..2 {
        let d = channel_derivative(
            &p.agent.channels[l],
            &channel_state(x, l),
            &ch[l],
            act.u[l] - v[l],
        );
        let o = 5 + l * ChannelState::LEN;
        dx[o..o + ChannelState::LEN].copy_from_slice(&d.to_array());
    }
    Signals { ch, act }
}

/// The UGV's dynamic state (what an FMU state snapshot holds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ugv {
    x: [f64; N],
    mode: ReferenceMode,
    clamps: u64,
}

fn inputs(vars: &UgvVars, v: &Values) -> [ChannelInputs; 2] {
    std::array::from_fn(|l| vars.agent.inputs(v, l))
}

impl Ugv {
    fn write_outputs(&mut self, vars: &UgvVars, p: &Params, v: &mut Values, ctx: &mut Ctx, t: f64) {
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
        let vel = offset_velocity(&x, p.ugv.l_r);
        for l in 0..2 {
            vars.agent.write_channel(
                v,
                l,
                &p.agent,
                &channel_state(&x, l),
                &s.ch[l],
                s.act.u[l],
                x[l],
                vel[l],
                &offset,
                t,
            );
        }
        let r = &mut v.real;
        r[vars.heading] = x[2];
        r[vars.speed] = x[3];
        r[vars.yaw_rate] = x[4];
        r[vars.t1] = s.act.t1;
        r[vars.t2] = s.act.t2;
        r[vars.agent.observer_clamps] = self.clamps as f64;
    }
}

impl Model for Ugv {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    type Static = UgvVars;

    fn instantiate(_resources: Option<&Path>) -> Result<(Self, Arc<UgvVars>, Arc<ModelDescription>), String> {
        let (desc, vars) = describe();
        let model = Ugv {
            x: [0.0; N],
            mode: ReferenceMode::Observer,
            clamps: 0,
        };
        Ok((model, Arc::new(vars), Arc::new(desc)))
    }

    fn initialize(&mut self, vars: &UgvVars, v: &mut Values, ctx: &mut Ctx, t0: f64) -> Result<(), String> {
        fmu_agent::check_start_time(t0)?;
        self.mode = vars.agent.mode(v)?;
        self.clamps = 0;
        let mut x = [0.0; N];
        for (xi, vr) in x.iter_mut().zip(vars.x0) {
            *xi = v.real[vr];
        }
        for l in 0..2 {
            let mut c = ChannelState::default();
            c.obs.zeta_p = x[l] + v.real[vars.agent.dims[l].zeta_p0_offset];
            let o = 5 + l * ChannelState::LEN;
            x[o..o + ChannelState::LEN].copy_from_slice(&c.to_array());
        }
        self.x = x;
        let p = vars.params(v, self.mode);
        self.write_outputs(vars, &p, v, ctx, t0);
        Ok(())
    }

    fn do_step(
        &mut self,
        vars: &UgvVars,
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

    fn check_state(&self, _vars: &UgvVars) -> Result<(), String> {
        fmu_agent::check_finite_state(&self.x)
    }
}

/// Body of documentation/index.html.
pub fn documentation() -> String {
    format!(
        r#"<h2>Plant (eq. UGV)</h2>
<pre>
ẋ = v cosθ − L_r ω sinθ    ẏ = v sinθ + L_r ω cosθ    θ̇ = ω    v̇ = (T1 + T2)/(m r)    ω̇ = (T1 − T2) d/(J r)
</pre>
<p>(x, y) is the offset point L_r ahead of the wheel axle, the point the controller steers.</p>
<h2>Feedback linearisation and saturation (SPEC §5)</h2>
<pre>
a∥ = u_x cosθ + u_y sinθ,   a⊥ = −u_x sinθ + u_y cosθ
v̇_d = a∥ + L_r ω²,   ω̇_d = (a⊥ − vω)/L_r,   T1 + T2 = m r v̇_d,   T1 − T2 = J r ω̇_d / d
</pre>
<p>|u_x|, |u_y| ≤ accel_max (2.5 m/s²) before the mapping, |T1|, |T2| ≤ torque_max (0.1 N·m) after; the realised u (output <code>u_l</code>, and the u of Δu = u − v) is the offset-point acceleration the clipped torques produce.</p>
{}"#,
        fmu_agent::CONTROLLER_DOC_HTML
    )
}
