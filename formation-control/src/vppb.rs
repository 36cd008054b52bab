//! Sliding-mode formation controller with a variable prescribed performance boundary
//! (docs/model.md#formation-controller; eqs. ddot_varepsilon, s, dot_s, control law), for
//! one channel.
//!
//! # Why the control law makes ṡ = −(E'/ρε) k_s s
//!
//! Write ρ for ρε, e = εp − q1, ė = εv − q2 and w = e/ρ. Then
//!
//! * ẇ = ė/ρ − e ρ̇/ρ²,
//! * ẅ = (ε̇v − q̇2)/ρ + D with D = 2eρ̇²/ρ³ − 2ėρ̇/ρ² − eρ̈/ρ²,
//! * E = E(w), Ė = E'ẇ, Ë = E''ẇ² + E'ẅ = Δ + (E'/ρ)(ε̇v − q̇2) with Δ = E''ẇ² + E'D.
//!
//! The error dynamics (eq. error_dynamics) are ε̇v = u − f with the feed-forward
//! f = ḣ_v + (reference acceleration), and the auxiliary system gives
//! q̇2 = −ωa² q1 − 2ωa q2 + (u − v). In ε̇v − q̇2 = v − f + ωa² q1 + 2ωa q2 the realised
//! (saturated) input u cancels, which is the point of the auxiliary system. Substituting
//! v = −k_s s + f − ωa² q1 − 2ωa q2 − (ρ/E')(Δ + λs Ė) gives
//! ε̇v − q̇2 = −k_s s − (ρ/E')(Δ + λs Ė), hence
//!
//! ṡ = λs Ė + Ë = λs Ė + Δ − (E'/ρ) k_s s − (Δ + λs Ė) = −(E'/ρ) k_s s,
//!
//! whatever the saturation does, as long as the reference acceleration is the exact second
//! derivative of the reference position (true for `ReferenceMode::Observer` and `Leader`).
//! Since E' ≥ 2/(δ1 + δ2) > 0, s decays at least like exp(−2k_s t/((δ1+δ2) ρ̄)).
//! The paper's factor 2ρ(w+δ1)(w−δ2)/(δ1+δ2) in eq. (control law) is exactly −ρ/E'.
//! `tests/vppb_closed_loop.rs` integrates this loop and checks the identity numerically.

use crate::perf::Perf;
use serde::{Deserialize, Serialize};

/// Relative margin by which w is kept inside (−δ1, δ2) when the boundary is violated.
pub const BOUNDARY_MARGIN: f64 = 1e-9;

/// Gains of the VPPB controller (docs/model.md#formation-controller).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VppbGains {
    /// δ1: the lower bound is −δ1 ρε + q1.
    pub delta1: f64,
    /// δ2: the upper bound is δ2 ρε + q1.
    pub delta2: f64,
    /// λs of the sliding surface s = λs E + Ė (eq. s).
    pub lambda_s: f64,
    /// k_s of eq. (control law).
    pub k_s: f64,
    /// ωa of the auxiliary system.
    pub omega_a: f64,
}

impl VppbGains {
    /// The paper's gains (docs/model.md#parameters): δ1 = δ2 = 1 (docs/decisions.md#vppb-bound-swap),
    /// λs = 5, ωa = 8, with the channel's k_s (5 for x, y; 10 for z).
    pub fn paper(k_s: f64) -> Self {
        Self {
            delta1: 1.0,
            delta2: 1.0,
            lambda_s: 5.0,
            k_s,
            omega_a: 8.0,
        }
    }
}

/// States of the auxiliary system q̇1 = q2, q̇2 = −ωa² q1 − 2ωa q2 + Δu
/// (docs/model.md#auxiliary-system, docs/decisions.md#auxiliary-system-typo).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct AuxState {
    /// q1, the boundary shift.
    pub q1: f64,
    /// q2 = q̇1.
    pub q2: f64,
}

/// w = (εp − q1)/ρε and E, E', E'' (the consistent form, docs/decisions.md#vppb-bound-swap).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// w = (εp − q1)/ρε, clamped into (−δ1, δ2) when the boundary is violated.
    pub w: f64,
    /// E = ½ ln((δ1 + w)/(δ2 − w)).
    pub e: f64,
    /// E' = dE/dw = ½(1/(δ1+w) + 1/(δ2−w)).
    pub de: f64,
    /// E'' = d²E/dw² = ½(1/(δ2−w)² − 1/(δ1+w)²).
    pub dde: f64,
    /// w was outside the open interval (−δ1, δ2) and has been clamped.
    pub clamped: bool,
}

