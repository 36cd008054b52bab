//! The observer's and the controller's variables, the same for every plant, and their
//! wiring to `formation-control`: parameters in, network inputs in, channel outputs out.

use std::array;

use fmi2_slave::Values;
use formation_control::actuator::ActuatorFault;
use formation_control::channel::{
    ChannelDrive, ChannelEval, ChannelInputs, ChannelParams, ChannelState, ConstantGains, Law,
};
use formation_control::observer::{NetworkInputs, ObserverGains, Reference, ReferenceMode, RATIO_CLAMP};
use formation_control::perf::PerformanceFunction;
use formation_control::trajectory::{FormationOffset, Offset};
use formation_control::vppb::VppbGains;

use crate::table::{Decl, Unit};
use crate::variables;

const M: Unit = Some("m");
const MS: Unit = Some("m/s");
const MS2: Unit = Some("m/s2");
const S: Unit = Some("s");
const PER_S: Unit = Some("1/s");
const RAD: Unit = Some("rad");
const RAD_S: Unit = Some("rad/s");
const INF: f64 = f64::INFINITY;
/// The start value of `t_s`: the paper's run starts at 1 ms (docs/decisions.md#start-time).
const T_S: f64 = 1e-3;

/// The start values that differ between the plants.
#[derive(Clone, Copy, Debug)]
pub struct AgentDefaults<const D: usize> {
    /// k_s per dimension (docs/model.md#scenario: 5 for x, y; 10 for z).
    pub k_s: [f64; D],
    /// The formation offset h of the plant's first agent in the scenario (docs/model.md#scenario).
    pub offset: FormationOffset,
}

variables! {
    /// What every dimension shares: observer gains (docs/model.md#leader-observer),
    /// performance functions (docs/model.md#performance-functions), VPPB gains
    /// (docs/model.md#formation-controller) and the formation offset (docs/model.md#scenario).
    pub(crate) struct SharedParams(
        obs: &ObserverGains,
        perf: &PerformanceFunction,
        perf_eps: &PerformanceFunction,
        vppb: &VppbGains,
        h: &FormationOffset,
    ) {
        k1: parameter("k1", obs.k1, None, 0.0..=INF, "Observer gain k1 (eq. alpha)"),
        k2: parameter("k2", obs.k2, None, 0.0..=INF, "Observer gain k2 (eq. alpha)"),
        eta: parameter("eta", obs.eta, None, 0.0..=INF, "Observer gain eta_zeta_v (eq. alpha)"),
        p: parameter("p", obs.p, None, 0.0..=INF, "Observer weight p in w = r p eps (eq. alpha)"),
        varsigma1: parameter("varsigma1", obs.varsigma1, S, 1e-6..=INF,
            "Filter time constant of alpha1 (eq. observer)"),
        varsigma2: parameter("varsigma2", obs.varsigma2, S, 1e-6..=INF,
            "Filter time constant of alpha2 (eq. observer)"),
        t_conv: parameter("T", perf.t_conv, S, 1e-6..=INF,
            "Convergence time T of rho(t) = rho_inf csc(pi t/(2T)) (see the model docs: performance-functions)"),
        rho_inf: parameter("rho_inf", perf.rho_inf, M, 1e-9..=INF,
            "Steady observer bound rho_inf (see the model docs: performance-functions)"),
        t_conv_eps: parameter("T_eps", perf_eps.t_conv, S, 1e-6..=INF,
            "Convergence time of the formation bound rho_eps (see the model docs: performance-functions)"),
        rho_eps_inf: parameter("rho_eps_inf", perf_eps.rho_inf, M, 1e-9..=INF,
            "Steady formation bound rho_eps_inf (see the model docs: performance-functions)"),
        t_s: parameter("t_s", T_S, S, 1e-9..=INF,
            "Earliest time of the clock of rho and rho_eps: a run that starts at t0 before t_s evaluates them at t + t_s - t0, since rho(0) is infinite (see the model docs: performance-functions)"),
        delta1: parameter("delta1", vppb.delta1, None, 1e-9..=INF,
            "Lower boundary factor delta1 (see the model docs: formation-controller)"),
        delta2: parameter("delta2", vppb.delta2, None, 1e-9..=INF,
            "Upper boundary factor delta2 (see the model docs: formation-controller)"),
        lambda_s: parameter("lambda_s", vppb.lambda_s, PER_S, 0.0..=INF,
            "Sliding surface slope lambda_s (eq. s)"),
        omega_a: parameter("omega_a", vppb.omega_a, RAD_S, 0.0..=INF,
            "Auxiliary system bandwidth omega_a (see the model docs: formation-controller)"),
        h_radius: parameter("h_radius", h.radius, M, ..,
            "Formation offset radius: h = radius [cos(omega t + phase), sin(omega t + phase)] + offset (see the model docs: scenario)"),
        h_omega: parameter("h_omega", h.omega, RAD_S, ..,
            "Formation offset angular rate (see the model docs: scenario)"),
        h_phase: parameter("h_phase", h.phase, RAD, ..,
            "Formation offset phase (see the model docs: scenario)"),
        max_internal_step: parameter("max_internal_step", 1e-3, S, 1e-9..=INF,
            "Largest RK4 step inside a communication step (see the model docs: plants-and-saturation)"),
        reference: parameter_string("reference", "observer",
            "Reference the controller tracks: observer | observer_naive | leader (see the model docs: formation-controller)"),
    }
}

