//! The part of the UAV and UGV FMUs that is the same for both: per dimension, the leader
//! observer (SPEC §3) and the VPPB formation controller (SPEC §4), declared once as FMI
//! variables and read back into `formation-control` types.
#![forbid(unsafe_code)]

use fmi2_slave::{Values, VarTable, Vr};
use formation_control::channel::{ChannelEval, ChannelInputs, ChannelParams, ChannelState};
use formation_control::observer::{observer_w, NetworkInputs, ObserverGains, Reference, ReferenceMode};
use formation_control::perf::PerformanceFunction;
use formation_control::trajectory::{FormationOffset, Offset};
use formation_control::vppb::VppbGains;
use serde::{Deserialize, Serialize};

/// Defaults that differ between agents of the paper's scenario.
#[derive(Clone, Copy, Debug)]
pub struct AgentDefaults {
    /// k_s per dimension (SPEC §1: 5 for x, y; 10 for z).
    pub k_s: [f64; 3],
    pub radius: f64,
    pub omega: f64,
    pub phase: f64,
}

/// Value references of one dimension's variables.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DimVars {
    pub xi_p: Vr,
    pub xi_v: Vr,
    pub linv_xi: Vr,
    pub lt_w: Vr,
    pub leader_p: Vr,
    pub leader_v: Vr,
    pub leader_a: Vr,
    pub zeta_p: Vr,
    pub zeta_v: Vr,
    pub w: Vr,
    pub pos: Vr,
    pub vel: Vr,
    pub h_p: Vr,
    pub form_err: Vr,
    pub vppb_lo: Vr,
    pub vppb_hi: Vr,
    pub v: Vr,
    pub u: Vr,
    pub q1: Vr,
    pub k_s: Vr,
    pub offset: Vr,
    pub zeta_p0_offset: Vr,
}

/// Value references of everything the agents share.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AgentVars {
    pub dims: Vec<DimVars>,
    pub k1: Vr,
    pub k2: Vr,
    pub eta: Vr,
    pub p: Vr,
    pub varsigma1: Vr,
    pub varsigma2: Vr,
    pub t_conv: Vr,
    pub rho_inf: Vr,
    pub t_conv_eps: Vr,
    pub rho_eps_inf: Vr,
    pub delta1: Vr,
    pub delta2: Vr,
    pub lambda_s: Vr,
    pub omega_a: Vr,
    pub h_radius: Vr,
    pub h_omega: Vr,
    pub h_phase: Vr,
    pub max_internal_step: Vr,
    pub reference: Vr,
    pub rho: Vr,
    pub rho_eps: Vr,
    pub observer_clamps: Vr,
}

const M: Option<&str> = Some("m");
const MS: Option<&str> = Some("m/s");
const MS2: Option<&str> = Some("m/s2");
const S: Option<&str> = Some("s");
const PER_S: Option<&str> = Some("1/s");

