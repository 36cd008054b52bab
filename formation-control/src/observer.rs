//! Distributed fault-tolerant leader observer with prescribed performance
//! (docs/model.md#leader-observer; eqs. observer, alpha, transformation), for one agent and
//! one dimension.
//!
//! The network (fmu-network) does the graph algebra: it supplies ξp, ξv (with the faulty
//! weights) and the two non-local terms [L⁻¹ξp]_i and [Lᵀw]_i (nominal L). Everything the
//! agent computes from those four numbers and its own state lives here.

use crate::perf::Perf;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The default of [`ObserverGains::ratio_clamp`], the largest |ξp/ρ| used once the
/// prescribed performance has been lost (docs/model.md#loss-of-prescribed-performance):
/// the paper's runs keep it, so that their results do not change.
pub const RATIO_CLAMP: f64 = 1.0 - 1e-9;

/// Gains of eq. (alpha) and the filter time constants of eq. (observer).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserverGains {
    /// k1 of eq. (alpha).
    pub k1: f64,
    /// k2 of eq. (alpha).
    pub k2: f64,
    /// η_ζv of eq. (alpha).
    pub eta: f64,
    /// p of eq. (alpha) (weight of this agent's w = r p ε).
    pub p: f64,
    /// ς1 of eq. (observer).
    pub varsigma1: f64,
    /// ς2 of eq. (observer).
    pub varsigma2: f64,
    /// c, the largest |ξp/ρ| the transformation uses: outside the funnel the gain is held at
    /// its value at c, k1 r ε ≤ k1 atanh(c)/(ρ(1 − c²)) (docs/model.md#loss-of-prescribed-performance).
    pub ratio_clamp: f64,
}

impl ObserverGains {
    /// The paper's gains (docs/model.md#parameters): k1 = 2, k2 = 50, η = 1, p = 1,
    /// ς1 = ς2 = 0.01, and the clamp [`RATIO_CLAMP`].
    pub fn paper() -> Self {
        Self {
            k1: 2.0,
            k2: 50.0,
            eta: 1.0,
            p: 1.0,
            varsigma1: 0.01,
            varsigma2: 0.01,
            ratio_clamp: RATIO_CLAMP,
        }
    }
}

/// States of eq. (observer): ζp, ζv and the first-order filters ᾱ1, ᾱ2.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ObserverState {
    /// ζp, the estimate of the leader position.
    pub zeta_p: f64,
    /// ζv, the estimate of the leader velocity.
    pub zeta_v: f64,
    /// ᾱ1, α1 filtered with time constant ς1.
    pub alpha1_bar: f64,
    /// ᾱ2, α2 filtered with time constant ς2.
    pub alpha2_bar: f64,
}

/// The four quantities the network supplies (eq. leaderstateerror and the two non-local terms).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct NetworkInputs {
    /// ξp of eq. (leaderstateerror), with the faulty weights.
    pub xi_p: f64,
    /// ξv of eq. (leaderstateerror), with the faulty weights.
    pub xi_v: f64,
    /// [L⁻¹ ξp]_i, nominal Laplacian (docs/model.md#non-local-terms).
    pub linv_xi: f64,
    /// [Lᵀ w]_i with w_j = r_j p_j ε_j, nominal Laplacian (docs/model.md#non-local-terms).
    pub lt_w: f64,
}

/// Everything eq. (observer) and eq. (alpha) produce at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserverEval {
    /// ζ̇p = ζv + ᾱ1, ζ̇v = ᾱ2, ᾱ̇1 = (α1−ᾱ1)/ς1, ᾱ̇2 = (α2−ᾱ2)/ς2 (eq. observer).
    pub deriv: ObserverState,
    /// α1 = −k1 r ε + γ [L⁻¹ξp]_i (eq. alpha).
    pub alpha1: f64,
    /// α2 = −η k2 ξv − η [Lᵀw]_i (eq. alpha).
    pub alpha2: f64,
    /// ξp/ρ before clamping.
    pub ratio: f64,
    /// |ξp/ρ| ≥ 1: clamped to ±c ([`ObserverGains::ratio_clamp`]).
    pub clamped: bool,
    /// ε = ½ ln((1+x)/(1−x)) of the clamped ratio (eq. transformation).
    pub epsilon: f64,
    /// r = 1/(ρ(1−x²)) (eq. dot_transformation).
    pub r: f64,
}

