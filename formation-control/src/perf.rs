//! Prescribed performance functions (docs/model.md#performance-functions).
//!
//! ρ(τ) = ρ∞ csc(πτ/(2T)) decreases from +∞ at τ = 0 to ρ∞ at τ = T, where it meets the
//! constant tail with zero slope. The join is only C¹ (ρ̈ jumps from ρ∞(π/2T)² to 0), so the
//! branch is picked from the midpoint of the integration step rather than from `t` itself:
//! every stage of one RK4 step then sees the same smooth branch.
//!
//! τ is the performance functions' own clock, τ = t + `clock_shift`. It is the simulation
//! time t unless a run starts before t_s, where ρ(0) = ∞ would be evaluated: then the clock
//! is shifted so that it reads t_s at the start ([`PerformanceFunction::started_at`],
//! docs/decisions.md#start-before-t_s).

use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// ρ(τ) = ρ∞ csc(πτ/(2T)) for τ ≤ T, ρ∞ after, on the clock τ = t + `clock_shift`
/// (docs/model.md#performance-functions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerformanceFunction {
    /// Steady-state bound ρ∞ (docs/model.md#parameters: 0.1 for the observer, 0.3 for the
    /// formation error).
    pub rho_inf: f64,
    /// Prescribed convergence time T (docs/model.md#parameters: 5 s).
    pub t_conv: f64,
    /// τ − t: 0 for a run that starts at or after t_s (the paper's), t_s − t0 for one
    /// that starts at t0 < t_s ([`PerformanceFunction::started_at`]), τ_r − t_r after a
    /// re-initialisation at t_r ([`PerformanceFunction::restarted_at`]).
    #[serde(default)]
    pub clock_shift: f64,
}

/// c > 1 of the re-initialisation: a bound restarts at c times the error that left it, so
/// that the ratio restarts at 1/c = 0.5 (docs/model.md#rho-re-initialisation).
pub const REINIT_FACTOR: f64 = 2.0;

/// ρ and its analytic derivatives at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Perf {
    /// ρ(t).
    pub rho: f64,
    /// ρ̇(t).
    pub rho_dot: f64,
    /// ρ̈(t).
    pub rho_ddot: f64,
}

impl Perf {
    /// γ = ρ̇/ρ (eq. dot_transformation).
    pub fn gamma(&self) -> f64 {
        self.rho_dot / self.rho
    }

    /// A constant bound ρ with zero derivatives (useful for tests and for the constant tail).
    pub fn constant(rho: f64) -> Self {
        Self {
            rho,
            rho_dot: 0.0,
            rho_ddot: 0.0,
        }
    }
}

impl PerformanceFunction {
    /// The observer's bound of the paper's scenario (docs/model.md#parameters): ρ∞ = 0.1, T = 5 s.
    pub fn observer_paper() -> Self {
        Self {
            rho_inf: 0.1,
            t_conv: 5.0,
            clock_shift: 0.0,
        }
    }

    /// The formation error's bound ρε of the paper's scenario (docs/model.md#parameters):
    /// ρε∞ = 0.3, T = 5 s.
    pub fn formation_paper() -> Self {
        Self {
            rho_inf: 0.3,
            t_conv: 5.0,
            clock_shift: 0.0,
        }
    }

    /// The same function for a run that starts at `t0`, never evaluated before `t_s` > 0
    /// (docs/decisions.md#start-before-t_s): the clock reads max(t0, t_s) at the start, that
    /// is `clock_shift` = max(0, t_s − t0).
    ///
    /// A shift rather than a clamp ρ(max(t, t_s)): the shifted ρ is the paper's smooth
    /// function of the time since the start, so ρ̇ and ρ̈, which the observer (γ = ρ̇/ρ) and
    /// the controller (ρ̈ε in Δ) use, stay continuous; a clamp would hold ρ constant until
    /// t_s and make γ jump from 0 to ≈ −1/t_s there. The start sees ρ(t_s) either way, large
    /// enough for |ξ_p| < ρ. A run that starts at or after t_s is not shifted at all, so its
    /// results do not change by a bit.
    pub fn started_at(self, t_s: f64, t0: f64) -> Self {
        Self {
            clock_shift: (t_s - t0).max(0.0),
            ..self
        }
    }