variables! {
    /// The law, the actuator fault and the remedy (docs/model.md#constant-gain-baseline,
    /// docs/model.md#actuator-faults, docs/model.md#rho-re-initialisation); the plant adds
    /// its per-channel biases.
    pub(crate) struct LawParams(c: &ConstantGains, f: &ActuatorFault) {
        law: parameter_int_in("law", 0, 0, 2,
            "Control law: 0 = the paper's prescribed-performance law, 1 = the constant-gain baseline (see the model docs: constant-gain-baseline), 2 = the certified law, which needs the network's certified bound (see the model docs: certified-bound)"),
        rho_c: parameter("rho_c", c.rho_c, M, 1e-9..=INF,
            "Constant observer bound of the baseline law (law = 1): gains k1/rho_c^2 and p/rho_c^2 on xi_p (see the model docs: constant-gain-baseline)"),
        rho_eps_c: parameter("rho_eps_c", c.rho_eps_c, M, 1e-9..=INF,
            "Constant formation bound of the baseline law (law = 1): gain k_s/rho_eps_c on the sliding surface (see the model docs: constant-gain-baseline)"),
        ratio_clamp: parameter("ratio_clamp", RATIO_CLAMP, None, 1e-6..=1.0 - 1e-15,
            "Largest |xi_p/rho| the observer's transformation uses: beyond it (inside the funnel or outside it) the gain is held at its value there, at most k1 atanh(c)/(rho (1 - c^2)); the default keeps the paper's runs as they were (see the model docs: loss-of-prescribed-performance)"),
        rho_reinit: parameter_bool("rho_reinit", false,
            "Remedy: re-initialise rho (rho_eps) above the error when the observer (formation) error leaves it, instead of clamping (see the model docs: rho-re-initialisation)"),
        act_fault_start: parameter("act_fault_start", f.start, S, ..,
            "Start of the actuator fault window [start, end); no fault when end <= start (see the model docs: actuator-faults)"),
        act_fault_end: parameter("act_fault_end", f.end, S, ..,
            "End of the actuator fault window [start, end) (see the model docs: actuator-faults)"),
        act_kappa: parameter("act_kappa", f.kappa, None, 0.0..=1.0,
            "Actuator effectiveness kappa in the fault window: applied = kappa u + bias (see the model docs: actuator-faults)"),
    }
}

variables! {
    /// The parameters of dimension `{dim}`.
    pub(crate) struct DimParams(k_s: f64) {
        k_s: parameter("k_s_{dim}", k_s, PER_S, 0.0..=INF,
            "Sliding-mode gain k_s in {dim} (eq. control law)"),
        h_offset: parameter("h_offset_{dim}", 0.0, M, ..,
            "Constant formation offset in {dim} (see the model docs: scenario)"),
        zeta_p0_offset: parameter("zeta_p0_offset_{dim}", 0.0, M, ..,
            "Initial observer estimate minus initial position in {dim} (0: the observer starts at the agent; see the model docs: scenario)"),
    }
}

variables! {
    /// What the network (and, for `reference = leader`, the leader) supplies in `{dim}`,
    /// held over a communication step.
    pub(crate) struct DimInputs() {
        xi_p: input("xi_p_{dim}", M,
            "Distributed leader state error xi_p in {dim} (eq. leaderstateerror, faulty weights)"),
        xi_v: input("xi_v_{dim}", MS, "Distributed leader state error xi_v in {dim}"),
        linv_xi: input("linv_xi_{dim}", M, "[L^-1 xi_p]_i in {dim}, nominal Laplacian (eq. alpha)"),
        lt_w: input("lt_w_{dim}", PER_S, "[L^T w]_i in {dim}, nominal Laplacian (eq. alpha)"),
        leader_p: input("leader_p_{dim}", M,
            "True leader position in {dim}, used only with reference = leader"),
        leader_v: input("leader_v_{dim}", MS,
            "True leader velocity in {dim}, used only with reference = leader"),
        leader_a: input("leader_a_{dim}", MS2,
            "True leader acceleration in {dim}, used only with reference = leader"),
    }
}

