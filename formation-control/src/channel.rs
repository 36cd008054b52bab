//! One dimension of one agent: leader observer, reference selection and VPPB controller
//! (docs/model.md#leader-observer, docs/model.md#formation-controller). The saturation
//! couples an agent's dimensions and is applied by the caller, who then feeds Δu = u − v of
//! each channel back into [`channel_derivative`].

use crate::certified::{widen, Widening};
use crate::observer::{
    observer_drive, observer_drive_constant_gain, observer_driven, observer_w, observer_w_constant_gain,
    reference, NetworkInputs, ObserverDrive, ObserverEval, ObserverGains, ObserverState, Reference,
    ReferenceMode,
};
use crate::perf::{Perf, PerformanceFunction};
use crate::vppb::{aux_derivative, constant_gain_control, vppb_control, AuxState, VppbEval, VppbGains};
use serde::{Deserialize, Serialize};

/// Which law the observer and the controller run (the `law` parameter,
/// docs/model.md#constant-gain-baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Law {
    /// The paper's prescribed-performance law (`law = 0`, the default).
    #[default]
    PrescribedPerformance,
    /// The constant-gain baseline (`law = 1`): the same observer and controller with
    /// constant bounds and without the transformations (docs/model.md#constant-gain-baseline).
    ConstantGain,
    /// The certified law (`law = 2`, docs/model.md#certified-bound): the paper's observer
    /// and controller with ρ and ρε widened to the floors of a certified bound, restarted
    /// on the paper's curve at each reconnection, and a pure predictor while cut off.
    Certified,
}

impl Law {
    /// The law of the `law` parameter's value, `None` for a value that names none.
    pub fn from_parameter(value: i32) -> Option<Law> {
        match value {
            0 => Some(Law::PrescribedPerformance),
            1 => Some(Law::ConstantGain),
            2 => Some(Law::Certified),
            _ => None,
        }
    }
}

/// The constant bounds of the baseline law, which set its constant gains k1/ρc², p/ρc² and
/// k_s/ρεc (docs/model.md#constant-gain-baseline).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConstantGains {
    /// ρc of the observer (m).
    pub rho_c: f64,
    /// ρεc of the formation controller (m).
    pub rho_eps_c: f64,
}

impl ConstantGains {
    /// The tuned values (docs/model.md#constant-gain-baseline).
    pub fn tuned() -> Self {
        Self {
            rho_c: 0.1,
            rho_eps_c: 0.3,
        }
    }
}

/// Parameters of one channel (docs/model.md#leader-observer, docs/model.md#formation-controller).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelParams {
    /// Observer gains (eq. alpha, observer).
    pub obs: ObserverGains,
    /// VPPB controller gains (docs/model.md#formation-controller).
    pub vppb: VppbGains,
    /// Observer performance function ρ (docs/model.md#performance-functions).
    pub perf: PerformanceFunction,
    /// Formation performance function ρε (docs/model.md#performance-functions).
    pub perf_eps: PerformanceFunction,
    /// Which reference the controller tracks (docs/model.md#reference).
    pub mode: ReferenceMode,
    /// The paper's law or the constant-gain baseline (docs/model.md#constant-gain-baseline).
    pub law: Law,
    /// The baseline's constant bounds; unused by the paper's law.
    pub constant: ConstantGains,
    /// The certified law's release acceleration a_r (m/s², `cert_release_accel`,
    /// docs/model.md#certified-bound): its auxiliary system's bandwidth at q1 is
    /// min(ωa, √(8 a_r/|q1|)), see [`ChannelParams::release_gains`]; 0 keeps ωa. Unused by
    /// laws 0 and 1.
    pub release_accel: f64,
}

impl ChannelParams {
    /// The paper's parameters (docs/model.md#parameters) with the channel's k_s (5 for x, y;
    /// 10 for z) and `reference = observer`.
    pub fn paper(k_s: f64) -> Self {
        Self {
            obs: ObserverGains::paper(),
            vppb: VppbGains::paper(k_s),
            perf: PerformanceFunction::observer_paper(),
            perf_eps: PerformanceFunction::formation_paper(),
            mode: ReferenceMode::Observer,
            law: Law::PrescribedPerformance,
            constant: ConstantGains::tuned(),
            release_accel: 0.0,
        }
    }

