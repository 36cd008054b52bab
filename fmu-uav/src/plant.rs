//! The quadrotor of eq. (UAV), integrated exactly as printed (docs/model.md#plants-and-saturation).
//!
//! State order [x, y, z, vx, vy, vz, φ, θ, ψ, φ̇, θ̇, ψ̇]; the Euler-angle rates are the
//! body rates, as the paper writes them.

use nalgebra::{Matrix3, Vector3};

/// Physical parameters of eq. (UAV).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct UavPlantParams {
    /// Mass m_a (kg).
    pub(crate) mass: f64,
    /// Gravity g (m/s²).
    pub(crate) g: f64,
    /// Roll moment of inertia I_x (kg·m²).
    pub(crate) ix: f64,
    /// Pitch moment of inertia I_y (kg·m²).
    pub(crate) iy: f64,
    /// Yaw moment of inertia I_z (kg·m²).
    pub(crate) iz: f64,
    /// Rotor inertia I_r (kg·m²).
    pub(crate) ir: f64,
    /// Overall residual rotor angular speed ω̄ (rad/s).
    pub(crate) omega_bar: f64,
}

impl UavPlantParams {
    /// The paper's quadrotor (docs/model.md#scenario): m = 1.5 kg, g = 9.81, Ix = Iy = 0.02, Iz = 0.04 kg·m², Ir = 0 (so ω̄ = 0 too).
    pub(crate) fn paper() -> Self {
        Self {
            mass: 1.5,
            g: 9.81,
            ix: 0.02,
            iy: 0.02,
            iz: 0.04,
            ir: 0.0,
            omega_bar: 0.0,
        }
    }

    /// [Ix, Iy, Iz], as `formation_control::saturation::attitude_torques` takes them.
    pub(crate) fn inertia(&self) -> [f64; 3] {
        [self.ix, self.iy, self.iz]
    }
}

/// R(φ, θ, ψ) = R_z(ψ) R_y(θ) R_x(φ), body to world: its third column is the thrust axis of eq. (UAV) (docs/model.md#uav-plant).
///
/// Each entry is written as eq. (UAV) prints it, factor by factor, so that the products round
/// as the paper's formula does (nalgebra's `Rotation3::from_euler_angles` groups them otherwise).
#[cfg(test)]
pub(crate) fn rotation(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    rotation_of(&euler_trig(phi, theta, psi))
}

/// (sin, cos) of φ, θ and ψ: what R(φ, θ, ψ) and the thrust U1 read of the attitude.
pub(crate) type EulerTrig = [(f64, f64); 3];

/// [`EulerTrig`] of the attitude (φ, θ, ψ).
pub(crate) fn euler_trig(phi: f64, theta: f64, psi: f64) -> EulerTrig {
    [phi.sin_cos(), theta.sin_cos(), psi.sin_cos()]
}

/// R(φ, θ, ψ) from the sines and cosines of the angles.
pub(crate) fn rotation_of(trig: &EulerTrig) -> Matrix3<f64> {
    let [(s_phi, c_phi), (s_theta, c_theta), (s_psi, c_psi)] = *trig;
    Matrix3::new(
        c_theta * c_psi,
        s_phi * s_theta * c_psi - c_phi * s_psi,
        c_phi * s_theta * c_psi + s_phi * s_psi,
        c_theta * s_psi,
        s_phi * s_theta * s_psi + c_phi * c_psi,
        c_phi * s_theta * s_psi - s_phi * c_psi,
        -s_theta,
        s_phi * c_theta,
        c_phi * c_theta,
    )
}

/// ẋ of eq. (UAV) for controls U = [U1, U2, U3, U4] (docs/model.md#uav-plant).
#[cfg(test)]
pub(crate) fn uav_derivative(x: &[f64; 12], u: &[f64; 4], p: &UavPlantParams) -> [f64; 12] {
    uav_derivative_with(x, &euler_trig(x[6], x[7], x[8]), u, p)
}

