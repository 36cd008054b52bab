//! The certified law (`law = 2`, docs/model.md#certified-bound): a bound B_i ≥ |ζp,i − ζ0|
//! that every agent can compute from what it hears, and performance functions widened to
//! it, so that no loss, reconnection or declared link error can carry ξp out of its funnel.
//!
//! Two halves, both pure functions:
//! - the bound's update at a communication point ([`predict`], [`through_neighbours`]),
//!   which the network FMU evaluates for every agent, O(edges) (it hosts the agents'
//!   network computations, as it does ξ);
//! - the widened bounds ρ = smax(ρ_paper(t), F) and their derivatives ([`widen`]), which
//!   the agents use inside their integration.

use crate::perf::Perf;
use serde::{Deserialize, Serialize};

/// Relative slack on every computed bound, for the rounding of its O(n) sums and of the
/// Laplacian solve: a bound that is tight in exact arithmetic (an agent whose neighbours
/// all err the same way) must not fall a rounding error below the error it bounds.
pub const ROUNDING_SLACK: f64 = 1e-9;

/// Absolute slack per metre of position (or m/s of velocity) added to each bound: ζp − ζ0
/// is rounded at the scale of the positions, not of the error.
pub const ABSOLUTE_SLACK: f64 = 1e-12;

/// The parameters of the certified law's envelope (docs/model.md#certified-bound).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Widening {
    /// The floor F of ρ (m): (1 + m)(d_i B_i + Σ_j a_ij B_j + E_i), from the network.
    pub rho_floor: f64,
    /// The floor Fε of ρε (m): (1 + m) times the smallest ρε that keeps the formation error
    /// inside its variable boundary, from the agent's own error at the step's start.
    pub rho_eps_floor: f64,
    /// δ of the smooth maximum, relative to each bound's ρ∞.
    pub width: f64,
}

impl Widening {
    /// No widening: both floors 0 (the smooth maximum then lies within δ²/(4ρ∞) of ρ).
    pub const NONE: Widening = Widening {
        rho_floor: 0.0,
        rho_eps_floor: 0.0,
        width: 0.1,
    };
}

/// smax(a, b) = ½(a + b + √((a − b)² + δ²)) ≥ max(a, b), with ∂/∂a and ∂²/∂a²
/// (docs/model.md#certified-bound): C^∞, within δ/2 of max(a, b), and equal to it far
/// from a = b.
pub fn smooth_max(a: f64, b: f64, delta: f64) -> (f64, f64, f64) {
    let d = a - b;
    let s = d.hypot(delta);
    let value = 0.5 * (a + b + s);
    let da = 0.5 * (1.0 + d / s);
    let daa = 0.5 * delta * delta / (s * s * s);
    (value, da, daa)
}

/// ρ widened to its floor: smax(ρ(t), F) with the derivatives of the composition, F held
/// over the step (docs/model.md#certified-bound).
pub fn widen(perf: Perf, floor: f64, delta: f64) -> Perf {
    let (rho, da, daa) = smooth_max(perf.rho, floor, delta);
    Perf {
        rho,
        rho_dot: da * perf.rho_dot,
        rho_ddot: da * perf.rho_ddot + daa * perf.rho_dot * perf.rho_dot,
    }
}

/// What one agent's bound was at the previous communication point, and its own estimates
/// then (one dimension).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct BoundState {
    /// B ≥ |ζp − ζ0|.
    pub b: f64,
    /// B_v ≥ |ζv − ζ0v|.
    pub b_v: f64,
    /// ζp then.
    pub zeta_p: f64,
    /// ζv then.
    pub zeta_v: f64,
}

/// The bounds carried over a communication step of h with nothing heard
/// (docs/model.md#certified-bound): with ζ0(t+h) = ζ0(t) + ζ0v(t) h + ∫∫u0 and
/// |ζ0v − ζv| ≤ B_v,
/// |ζp − ζ0|(t+h) ≤ B + |Δζp − ζv h| + B_v h + ½ ū0 h² + J h,
/// |ζv − ζ0v|(t+h) ≤ B_v + |Δζv| + ū0 h + J.
/// `zeta_p`, `zeta_v` are the agent's estimates at t + h; `u0` bounds |ζ̈0| and `jump` is
/// the size of a jump of ζ0v inside the step (the leader's start), 0 without.
pub fn predict(prev: &BoundState, zeta_p: f64, zeta_v: f64, h: f64, u0: f64, jump: f64) -> (f64, f64) {
    let drift = (zeta_p - prev.zeta_p - prev.zeta_v * h).abs();
    let b = prev.b + drift + prev.b_v * h + 0.5 * u0 * h * h + jump * h;
    let b_v = prev.b_v + (zeta_v - prev.zeta_v).abs() + u0 * h + jump;
    (b * (1.0 + ROUNDING_SLACK), b_v * (1.0 + ROUNDING_SLACK))
}