    /// The VPPB gains of the certified law's controller and auxiliary system at q1
    /// (docs/model.md#certified-bound): ωa lowered to √(8 a_r/|q1|) where that is smaller.
    /// The auxiliary system releases q1 like a PD of bandwidth ωa, whose saturated switching
    /// line q̇1 = −(ωa/2) q1 brakes in time only for |q1| ≤ 8 a_r/ωa²; with the bandwidth
    /// at most √(8 a_r/|q1|) the line is q̇1² = 2 a_r |q1|, the time-optimal braking curve
    /// of an acceleration a_r, so a large gap is closed without overshoot. For
    /// |q1| ≤ 8 a_r/ωa² (and a_r = 0) the gains are the paper's.
    #[inline(always)]
    pub fn release_gains(&self, q1: f64) -> VppbGains {
        let mut g = self.vppb;
        if self.release_accel > 0.0 {
            g.omega_a = g.omega_a.min((8.0 * self.release_accel / q1.abs()).sqrt());
        }
        g
    }

    /// w, what the agent sends the network for [Lᵀw]_i (docs/model.md#non-local-terms),
    /// under the channel's law; `perf` is ρ at the instant.
    pub fn w(&self, xi_p: f64, perf: &Perf) -> f64 {
        match self.law {
            Law::PrescribedPerformance | Law::Certified => observer_w(&self.obs, xi_p, perf),
            Law::ConstantGain => observer_w_constant_gain(&self.obs, self.constant.rho_c, xi_p),
        }
    }
}

/// Integrated states of one channel: observer and auxiliary system.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ChannelState {
    /// ζp, ζv, ᾱ1, ᾱ2 (eq. observer).
    pub obs: ObserverState,
    /// q1, q2 (docs/model.md#auxiliary-system).
    pub aux: AuxState,
}

impl ChannelState {
    /// Number of scalar states, for packing into an integrator's state array.
    pub const LEN: usize = 6;

    /// [ζp, ζv, ᾱ1, ᾱ2, q1, q2].
    pub fn to_array(&self) -> [f64; Self::LEN] {
        [
            self.obs.zeta_p,
            self.obs.zeta_v,
            self.obs.alpha1_bar,
            self.obs.alpha2_bar,
            self.aux.q1,
            self.aux.q2,
        ]
    }

    /// The inverse of [`ChannelState::to_array`].
    pub fn from_array(a: &[f64; Self::LEN]) -> Self {
        Self {
            obs: ObserverState {
                zeta_p: a[0],
                zeta_v: a[1],
                alpha1_bar: a[2],
                alpha2_bar: a[3],
            },
            aux: AuxState { q1: a[4], q2: a[5] },
        }
    }
}

/// What the network and (for `reference = leader`) the leader supply to one channel.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ChannelInputs {
    /// ξp, ξv, [L⁻¹ξp]_i, [Lᵀw]_i (docs/model.md#leader-observer).
    pub net: NetworkInputs,
    /// ζ0 and its derivatives; only read in `ReferenceMode::Leader`.
    pub leader: Reference,
}

/// Everything one channel computes at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelEval {
    /// Observer derivatives and diagnostics (docs/model.md#observer-and-virtual-laws).
    pub obs: ObserverEval,
    /// The reference tracked (docs/model.md#reference).
    pub reference: Reference,
    /// εp = pos − h_p − ref.p.
    pub eps_p: f64,
    /// εv = vel − h_v − ref.v.
    pub eps_v: f64,
    /// Virtual control, sliding surface and boundary (docs/model.md#sliding-surface-and-control-law).
    pub vppb: VppbEval,
}

/// The observer and the controller of one law as a type, so that an agent's integration
/// loop is compiled once per law and has no branch on the law in its stages
/// (docs/model.md#constant-gain-baseline).
pub trait LawKind {
    /// ρ and ρε at t, the branch of `branch_t` (docs/model.md#performance-functions); the
    /// certified law widens them to the floors of `w`, the others do not read it.
    #[inline(always)]
    fn bounds(p: &ChannelParams, _w: &Widening, t: f64, branch_t: f64) -> (Perf, Perf) {
        PerformanceFunction::eval_pair(&p.perf, &p.perf_eps, t, branch_t)
    }
    /// Eq. (alpha) of the law: the observer's part that its state does not enter.
    fn drive(p: &ChannelParams, net: &NetworkInputs, perf: &Perf) -> ObserverDrive;
    /// The law's virtual control v for the formation error (εp, εv).
    fn control(
        p: &ChannelParams,
        eps_p: f64,
        eps_v: f64,
        aux: &AuxState,
        perf_eps: &Perf,
        feedforward: f64,
    ) -> VppbEval;
}