/// [`uav_derivative`] with the attitude's [`EulerTrig`], which the thrust has read already.
pub(crate) fn uav_derivative_with(
    x: &[f64; 12],
    trig: &EulerTrig,
    u: &[f64; 4],
    p: &UavPlantParams,
) -> [f64; 12] {
    let [_, _, _, vx, vy, vz, _, _, _, phi_dot, theta_dot, psi_dot] = *x;
    let [u1, u2, u3, u4] = *u;
    let velocity = Vector3::new(vx, vy, vz);
    let rates = Vector3::new(phi_dot, theta_dot, psi_dot);
    let inertia = Vector3::new(p.ix, p.iy, p.iz);
    let gravity = Vector3::new(0.0, 0.0, p.g);

    // ẍ = R e₃ U1/m − g e₃: the thrust along the body z axis, gravity along the world one.
    let acceleration = rotation_of(trig).column(2) * (u1 / p.mass) - gravity;

    // Euler's equations axis by axis: the other two rates times the inertia difference, the
    // rotor's gyroscopic term (none about z), the torque.
    let coupling = Vector3::new(theta_dot * psi_dot, phi_dot * psi_dot, phi_dot * theta_dot)
        .component_mul(&Vector3::new(p.iy - p.iz, p.iz - p.ix, p.ix - p.iy))
        .component_div(&inertia);
    let gyroscopic = Vector3::new(
        p.ir / p.ix * theta_dot * p.omega_bar,
        p.ir / p.iy * phi_dot * p.omega_bar,
        0.0,
    );
    let angular_acceleration = coupling - gyroscopic + Vector3::new(u2, u3, u4).component_div(&inertia);

    let (v, a, w, w_dot) = (velocity, acceleration, rates, angular_acceleration);
    [
        v.x, v.y, v.z, a.x, a.y, a.z, w.x, w.y, w.z, w_dot.x, w_dot.y, w_dot.z,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use formation_control::integrate::rk4_step;
    use formation_control::saturation::{
        attitude_command, attitude_torques, saturate_uav, thrust, AttitudeCommand, AttitudeGains, UavLimits,
    };

    fn hover_state() -> [f64; 12] {
        let mut x = [0.0; 12];
        x[..3].copy_from_slice(&[1.0, -2.0, 4.0]);
        x
    }

    #[test]
    fn the_rotation_is_nalgebras_zyx_euler_rotation() {
        use nalgebra::Rotation3;
        for (phi, theta, psi) in [
            (0.3, -0.2, 1.1),
            (-1.2, 0.7, -2.5),
            (0.0, 0.0, 0.0),
            (2.0, 1.5, 3.0),
        ] {
            let want = Rotation3::from_euler_angles(phi, theta, psi);
            let r = rotation(phi, theta, psi);
            assert!((r - want.matrix()).abs().max() < 1e-15, "{r} vs {want}");
            assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-15);
        }
    }

    #[test]
    fn hover_is_an_equilibrium() {
        let p = UavPlantParams::paper();
        let d = uav_derivative(&hover_state(), &[p.mass * p.g, 0.0, 0.0, 0.0], &p);
        assert_eq!(d, [0.0; 12]);
    }

    #[test]
    fn hover_with_yaw_is_an_equilibrium() {
        let p = UavPlantParams::paper();
        let mut x = hover_state();
        x[8] = 1.2;
        let d = uav_derivative(&x, &[p.mass * p.g, 0.0, 0.0, 0.0], &p);
        for (i, di) in d.iter().enumerate() {
            assert!(di.abs() < 1e-15, "component {i}: {di}");
        }
    }

    #[test]
    fn positions_integrate_velocities_and_angles_integrate_rates() {
        let p = UavPlantParams::paper();
        let x = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 4.0, 5.0, 6.0];
        let d = uav_derivative(&x, &[p.mass * p.g, 0.0, 0.0, 0.0], &p);
        assert_eq!(&d[..3], &[1.0, 2.0, 3.0]);
        assert_eq!(&d[6..9], &[4.0, 5.0, 6.0]);
    }

    #[test]
    fn pitch_accelerates_forward_and_roll_accelerates_towards_minus_y() {
        let p = UavPlantParams::paper();
        let u1 = 20.0;
        let mut x = hover_state();
        x[7] = 0.3;
        let d = uav_derivative(&x, &[u1, 0.0, 0.0, 0.0], &p);
        assert!((d[3] - 0.3f64.sin() * u1 / p.mass).abs() < 1e-14);
        assert_eq!(d[4], 0.0);
        assert!((d[5] - (0.3f64.cos() * u1 / p.mass - p.g)).abs() < 1e-14);

        let mut x = hover_state();
        x[6] = 0.3;
        let d = uav_derivative(&x, &[u1, 0.0, 0.0, 0.0], &p);
        assert_eq!(d[3], 0.0);
        assert!((d[4] + 0.3f64.sin() * u1 / p.mass).abs() < 1e-14);
    }

    #[test]
    fn yaw_rotates_the_thrust_direction() {
        // With ψ = π/2 a positive pitch points the thrust along +y, a positive roll along +x.
        let p = UavPlantParams::paper();
        let u1 = 15.0;
        let mut x = hover_state();
        x[8] = std::f64::consts::FRAC_PI_2;
        x[7] = 0.2;
        let d = uav_derivative(&x, &[u1, 0.0, 0.0, 0.0], &p);
        assert!(d[3].abs() < 1e-15);
        assert!((d[4] - 0.2f64.sin() * u1 / p.mass).abs() < 1e-14);
        x[7] = 0.0;
        x[6] = 0.2;
        let d = uav_derivative(&x, &[u1, 0.0, 0.0, 0.0], &p);
        assert!((d[3] - 0.2f64.sin() * u1 / p.mass).abs() < 1e-14);
        assert!(d[4].abs() < 1e-15);
    }

    #[test]
    fn rotational_coupling_terms() {
        // Ix = 0.02, Iy = 0.03, Iz = 0.04, φ̇ = 1, θ̇ = 2, ψ̇ = 3, no torques, no rotor:
        // φ̈ = θ̇ψ̇(Iy−Iz)/Ix = 6·(−0.01)/0.02 = −3
        // θ̈ = φ̇ψ̇(Iz−Ix)/Iy = 3·0.02/0.03 = 2
        // ψ̈ = φ̇θ̇(Ix−Iy)/Iz = 2·(−0.01)/0.04 = −0.5
        let p = UavPlantParams {
            iy: 0.03,
            ..UavPlantParams::paper()
        };
        let mut x = hover_state();
        x[9..].copy_from_slice(&[1.0, 2.0, 3.0]);
        let d = uav_derivative(&x, &[p.mass * p.g, 0.0, 0.0, 0.0], &p);
        assert!((d[9] + 3.0).abs() < 1e-12, "{}", d[9]);
        assert!((d[10] - 2.0).abs() < 1e-12, "{}", d[10]);
        assert!((d[11] + 0.5).abs() < 1e-12, "{}", d[11]);
    }

    #[test]
    fn rotor_gyroscopic_terms_and_torques() {
        // Ir = 0.001, ω̄ = 10: φ̈ gains −(Ir/Ix)θ̇ω̄ = −0.05·2·10 = −1, θ̈ gains −(Ir/Iy)φ̇ω̄ = −0.5;
        // torques U2 = 0.01, U3 = −0.02, U4 = 0.04 add U/I = 0.5, −1, 1.
        let p = UavPlantParams {
            ir: 0.001,
            omega_bar: 10.0,
            ..UavPlantParams::paper()
        };
        let mut x = hover_state();
        x[9..].copy_from_slice(&[1.0, 2.0, 0.0]);
        let d = uav_derivative(&x, &[p.mass * p.g, 0.01, -0.02, 0.04], &p);
        assert!((d[9] - (-1.0 + 0.5)).abs() < 1e-12, "{}", d[9]);
        assert!((d[10] - (-0.5 - 1.0)).abs() < 1e-12, "{}", d[10]);
        // ψ̈ = φ̇θ̇(Ix−Iy)/Iz + U4/Iz = 0 + 1.
        assert!((d[11] - 1.0).abs() < 1e-12, "{}", d[11]);
    }

    #[test]
    fn inner_loop_cancels_the_coupling_exactly() {
        // With the torques of attitude_torques the plant's angular accelerations are the pure
        // PD laws φ̈ = ω²(φd−φ) − 2ζωφ̇ etc., whatever the rates.
        let p = UavPlantParams {
            iy: 0.03,
            ..UavPlantParams::paper()
        };
        let gains = AttitudeGains::paper();
        let cmd = AttitudeCommand {
            phi_d: 0.2,
            theta_d: -0.1,
            psi_d: 0.05,
        };
        let mut x = hover_state();
        x[6..].copy_from_slice(&[0.1, 0.05, -0.02, 1.5, -2.0, 3.0]);
        let att: [f64; 6] = x[6..].try_into().unwrap();
        let [u2, u3, u4] = attitude_torques(&att, &cmd, p.inertia(), &gains);
        let d = uav_derivative(&x, &[p.mass * p.g, u2, u3, u4], &p);
        let pd = |w: f64, z: f64, e: f64, rate: f64| w * w * e - 2.0 * z * w * rate;
        assert!((d[9] - pd(40.0, 1.0, 0.2 - 0.1, 1.5)).abs() < 1e-10);
        assert!((d[10] - pd(40.0, 1.0, -0.1 - 0.05, -2.0)).abs() < 1e-10);
        assert!((d[11] - pd(20.0, 1.0, 0.05 + 0.02, 3.0)).abs() < 1e-10);
    }

    #[test]
    fn saturated_command_is_realised_by_the_plant() {
        // sat → attitude command → thrust at the commanded attitude: the plant's translational
        // acceleration equals the saturated u.
        let lim = UavLimits::paper();
        let p = UavPlantParams::paper();
        for (v, psi_d) in [
            ([0.3, -0.4, 0.5], 0.0),
            ([4.0, 3.0, 2.0], 0.0),
            ([-30.0, 12.0, 40.0], 0.0),
            ([1.0, 2.0, -0.5], 0.7),
        ] {
            let u = saturate_uav(v, &lim);
            let cmd = attitude_command(u, psi_d, &lim);
            let u1 = thrust(u[2], cmd.phi_d, cmd.theta_d, &lim);
            let mut x = hover_state();
            x[6..9].copy_from_slice(&[cmd.phi_d, cmd.theta_d, cmd.psi_d]);
            let d = uav_derivative(&x, &[u1, 0.0, 0.0, 0.0], &p);
            for k in 0..3 {
                assert!((d[3 + k] - u[k]).abs() < 1e-12, "v={v:?} u={u:?} d={d:?}");
            }
        }
    }

    #[test]
    fn inner_loop_tracks_a_step_in_attitude() {
        let p = UavPlantParams::paper();
        let gains = AttitudeGains::paper();
        let cmd = AttitudeCommand {
            phi_d: 0.3,
            theta_d: -0.2,
            psi_d: 0.1,
        };
        let mut x = hover_state();
        let h = 1e-3;
        for k in 0..1000 {
            rk4_step(&mut x, k as f64 * h, h, |_, s, d| {
                let att: [f64; 6] = s[6..].try_into().unwrap();
                let [u2, u3, u4] = attitude_torques(&att, &cmd, p.inertia(), &gains);
                *d = uav_derivative(s, &[p.mass * p.g, u2, u3, u4], &p);
            });
        }
        assert!((x[6] - 0.3).abs() < 1e-6, "{}", x[6]);
        assert!((x[7] + 0.2).abs() < 1e-6, "{}", x[7]);
        assert!((x[8] - 0.1).abs() < 1e-3, "{}", x[8]);
    }
}