/// Declares the shared parameters, then per dimension the network inputs and the outputs.
pub fn declare(t: &mut VarTable, dims: &[&str], d: &AgentDefaults) -> AgentVars {
    let obs = ObserverGains::paper();
    let vppb = VppbGains::paper(d.k_s[0]);
    let perf = PerformanceFunction::observer_paper();
    let perf_eps = PerformanceFunction::formation_paper();
    let pos_inf = f64::INFINITY;
    let k1 = t.parameter_in("k1", obs.k1, None, 0.0, pos_inf, "Observer gain k1 (eq. alpha)");
    let k2 = t.parameter_in("k2", obs.k2, None, 0.0, pos_inf, "Observer gain k2 (eq. alpha)");
    let eta = t.parameter_in(
        "eta",
        obs.eta,
        None,
        0.0,
        pos_inf,
        "Observer gain eta_zeta_v (eq. alpha)",
    );
    let p = t.parameter_in(
        "p",
        obs.p,
        None,
        0.0,
        pos_inf,
        "Observer weight p in w = r p eps (eq. alpha)",
    );
    let varsigma1 = t.parameter_in(
        "varsigma1",
        obs.varsigma1,
        S,
        1e-6,
        pos_inf,
        "Filter time constant of alpha1 (eq. observer)",
    );
    let varsigma2 = t.parameter_in(
        "varsigma2",
        obs.varsigma2,
        S,
        1e-6,
        pos_inf,
        "Filter time constant of alpha2 (eq. observer)",
    );
    let t_conv = t.parameter_in(
        "T",
        perf.t_conv,
        S,
        1e-6,
        pos_inf,
        "Convergence time T of rho(t) = rho_inf csc(pi t/(2T)) (SPEC 2)",
    );
    let rho_inf = t.parameter_in(
        "rho_inf",
        perf.rho_inf,
        M,
        1e-9,
        pos_inf,
        "Steady observer bound rho_inf (SPEC 2)",
    );
    let t_conv_eps = t.parameter_in(
        "T_eps",
        perf_eps.t_conv,
        S,
        1e-6,
        pos_inf,
        "Convergence time of the formation bound rho_eps (SPEC 2)",
    );
    let rho_eps_inf = t.parameter_in(
        "rho_eps_inf",
        perf_eps.rho_inf,
        M,
        1e-9,
        pos_inf,
        "Steady formation bound rho_eps_inf (SPEC 2)",
    );
    let delta1 = t.parameter_in(
        "delta1",
        vppb.delta1,
        None,
        1e-9,
        pos_inf,
        "Lower boundary factor delta1 (SPEC 4)",
    );
    let delta2 = t.parameter_in(
        "delta2",
        vppb.delta2,
        None,
        1e-9,
        pos_inf,
        "Upper boundary factor delta2 (SPEC 4)",
    );
    let lambda_s = t.parameter_in(
        "lambda_s",
        vppb.lambda_s,
        PER_S,
        0.0,
        pos_inf,
        "Sliding surface slope lambda_s (eq. s)",
    );
    let omega_a = t.parameter_in(
        "omega_a",
        vppb.omega_a,
        Some("rad/s"),
        0.0,
        pos_inf,
        "Auxiliary system bandwidth omega_a (SPEC 4)",
    );
    let h_radius = t.parameter(
        "h_radius",
        d.radius,
        M,
        "Formation offset radius: h = radius [cos(omega t + phase), sin(omega t + phase)] + offset (SPEC 1)",
    );
    let h_omega = t.parameter(
        "h_omega",
        d.omega,
        Some("rad/s"),
        "Formation offset angular rate (SPEC 1)",
    );
    let h_phase = t.parameter("h_phase", d.phase, Some("rad"), "Formation offset phase (SPEC 1)");
    let max_internal_step = t.parameter_in(
        "max_internal_step",
        1e-3,
        S,
        1e-9,
        pos_inf,
        "Largest RK4 step inside a communication step (SPEC 5)",
    );
    let reference = t.parameter_string(
        "reference",
        "observer",
        "Reference the controller tracks: observer | observer_naive | leader (SPEC 4)",
    );
    let mut dim_vars = Vec::new();
    for (l, dim) in dims.iter().enumerate() {
        let k_s = t.parameter_in(
            &format!("k_s_{dim}"),
            d.k_s[l],
            PER_S,
            0.0,
            pos_inf,
            &format!("Sliding-mode gain k_s in {dim} (eq. control law)"),
        );
        let offset = t.parameter(
            &format!("h_offset_{dim}"),
            0.0,
            M,
            &format!("Constant formation offset in {dim} (SPEC 1)"),
        );
        let zeta0 = t.parameter(
            &format!("zeta_p0_offset_{dim}"),
            0.0,
            M,
            &format!("Initial observer estimate minus initial position in {dim} (SPEC 1: 0, the observer starts at the agent)"),
        );
        dim_vars.push((k_s, offset, zeta0));
    }
    let mut out = Vec::new();
    for dim in dims.iter() {
        let xi_p = t.input(
            &format!("xi_p_{dim}"),
            M,
            &format!("Distributed leader state error xi_p in {dim} (eq. leaderstateerror, faulty weights)"),
        );
        let xi_v = t.input(
            &format!("xi_v_{dim}"),
            MS,
            &format!("Distributed leader state error xi_v in {dim}"),
        );
        let linv_xi = t.input(
            &format!("linv_xi_{dim}"),
            M,
            &format!("[L^-1 xi_p]_i in {dim}, nominal Laplacian (eq. alpha)"),
        );
        let lt_w = t.input(
            &format!("lt_w_{dim}"),
            PER_S,
            &format!("[L^T w]_i in {dim}, nominal Laplacian (eq. alpha)"),
        );
        let leader_p = t.input(
            &format!("leader_p_{dim}"),
            M,
            &format!("True leader position in {dim}, used only with reference = leader"),
        );
        let leader_v = t.input(
            &format!("leader_v_{dim}"),
            MS,
            &format!("True leader velocity in {dim}, used only with reference = leader"),
        );
        let leader_a = t.input(
            &format!("leader_a_{dim}"),
            MS2,
            &format!("True leader acceleration in {dim}, used only with reference = leader"),
        );
        out.push((xi_p, xi_v, linv_xi, lt_w, leader_p, leader_v, leader_a, dim));
    }
    let mut dims_out = Vec::new();
    for (l, (xi_p, xi_v, linv_xi, lt_w, leader_p, leader_v, leader_a, dim)) in out.into_iter().enumerate() {
        dims_out.push(DimVars {
            xi_p,
            xi_v,
            linv_xi,
            lt_w,
            leader_p,
            leader_v,
            leader_a,
            zeta_p: t.output(&format!("zeta_p_{dim}"), M, &format!("Leader position estimate zeta_p in {dim} (eq. observer)")),
            zeta_v: t.output(&format!("zeta_v_{dim}"), MS, &format!("Leader velocity estimate zeta_v in {dim} (eq. observer)")),
            w: t.output(&format!("w_{dim}"), PER_S, &format!("w = r p eps in {dim}, sent to the network for [L^T w] (eq. alpha); evaluated with the last step's xi_p")),
            pos: t.output(&format!("pos_{dim}"), M, &format!("Position in {dim}")),
            vel: t.output(&format!("vel_{dim}"), MS, &format!("Velocity in {dim}")),
            h_p: t.output(&format!("h_p_{dim}"), M, &format!("Formation offset h_p in {dim}")),
            form_err: t.output(&format!("form_err_{dim}"), M, &format!("Formation error eps_p = pos - h_p - reference in {dim} (SPEC 4)")),
            vppb_lo: t.output(&format!("vppb_lo_{dim}"), M, &format!("Lower variable boundary -delta1 rho_eps + q1 in {dim}")),
            vppb_hi: t.output(&format!("vppb_hi_{dim}"), M, &format!("Upper variable boundary delta2 rho_eps + q1 in {dim}")),
            v: t.output(&format!("v_{dim}"), MS2, &format!("Virtual control v in {dim} (eq. control law)")),
            u: t.output(&format!("u_{dim}"), MS2, &format!("Saturated / realised control u in {dim}")),
            q1: t.output(&format!("q1_{dim}"), M, &format!("Auxiliary state q1 in {dim} (SPEC 4)")),
            k_s: dim_vars[l].0,
            offset: dim_vars[l].1,
            zeta_p0_offset: dim_vars[l].2,
        });
    }
    AgentVars {
        dims: dims_out,
        k1,
        k2,
        eta,
        p,
        varsigma1,
        varsigma2,
        t_conv,
        rho_inf,
        t_conv_eps,
        rho_eps_inf,
        delta1,
        delta2,
        lambda_s,
        omega_a,
        h_radius,
        h_omega,
        h_phase,
        max_internal_step,
        reference,
        rho: t.output("rho", M, "Observer performance function rho(t) (SPEC 2)"),
        rho_eps: t.output("rho_eps", M, "Formation performance function rho_eps(t) (SPEC 2)"),
        observer_clamps: t.output(
            "observer_clamps",
            None,
            "Communication steps at whose end |xi_p/rho| >= 1 was clamped (prescribed performance lost, SPEC 3)",
        ),
    }
}