/// The error transformation (docs/model.md#transformation): w = (εp − q1)/ρε, E(w), E'(w), E''(w).
///
/// If w ∉ (−δ1, δ2) the boundary has been violated: w is clamped to −δ1(1 − 1e−9) or
/// δ2(1 − 1e−9) (the observer's ±(1 − 1e−9) for δ = 1) and `clamped` is set, so that E stays
/// finite and the run can go on. Inside the open interval w is used unchanged.
pub fn transform(eps_p: f64, q1: f64, rho_eps: f64, delta1: f64, delta2: f64) -> Transform {
    let raw = (eps_p - q1) / rho_eps;
    let lo = -delta1 * (1.0 - BOUNDARY_MARGIN);
    let hi = delta2 * (1.0 - BOUNDARY_MARGIN);
    let (w, clamped) = if raw <= -delta1 {
        (lo, true)
    } else if raw >= delta2 {
        (hi, true)
    } else {
        (raw, false)
    };
    let below = delta1 + w;
    let above = delta2 - w;
    Transform {
        w,
        e: half_log_ratio(below, above),
        de: 0.5 * (1.0 / below + 1.0 / above),
        dde: 0.5 * (1.0 / (above * above) - 1.0 / (below * below)),
        clamped,
    }
}

/// ½ ln(below/above) for positive arguments, through ln_1p of a non-negative argument so that
/// E keeps full relative precision at the centre of the band (E ≈ 0) and near both edges.
fn half_log_ratio(below: f64, above: f64) -> f64 {
    if below >= above {
        0.5 * ((below - above) / above).ln_1p()
    } else {
        -0.5 * ((above - below) / below).ln_1p()
    }
}

/// The intermediate quantities ẇ, Ė, Δ (docs/model.md#derivatives) on top of the transform.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VppbTerms {
    /// w, E, E', E'' (docs/model.md#transformation).
    pub tr: Transform,
    /// ẇ = (εv − q2)/ρε − (εp − q1)ρ̇ε/ρε².
    pub w_dot: f64,
    /// Ė = E' ẇ.
    pub e_dot: f64,
    /// Δ = E''ẇ² + E'(2(εp−q1)ρ̇ε²/ρε³ − 2(εv−q2)ρ̇ε/ρε² − (εp−q1)ρ̈ε/ρε²) (eq. ddot_varepsilon).
    pub delta: f64,
}

/// ẇ, Ė and Δ (docs/model.md#derivatives) at one instant; Ë = Δ + (E'/ρε)(ε̇v − q̇2).
///
/// When the transform clamps, εp − q1 is replaced by the clamped w ρε throughout, so that
/// Ė and Δ stay those of the (finite) surrogate error.
pub fn vppb_terms(
    eps_p: f64,
    eps_v: f64,
    aux: &AuxState,
    perf_eps: &Perf,
    delta1: f64,
    delta2: f64,
) -> VppbTerms {
    let tr = transform(eps_p, aux.q1, perf_eps.rho, delta1, delta2);
    let rho = perf_eps.rho;
    let gamma = perf_eps.gamma();
    let w = tr.w;
    // ė/ρ, with ė = εv − q2.
    let e_dot_over_rho = (eps_v - aux.q2) / rho;
    let w_dot = e_dot_over_rho - w * gamma;
    // D of the module docs, written with w = e/ρ and γ = ρ̇/ρ.
    let d = 2.0 * w * gamma * gamma - 2.0 * e_dot_over_rho * gamma - w * perf_eps.rho_ddot / rho;
    VppbTerms {
        tr,
        w_dot,
        e_dot: tr.de * w_dot,
        delta: tr.dde * w_dot * w_dot + tr.de * d,
    }
}

/// The controller's output for one channel (docs/model.md#sliding-surface-and-control-law).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VppbEval {
    /// Virtual control v of eq. (control law).
    pub v: f64,
    /// Sliding surface s = λs E + Ė (eq. s).
    pub s: f64,
    /// Transformed error E.
    pub e: f64,
    /// Ė.
    pub e_dot: f64,
    /// Lower boundary −δ1 ρε + q1.
    pub lo: f64,
    /// Upper boundary δ2 ρε + q1.
    pub hi: f64,
    /// The formation error was outside (lo, hi) and w was clamped.
    pub clamped: bool,
}

