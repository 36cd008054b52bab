//! The two-wheeled UGV of eq. (UGV) (docs/model.md#plants-and-saturation); (x, y) is the
//! offset point at L_r ahead of the wheel axle, the point the formation controller steers.

use formation_control::ugv::UgvParams;
use nalgebra::{Rotation2, Vector2};

/// ẋ of eq. (UGV) for wheel torques T1 (right), T2 (left) (docs/model.md#ugv-plant).
///
/// State [x, y, θ, v, ω]: ẋ = v cosθ − L_r ω sinθ, ẏ = v sinθ + L_r ω cosθ, θ̇ = ω,
/// v̇ = (T1 + T2)/(m r), ω̇ = (T1 − T2) d/(J r).
#[cfg(test)]
pub(crate) fn ugv_derivative(x: &[f64; 5], t1: f64, t2: f64, p: &UgvParams) -> [f64; 5] {
    ugv_derivative_with(x, &Rotation2::new(x[2]), t1, t2, p)
}

/// [`ugv_derivative`] with the heading's rotation R(θ), which the actuation has read already.
pub(crate) fn ugv_derivative_with(
    x: &[f64; 5],
    heading: &Rotation2<f64>,
    t1: f64,
    t2: f64,
    p: &UgvParams,
) -> [f64; 5] {
    let [_, _, _, _, omega] = *x;
    let [x_dot, y_dot] = offset_point_velocity_with(x, heading, p.l_r);
    [
        x_dot,
        y_dot,
        omega,
        (t1 + t2) / (p.mass * p.r),
        (t1 - t2) * p.d / (p.inertia * p.r),
    ]
}

