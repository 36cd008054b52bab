//! The paper's claims and their thresholds (docs/model.md#claims), from the metrics of a
//! finished run.

use super::{Claim, MetricsReport, HULL_KEYS};

/// Claim threshold of the observer's |ξ_p / ρ|: the prescribed performance holds below 1.
const OBSERVER_RATIO_LIMIT: f64 = 1.0;
/// Claim threshold of the formation error peak after 10 s (1 cm).
const FORMATION_PEAK_LIMIT_M: f64 = 0.01;

/// The paper's claims (docs/model.md#claims), checked on the report's metrics.
pub(super) fn build_claims(r: &MetricsReport) -> Vec<Claim> {
    let less = |name: &str, value: Option<f64>, threshold: f64| Claim {
        name: name.to_string(),
        value: value.filter(|v| v.is_finite()),
        threshold,
        op: "<".to_string(),
        evaluated: value.is_some(),
        pass: value.is_some_and(|v| v < threshold),
    };
    let mut claims = vec![
        less("observer_max_ratio", r.observer_max_ratio, OBSERVER_RATIO_LIMIT),
        Claim {
            name: "vppb_violations".to_string(),
            value: r.vppb_violations.map(|v| v as f64),
            threshold: 0.0,
            op: "==".to_string(),
            evaluated: r.vppb_violations.is_some(),
            pass: r.vppb_violations == Some(0),
        },
    ];
    let n_ugv = r.hull_ugvs.len();
    for key in HULL_KEYS {
        let snap = r
            .hull_inside
            .as_ref()
            .and_then(|m| m.get(key))
            .and_then(|s| s.as_ref());
        let inside = snap.map(|s| s.iter().filter(|&&b| b).count() as f64);
        let evaluated = snap.is_some() && n_ugv > 0;
        claims.push(Claim {
            name: format!("hull_inside_{key}s_all_ugvs"),
            value: inside,
            threshold: n_ugv as f64,
            op: "==".to_string(),
            evaluated,
            pass: evaluated && inside == Some(n_ugv as f64),
        });
    }
    claims.push(less(
        "formation_peak_after_10s_m",
        r.formation_peak_after_10s_m,
        FORMATION_PEAK_LIMIT_M,
    ));
    claims
}

/// The run passes its claims when at least one was evaluated and every evaluated one holds:
/// a claim the run did not cover (a hull snapshot beyond the stop time, a missing column) is
/// n/a, it neither passes nor fails the run.
pub(super) fn claims_pass(claims: &[Claim]) -> bool {
    claims.iter().any(|c| c.evaluated) && claims.iter().all(|c| !c.evaluated || c.pass)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(name: &str, evaluated: bool, pass: bool) -> Claim {
        Claim {
            name: name.into(),
            value: None,
            threshold: 0.0,
            op: "==".into(),
            evaluated,
            pass,
        }
    }

    #[test]
    fn claims_not_covered_by_the_run_neither_pass_nor_fail_it() {
        assert!(claims_pass(&[claim("a", true, true), claim("b", false, false)]));
        assert!(!claims_pass(&[claim("a", true, false), claim("b", false, false)]));
        assert!(!claims_pass(&[claim("a", false, false)]));
        assert!(!claims_pass(&[]));
    }
}