/// The clamped ratio x, ε(x), r(x) and whether the clamp was needed
/// (docs/model.md#loss-of-prescribed-performance).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserverTransform {
    /// ξp/ρ before clamping.
    pub ratio: f64,
    /// The ratio actually used: ξp/ρ, or ±c when clamped.
    pub x: f64,
    /// |ξp/ρ| ≥ 1 (prescribed performance lost).
    pub clamped: bool,
    /// ε = ½ ln((1+x)/(1−x)) (eq. transformation).
    pub epsilon: f64,
    /// r = 1/(ρ(1−x²)) (eq. dot_transformation).
    pub r: f64,
}

/// ε and r of eq. (transformation)/(dot_transformation) for ξp against the bound ρ
/// (docs/model.md#error-transformation), the ratio clamped to ±`clamp` once it leaves the
/// open funnel (|ξp/ρ| ≥ 1) or passes the clamp.
pub fn observer_transform(xi_p: f64, rho: f64, clamp: f64) -> ObserverTransform {
    let ratio = xi_p / rho;
    let clamped = ratio.abs() >= 1.0;
    // Held at ±clamp beyond it, inside the funnel or outside (clamp < 1, so |ratio| ≥ 1 is
    // beyond it too): the gain is bounded there, and only leaving the funnel counts as lost
    // performance. A NaN ratio passes through, as any non-finite input does.
    let x = if ratio.abs() > clamp {
        clamp.copysign(ratio)
    } else {
        ratio
    };
    // atanh(x) is ½ ln((1+x)/(1−x)) with full relative precision near x = 0, where the
    // observer spends its steady state. std's atanh goes through ln_1p(2x/(1−x)), which is
    // accurate for x > 0 only (for x → −1 it takes ln_1p of an argument near −1 and loses
    // ~7 digits at the clamp), hence the odd extension from |x|.
    let epsilon = x.abs().atanh().copysign(x);
    // (1−x)(1+x) rather than 1−x² so that r stays accurate close to the clamp.
    let r = 1.0 / (rho * ((1.0 - x) * (1.0 + x)));
    ObserverTransform {
        ratio,
        x,
        clamped,
        epsilon,
        r,
    }
}

/// What eq. (alpha) makes of the network's inputs and ρ alone: α1, α2 and the
/// transformation of ξp. The observer's state does not enter, so over a communication step
/// (inputs held) it changes only with ρ(t): an RK4 step needs it at three instants, not four
/// times per stage ([`observer_driven`] adds the state).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObserverDrive {
    /// α1 = −k1 r ε + γ [L⁻¹ξp]_i (eq. alpha).
    pub alpha1: f64,
    /// α2 = −η k2 ξv − η [Lᵀw]_i (eq. alpha).
    pub alpha2: f64,
    /// ξp/ρ before clamping.
    pub ratio: f64,
    /// |ξp/ρ| ≥ 1: clamped to ±c ([`ObserverGains::ratio_clamp`]).
    pub clamped: bool,
    /// ε of the clamped ratio (eq. transformation).
    pub epsilon: f64,
    /// r = 1/(ρ(1−x²)) (eq. dot_transformation).
    pub r: f64,
}