    /// The same function re-initialised at `t_r` to start from `rho0` (the remedy
    /// `rho_reinit`, docs/model.md#rho-re-initialisation): the clock moves to the point
    /// τ_r = asin(ρ∞/ρ0)/a of the csc branch where ρ = ρ0, so that from t_r on ρ is the
    /// paper's curve again, decaying smoothly (C¹) to ρ∞, which it reaches at
    /// t_r + T − τ_r ≤ t_r + T.
    ///
    /// A bound without a csc branch (T not positive and finite) is constant and cannot be
    /// restarted, nor can it be restarted below ρ∞: both return `self` unchanged.
    pub fn restarted_at(self, t_r: f64, rho0: f64) -> Self {
        let has_csc = self.t_conv > 0.0 && self.t_conv.is_finite();
        let restartable = has_csc && rho0.is_finite() && rho0 > self.rho_inf;
        if !restartable {
            return self;
        }
        let a = FRAC_PI_2 / self.t_conv;
        // τ_r is at least 1e-9 max(1, |t_r|): far above the rounding of t + (τ_r − t_r), so
        // that ρ(t_r) stays finite and positive for any error; a larger ρ0 (above some
        // 10⁸ ρ∞ T / s at t_r = 1 s) starts at that cap, and the clamp takes the rest.
        let tau_r = ((self.rho_inf / rho0).asin() / a).max(1e-9 * t_r.abs().max(1.0));
        Self {
            clock_shift: tau_r - t_r,
            ..self
        }
    }

    /// Value at simulation time `t`, with the branch (csc part or constant) chosen by
    /// `branch_t` (the midpoint of the integration step, docs/decisions.md#midpoint-branches)
    /// so that no RK4 step straddles the switch at T. Both are read on the clock
    /// τ = t + `clock_shift`; derivatives are with respect to t (dτ/dt = 1).
    ///
    /// With a = π/(2T) and the csc branch: ρ = ρ∞/sin(aτ), ρ̇ = −ρ∞ a cos(aτ)/sin²(aτ)
    /// (= −ρ∞ a csc·cot) and ρ̈ = ρ∞ a² (1 + cos²(aτ))/sin³(aτ) (= ρ∞ a² csc (csc² + cot²)).
    /// The csc branch is only defined for τ > 0 (ρ(0) = ∞, hence the start time t_s of
    /// docs/decisions.md#start-time and the shift of [`PerformanceFunction::started_at`]).
    /// A non-positive or non-finite T has no csc part and yields the constant ρ∞.
    pub fn eval(&self, t: f64, branch_t: f64) -> Perf {
        if !self.in_csc_branch(branch_t) {
            return Perf::constant(self.rho_inf);
        }
        self.on_csc_branch(self.angle(t).sin_cos())
    }

    /// ρ and ρε at one instant, as [`PerformanceFunction::eval`] gives each: one `sin_cos`
    /// serves both when their angles aτ agree bit for bit (the paper's: the same T and
    /// the same clock), since the sine and cosine of the same number are the same numbers.
    pub fn eval_pair(rho: &Self, rho_eps: &Self, t: f64, branch_t: f64) -> (Perf, Perf) {
        let angle = |f: &Self| f.in_csc_branch(branch_t).then(|| f.angle(t));
        let (a, a_eps) = (angle(rho), angle(rho_eps));
        let sc = a.map(f64::sin_cos);
        let sc_eps = match (a_eps, a, sc) {
            (Some(x), Some(y), Some(sc)) if x.to_bits() == y.to_bits() => Some(sc),
            _ => a_eps.map(f64::sin_cos),
        };
        let at = |f: &Self, sc: Option<(f64, f64)>| match sc {
            Some(sc) => f.on_csc_branch(sc),
            None => Perf::constant(f.rho_inf),
        };
        (at(rho, sc), at(rho_eps, sc_eps))
    }

    /// Whether `branch_t` (on the clock τ) lies on the csc branch: T positive and finite and
    /// τ ≤ T. [`PerformanceFunction::eval`] reads `branch_t` through this alone.
    #[inline]
    pub fn in_csc_branch(&self, branch_t: f64) -> bool {
        // t + 0.0 is t bit for bit (but for t = −0): an unshifted run computes exactly what it
        // computed before the shift existed.
        let branch_t = branch_t + self.clock_shift;
        self.t_conv > 0.0 && self.t_conv.is_finite() && branch_t <= self.t_conv
    }

    /// aτ with a = π/(2T), τ = t + `clock_shift`: the argument of the csc branch.
    #[inline]
    fn angle(&self, t: f64) -> f64 {
        let a = FRAC_PI_2 / self.t_conv;
        a * (t + self.clock_shift)
    }