/// The paper's prescribed-performance law (`law = 0`).
pub struct PaperLaw;

/// The constant-gain baseline (`law = 1`, docs/model.md#constant-gain-baseline).
pub struct ConstantGainLaw;

/// The certified law (`law = 2`, docs/model.md#certified-bound).
pub struct CertifiedLaw;

impl LawKind for CertifiedLaw {
    #[inline(always)]
    fn bounds(p: &ChannelParams, w: &Widening, t: f64, branch_t: f64) -> (Perf, Perf) {
        let (rho, rho_eps) = PerformanceFunction::eval_pair(&p.perf, &p.perf_eps, t, branch_t);
        (
            widen(rho, w.rho_floor, w.width * p.perf.rho_inf),
            widen(rho_eps, w.rho_eps_floor, w.width * p.perf_eps.rho_inf),
        )
    }

    /// The paper's observer, with the widened ρ.
    #[inline(always)]
    fn drive(p: &ChannelParams, net: &NetworkInputs, perf: &Perf) -> ObserverDrive {
        PaperLaw::drive(p, net, perf)
    }

    /// The paper's controller, with the widened ρε and the release gains at q1
    /// ([`ChannelParams::release_gains`]).
    #[inline(always)]
    fn control(
        p: &ChannelParams,
        eps_p: f64,
        eps_v: f64,
        aux: &AuxState,
        perf_eps: &Perf,
        feedforward: f64,
    ) -> VppbEval {
        vppb_control(&p.release_gains(aux.q1), eps_p, eps_v, aux, perf_eps, feedforward)
    }
}

impl LawKind for PaperLaw {
    #[inline(always)]
    fn drive(p: &ChannelParams, net: &NetworkInputs, perf: &Perf) -> ObserverDrive {
        observer_drive(&p.obs, net, perf)
    }

    #[inline(always)]
    fn control(
        p: &ChannelParams,
        eps_p: f64,
        eps_v: f64,
        aux: &AuxState,
        perf_eps: &Perf,
        feedforward: f64,
    ) -> VppbEval {
        vppb_control(&p.vppb, eps_p, eps_v, aux, perf_eps, feedforward)
    }
}

impl LawKind for ConstantGainLaw {
    #[inline(always)]
    fn drive(p: &ChannelParams, net: &NetworkInputs, perf: &Perf) -> ObserverDrive {
        observer_drive_constant_gain(&p.obs, p.constant.rho_c, net, perf)
    }

    #[inline(always)]
    fn control(
        p: &ChannelParams,
        eps_p: f64,
        eps_v: f64,
        aux: &AuxState,
        perf_eps: &Perf,
        feedforward: f64,
    ) -> VppbEval {
        constant_gain_control(
            &p.vppb,
            p.constant.rho_eps_c,
            eps_p,
            eps_v,
            aux,
            perf_eps,
            feedforward,
        )
    }
}

/// Evaluate the channel at time t (branch_t: midpoint of the current integration step) for agent position `pos`, velocity `vel` and formation offset (h_p, h_v, h_a) in this dimension, under `p.law` (the certified law without widening: [`channel_eval_of`] takes the floors).
#[allow(clippy::too_many_arguments)]
pub fn channel_eval(
    p: &ChannelParams,
    x: &ChannelState,
    inp: &ChannelInputs,
    pos: f64,
    vel: f64,
    h_p: f64,
    h_v: f64,
    h_a: f64,
    t: f64,
    branch_t: f64,
) -> ChannelEval {
    match p.law {
        Law::PrescribedPerformance => {
            channel_eval_of::<PaperLaw>(p, &Widening::NONE, x, inp, pos, vel, h_p, h_v, h_a, t, branch_t)
        }
        Law::ConstantGain => channel_eval_of::<ConstantGainLaw>(
            p,
            &Widening::NONE,
            x,
            inp,
            pos,
            vel,
            h_p,
            h_v,
            h_a,
            t,
            branch_t,
        ),
        Law::Certified => {
            channel_eval_of::<CertifiedLaw>(p, &Widening::NONE, x, inp, pos, vel, h_p, h_v, h_a, t, branch_t)
        }
    }
}

