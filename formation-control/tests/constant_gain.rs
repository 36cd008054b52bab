//! The constant-gain baseline (docs/model.md#constant-gain-baseline): its observer and
//! controller equations against a direct computation, and a small closed loop that
//! converges under it.

use formation_control::channel::{
    channel_eval, ChannelInputs, ChannelParams, ChannelState, ConstantGains, Law,
};
use formation_control::integrate::rk4_step;
use formation_control::observer::{
    observer_constant_gain, observer_w_constant_gain, NetworkInputs, ObserverGains, ObserverState, Reference,
};
use formation_control::perf::Perf;
use formation_control::trajectory::{FormationOffset, LeaderTrajectory};
use formation_control::vppb::{constant_gain_control, AuxState, VppbGains};

#[test]
fn the_baseline_observer_is_linear_in_xi_p_with_the_gains_k1_over_rho_c_squared() {
    let g = ObserverGains::paper();
    let x = ObserverState {
        zeta_p: 1.0,
        zeta_v: 0.5,
        alpha1_bar: -0.25,
        alpha2_bar: 2.0,
    };
    let net = NetworkInputs {
        xi_p: 0.3,
        xi_v: -0.2,
        linv_xi: 7.0,
        lt_w: 1.5,
    };
    let rho_c = 0.2;
    // A fast-shrinking envelope: the law must not see it (no γ term, no clamp at |ξp| ≥ ρ).
    let envelope = Perf {
        rho: 0.25,
        rho_dot: -3.0,
        rho_ddot: 1.0,
    };
    let ev = observer_constant_gain(&g, rho_c, &x, &net, &envelope);
    // α1 = −(k1/ρc²) ξp = −(2/0.04)·0.3 = −15; α2 = −η k2 ξv − η [Lᵀw] = 10 − 1.5.
    assert!((ev.alpha1 - -15.0).abs() < 1e-12, "{}", ev.alpha1);
    assert_eq!(ev.alpha2, 8.5);
    assert_eq!(ev.deriv.zeta_p, 0.5 - 0.25);
    assert_eq!(ev.deriv.zeta_v, 2.0);
    assert!((ev.deriv.alpha1_bar - (-15.0 + 0.25) / 0.01).abs() < 1e-9);
    assert!((ev.deriv.alpha2_bar - (8.5 - 2.0) / 0.01).abs() < 1e-9);
    // w = (p/ρc²) ξp = 25·0.3.
    assert!((observer_w_constant_gain(&g, rho_c, 0.3) - 7.5).abs() < 1e-12);
    // The envelope is reported, not used: ratio 0.3/0.25 > 1, nothing clamped in the law.
    assert!((ev.ratio - 1.2).abs() < 1e-15);
    assert!(ev.clamped);
    let other = observer_constant_gain(&g, rho_c, &x, &net, &Perf::constant(5.0));
    assert_eq!(
        (other.alpha1, other.alpha2, other.deriv),
        (ev.alpha1, ev.alpha2, ev.deriv)
    );
}

#[test]
fn the_baseline_controller_is_the_linear_sliding_law_with_the_gain_k_s_over_rho_eps_c() {
    let g = VppbGains::paper(5.0);
    let aux = AuxState { q1: 0.1, q2: -0.4 };
    let (eps_p, eps_v, ff, rho_c) = (0.7, 0.2, 1.3, 0.5);
    let envelope = Perf {
        rho: 0.3,
        rho_dot: -0.2,
        rho_ddot: 0.1,
    };
    let ev = constant_gain_control(&g, rho_c, eps_p, eps_v, &aux, &envelope, ff);
    // e = 0.6, ė = 0.6; s = λs e/ρc + ė/ρc = (5·0.6 + 0.6)/0.5 = 7.2;
    // v = −k_s s + ff − ωa² q1 − 2ωa q2 − λs ė = −36 + 1.3 − 6.4 + 6.4 − 3.
    assert!((ev.s - 7.2).abs() < 1e-12, "{}", ev.s);
    assert!((ev.v - (-36.0 + 1.3 - 6.4 + 6.4 - 3.0)).abs() < 1e-12, "{}", ev.v);
    // The paper's boundary around q1 as the envelope; 0.6 > δ2 ρε = 0.3: outside it.
    assert!((ev.lo - (-0.3 + 0.1)).abs() < 1e-15 && (ev.hi - 0.4).abs() < 1e-15);
    assert!(ev.clamped);
    let wide = constant_gain_control(&g, rho_c, eps_p, eps_v, &aux, &Perf::constant(10.0), ff);
    assert_eq!(
        (wide.v, wide.s),
        (ev.v, ev.s),
        "the envelope does not enter the law"
    );
    assert!(!wide.clamped);
}

#[test]
fn with_the_baseline_the_sliding_surface_decays_at_k_s_over_rho_eps_c() {
    // ṡ = −(k_s/ρc) s whatever u is (the auxiliary system cancels it): check by a central
    // difference of s along the error dynamics ε̇p = εv, ε̇v = u − ff, q̇1 = q2,
    // q̇2 = −ωa² q1 − 2ωa q2 + (u − v), for a u that is not v (saturated).
    let g = VppbGains::paper(5.0);
    let (rho_c, ff) = (0.3, 0.4);
    let env = Perf::constant(1.0);
    let state = |x: [f64; 4]| {
        let aux = AuxState { q1: x[2], q2: x[3] };
        constant_gain_control(&g, rho_c, x[0], x[1], &aux, &env, ff)
    };
    let f = |x: [f64; 4]| {
        let ev = state(x);
        let u = ev.v.clamp(-2.0, 2.0);
        [
            x[1],
            u - ff,
            x[3],
            -g.omega_a * g.omega_a * x[2] - 2.0 * g.omega_a * x[3] + (u - ev.v),
        ]
    };
    let x = [0.8, -0.3, 0.05, 0.1];
    let d = f(x);
    let h = 1e-6;
    let shifted = |sign: f64| {
        let mut y = x;
        for (yi, di) in y.iter_mut().zip(d) {
            *yi += sign * h * di;
        }
        state(y).s
    };
    let s_dot = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
    let want = -(g.k_s / rho_c) * state(x).s;
    assert!((s_dot - want).abs() < 1e-5 * want.abs(), "{s_dot} vs {want}");
}