/// Everything the agent's channels need, read from the parameter values once per call.
#[derive(Clone, Debug)]
pub struct AgentParams {
    /// Per dimension (the unused trailing entries of a UGV repeat its x channel).
    pub channels: [ChannelParams; 3],
    pub offset: FormationOffset,
    pub max_internal_step: f64,
}

impl AgentVars {
    /// Parses `reference`; its error lists the valid values.
    pub fn mode(&self, v: &Values) -> Result<ReferenceMode, String> {
        v.string[self.reference]
            .parse::<ReferenceMode>()
            .map_err(|e| format!("parameter reference: {e}"))
    }

    pub fn params(&self, v: &Values, mode: ReferenceMode) -> AgentParams {
        let r = &v.real;
        let obs = ObserverGains {
            k1: r[self.k1],
            k2: r[self.k2],
            eta: r[self.eta],
            p: r[self.p],
            varsigma1: r[self.varsigma1],
            varsigma2: r[self.varsigma2],
        };
        let perf = PerformanceFunction {
            rho_inf: r[self.rho_inf],
            t_conv: r[self.t_conv],
        };
        let perf_eps = PerformanceFunction {
            rho_inf: r[self.rho_eps_inf],
            t_conv: r[self.t_conv_eps],
        };
        // An array, not a Vec: this runs twice per step and must not allocate.
        let channels = std::array::from_fn(|l| {
            let d = &self.dims[l.min(self.dims.len() - 1)];
            ChannelParams {
                obs,
                vppb: VppbGains {
                    delta1: r[self.delta1],
                    delta2: r[self.delta2],
                    lambda_s: r[self.lambda_s],
                    k_s: r[d.k_s],
                    omega_a: r[self.omega_a],
                },
                perf,
                perf_eps,
                mode,
            }
        });
        let mut offset = [0.0; 3];
        for (o, d) in offset.iter_mut().zip(&self.dims) {
            *o = r[d.offset];
        }
        AgentParams {
            channels,
            offset: FormationOffset {
                radius: r[self.h_radius],
                omega: r[self.h_omega],
                phase: r[self.h_phase],
                offset,
            },
            max_internal_step: r[self.max_internal_step],
        }
    }