variables! {
    /// The outputs of dimension `{dim}`.
    pub(crate) struct DimOutputs() {
        zeta_p: output("zeta_p_{dim}", M, "Leader position estimate zeta_p in {dim} (eq. observer)"),
        zeta_v: output("zeta_v_{dim}", MS, "Leader velocity estimate zeta_v in {dim} (eq. observer)"),
        w: output("w_{dim}", PER_S,
            "w = r p eps in {dim}, sent to the network for [L^T w] (eq. alpha); evaluated with the last step's xi_p"),
        pos: output("pos_{dim}", M, "Position in {dim}"),
        vel: output("vel_{dim}", MS, "Velocity in {dim}"),
        h_p: output("h_p_{dim}", M, "Formation offset h_p in {dim}"),
        eps_p: output("form_err_{dim}", M,
            "Formation error eps_p = pos - h_p - reference in {dim} (see the model docs: formation-controller)"),
        vppb_lo: output("vppb_lo_{dim}", M, "Lower variable boundary -delta1 rho_eps + q1 in {dim}"),
        vppb_hi: output("vppb_hi_{dim}", M, "Upper variable boundary delta2 rho_eps + q1 in {dim}"),
        v: output("v_{dim}", MS2, "Virtual control v in {dim} (eq. control law)"),
        u: output("u_{dim}", MS2, "Saturated / realised control u in {dim}"),
        q1: output("q1_{dim}", M, "Auxiliary state q1 in {dim} (see the model docs: formation-controller)"),
    }
}

variables! {
    /// The outputs that are the same in every dimension.
    pub(crate) struct SharedOutputs() {
        rho: output("rho", M,
            "Observer performance function rho(t) (see the model docs: performance-functions)"),
        rho_eps: output("rho_eps", M,
            "Formation performance function rho_eps(t) (see the model docs: performance-functions)"),
        observer_clamps: output("observer_clamps", None,
            "Communication steps at whose end |xi_p/rho| >= 1 was clamped (prescribed performance lost; see the model docs: leader-observer)"),
    }
}

variables! {
    /// Diagnostics of the remedy, locals so that a run recording every output is unchanged
    /// (docs/model.md#rho-re-initialisation).
    pub(crate) struct SharedLocals() {
        rho_reinits: local("rho_reinits", None,
            "Re-initialisations of rho so far (rho_reinit = true; see the model docs: rho-re-initialisation)"),
        rho_eps_reinits: local("rho_eps_reinits", None,
            "Re-initialisations of rho_eps so far (rho_reinit = true; see the model docs: rho-re-initialisation)"),
    }
}

/// The variables of one dimension.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DimVars {
    params: DimParams,
    inputs: DimInputs,
    outputs: DimOutputs,
}

/// The observer's and the controller's variables in `D` dimensions.
#[derive(Clone, Debug)]
pub(crate) struct ControllerVars<const D: usize> {
    shared: SharedParams,
    law: LawParams,
    dims: [DimVars; D],
    pub(crate) outputs: SharedOutputs,
    pub(crate) locals: SharedLocals,
}

/// The controller's parameter values of one call.
#[derive(Clone, Debug)]
pub(crate) struct ControllerParams<const D: usize> {
    pub(crate) channels: [ChannelParams; D],
    pub(crate) offset: FormationOffset,
    pub(crate) max_internal_step: f64,
    /// The actuator fault window and κ (docs/model.md#actuator-faults).
    pub(crate) fault: ActuatorFault,
    /// The remedy is on (docs/model.md#rho-re-initialisation).
    pub(crate) rho_reinit: bool,
}

/// Per dimension at one instant: the steered point, the channel and the realised u.
pub(crate) struct Steering<const D: usize> {
    pub(crate) pos: [f64; D],
    pub(crate) vel: [f64; D],
    pub(crate) channels: [ChannelEval; D],
    pub(crate) u: [f64; D],
}

