//! Feedback linearisation of the UGV's offset point (docs/model.md#ugv-feedback-linearisation,
//! eq. UGV).
//!
//! Differentiating the offset-point velocity of eq. (UGV) gives
//! ẍ = (v̇ − L_r ω²) cosθ − (L_r ω̇ + vω) sinθ, ÿ = (v̇ − L_r ω²) sinθ + (L_r ω̇ + vω) cosθ,
//! i.e. in the body frame a∥ = v̇ − L_r ω², a⊥ = L_r ω̇ + vω. Solving for v̇, ω̇ and then for
//! the wheel torques through v̇ = (T1 + T2)/(m r), ω̇ = (T1 − T2) d/(J r) makes the offset
//! point a double integrator, as long as L_r ≠ 0 and no torque saturates.

use nalgebra::{Rotation2, Vector2};
use serde::{Deserialize, Serialize};

/// UGV parameters of eq. (UGV) and its actuator limits (docs/model.md#parameters,
/// docs/decisions.md#ugv-saturation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UgvParams {
    /// Mass m_g (kg).
    pub mass: f64,
    /// Offset L_r of the controlled point from the wheel axle (m).
    pub l_r: f64,
    /// Half the distance between the wheels d (m).
    pub d: f64,
    /// Yaw moment of inertia J_g (kg·m²).
    pub inertia: f64,
    /// Wheel radius r (m).
    pub r: f64,
    /// |u_x|, |u_y| ≤ accel_max before the mapping (m/s², docs/decisions.md#ugv-saturation: 2.5).
    pub accel_max: f64,
    /// |T1|, |T2| ≤ torque_max (N·m, docs/decisions.md#ugv-saturation: 0.1).
    pub torque_max: f64,
}

impl UgvParams {
    /// The paper's UGV (docs/model.md#parameters) and the limits of
    /// docs/decisions.md#ugv-saturation: m = 1, L_r = 0.2, d = 0.1, J = 0.02, r = 0.02,
    /// accel_max = 2.5, torque_max = 0.1.
    pub fn paper() -> Self {
        Self {
            mass: 1.0,
            l_r: 0.2,
            d: 0.1,
            inertia: 0.02,
            r: 0.02,
            accel_max: 2.5,
            torque_max: 0.1,
        }
    }
}

/// Wheel torques for a commanded offset-point acceleration and what they realise
/// (docs/model.md#ugv-feedback-linearisation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UgvActuation {
    /// Right wheel torque T1 (N·m), clipped.
    pub t1: f64,
    /// Left wheel torque T2 (N·m), clipped.
    pub t2: f64,
    /// Offset-point acceleration realised by the clipped torques (the u of Δu = u − v).
    pub u: [f64; 2],
    /// v̇ = (T1 + T2)/(m r) realised.
    pub v_dot: f64,
    /// ω̇ = (T1 − T2) d/(J r) realised.
    pub omega_dot: f64,
    /// At least one torque was clipped to ±torque_max (the per-axis acceleration clip is not
    /// counted here; it shows as `u` ≠ `u_cmd`).
    pub torque_limited: bool,
}

/// Feedback linearisation of the offset point (docs/model.md#ugv-feedback-linearisation):
/// clip u_cmd to ±accel_max per axis, map to T1, T2, clip each to ±torque_max, return what
/// is realised.
pub fn ugv_actuation(u_cmd: [f64; 2], theta: f64, v: f64, omega: f64, p: &UgvParams) -> UgvActuation {
    ugv_actuation_with(u_cmd, &Rotation2::new(theta), v, omega, p)
}

/// [`ugv_actuation`] for the heading's rotation R(θ), which the plant's kinematics need as
/// well: a model takes sin θ and cos θ once per stage for both.
pub fn ugv_actuation_with(
    u_cmd: [f64; 2],
    heading: &Rotation2<f64>,
    v: f64,
    omega: f64,
    p: &UgvParams,
) -> UgvActuation {
    let accel_max = p.accel_max.abs();
    let u = Vector2::from(u_cmd.map(|u| u.max(-accel_max).min(accel_max)));
    // R(θ) maps the body frame (along the heading, across it) into the world frame.
    let [a_par, a_perp]: [f64; 2] = heading.inverse_transform_vector(&u).into();
    let v_dot_d = a_par + p.l_r * omega * omega;
    let omega_dot_d = (a_perp - v * omega) / p.l_r;
    let t_sum = p.mass * p.r * v_dot_d;
    let t_diff = p.inertia * p.r * omega_dot_d / p.d;
    let t1_d = 0.5 * (t_sum + t_diff);
    let t2_d = 0.5 * (t_sum - t_diff);
    let torque_max = p.torque_max.abs();
    let t1 = t1_d.max(-torque_max).min(torque_max);
    let t2 = t2_d.max(-torque_max).min(torque_max);
    let torque_limited = t1 != t1_d || t2 != t2_d;
    let v_dot = (t1 + t2) / (p.mass * p.r);
    let omega_dot = (t1 - t2) * p.d / (p.inertia * p.r);
    let along = v_dot - p.l_r * omega * omega;
    let across = p.l_r * omega_dot + v * omega;
    UgvActuation {
        t1,
        t2,
        u: (heading * Vector2::new(along, across)).into(),
        v_dot,
        omega_dot,
        torque_limited,
    }
}
