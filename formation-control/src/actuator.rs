//! Actuator faults beyond the paper (docs/model.md#actuator-faults): loss of effectiveness κ
//! and a bias b per control channel in a window [start, end). The controller does not know
//! them: it computes and saturates its command u as always, and the plant receives κ·u + b.

use serde::{Deserialize, Serialize};

/// One actuator fault window: inside [start, end) the applied control is κ·u + b
/// (docs/model.md#actuator-faults); `end <= start` is no fault.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorFault {
    /// First instant of the window (s).
    pub start: f64,
    /// First instant after the window (s).
    pub end: f64,
    /// Effectiveness κ ∈ [0, 1] inside the window (1: none lost).
    pub kappa: f64,
}

impl ActuatorFault {
    /// No fault: an empty window.
    pub const NONE: ActuatorFault = ActuatorFault {
        start: 0.0,
        end: 0.0,
        kappa: 1.0,
    };

    /// Whether the fault acts at `t`: start ≤ t < end. The agents pass the midpoint of the
    /// RK4 step, so that every stage of one step sees the same side of a window edge
    /// (docs/decisions.md#midpoint-branches); an empty window is never active.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        self.start <= t && t < self.end
    }

    /// The controls the plant receives at `t`: κ·u + b inside the window, u outside.
    #[inline]
    pub fn applied<const K: usize>(&self, t: f64, u: [f64; K], bias: [f64; K]) -> [f64; K] {
        if self.active(t) {
            faulted(u, self.kappa, bias)
        } else {
            u
        }
    }
}

/// κ·u + b per channel (docs/model.md#actuator-faults).
#[inline]
pub fn faulted<const K: usize>(u: [f64; K], kappa: f64, bias: [f64; K]) -> [f64; K] {
    let mut out = u;
    for (o, b) in out.iter_mut().zip(bias) {
        *o = kappa * *o + b;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kappa_u_plus_b_is_applied_exactly_inside_the_window_and_not_outside() {
        let f = ActuatorFault {
            start: 15.0,
            end: 25.0,
            kappa: 0.5,
        };
        let u = [14.7, -0.02, 0.3, 1e-3];
        let b = [0.5, 0.0, -0.01, 2.0];
        let direct = [
            0.5 * 14.7 + 0.5,
            0.5 * -0.02 + 0.0,
            0.5 * 0.3 - 0.01,
            0.5 * 1e-3 + 2.0,
        ];
        for t in [15.0, 15.0005, 20.0, 24.999_999] {
            assert_eq!(f.applied(t, u, b), direct, "t = {t}");
        }
        for t in [0.0, 14.999_999, 25.0, 25.0005, 40.0, f64::NAN] {
            assert_eq!(f.applied(t, u, b), u, "t = {t}");
        }
    }

    #[test]
    fn an_empty_or_reversed_window_is_no_fault() {
        for (start, end) in [(0.0, 0.0), (10.0, 10.0), (20.0, 10.0)] {
            let f = ActuatorFault {
                start,
                end,
                kappa: 0.0,
            };
            for t in [-1.0, 0.0, 5.0, 10.0, 15.0, 20.0] {
                assert!(!f.active(t), "[{start}, {end}) at {t}");
            }
        }
        assert!(!ActuatorFault::NONE.active(0.0));
    }

    #[test]
    fn total_loss_leaves_only_the_bias() {
        assert_eq!(faulted([3.0, -4.0], 0.0, [0.1, -0.2]), [0.1, -0.2]);
        assert_eq!(faulted([3.0, -4.0], 1.0, [0.0, 0.0]), [3.0, -4.0]);
    }
}