impl<const D: usize> ControllerVars<D> {
    /// The shared parameters, the law's, then per dimension its parameters, its inputs and
    /// its outputs, then the shared outputs and locals: the order of modelDescription.xml.
    pub(crate) fn declare(decl: &mut Decl<'_>, dims: [&str; D], d: &AgentDefaults<D>) -> Self {
        let shared = SharedParams::declare(
            decl,
            &ObserverGains::paper(),
            &PerformanceFunction::observer_paper(),
            &PerformanceFunction::formation_paper(),
            &VppbGains::paper(d.k_s[0]),
            &d.offset,
        );
        let law = LawParams::declare(decl, &ConstantGains::tuned(), &ActuatorFault::NONE);
        let params: [DimParams; D] =
            array::from_fn(|l| DimParams::declare(&mut decl.with("dim", dims[l]), d.k_s[l]));
        let inputs = dims.map(|dim| DimInputs::declare(&mut decl.with("dim", dim)));
        let outputs = dims.map(|dim| DimOutputs::declare(&mut decl.with("dim", dim)));
        Self {
            shared,
            dims: array::from_fn(|l| DimVars {
                params: params[l],
                inputs: inputs[l],
                outputs: outputs[l],
            }),
            outputs: SharedOutputs::declare(decl),
            locals: SharedLocals::declare(decl),
            law,
        }
    }

    /// The law's and the fault's parameters, checked at initialisation: the value, the range
    /// and the fix (the FMI setters refuse most of these already; a start value written into
    /// a copy of modelDescription.xml or an importer that skips the ranges gets here).
    pub(crate) fn validate(&self, v: &Values) -> Result<(), String> {
        let (l, r) = (&self.law, &v.real);
        let law = v.int[l.law];
        if Law::from_parameter(law).is_none() {
            return Err(format!(
                "parameter law = {law} is outside [0, 2]: set 0 for the paper's prescribed-performance law, 1 for the constant-gain baseline or 2 for the certified law"
            ));
        }
        if law == 2 && v.boolean[l.rho_reinit] {
            return Err(
                "parameters law = 2 and rho_reinit = true: the certified law restarts its bounds at reconnections itself; rho_reinit is the reactive remedy of law 0, set it to false".to_string()
            );
        }
        let kappa = r[l.act_kappa];
        if !(0.0..=1.0).contains(&kappa) {
            return Err(format!(
                "parameter act_kappa = {kappa} is outside [0, 1]: the actuator keeps the fraction act_kappa of the command (1 = no loss, 0 = total loss)"
            ));
        }
        for (name, vr) in [
            ("act_fault_start", l.act_fault_start),
            ("act_fault_end", l.act_fault_end),
        ] {
            if !r[vr].is_finite() {
                return Err(format!(
                    "parameter {name} = {} is not finite: give the fault window [act_fault_start, act_fault_end) in seconds (end <= start: no fault)",
                    r[vr]
                ));
            }
        }
        let clamp = r[l.ratio_clamp];
        if !(clamp > 0.0 && clamp < 1.0) {
            return Err(format!(
                "parameter ratio_clamp = {clamp} is outside (0, 1): it is the largest |xi_p/rho| the observer uses (default {RATIO_CLAMP}; 0.99 bounds the gain at 133 k1/rho)"
            ));
        }
        for (name, vr) in [("rho_c", l.rho_c), ("rho_eps_c", l.rho_eps_c)] {
            if !(r[vr] > 0.0 && r[vr].is_finite()) {
                return Err(format!(
                    "parameter {name} = {} is outside (0, inf): the baseline's constant bound must be a positive length in m",
                    r[vr]
                ));
            }
        }
        Ok(())
    }

    /// Parses `reference`; its error lists the valid values.
    pub(crate) fn mode(&self, v: &Values) -> Result<ReferenceMode, String> {
        v.string[self.shared.reference]
            .parse::<ReferenceMode>()
            .map_err(|e| format!("parameter reference: {e}"))
    }

