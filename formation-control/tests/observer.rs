//! The leader observer (docs/model.md#leader-observer; eqs. observer, alpha, transformation).

use formation_control::observer::{
    observer, observer_transform, observer_w, reference, NetworkInputs, ObserverGains, ObserverState,
    Reference, ReferenceMode, RATIO_CLAMP,
};
use formation_control::perf::Perf;

fn perf(rho: f64, rho_dot: f64) -> Perf {
    Perf {
        rho,
        rho_dot,
        rho_ddot: 0.0,
    }
}

#[test]
fn zero_network_inputs_give_the_filter_and_integrator_structure() {
    let g = ObserverGains::paper();
    let x = ObserverState {
        zeta_p: 1.5,
        zeta_v: -0.25,
        alpha1_bar: 0.75,
        alpha2_bar: -2.0,
    };
    let ev = observer(&g, &x, &NetworkInputs::default(), &perf(0.3, -0.1));
    // ξp = 0 → ε = 0, α1 = 0; ξv = 0 and Lᵀw = 0 → α2 = 0.
    assert_eq!((ev.epsilon, ev.alpha1, ev.alpha2), (0.0, 0.0, 0.0));
    assert_eq!(ev.deriv.zeta_p, -0.25 + 0.75);
    assert_eq!(ev.deriv.zeta_v, -2.0);
    // (0 − ᾱ)/ς with ς = 0.01.
    assert!((ev.deriv.alpha1_bar - (-75.0)).abs() < 1e-12);
    assert!((ev.deriv.alpha2_bar - 200.0).abs() < 1e-12);
    assert!(!ev.clamped);
    // r = 1/ρ at ξp = 0.
    assert!((ev.r - 1.0 / 0.3).abs() < 1e-15);
}

#[test]
fn alpha1_and_alpha2_hand_values() {
    // ρ = 0.5, ρ̇ = −0.25 (γ = −0.5), ξp = 0.25 → x = 0.5,
    // ε = ½ ln(1.5/0.5) = ½ ln 3, r = 1/(0.5·(1 − 0.25)) = 8/3.
    // k1 = 2, [L⁻¹ξp] = 0.4: α1 = −2·(8/3)·½ln3 + (−0.5)(0.4) = −(8/3) ln 3 − 0.2.
    // k2 = 50, η = 1, ξv = 0.1, [Lᵀw] = 0.3: α2 = −5 − 0.3 = −5.3.
    let g = ObserverGains::paper();
    let net = NetworkInputs {
        xi_p: 0.25,
        xi_v: 0.1,
        linv_xi: 0.4,
        lt_w: 0.3,
    };
    let ev = observer(&g, &ObserverState::default(), &net, &perf(0.5, -0.25));
    let ln3 = 3f64.ln();
    assert!((ev.ratio - 0.5).abs() < 1e-15);
    assert!((ev.epsilon - 0.5 * ln3).abs() < 1e-15);
    assert!((ev.r - 8.0 / 3.0).abs() < 1e-14);
    assert!(
        (ev.alpha1 - (-(8.0 / 3.0) * ln3 - 0.2)).abs() < 1e-13,
        "{}",
        ev.alpha1
    );
    assert!((ev.alpha2 + 5.3).abs() < 1e-13, "{}", ev.alpha2);
    // ᾱ = 0: the filters move towards α at rate 1/ς = 100.
    assert!((ev.deriv.alpha1_bar - 100.0 * ev.alpha1).abs() < 1e-10);
    assert!((ev.deriv.alpha2_bar - 100.0 * ev.alpha2).abs() < 1e-10);
    // η scales both terms of α2, k2 only the first.
    let g2 = ObserverGains {
        eta: 2.0,
        k2: 10.0,
        ..g
    };
    let ev2 = observer(&g2, &ObserverState::default(), &net, &perf(0.5, -0.25));
    assert!((ev2.alpha2 - (-2.0 * 10.0 * 0.1 - 2.0 * 0.3)).abs() < 1e-13);
}