/// The bound through the neighbours (docs/model.md#certified-bound): ξ_i = d_i ζ̃_i −
/// Σ_j a_ij ζ̃_j with the weights in force, so |ζ̃_i| ≤ (|ξ_i| + E_i + Σ_j |a_ij| B_j)/d_i
/// for d_i > 0, E_i the declared error of what the links deliver. `None` when the agent
/// hears nobody (d_i ≤ 0): the prediction is then all there is.
pub fn through_neighbours(xi_abs: f64, link_error: f64, weighted_bounds: f64, d: f64) -> Option<f64> {
    (d > 0.0).then(|| (xi_abs + link_error + weighted_bounds) / d * (1.0 + ROUNDING_SLACK))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_max_bounds_both_arguments_and_tends_to_the_larger() {
        for (a, b) in [(1.0, 0.0), (0.0, 1.0), (0.3, 0.3), (5.0, 4.9), (-1.0, 2.0)] {
            let (m, ..) = smooth_max(a, b, 0.01);
            assert!(m >= a && m >= b, "smax({a}, {b}) = {m}");
            assert!(m <= a.max(b) + 0.005 + 1e-15, "smax({a}, {b}) = {m}");
        }
        let (m, da, _) = smooth_max(10.0, 0.1, 0.01);
        assert!((m - 10.0).abs() < 1e-5 && (da - 1.0).abs() < 1e-6);
    }

    #[test]
    fn widened_derivatives_match_finite_differences() {
        // ρ(t) = 1 + e^{−t}, F = 1.2: the composition crosses the floor near t = 1.6.
        let perf = |t: f64| Perf {
            rho: 1.0 + (-t).exp(),
            rho_dot: -(-t).exp(),
            rho_ddot: (-t).exp(),
        };
        let h = 1e-5;
        for t in [0.5, 1.5, 1.6, 1.7, 3.0] {
            let w = widen(perf(t), 1.2, 0.05);
            let (wp, wm) = (widen(perf(t + h), 1.2, 0.05), widen(perf(t - h), 1.2, 0.05));
            let fd = (wp.rho - wm.rho) / (2.0 * h);
            let fdd = (wp.rho_dot - wm.rho_dot) / (2.0 * h);
            assert!((fd - w.rho_dot).abs() < 1e-7, "t = {t}: {fd} vs {}", w.rho_dot);
            assert!(
                (fdd - w.rho_ddot).abs() < 1e-5,
                "t = {t}: {fdd} vs {}",
                w.rho_ddot
            );
        }
    }

    #[test]
    fn the_prediction_bounds_a_leader_that_accelerates_as_hard_as_declared() {
        // The leader accelerates at u0 from rest; the agent's estimate stays put, knowing
        // the leader exactly at the start.
        let (u0, h) = (0.3, 0.001);
        let mut s = BoundState::default();
        for k in 1..=5000 {
            let t = k as f64 * h;
            let (b, b_v) = predict(&s, 0.0, 0.0, h, u0, 0.0);
            let (err, err_v) = (0.5 * u0 * t * t, u0 * t);
            assert!(
                b >= err && b_v >= err_v,
                "t = {t}: {b} < {err} or {b_v} < {err_v}"
            );
            s = BoundState {
                b,
                b_v,
                zeta_p: 0.0,
                zeta_v: 0.0,
            };
        }
    }

    #[test]
    fn an_agent_that_hears_nobody_gets_no_bound_through_neighbours() {
        assert_eq!(through_neighbours(1.0, 0.0, 2.0, 0.0), None);
        let b = through_neighbours(0.2, 0.01, 0.3, 2.0).unwrap();
        assert!((b - 0.255).abs() < 1e-9);
    }
}