/// What one channel's right-hand side reads that depends on the time and the inputs held
/// over the communication step, but not on the state: ρ, ρε and eq. (alpha). An RK4 step
/// evaluates its right-hand side four times at three instants (the middle two share
/// t + h/2), so the caller can compute this once per instant ([`channel_drive_of`]) and
/// hand it to every stage at that instant ([`channel_eval_driven`]): the same numbers,
/// without the csc's sin_cos and the transformation's atanh of the repeats.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ChannelDrive {
    /// ρ at the instant (widened under the certified law).
    pub perf: Perf,
    /// ρε at the instant (widened under the certified law).
    pub perf_eps: Perf,
    /// Eq. (alpha) under ρ.
    pub obs: ObserverDrive,
}

impl ChannelDrive {
    /// w = r p ε, what the agent sends the network for [Lᵀw]_i
    /// (docs/model.md#non-local-terms), from the transformation of this drive's ξp: the
    /// value of [`ChannelParams::w`] under every law (the baseline's r = 1/ρc, ε = ξp/ρc).
    pub fn w(&self, p: &ChannelParams) -> f64 {
        self.obs.r * p.obs.p * self.obs.epsilon
    }
}

/// The drive of one channel at time t, the branch of `branch_t`, under the law `L`.
#[inline(always)]
pub fn channel_drive_of<L: LawKind>(
    p: &ChannelParams,
    w: &Widening,
    net: &NetworkInputs,
    t: f64,
    branch_t: f64,
) -> ChannelDrive {
    let (perf, perf_eps) = L::bounds(p, w, t, branch_t);
    channel_drive_with::<L>(p, net, perf, perf_eps)
}

/// The drive of one channel for given bounds ρ, ρε (the dimensions of an agent share them,
/// so it evaluates them once for all).
#[inline(always)]
pub fn channel_drive_with<L: LawKind>(
    p: &ChannelParams,
    net: &NetworkInputs,
    perf: Perf,
    perf_eps: Perf,
) -> ChannelDrive {
    ChannelDrive {
        obs: L::drive(p, net, &perf),
        perf,
        perf_eps,
    }
}

/// [`channel_eval`] under the law `L`, whatever `p.law` says (the caller has dispatched on it).
#[allow(clippy::too_many_arguments)]
pub fn channel_eval_of<L: LawKind>(
    p: &ChannelParams,
    w: &Widening,
    x: &ChannelState,
    inp: &ChannelInputs,
    pos: f64,
    vel: f64,
    h_p: f64,
    h_v: f64,
    h_a: f64,
    t: f64,
    branch_t: f64,
) -> ChannelEval {
    let drive = channel_drive_of::<L>(p, w, &inp.net, t, branch_t);
    channel_eval_driven::<L>(p, &drive, x, inp, pos, vel, h_p, h_v, h_a)
}

/// The channel at the state `x` under the drive of its instant ([`channel_drive_of`]).
///
/// Not inlined into the agent's right-hand side: one call per channel and stage, as for the
/// non-generic function before the baseline existed, keeps the stage loop as fast as it was
/// (inlined, it measured 35 % slower per UAV step).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn channel_eval_driven<L: LawKind>(
    p: &ChannelParams,
    drive: &ChannelDrive,
    x: &ChannelState,
    inp: &ChannelInputs,
    pos: f64,
    vel: f64,
    h_p: f64,
    h_v: f64,
    h_a: f64,
) -> ChannelEval {
    let obs = observer_driven(&p.obs, &x.obs, &drive.obs);
    let reference = reference(p.mode, &p.obs, &x.obs, &obs, &inp.leader);
    let eps_p = pos - h_p - reference.p;
    let eps_v = vel - h_v - reference.v;
    let feedforward = h_a + reference.a;
    let vppb = L::control(p, eps_p, eps_v, &x.aux, &drive.perf_eps, feedforward);
    ChannelEval {
        obs,
        reference,
        eps_p,
        eps_v,
        vppb,
    }
}

