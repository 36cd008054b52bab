//! UAV input saturation, attitude command and inner attitude loop
//! (docs/model.md#plants-and-saturation).
//!
//! The position controller asks for an acceleration v = (a_x, a_y, a_z); the thrust vector
//! that realises it is m(a_x, a_y, g + a_z). Saturation acts on that vector, in this order:
//!
//! 1. vertical: g + a_z ∈ [az_min_frac·g, U1max/m] (never fall freely, never ask for more
//!    vertical thrust than the rotors have);
//! 2. tilt cone: with R = tan(tilt_max)(g + a_z), a horizontal part (a_x, a_y) longer than
//!    R is scaled radially onto the circle of radius R (direction kept), so the thrust
//!    vector is within tilt_max of vertical. Clipping a_x first and giving a_y what is
//!    left of the cone would give x all the authority when both channels saturate and let
//!    the y error grow (measured on the paper scenario: peak formation error after 10 s
//!    2.7 mm, against 0.53 mm with the radial projection, which is also the figure of the
//!    independent reference implementation; docs/decisions.md#radial-tilt-cone);
//! 3. total thrust: if m|(a_x, a_y, g + a_z)| > U1max the horizontal part is scaled down
//!    (direction kept) to fit, keeping the vertical part, which step 1 already made feasible.
//!    Only with contradictory limits (az_min_frac·g > U1max/m) is the vertical part then
//!    cut to U1max/m and the horizontal part dropped.
//!
//! A step whose limit is inactive leaves its components untouched, so an unsaturated v comes
//! back bit-identical (Δu = 0 exactly, the auxiliary system stays at rest).

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Limits of the UAV's virtual control (docs/model.md#uav-saturation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UavLimits {
    /// Mass m (kg).
    pub mass: f64,
    /// Gravity g (m/s²).
    pub g: f64,
    /// Largest tilt of the thrust vector and largest |φ_d|, |θ_d| (rad).
    pub tilt_max: f64,
    /// U1max (N).
    pub thrust_max: f64,
    /// Smallest g + a_z as a fraction of g (docs/model.md#uav-saturation: 0.2).
    pub az_min_frac: f64,
}

impl UavLimits {
    /// The limits of docs/model.md#uav-saturation for the paper's UAV (m = 1.5 kg, g = 9.81):
    /// tilt 30°, U1max = 2mg, floor 0.2g.
    pub fn paper() -> Self {
        Self::paper_for(1.5, 9.81)
    }

    /// The same rules (docs/model.md#uav-saturation: tilt 30°, U1max = 2mg, floor 0.2g) for
    /// another mass and gravity.
    pub fn paper_for(mass: f64, g: f64) -> Self {
        Self {
            mass,
            g,
            tilt_max: 30f64.to_radians(),
            thrust_max: 2.0 * mass * g,
            az_min_frac: 0.2,
        }
    }

    /// tan(tilt_max), with tilts of 90° or more meaning "no cone" and negative ones "vertical only".
    pub fn tan_tilt(&self) -> f64 {
        if self.tilt_max >= FRAC_PI_2 {
            f64::INFINITY
        } else {
            self.tilt_max.tan().max(0.0)
        }
    }
}

/// u = sat(v): z first (g+a_z ∈ [az_min_frac·g, U1max/m]), then the tilt cone (|(a_x, a_y)| ≤ tan(tilt_max)(g+a_z), radial), then |thrust| ≤ U1max.
///
/// See the module docs for the exact order and the choices made.
pub fn saturate_uav(v: [f64; 3], lim: &UavLimits) -> [f64; 3] {
    saturate_uav_with(v, lim, lim.tan_tilt())
}

/// [`saturate_uav`] with `tan_tilt` = [`UavLimits::tan_tilt`] computed by the caller: the
/// limits are parameters, so a model takes the tangent once per step, not in every stage.
pub fn saturate_uav_with(v: [f64; 3], lim: &UavLimits, tan_tilt: f64) -> [f64; 3] {
    let [a_x, a_y, mut a_z] = v;
    let mut horizontal = Vector2::new(a_x, a_y);
    let t_max = lim.thrust_max / lim.mass;
    let t_min = lim.az_min_frac * lim.g;

    // 1. vertical. The upper limit is applied last so that it wins for contradictory limits.
    let mut t_z = lim.g + a_z;
    if t_z < t_min {
        t_z = t_min;
        a_z = t_z - lim.g;
    }
    if t_z > t_max {
        t_z = t_max;
        a_z = t_z - lim.g;
    }

    // 2. tilt cone.
    let radius = tan_tilt * t_z.max(0.0);
    let h = horizontal.norm();
    if h > radius {
        horizontal *= radius / h;
    }

    // 3. total thrust.
    let h2 = horizontal.norm_squared();
    if h2 + t_z * t_z > t_max * t_max {
        let room = t_max * t_max - t_z * t_z;
        if room > 0.0 {
            horizontal *= (room / h2).sqrt();
        } else {
            horizontal = Vector2::zeros();
            if t_z > t_max {
                a_z = t_max - lim.g;
            }
        }
    }
    [horizontal.x, horizontal.y, a_z]
}

/// Desired attitude handed to the inner loop (docs/model.md#attitude-command-and-thrust).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttitudeCommand {
    /// φ_d (rad).
    pub phi_d: f64,
    /// θ_d (rad).
    pub theta_d: f64,
    /// ψ_d (rad).
    pub psi_d: f64,
}