    /// ρ, ρ̇, ρ̈ on the csc branch from (sin aτ, cos aτ).
    #[inline]
    fn on_csc_branch(&self, (sin_at, cos_at): (f64, f64)) -> Perf {
        let a = FRAC_PI_2 / self.t_conv;
        let rho = self.rho_inf / sin_at;
        let rho_dot = -self.rho_inf * a * cos_at / (sin_at * sin_at);
        let rho_ddot = self.rho_inf * a * a * (1.0 + cos_at * cos_at) / (sin_at * sin_at * sin_at);
        Perf {
            rho,
            rho_dot,
            rho_ddot,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_branch_has_zero_derivatives() {
        let p = PerformanceFunction::observer_paper().eval(12.0, 12.0);
        assert_eq!(p, Perf::constant(0.1));
        assert_eq!(p.gamma(), 0.0);
    }

    #[test]
    fn a_start_at_or_after_t_s_leaves_the_clock_alone() {
        let f = PerformanceFunction::observer_paper();
        assert_eq!(f.started_at(1e-3, 1e-3), f);
        assert_eq!(f.started_at(1e-3, 2.0), f);
    }

    #[test]
    fn a_start_before_t_s_shifts_the_clock_by_what_is_missing_to_t_s() {
        let f = PerformanceFunction::formation_paper();
        assert_eq!(f.started_at(1e-3, 0.0).clock_shift, 1e-3);
        assert_eq!(f.started_at(1e-3, 4e-4).clock_shift, 1e-3 - 4e-4);
        assert_eq!(f.started_at(1e-3, -2.0).clock_shift, 2.001);
    }

    #[test]
    fn a_restart_starts_at_rho0_and_decays_to_rho_inf_on_the_papers_curve() {
        let f = PerformanceFunction::observer_paper();
        let (t_r, rho0) = (12.0, 3.7);
        let g = f.restarted_at(t_r, rho0);
        let at = |t: f64| g.eval(t, t);
        assert!((at(t_r).rho - rho0).abs() <= 1e-12 * rho0, "{}", at(t_r).rho);
        // Decreasing from ρ0, the same shape: ρ(t) = ρ∞ csc(a (t − t_r + τ_r)).
        let a = FRAC_PI_2 / f.t_conv;
        let tau_r = (0.1f64 / rho0).asin() / a;
        for dt in [0.0, 0.01, 0.5, 2.0, f.t_conv - tau_r - 1e-3] {
            let direct = 0.1 / (a * (dt + tau_r)).sin();
            assert!((at(t_r + dt).rho - direct).abs() <= 1e-12 * direct, "t_r + {dt}");
            assert!(at(t_r + dt).rho_dot < 0.0, "decreasing at t_r + {dt}");
        }
        // At ρ∞ from t_r + T − τ_r on, with zero slope.
        let t_end = t_r + f.t_conv - tau_r;
        assert!((at(t_end).rho - 0.1).abs() < 1e-12);
        assert_eq!(at(t_end + 1e-3), Perf::constant(0.1));
        assert_eq!(at(t_r + 40.0), Perf::constant(0.1));
    }

    #[test]
    fn a_restart_for_a_huge_error_is_capped_but_finite() {
        let f = PerformanceFunction::observer_paper();
        for t_r in [0.5, 12.0, 1e6] {
            let g = f.restarted_at(t_r, 1e300);
            let p = g.eval(t_r, t_r);
            assert!(p.rho.is_finite() && p.rho > 100.0, "t_r = {t_r}: {p:?}");
            assert!(
                p.rho_dot.is_finite() && p.rho_ddot.is_finite(),
                "t_r = {t_r}: {p:?}"
            );
        }
    }

    #[test]
    fn a_restart_below_rho_inf_or_of_a_constant_bound_changes_nothing() {
        let f = PerformanceFunction::observer_paper();
        assert_eq!(f.restarted_at(12.0, 0.05), f);
        assert_eq!(f.restarted_at(12.0, f64::NAN), f);
        let constant = PerformanceFunction { t_conv: 0.0, ..f };
        assert_eq!(constant.restarted_at(12.0, 3.0), constant);
    }

    #[test]
    fn a_pair_is_each_bound_evaluated_alone_bit_for_bit() {
        let (rho, eps) = (
            PerformanceFunction::observer_paper(),
            PerformanceFunction::formation_paper(),
        );
        let other_t = PerformanceFunction { t_conv: 3.0, ..eps };
        let shifted = eps.restarted_at(2.0, 1.7);
        for g in [eps, other_t, shifted] {
            for (t, branch_t) in [
                (1e-3, 1.5e-3),
                (2.5, 2.5),
                (4.9995, 5.0005),
                (3.0, 3.0),
                (7.0, 7.0),
            ] {
                let (a, b) = PerformanceFunction::eval_pair(&rho, &g, t, branch_t);
                let (x, y) = (rho.eval(t, branch_t), g.eval(t, branch_t));
                for (p, q) in [(a, x), (b, y)] {
                    assert_eq!(
                        [p.rho, p.rho_dot, p.rho_ddot].map(f64::to_bits),
                        [q.rho, q.rho_dot, q.rho_ddot].map(f64::to_bits),
                        "t = {t}, branch {branch_t}"
                    );
                }
            }
        }
    }

    #[test]
    fn degenerate_convergence_time_gives_the_constant_tail() {
        for t_conv in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let f = PerformanceFunction {
                rho_inf: 0.2,
                t_conv,
                clock_shift: 0.0,
            };
            assert_eq!(f.eval(0.5, 0.5), Perf::constant(0.2));
        }
    }
}