/// Observer and auxiliary-system derivatives, given Δu = u − v of this channel.
pub fn channel_derivative(
    p: &ChannelParams,
    x: &ChannelState,
    eval: &ChannelEval,
    delta_u: f64,
) -> ChannelState {
    // The certified law's auxiliary system runs with the gains its controller used.
    let gains = match p.law {
        Law::Certified => p.release_gains(x.aux.q1),
        Law::PrescribedPerformance | Law::ConstantGain => p.vppb,
    };
    ChannelState {
        obs: eval.obs.deriv,
        aux: aux_derivative(&gains, &x.aux, delta_u),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;

    /// One channel of the certified law closing a gap of `gap` to a reference at rest on a
    /// double integrator with |u| ≤ 2.5 m/s² (the UGV's bound per axis), ρε widened to
    /// (1 + 0.5)|εp − q1| as the agent does: (the largest overshoot past the reference, the
    /// last time |εp| > 10 mm) over 20 s.
    fn close_gap(release_accel: f64, gap: f64) -> (f64, f64) {
        let p = ChannelParams {
            law: Law::Certified,
            release_accel,
            ..ChannelParams::paper(5.0)
        };
        let (h, u_max, t0) = (1e-3, 2.5, 20.0);
        let mut x = [gap, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let inp = ChannelInputs::default();
        let (mut overshoot, mut last) = (0.0f64, 0.0);
        for k in 0..20_000 {
            let t = t0 + k as f64 * h;
            let w = Widening {
                rho_floor: 0.0,
                rho_eps_floor: 1.5 * (x[0] - x[6]).abs(),
                width: 0.1,
            };
            rk4_step(&mut x, t, h, |tt, xx, dx| {
                let s = ChannelState::from_array(xx[2..8].try_into().unwrap());
                let ev = channel_eval_of::<CertifiedLaw>(
                    &p,
                    &w,
                    &s,
                    &inp,
                    xx[0],
                    xx[1],
                    0.0,
                    0.0,
                    0.0,
                    tt,
                    t + 0.5 * h,
                );
                let u = ev.vppb.v.clamp(-u_max, u_max);
                let d = channel_derivative(&p, &s, &ev, u - ev.vppb.v).to_array();
                dx[0] = xx[1];
                dx[1] = u;
                dx[2..8].copy_from_slice(&d);
            });
            overshoot = overshoot.max(-x[0]);
            if x[0].abs() > 0.01 {
                last = (k + 1) as f64 * h;
            }
        }
        (overshoot, last)
    }

    #[test]
    fn the_release_gains_are_the_papers_near_the_reference_and_brake_in_time_far_from_it() {
        let p = ChannelParams {
            law: Law::Certified,
            release_accel: 1.5,
            ..ChannelParams::paper(5.0)
        };
        // 8 a_r/ωa² = 0.1875 m: the paper's gains up to there.
        for q1 in [0.0, 0.1, -0.18] {
            assert_eq!(p.release_gains(q1), p.vppb);
        }
        let g = p.release_gains(-3.0);
        assert!((g.omega_a - 2.0).abs() < 1e-12, "{}", g.omega_a);
        // The switching line q̇1 = (ωa/2)|q1| is the braking curve √(2 a_r |q1|).
        assert!((0.5 * g.omega_a * 3.0 - (2.0f64 * 1.5 * 3.0).sqrt()).abs() < 1e-12);
        let paper = ChannelParams {
            release_accel: 0.0,
            ..p
        };
        assert_eq!(paper.release_gains(-3.0), p.vppb);
    }

    #[test]
    fn a_released_gap_closes_without_the_papers_overshoot() {
        let (over_paper, t_paper) = close_gap(0.0, 3.6);
        let (over, t) = close_gap(1.5, 3.6);
        eprintln!(
            "paper's aux: overshoot {over_paper} m, last above 10 mm {t_paper} s; released: {over} m, {t} s"
        );
        assert!(over_paper > 0.5, "{over_paper}");
        assert!(over < 0.01, "{over}");
        assert!(t < t_paper, "{t} against {t_paper}");
    }
}