/// Eq. (alpha) for one agent and dimension, given the network's inputs and ρ
/// (docs/model.md#observer-and-virtual-laws).
pub fn observer_drive(gains: &ObserverGains, net: &NetworkInputs, perf: &Perf) -> ObserverDrive {
    let tr = observer_transform(net.xi_p, perf.rho, gains.ratio_clamp);
    let gamma = perf.gamma();
    let alpha1 = -gains.k1 * tr.r * tr.epsilon + gamma * net.linv_xi;
    let alpha2 = -gains.eta * gains.k2 * net.xi_v - gains.eta * net.lt_w;
    ObserverDrive {
        alpha1,
        alpha2,
        ratio: tr.ratio,
        clamped: tr.clamped,
        epsilon: tr.epsilon,
        r: tr.r,
    }
}

/// Eq. (observer) for the state `x` under the virtual laws `d` of eq. (alpha)
/// (docs/model.md#observer-and-virtual-laws): ζ̇p = ζv + ᾱ1, ζ̇v = ᾱ2 and the filters.
#[inline]
pub fn observer_driven(gains: &ObserverGains, x: &ObserverState, d: &ObserverDrive) -> ObserverEval {
    let deriv = ObserverState {
        zeta_p: x.zeta_v + x.alpha1_bar,
        zeta_v: x.alpha2_bar,
        alpha1_bar: (d.alpha1 - x.alpha1_bar) / gains.varsigma1,
        alpha2_bar: (d.alpha2 - x.alpha2_bar) / gains.varsigma2,
    };
    ObserverEval {
        deriv,
        alpha1: d.alpha1,
        alpha2: d.alpha2,
        ratio: d.ratio,
        clamped: d.clamped,
        epsilon: d.epsilon,
        r: d.r,
    }
}

/// Eqs. (observer) and (alpha) for one agent and dimension, given the network's inputs
/// (docs/model.md#observer-and-virtual-laws).
pub fn observer(gains: &ObserverGains, x: &ObserverState, net: &NetworkInputs, perf: &Perf) -> ObserverEval {
    observer_driven(gains, x, &observer_drive(gains, net, perf))
}

/// w = r p ε, what the agent sends the network for [Lᵀw]_i (docs/model.md#non-local-terms).
pub fn observer_w(gains: &ObserverGains, xi_p: f64, perf: &Perf) -> f64 {
    let tr = observer_transform(xi_p, perf.rho, gains.ratio_clamp);
    tr.r * gains.p * tr.epsilon
}

/// Eqs. (observer) and (alpha) of the constant-gain baseline
/// (docs/model.md#constant-gain-baseline): ε = ξp/ρc and r = 1/ρc for the constant bound
/// ρc = `rho_c`, and γ = 0, so that α1 = −(k1/ρc²) ξp and w = (p/ρc²) ξp are linear in ξp
/// with constant gains.
///
/// `perf` is the paper's performance function, which this law does not use: `ratio` and
/// `clamped` still report ξp against it (the reference envelope the metrics compare both
/// laws with); nothing is clamped.
pub fn observer_constant_gain(
    gains: &ObserverGains,
    rho_c: f64,
    x: &ObserverState,
    net: &NetworkInputs,
    perf: &Perf,
) -> ObserverEval {
    observer_driven(gains, x, &observer_drive_constant_gain(gains, rho_c, net, perf))
}

/// Eq. (alpha) of the constant-gain baseline ([`observer_constant_gain`] without the state).
pub fn observer_drive_constant_gain(
    gains: &ObserverGains,
    rho_c: f64,
    net: &NetworkInputs,
    perf: &Perf,
) -> ObserverDrive {
    let r = 1.0 / rho_c;
    let epsilon = net.xi_p * r;
    let alpha1 = -gains.k1 * r * epsilon;
    let alpha2 = -gains.eta * gains.k2 * net.xi_v - gains.eta * net.lt_w;
    let ratio = net.xi_p / perf.rho;
    ObserverDrive {
        alpha1,
        alpha2,
        ratio,
        clamped: ratio.abs() >= 1.0,
        epsilon,
        r,
    }
}