/// The virtual control v of eq. (control law) in the form of
/// docs/model.md#sliding-surface-and-control-law; `feedforward` = ḣ_v + reference acceleration.
///
/// v = −k_s s + feedforward − ωa² q1 − 2ωa q2 − (ρε/E')(Δ + λs Ė); see the module docs for
/// why this yields ṡ = −(E'/ρε) k_s s.
///
/// Inlined into the channel's evaluation, its one caller per stage: as a call it spent
/// some 20 of its 150 instructions on the call and on returning the struct through memory.
#[inline(always)]
pub fn vppb_control(
    g: &VppbGains,
    eps_p: f64,
    eps_v: f64,
    aux: &AuxState,
    perf_eps: &Perf,
    feedforward: f64,
) -> VppbEval {
    let terms = vppb_terms(eps_p, eps_v, aux, perf_eps, g.delta1, g.delta2);
    let rho = perf_eps.rho;
    let s = g.lambda_s * terms.tr.e + terms.e_dot;
    let v = -g.k_s * s + feedforward
        - g.omega_a * g.omega_a * aux.q1
        - 2.0 * g.omega_a * aux.q2
        - (rho / terms.tr.de) * (terms.delta + g.lambda_s * terms.e_dot);
    VppbEval {
        v,
        s,
        e: terms.tr.e,
        e_dot: terms.e_dot,
        lo: -g.delta1 * rho + aux.q1,
        hi: g.delta2 * rho + aux.q1,
        clamped: terms.tr.clamped,
    }
}

/// The constant-gain baseline's virtual control (docs/model.md#constant-gain-baseline): the
/// law of [`vppb_control`] for the constant bound ρc = `rho_eps_c` and without the
/// transformation (E = w = (εp − q1)/ρc, E' = 1, E'' = 0, ρ̇ = ρ̈ = 0, so Δ = 0):
///
/// s = λs w + ẇ,  v = −k_s s + feedforward − ωa² q1 − 2ωa q2 − λs (εv − q2),
///
/// which gives ṡ = −(k_s/ρc) s, the constant gain k_s/ρc on the linear surface
/// λs e + ė (e = εp − q1).
///
/// `perf_eps` is the paper's formation bound, which this law does not use: `lo`, `hi` and
/// `clamped` still report the error against it (the reference envelope).
pub fn constant_gain_control(
    g: &VppbGains,
    rho_eps_c: f64,
    eps_p: f64,
    eps_v: f64,
    aux: &AuxState,
    perf_eps: &Perf,
    feedforward: f64,
) -> VppbEval {
    let e = eps_p - aux.q1;
    let e_dot = eps_v - aux.q2;
    let w = e / rho_eps_c;
    let w_dot = e_dot / rho_eps_c;
    let s = g.lambda_s * w + w_dot;
    let v = -g.k_s * s + feedforward
        - g.omega_a * g.omega_a * aux.q1
        - 2.0 * g.omega_a * aux.q2
        - g.lambda_s * e_dot;
    let rho = perf_eps.rho;
    let (lo, hi) = (-g.delta1 * rho + aux.q1, g.delta2 * rho + aux.q1);
    VppbEval {
        v,
        s,
        e: w,
        e_dot: w_dot,
        lo,
        hi,
        // The same test as `transform`'s, on the envelope: w_env ∉ (−δ1, δ2).
        clamped: e / rho <= -g.delta1 || e / rho >= g.delta2,
    }
}

/// q̇1 = q2, q̇2 = −ωa² q1 − 2ωa q2 + Δu.
pub fn aux_derivative(g: &VppbGains, aux: &AuxState, delta_u: f64) -> AuxState {
    AuxState {
        q1: aux.q2,
        q2: -g.omega_a * g.omega_a * aux.q1 - 2.0 * g.omega_a * aux.q2 + delta_u,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aux_system_is_a_critically_damped_filter_of_delta_u() {
        let g = VppbGains::paper(5.0);
        let d = aux_derivative(&g, &AuxState { q1: 0.5, q2: -2.0 }, 3.0);
        assert_eq!(d.q1, -2.0);
        assert_eq!(d.q2, -64.0 * 0.5 + 16.0 * 2.0 + 3.0);
    }

    #[test]
    fn boundaries_follow_q1() {
        let g = VppbGains {
            delta1: 0.5,
            delta2: 2.0,
            ..VppbGains::paper(5.0)
        };
        let ev = vppb_control(
            &g,
            0.1,
            0.0,
            &AuxState { q1: 0.2, q2: 0.0 },
            &Perf::constant(0.3),
            0.0,
        );
        assert!((ev.lo - (-0.15 + 0.2)).abs() < 1e-15);
        assert!((ev.hi - (0.6 + 0.2)).abs() < 1e-15);
        assert!(!ev.clamped);
    }
}
