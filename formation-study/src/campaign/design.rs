//! The designs: which factor values each design point takes. Deterministic for a given
//! campaign file: factorial in file order (the first factor varies slowest), random and
//! Latin-hypercube draws from the project's splitmix generator seeded by `design.seed`.

use crate::generate::Rng;

use super::spec::{DesignKind, Domain, Factor, Spec};

/// Mixed into the design seed so that a campaign's draws differ from a swarm's of the same
/// seed.
const DESIGN_STREAM: u64 = 0xCA4D_1A16_0000_0000;

/// One value per factor for every design point, in case order.
pub(crate) fn points(spec: &Spec) -> Vec<Vec<toml::Value>> {
    match spec.design.kind {
        DesignKind::Factorial => factorial(&spec.factors),
        DesignKind::Random => {
            let mut rng = Rng(spec.design.seed ^ DESIGN_STREAM);
            (0..spec.design.samples)
                .map(|_| spec.factors.iter().map(|f| draw(&f.domain, rng.unit())).collect())
                .collect()
        }
        DesignKind::Lhs => lhs(&spec.factors, spec.design.samples, spec.design.seed),
    }
}

fn factorial(factors: &[Factor]) -> Vec<Vec<toml::Value>> {
    let mut out: Vec<Vec<toml::Value>> = vec![Vec::new()];
    for f in factors {
        let Domain::Levels(levels) = &f.domain else {
            unreachable!("spec::check_design_domains refuses ranges in a factorial design")
        };
        out = out
            .into_iter()
            .flat_map(|p| {
                levels.iter().map(move |l| {
                    let mut q = p.clone();
                    q.push(l.clone());
                    q
                })
            })
            .collect();
    }
    out
}

/// Latin hypercube: each factor's unit interval is cut into n strata and every stratum is
/// used by exactly one point (a random permutation per factor, a uniform draw inside).
fn lhs(factors: &[Factor], n: usize, seed: u64) -> Vec<Vec<toml::Value>> {
    let mut rng = Rng(seed ^ DESIGN_STREAM ^ 0x4C48_5300);
    let mut columns = Vec::with_capacity(factors.len());
    for f in factors {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = rng.below(i + 1);
            perm.swap(i, j);
        }
        let col: Vec<toml::Value> = perm
            .iter()
            .map(|&s| draw(&f.domain, (s as f64 + rng.unit()) / n as f64))
            .collect();
        columns.push(col);
    }
    (0..n)
        .map(|i| columns.iter().map(|c| c[i].clone()).collect())
        .collect()
}

/// The value at quantile `u` in [0, 1) of a domain: levels are equally likely; a range is
/// uniform (in log for `scale = "log"`); an integer range gives each integer an equal share.
pub(crate) fn draw(domain: &Domain, u: f64) -> toml::Value {
    match domain {
        Domain::Levels(levels) => levels[((u * levels.len() as f64) as usize).min(levels.len() - 1)].clone(),
        &Domain::Range {
            min,
            max,
            log,
            integer,
        } => {
            if integer {
                let k = (min + u * (max - min + 1.0)).floor().min(max);
                toml::Value::Integer(k as i64)
            } else if log {
                toml::Value::Float((min.ln() + u * (max.ln() - min.ln())).exp().clamp(min, max))
            } else {
                toml::Value::Float(min + u * (max - min))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn spec(text: &str) -> Spec {
        super::super::spec::parse(Path::new("t.toml"), text.to_owned()).unwrap()
    }

    #[test]
    fn a_factorial_design_varies_the_first_factor_slowest() {
        let s = spec(
            "base = \"builtin:paper\"\n[design]\nkind = \"factorial\"\n[[factor]]\nname = \"a\"\nstart = \"uav1.k1\"\nlevels = [1, 2]\n[[factor]]\nname = \"b\"\nexperiment = \"algorithm\"\nlevels = [\"x\", \"y\", \"z\"]\n",
        );
        let p = points(&s);
        assert_eq!(p.len(), 6);
        assert_eq!(
            p[0],
            vec![toml::Value::Integer(1), toml::Value::String("x".into())]
        );
        assert_eq!(
            p[2],
            vec![toml::Value::Integer(1), toml::Value::String("z".into())]
        );
        assert_eq!(p[3][0], toml::Value::Integer(2));
    }

    #[test]
    fn a_latin_hypercube_hits_every_stratum_of_every_factor_once() {
        let s = spec(
            "base = \"builtin:paper\"\n[design]\nkind = \"lhs\"\nsamples = 10\nseed = 7\n[[factor]]\nname = \"a\"\nstart = \"uav1.k1\"\nmin = 0.0\nmax = 1.0\n[[factor]]\nname = \"b\"\nstart = \"uav1.k2\"\nmin = 1.0\nmax = 100.0\nscale = \"log\"\n",
        );
        let p = points(&s);
        assert_eq!(p.len(), 10);
        let mut strata: Vec<usize> = p
            .iter()
            .map(|q| (q[0].as_float().unwrap() * 10.0) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
        let mut log_strata: Vec<usize> = p
            .iter()
            .map(|q| (q[1].as_float().unwrap().log10() / 2.0 * 10.0) as usize)
            .collect();
        log_strata.sort_unstable();
        assert_eq!(log_strata, (0..10).collect::<Vec<_>>());
        assert_eq!(points(&s), p, "deterministic");
    }

    #[test]
    fn an_integer_range_draws_every_integer_including_the_maximum() {
        let d = Domain::Range {
            min: 2.0,
            max: 4.0,
            log: false,
            integer: true,
        };
        let got: Vec<i64> = [0.0, 0.34, 0.67, 0.999]
            .iter()
            .map(|&u| draw(&d, u).as_integer().unwrap())
            .collect();
        assert_eq!(got, vec![2, 3, 4, 4]);
    }
}