/// Three agents in x on the chain leader → 1 → 2 → 3 (b1 = a21 = a32 = 1), double
/// integrators with |u| ≤ 5 m/s², under `law`; the largest |pos − h − ζ0| and
/// |ζp − ζ0| over t ≥ `after`.
fn chain(law: Law, t_end: f64, after: f64) -> (f64, f64) {
    const N: usize = 3;
    let p = ChannelParams {
        law,
        constant: ConstantGains::tuned(),
        ..ChannelParams::paper(5.0)
    };
    let leader = LeaderTrajectory::paper();
    let offsets: [FormationOffset; N] = std::array::from_fn(|i| FormationOffset::paper_uav(i + 1));
    // L = [[1, 0, 0], [−1, 1, 0], [0, −1, 1]]: ξ = L ζ̃, so L⁻¹ξ = ζ̃; (Lᵀw)_i = w_i − w_{i+1}.
    let lap = [[1.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]];
    // Per agent [pos, vel, ζp, ζv, ᾱ1, ᾱ2, q1, q2].
    let mut x = [0.0; 8 * N];
    for (i, pos) in [1.0, 2.0, -1.0].into_iter().enumerate() {
        x[8 * i] = pos;
        x[8 * i + 2] = pos;
    }
    let rhs = |t: f64, branch_t: f64, x: &[f64; 8 * N], dx: &mut [f64; 8 * N]| {
        let l0 = leader.eval(t, branch_t);
        let tilde_p: [f64; N] = std::array::from_fn(|i| x[8 * i + 2] - l0.p[0]);
        let tilde_v: [f64; N] = std::array::from_fn(|i| x[8 * i + 3] - l0.v[0]);
        let xi = |tilde: &[f64; N], i: usize| (0..N).map(|j| lap[i][j] * tilde[j]).sum::<f64>();
        let perf = p.perf.eval(t, branch_t);
        let w: [f64; N] = std::array::from_fn(|i| p.w(xi(&tilde_p, i), &perf));
        for i in 0..N {
            let s = ChannelState::from_array(x[8 * i + 2..8 * i + 8].try_into().unwrap());
            let inp = ChannelInputs {
                net: NetworkInputs {
                    xi_p: xi(&tilde_p, i),
                    xi_v: xi(&tilde_v, i),
                    linv_xi: tilde_p[i],
                    lt_w: (0..N).map(|k| lap[k][i] * w[k]).sum(),
                },
                leader: Reference::default(),
            };
            let h = offsets[i].eval(t);
            let ev = channel_eval(
                &p,
                &s,
                &inp,
                x[8 * i],
                x[8 * i + 1],
                h.h_p[0],
                h.h_v[0],
                h.h_a[0],
                t,
                branch_t,
            );
            let u = ev.vppb.v.clamp(-5.0, 5.0);
            let d = formation_control::channel::channel_derivative(&p, &s, &ev, u - ev.vppb.v);
            dx[8 * i] = x[8 * i + 1];
            dx[8 * i + 1] = u;
            dx[8 * i + 2..8 * i + 8].copy_from_slice(&d.to_array());
        }
    };
    let (t_s, h) = (1e-3, 1e-3);
    let (mut formation, mut observer) = (0.0f64, 0.0f64);
    let steps = ((t_end - t_s) / h).round() as usize;
    for k in 0..steps {
        let t = t_s + k as f64 * h;
        let branch_t = t + 0.5 * h;
        rk4_step(&mut x, t, h, |tt, xx, dd| rhs(tt, branch_t, xx, dd));
        let t1 = t + h;
        if t1 >= after {
            let l0 = leader.eval(t1, t1);
            for i in 0..N {
                let e = x[8 * i] - offsets[i].eval(t1).h_p[0] - l0.p[0];
                formation = formation.max(e.abs());
                observer = observer.max((x[8 * i + 2] - l0.p[0]).abs());
            }
        }
    }
    (formation, observer)
}

#[test]
fn the_baseline_law_converges_on_a_small_closed_loop() {
    let (formation, observer) = chain(Law::ConstantGain, 15.0, 10.0);
    assert!(formation < 1e-6, "formation error after 10 s: {formation} m");
    assert!(observer < 1e-6, "observer error after 10 s: {observer} m");
    // Not by luck of the start: the errors were large at first.
    let (early, _) = chain(Law::ConstantGain, 1.0, 0.0);
    assert!(early > 0.5, "{early}");
}

#[test]
fn on_the_small_closed_loop_both_laws_end_within_a_millimetre() {
    let (baseline, _) = chain(Law::ConstantGain, 15.0, 10.0);
    let (paper, _) = chain(Law::PrescribedPerformance, 15.0, 10.0);
    assert!(paper < 1e-3, "{paper}");
    assert!((baseline - paper).abs() < 1e-3, "{baseline} vs {paper}");
}