/// w = r p ε = (p/ρc²) ξp of the constant-gain baseline (docs/model.md#constant-gain-baseline).
pub fn observer_w_constant_gain(gains: &ObserverGains, rho_c: f64, xi_p: f64) -> f64 {
    let r = 1.0 / rho_c;
    r * gains.p * (xi_p * r)
}

/// Which reference the formation controller tracks (the `reference` parameter,
/// docs/model.md#reference).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceMode {
    /// The agent's own observer with its exact derivatives (the default,
    /// docs/decisions.md#observer-reference).
    #[default]
    Observer,
    /// ζp, ζv, ᾱ2: the observer without the ᾱ1 corrections (`observer_naive`,
    /// docs/model.md#reference).
    ObserverNaive,
    /// The true leader ζ0, as the paper literally writes (`leader`, docs/model.md#reference).
    Leader,
}

impl ReferenceMode {
    /// All modes, in the order their names are listed in error messages.
    pub const ALL: [ReferenceMode; 3] = [
        ReferenceMode::Observer,
        ReferenceMode::ObserverNaive,
        ReferenceMode::Leader,
    ];

    /// The parameter value naming this mode (docs/model.md#reference): "observer",
    /// "observer_naive" or "leader".
    pub fn as_str(&self) -> &'static str {
        match self {
            ReferenceMode::Observer => "observer",
            ReferenceMode::ObserverNaive => "observer_naive",
            ReferenceMode::Leader => "leader",
        }
    }
}

impl fmt::Display for ReferenceMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ReferenceMode {
    type Err = String;

    /// Parses the `reference` parameter (docs/model.md#reference; surrounding blanks and ASCII
    /// case ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim();
        ReferenceMode::ALL
            .into_iter()
            .find(|m| m.as_str().eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                format!(
                    "unknown reference mode {s:?}; valid values are \"observer\", \"observer_naive\", \"leader\""
                )
            })
    }
}

/// Reference position, velocity and acceleration for one dimension.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Reference {
    /// Position.
    pub p: f64,
    /// Velocity (the exact derivative of `p` in the `Observer` and `Leader` modes).
    pub v: f64,
    /// Acceleration (the exact derivative of `v` in the `Observer` and `Leader` modes).
    pub a: f64,
}

/// Observer: (ζp, ζv+ᾱ1, ᾱ2+(α1−ᾱ1)/ς1); ObserverNaive: (ζp, ζv, ᾱ2); Leader: the given leader reference.
///
/// In the `Observer` mode v and a are ζ̇p and ζ̈p of eq. (observer) exactly, so the
/// formation error's derivative is the εv the controller is given
/// (docs/model.md#formation-error).
pub fn reference(
    mode: ReferenceMode,
    gains: &ObserverGains,
    x: &ObserverState,
    eval: &ObserverEval,
    leader: &Reference,
) -> Reference {
    match mode {
        ReferenceMode::Observer => Reference {
            p: x.zeta_p,
            v: x.zeta_v + x.alpha1_bar,
            a: x.alpha2_bar + (eval.alpha1 - x.alpha1_bar) / gains.varsigma1,
        },
        ReferenceMode::ObserverNaive => Reference {
            p: x.zeta_p,
            v: x.zeta_v,
            a: x.alpha2_bar,
        },
        ReferenceMode::Leader => *leader,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_mode_names_round_trip() {
        for m in ReferenceMode::ALL {
            assert_eq!(m.as_str().parse::<ReferenceMode>(), Ok(m));
            assert_eq!(m.to_string(), m.as_str());
        }
        assert_eq!(
            " Observer_Naive ".parse::<ReferenceMode>(),
            Ok(ReferenceMode::ObserverNaive)
        );
        assert_eq!(ReferenceMode::default(), ReferenceMode::Observer);
    }

    #[test]
    fn reference_mode_error_lists_valid_values() {
        let err = "truth".parse::<ReferenceMode>().unwrap_err();
        for m in ReferenceMode::ALL {
            assert!(err.contains(m.as_str()), "{err}");
        }
        assert!(err.contains("truth"));
    }
}