    /// The inputs of dimension `l`, held over the step.
    pub fn inputs(&self, v: &Values, l: usize) -> ChannelInputs {
        let d = &self.dims[l];
        let r = &v.real;
        ChannelInputs {
            net: NetworkInputs {
                xi_p: r[d.xi_p],
                xi_v: r[d.xi_v],
                linv_xi: r[d.linv_xi],
                lt_w: r[d.lt_w],
            },
            leader: Reference {
                p: r[d.leader_p],
                v: r[d.leader_v],
                a: r[d.leader_a],
            },
        }
    }

    /// Writes the channel outputs of dimension `l` at time `t`.
    #[allow(clippy::too_many_arguments)]
    pub fn write_channel(
        &self,
        v: &mut Values,
        l: usize,
        params: &AgentParams,
        state: &ChannelState,
        eval: &ChannelEval,
        u: f64,
        pos: f64,
        vel: f64,
        offset: &Offset,
        t: f64,
    ) {
        let d = &self.dims[l];
        let ch = &params.channels[l];
        let perf = ch.perf.eval(t, t);
        let xi_p = v.real[d.xi_p];
        let r = &mut v.real;
        r[d.zeta_p] = state.obs.zeta_p;
        r[d.zeta_v] = state.obs.zeta_v;
        r[d.w] = observer_w(&ch.obs, xi_p, &perf);
        r[d.pos] = pos;
        r[d.vel] = vel;
        r[d.h_p] = offset.h_p[l];
        r[d.form_err] = eval.eps_p;
        r[d.vppb_lo] = eval.vppb.lo;
        r[d.vppb_hi] = eval.vppb.hi;
        r[d.v] = eval.vppb.v;
        r[d.u] = u;
        r[d.q1] = state.aux.q1;
        r[self.rho] = perf.rho;
        r[self.rho_eps] = ch.perf_eps.eval(t, t).rho;
    }
}

/// Most RK4 steps one `fmi2DoStep` may take: a communication step that would need more
/// is refused rather than left to run for hours.
pub const MAX_INTERNAL_STEPS: usize = 10_000_000;

/// Internal steps for a communication step `h` (SPEC §5: min(h, max_internal_step)).
pub fn internal_steps(h: f64, max_internal_step: f64) -> Result<(usize, f64), String> {
    let (n, dt) = formation_control::integrate::substeps(h, max_internal_step);
    if n > MAX_INTERNAL_STEPS {
        return Err(format!(
            "a communication step of {h} s needs {n} internal steps of at most max_internal_step = {max_internal_step} s (limit {MAX_INTERNAL_STEPS}); use a smaller step or a larger max_internal_step"
        ));
    }
    Ok((n, dt))
}

/// Integrates `x` over the communication step [t, t + h] with the inputs held: equal RK4
/// steps of at most `max_internal_step`, each evaluating piecewise signals on the branch
/// of its midpoint (SPEC §2). `f(t, branch_t, x, dx)` is the agent's right-hand side.
pub fn integrate<const N: usize>(
    x: &mut [f64; N],
    t: f64,
    h: f64,
    max_internal_step: f64,
    mut f: impl FnMut(f64, f64, &[f64; N], &mut [f64; N]),
) -> Result<(), String> {
    let (n, dt) = internal_steps(h, max_internal_step)?;
    for k in 0..n {
        let ts = t + k as f64 * dt;
        let branch_t = ts + 0.5 * dt;
        formation_control::integrate::rk4_step(x, ts, dt, |tt, xx, dx| f(tt, branch_t, xx, dx));
    }
    Ok(())
}

/// A restored state must be finite (a damaged serialised state is refused, not stepped).
pub fn check_finite_state(x: &[f64]) -> Result<(), String> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!("state component {i} is not finite")),
        None => Ok(()),
    }
}

/// Start time check shared by both agents: ρ(0) = ∞, so a run must start after 0 (SPEC §2).
pub fn check_start_time(t0: f64) -> Result<(), String> {
    if t0 > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "startTime {t0} is not > 0: the performance function rho(t) = rho_inf csc(pi t/(2T)) is infinite at t = 0; start at t_s > 0 (SPEC 2 uses t_s = 0.001 s)"
        ))
    }
}

/// Documentation of the observer and controller, shared by both agents' index.html.
pub const CONTROLLER_DOC_HTML: &str = include_str!("doc.html");