    /// The parameter values for a run that started at `t0`, which sets the performance
    /// functions' clock (docs/decisions.md#start-before-t_s).
    pub(crate) fn params(&self, v: &Values, mode: ReferenceMode, t0: f64) -> ControllerParams<D> {
        let r = &v.real[..];
        let s = &self.shared;
        let l = &self.law;
        // validate() has refused any other value before the first call.
        let law = Law::from_parameter(v.int[l.law]).unwrap_or_default();
        let constant = ConstantGains {
            rho_c: r[l.rho_c],
            rho_eps_c: r[l.rho_eps_c],
        };
        let obs = ObserverGains {
            k1: r[s.k1],
            k2: r[s.k2],
            eta: r[s.eta],
            p: r[s.p],
            varsigma1: r[s.varsigma1],
            varsigma2: r[s.varsigma2],
            ratio_clamp: r[l.ratio_clamp],
        };
        let perf = PerformanceFunction {
            rho_inf: r[s.rho_inf],
            t_conv: r[s.t_conv],
            clock_shift: 0.0,
        }
        .started_at(r[s.t_s], t0);
        let perf_eps = PerformanceFunction {
            rho_inf: r[s.rho_eps_inf],
            t_conv: r[s.t_conv_eps],
            clock_shift: 0.0,
        }
        .started_at(r[s.t_s], t0);
        // Arrays, not Vecs: this runs every step and must not allocate. The dimensions
        // differ in k_s only: one channel's parameters, copied and given each its own k_s
        // (array::from_fn would build each in a temporary and move it, some 800
        // instructions per step).
        let shared = ChannelParams {
            obs,
            vppb: VppbGains {
                delta1: r[s.delta1],
                delta2: r[s.delta2],
                lambda_s: r[s.lambda_s],
                k_s: 0.0,
                omega_a: r[s.omega_a],
            },
            perf,
            perf_eps,
            mode,
            law,
            constant,
            // The certified law's, set from its parameters (fmu_agent::certified).
            release_accel: 0.0,
        };
        let mut channels = [shared; D];
        for (ch, d) in channels.iter_mut().zip(&self.dims) {
            ch.vppb.k_s = r[d.params.k_s];
        }
        let mut offset = [0.0; 3];
        for (o, d) in offset.iter_mut().zip(&self.dims) {
            *o = r[d.params.h_offset];
        }
        ControllerParams {
            channels,
            offset: FormationOffset {
                radius: r[s.h_radius],
                omega: r[s.h_omega],
                phase: r[s.h_phase],
                offset,
            },
            max_internal_step: r[s.max_internal_step],
            fault: ActuatorFault {
                start: r[l.act_fault_start],
                end: r[l.act_fault_end],
                kappa: r[l.act_kappa],
            },
            rho_reinit: v.boolean[l.rho_reinit],
        }
    }

    /// ζp(t0) per dimension: the agent's position plus `zeta_p0_offset`.
    pub(crate) fn zeta_p0(&self, r: &[f64], pos: [f64; D]) -> [f64; D] {
        array::from_fn(|l| pos[l] + r[self.dims[l].params.zeta_p0_offset])
    }

    /// The inputs of every dimension, held over the step.
    pub(crate) fn inputs(&self, r: &[f64]) -> [ChannelInputs; D] {
        // Filled in place: `map` moves every element through a drain guard.
        let mut inputs = [ChannelInputs::default(); D];
        for (inp, DimVars { inputs: i, .. }) in inputs.iter_mut().zip(&self.dims) {
            *inp = ChannelInputs {
                net: NetworkInputs {
                    xi_p: r[i.xi_p],
                    xi_v: r[i.xi_v],
                    linv_xi: r[i.linv_xi],
                    lt_w: r[i.lt_w],
                },
                leader: Reference {
                    p: r[i.leader_p],
                    v: r[i.leader_v],
                    a: r[i.leader_a],
                },
            };
        }
        inputs
    }

    /// Writes the outputs of every dimension and ρ, ρε at the instant of the offset `h`
    /// and the channels' `drives` (ρ, ρε and eq. alpha of the inputs held, widened under
    /// the certified law).
    pub(crate) fn write_outputs(
        &self,
        r: &mut [f64],
        params: &ControllerParams<D>,
        h: &Offset,
        drives: &[ChannelDrive; D],
        states: &[ChannelState; D],
        s: &Steering<D>,
    ) {
        for (l, d) in self.dims.iter().enumerate() {
            let (ch, state, eval, drive) = (&params.channels[l], &states[l], &s.channels[l], &drives[l]);
            let (perf, rho_eps) = (drive.perf, drive.perf_eps.rho);
            let o = &d.outputs;
            // w uses the xi_p held over the step that just ended (docs/decisions.md): no
            // output may feed through from an input.
            r[o.w] = drive.w(ch);
            r[o.zeta_p] = state.obs.zeta_p;
            r[o.zeta_v] = state.obs.zeta_v;
            r[o.pos] = s.pos[l];
            r[o.vel] = s.vel[l];
            r[o.h_p] = h.h_p[l];
            r[o.eps_p] = eval.eps_p;
            r[o.vppb_lo] = eval.vppb.lo;
            r[o.vppb_hi] = eval.vppb.hi;
            r[o.v] = eval.vppb.v;
            r[o.u] = s.u[l];
            r[o.q1] = state.aux.q1;
            r[self.outputs.rho] = perf.rho;
            r[self.outputs.rho_eps] = rho_eps;
        }
    }
}