/// Desired attitude from u with ψ_d (docs/model.md#attitude-command-and-thrust), each angle
/// clamped to ±tilt_max.
///
/// φ_d = asin((a_x sinψ_d − a_y cosψ_d)/|a|), θ_d = atan2(a_x cosψ_d + a_y sinψ_d, g + a_z),
/// |a| = |(a_x, a_y, g + a_z)|; these invert the translational part of eq. (UAV), so with
/// U1 = m|a| the plant's acceleration is u. A zero thrust vector gives a level command.
pub fn attitude_command(u: [f64; 3], psi_d: f64, lim: &UavLimits) -> AttitudeCommand {
    attitude_command_with(u, psi_d, psi_d.sin_cos(), lim)
}

/// [`attitude_command`] with (sin ψ_d, cos ψ_d) computed by the caller: ψ_d is a parameter,
/// so a model takes its sine and cosine once per step, not in every stage.
pub fn attitude_command_with(
    u: [f64; 3],
    psi_d: f64,
    (sin_psi, cos_psi): (f64, f64),
    lim: &UavLimits,
) -> AttitudeCommand {
    let [a_x, a_y, a_z] = u;
    let t_z = lim.g + a_z;
    let norm = Vector3::new(a_x, a_y, t_z).norm();
    let sin_phi = if norm > 0.0 {
        ((a_x * sin_psi - a_y * cos_psi) / norm).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let tilt = lim.tilt_max.abs();
    AttitudeCommand {
        phi_d: sin_phi.asin().max(-tilt).min(tilt),
        theta_d: (a_x * cos_psi + a_y * sin_psi).atan2(t_z).max(-tilt).min(tilt),
        psi_d,
    }
}

/// U1 = m(g + a_z)/(cos φ cos θ) clamped to [0, U1max].
///
/// Pass the measured φ, θ to hold the vertical acceleration exactly while the attitude is
/// still converging; an inverted attitude (cos φ cos θ ≤ 0) gives 0 or U1max, never NaN.
pub fn thrust(u_z: f64, phi: f64, theta: f64, lim: &UavLimits) -> f64 {
    thrust_with(u_z, phi.cos(), theta.cos(), lim)
}

/// [`thrust`] from cos φ and cos θ, which the plant's rotation R(φ, θ, ψ) needs as well:
/// a model takes them once per stage for both.
pub fn thrust_with(u_z: f64, cos_phi: f64, cos_theta: f64, lim: &UavLimits) -> f64 {
    let u1 = lim.mass * (lim.g + u_z) / (cos_phi * cos_theta);
    // f64::max drops a NaN (0/0), which then reads as zero thrust.
    u1.max(0.0).min(lim.thrust_max)
}

/// Gains of the inner PD attitude loop (docs/model.md#inner-attitude-loop).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttitudeGains {
    /// Natural frequency of roll and pitch (rad/s).
    pub omega_rp: f64,
    /// Damping ratio of roll and pitch.
    pub zeta_rp: f64,
    /// Natural frequency of yaw (rad/s).
    pub omega_yaw: f64,
    /// Damping ratio of yaw.
    pub zeta_yaw: f64,
    /// |U2|, |U3|, |U4| ≤ torque_max (N·m); f64::INFINITY = no limit.
    pub torque_max: f64,
}

impl AttitudeGains {
    /// The gains of docs/model.md#inner-attitude-loop: ω_rp = 40 rad/s, ζ_rp = 1,
    /// ω_yaw = 20 rad/s, ζ_yaw = 1, no torque limit.
    pub fn paper() -> Self {
        Self {
            omega_rp: 40.0,
            zeta_rp: 1.0,
            omega_yaw: 20.0,
            zeta_yaw: 1.0,
            torque_max: f64::INFINITY,
        }
    }
}

/// Inner PD loop with the inertia coupling cancelled: U2 = Ix(ω²(φd−φ) − 2ζωφ̇ − θ̇ψ̇(Iy−Iz)/Ix), U3, U4 likewise, clipped to ±torque_max. `att` = [φ, θ, ψ, φ̇, θ̇, ψ̇], `inertia` = [Ix, Iy, Iz].
///
/// U3 = Iy(ω²(θd−θ) − 2ζωθ̇) − φ̇ψ̇(Iz−Ix), U4 = Iz(ω_yaw²(ψd−ψ) − 2ζ_yaw ω_yaw ψ̇) − φ̇θ̇(Ix−Iy)
/// (the coupling is written multiplied out so that no inertia is divided by). The rotor
/// gyroscopic term Ir θ̇ ω̄ is not cancelled: the controller has no ω̄ (I_r = 0,
/// docs/decisions.md#uav-inner-loop).
/// The yaw error is used as is, not wrapped.
pub fn attitude_torques(
    att: &[f64; 6],
    cmd: &AttitudeCommand,
    inertia: [f64; 3],
    gains: &AttitudeGains,
) -> [f64; 3] {
    let [phi, theta, psi, phi_dot, theta_dot, psi_dot] = *att;
    let [i_x, i_y, i_z] = inertia;
    let (w_rp, z_rp) = (gains.omega_rp, gains.zeta_rp);
    let (w_y, z_y) = (gains.omega_yaw, gains.zeta_yaw);
    let u2 = i_x * (w_rp * w_rp * (cmd.phi_d - phi) - 2.0 * z_rp * w_rp * phi_dot)
        - theta_dot * psi_dot * (i_y - i_z);
    let u3 = i_y * (w_rp * w_rp * (cmd.theta_d - theta) - 2.0 * z_rp * w_rp * theta_dot)
        - phi_dot * psi_dot * (i_z - i_x);
    let u4 =
        i_z * (w_y * w_y * (cmd.psi_d - psi) - 2.0 * z_y * w_y * psi_dot) - phi_dot * theta_dot * (i_x - i_y);
    let limit = gains.torque_max.abs();
    [u2, u3, u4].map(|u| u.max(-limit).min(limit))
}