/// Velocity of the offset point, R(θ) [v, L_r ω]ᵀ for the heading's rotation R(θ) of the
/// state `x`: the axle's speed along the heading and the offset's swing across it, turned
/// into the world frame (eq. UGV, docs/model.md#ugv-plant).
pub(crate) fn offset_point_velocity_with(x: &[f64; 5], heading: &Rotation2<f64>, l_r: f64) -> [f64; 2] {
    let [_, _, _, v, omega] = *x;
    (heading * Vector2::new(v, l_r * omega)).into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use formation_control::integrate::rk4_step;
    use formation_control::ugv::ugv_actuation;

    /// Offset-point acceleration along the flow, by a central difference of the plant's own
    /// velocity output (independent of the paper's ẍ formula).
    fn offset_acceleration(x: &[f64; 5], t1: f64, t2: f64, p: &UgvParams) -> [f64; 2] {
        let d = ugv_derivative(x, t1, t2, p);
        let h = 1e-6;
        let shifted = |sign: f64| {
            let mut y = *x;
            for (yi, di) in y.iter_mut().zip(d) {
                *yi += sign * h * di;
            }
            ugv_derivative(&y, t1, t2, p)
        };
        let (fwd, bwd) = (shifted(1.0), shifted(-1.0));
        [(fwd[0] - bwd[0]) / (2.0 * h), (fwd[1] - bwd[1]) / (2.0 * h)]
    }

    #[test]
    fn rest_with_zero_torque_is_an_equilibrium() {
        let p = UgvParams::paper();
        let d = ugv_derivative(&[0.3, -1.0, 0.7, 0.0, 0.0], 0.0, 0.0, &p);
        assert_eq!(d, [0.0; 5]);
    }

    #[test]
    fn kinematics_and_wheel_dynamics() {
        let p = UgvParams::paper();
        // θ = 0, v = 2, ω = 0.5: ẋ = 2, ẏ = L_r ω = 0.1.
        let d = ugv_derivative(&[0.0, 0.0, 0.0, 2.0, 0.5], 0.05, 0.03, &p);
        assert_eq!(d[0], 2.0);
        assert!((d[1] - 0.1).abs() < 1e-15);
        assert_eq!(d[2], 0.5);
        // v̇ = 0.08/(1·0.02) = 4, ω̇ = 0.02·0.1/(0.02·0.02) = 5.
        assert!((d[3] - 4.0).abs() < 1e-12);
        assert!((d[4] - 5.0).abs() < 1e-12);
        // θ = π/2: the axle velocity points along +y, the offset term along −x.
        let d = ugv_derivative(&[0.0, 0.0, std::f64::consts::FRAC_PI_2, 2.0, 0.5], 0.0, 0.0, &p);
        assert!((d[0] + 0.1).abs() < 1e-15);
        assert!((d[1] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn feedback_linearisation_realises_the_command_when_unsaturated() {
        let p = UgvParams::paper();
        for (u_cmd, theta, v, omega) in [
            ([1.0, -0.5], 0.0, 0.0, 0.0),
            ([-2.0, 1.5], 0.8, 0.4, -0.3),
            ([0.7, 2.4], -2.5, -0.6, 0.9),
            ([2.5, -2.5], 3.0, 0.2, 0.1),
        ] {
            let act = ugv_actuation(u_cmd, theta, v, omega, &p);
            assert!(!act.torque_limited, "{act:?}");
            assert!((act.u[0] - u_cmd[0]).abs() < 1e-12 && (act.u[1] - u_cmd[1]).abs() < 1e-12);
            let x = [0.5, -0.2, theta, v, omega];
            let acc = offset_acceleration(&x, act.t1, act.t2, &p);
            for k in 0..2 {
                assert!((acc[k] - u_cmd[k]).abs() < 1e-7, "{acc:?} vs {u_cmd:?}");
            }
            let d = ugv_derivative(&x, act.t1, act.t2, &p);
            assert!((d[3] - act.v_dot).abs() < 1e-12 && (d[4] - act.omega_dot).abs() < 1e-12);
        }
    }

    #[test]
    fn clipped_torques_report_the_realised_acceleration() {
        let p = UgvParams::paper();
        // A fast spin needs a large centripetal v̇_d and a large ω̇_d: both torques saturate.
        for (u_cmd, theta, v, omega) in [
            ([2.0, 2.0], 0.3, 3.0, 4.0),
            ([-2.5, 0.0], 0.0, -1.0, -6.0),
            ([0.0, 2.5], 1.0, 5.0, 5.0),
        ] {
            let act = ugv_actuation(u_cmd, theta, v, omega, &p);
            assert!(act.torque_limited, "{act:?}");
            assert!(act.t1.abs() <= 0.1 && act.t2.abs() <= 0.1);
            assert!(act.t1.abs() == 0.1 || act.t2.abs() == 0.1);
            let x = [0.0, 0.0, theta, v, omega];
            let acc = offset_acceleration(&x, act.t1, act.t2, &p);
            for k in 0..2 {
                assert!((acc[k] - act.u[k]).abs() < 1e-6, "{acc:?} vs {:?}", act.u);
            }
            assert!((act.u[0] - u_cmd[0]).abs() + (act.u[1] - u_cmd[1]).abs() > 1e-3);
        }
    }

    #[test]
    fn offset_point_follows_a_double_integrator() {
        // Integrate plant + linearisation with a constant unsaturated command: the offset
        // point moves as p0 + ½ u t².
        let p = UgvParams::paper();
        let u_cmd = [0.3, -0.2];
        let mut x = [0.0, 0.0, 0.4, 0.0, 0.0];
        let h = 1e-3;
        for k in 0..1000 {
            rk4_step(&mut x, k as f64 * h, h, |_, s, d| {
                let act = ugv_actuation(u_cmd, s[2], s[3], s[4], &p);
                assert!(!act.torque_limited);
                *d = ugv_derivative(s, act.t1, act.t2, &p);
            });
        }
        assert!((x[0] - 0.15).abs() < 1e-9, "{}", x[0]);
        assert!((x[1] + 0.1).abs() < 1e-9, "{}", x[1]);
    }
}