#[test]
fn epsilon_is_the_log_transformation_and_r_its_derivative() {
    let rho = 0.2;
    for &xi in &[-0.19, -0.1, -0.01, 0.0, 0.003, 0.05, 0.15, 0.199] {
        let tr = observer_transform(xi, rho, RATIO_CLAMP);
        let x: f64 = xi / rho;
        assert!((tr.epsilon - 0.5 * ((1.0 + x) / (1.0 - x)).ln()).abs() < 1e-12 * (1.0 + tr.epsilon.abs()));
        // r = ∂ε/∂ξp, by central difference.
        let h = 1e-7;
        let fd = (observer_transform(xi + h, rho, RATIO_CLAMP).epsilon
            - observer_transform(xi - h, rho, RATIO_CLAMP).epsilon)
            / (2.0 * h);
        assert!((fd - tr.r).abs() < 1e-5 * tr.r, "xi={xi}: {fd} vs {}", tr.r);
        // Inequality (inequ:2): |ξp/ρ| ≤ |ε|.
        assert!(x.abs() <= tr.epsilon.abs() + 1e-15);
    }
}

#[test]
fn lost_performance_is_clamped_and_reported() {
    let g = ObserverGains::paper();
    for &(xi, sign) in &[(0.15, 1.0), (0.1, 1.0), (-0.1, -1.0), (-1e6, -1.0)] {
        let net = NetworkInputs {
            xi_p: xi,
            ..Default::default()
        };
        let ev = observer(&g, &ObserverState::default(), &net, &perf(0.1, 0.0));
        assert!(ev.clamped, "xi={xi}");
        assert!((ev.ratio - xi / 0.1).abs() < 1e-9 * ev.ratio.abs());
        let eps_clamp = RATIO_CLAMP.atanh();
        assert!(ev.epsilon.is_finite() && ev.r.is_finite());
        assert_eq!(ev.epsilon, sign * eps_clamp);
        // ½ ln((2 − 1e−9)/1e−9) ≈ 10.7.
        assert!((eps_clamp - 0.5 * (2e9f64).ln()).abs() < 1e-6);
    }
    let inside = observer_transform(0.0999, 0.1, RATIO_CLAMP);
    assert!(!inside.clamped && inside.x == inside.ratio);
}

#[test]
fn w_is_r_p_epsilon() {
    let g = ObserverGains {
        p: 3.0,
        ..ObserverGains::paper()
    };
    let pf = perf(0.5, -0.25);
    let w = observer_w(&g, 0.25, &pf);
    assert!((w - 3.0 * (8.0 / 3.0) * 0.5 * 3f64.ln()).abs() < 1e-13);
    assert_eq!(observer_w(&g, 0.0, &pf), 0.0);
    assert!(observer_w(&g, -0.25, &pf) < 0.0);
}

#[test]
fn reference_modes() {
    let g = ObserverGains::paper();
    let x = ObserverState {
        zeta_p: 2.0,
        zeta_v: 0.5,
        alpha1_bar: 0.1,
        alpha2_bar: -0.3,
    };
    let net = NetworkInputs {
        xi_p: 0.02,
        xi_v: 0.01,
        linv_xi: 0.03,
        lt_w: 0.0,
    };
    let ev = observer(&g, &x, &net, &perf(0.1, -0.02));
    let leader = Reference {
        p: 9.0,
        v: 8.0,
        a: 7.0,
    };
    let r = reference(ReferenceMode::Observer, &g, &x, &ev, &leader);
    assert_eq!(r.p, 2.0);
    assert_eq!(r.v, 0.6);
    assert!((r.a - (-0.3 + (ev.alpha1 - 0.1) / 0.01)).abs() < 1e-12);
    // v and a are the exact derivatives of the observer's ζp and ζ̇p.
    assert_eq!(r.v, ev.deriv.zeta_p);
    assert!((r.a - (ev.deriv.zeta_v + ev.deriv.alpha1_bar)).abs() < 1e-12);
    let n = reference(ReferenceMode::ObserverNaive, &g, &x, &ev, &leader);
    assert_eq!(
        n,
        Reference {
            p: 2.0,
            v: 0.5,
            a: -0.3
        }
    );
    assert_eq!(reference(ReferenceMode::Leader, &g, &x, &ev, &leader), leader);
}

#[test]
fn single_agent_observer_converges_inside_its_bound() {
    // One agent pinned to a moving leader (L = [1]): ξ = ζ − ζ0, L⁻¹ξp = ξp, Lᵀw = w.
    use formation_control::integrate::rk4_step;
    use formation_control::perf::PerformanceFunction;
    let g = ObserverGains::paper();
    let pf = PerformanceFunction::observer_paper();
    let leader = |t: f64| (t.sin(), t.cos());
    let t_s = 1e-3;
    let h = 1e-4;
    let mut x = [0.05, 0.0, 0.0, 0.0]; // ζp(0) − ζ0(0) = 0.05
    let mut t = t_s;
    let mut max_ratio: f64 = 0.0;
    let f = |t: f64, s: &[f64; 4], d: &mut [f64; 4]| {
        let st = ObserverState {
            zeta_p: s[0],
            zeta_v: s[1],
            alpha1_bar: s[2],
            alpha2_bar: s[3],
        };
        let p = pf.eval(t, t);
        let (lp, lv) = leader(t);
        let xi_p = s[0] - lp;
        let net = NetworkInputs {
            xi_p,
            xi_v: s[1] - lv,
            linv_xi: xi_p,
            lt_w: observer_w(&g, xi_p, &p),
        };
        let ev = observer(&g, &st, &net, &p);
        *d = [
            ev.deriv.zeta_p,
            ev.deriv.zeta_v,
            ev.deriv.alpha1_bar,
            ev.deriv.alpha2_bar,
        ];
    };
    while t < 10.0 {
        rk4_step(&mut x, t, h, f);
        t += h;
        let rho = pf.eval(t, t).rho;
        max_ratio = max_ratio.max(((x[0] - leader(t).0) / rho).abs());
    }
    assert!(max_ratio < 1.0, "{max_ratio}");
    assert!((x[0] - leader(t).0).abs() < 0.02, "{}", x[0] - leader(t).0);
}

#[test]
fn a_lower_clamp_bounds_the_gain_inside_and_outside_the_funnel() {
    let c = 0.99;
    let (rho, k1) = (0.1, ObserverGains::paper().k1);
    // the gain k1 r ε at the clamp: atanh(c)/(ρ(1 − c²)) per unit k1
    let held = observer_transform(0.0, rho, c);
    assert!(!held.clamped && held.epsilon == 0.0);
    let at_clamp = observer_transform(c * rho, rho, c);
    let bound = k1 * at_clamp.r * at_clamp.epsilon;
    assert!((bound - k1 * c.atanh() / (rho * (1.0 - c * c))).abs() < 1e-9 * bound);
    for ratio in [0.995, 1.0, 3.0, 1e9] {
        let tr = observer_transform(ratio * rho, rho, c);
        // held at the clamp: the same ε and r, so the same gain, whatever the error
        assert_eq!(
            (tr.x, tr.epsilon, tr.r),
            (c, at_clamp.epsilon, at_clamp.r),
            "ratio {ratio}"
        );
        // only leaving the funnel itself counts as lost performance
        assert_eq!(tr.clamped, ratio >= 1.0, "ratio {ratio}");
        let neg = observer_transform(-ratio * rho, rho, c);
        assert_eq!((neg.x, neg.epsilon), (-c, -at_clamp.epsilon));
    }
    // the paper's clamp at ρ = ρ∞ = 0.1 m: r alone is 5·10⁹ /m, the gain 4·10⁷ times that at 0.99
    let paper = observer_transform(rho, rho, RATIO_CLAMP);
    assert!(paper.r > 4.9e9 && paper.r * paper.epsilon > 4e7 * bound / k1);
}
