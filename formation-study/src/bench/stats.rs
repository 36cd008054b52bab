//! The statistics of `bench`'s wall-clock ratios: the median of paired ratios, its
//! distribution-free 95 % interval, the stopping rule and the verdict against a target.
//!
//! A shared VM drifts in speed by 10–20 % within minutes, so two figures measured minutes
//! apart cannot be divided. Each ratio is therefore taken from pairs: side A and side B run
//! back to back (A then B, then B then A, alternating, so that a trend over the pair hits
//! both sides equally often), and the figure is the median of the per-pair ratios. The
//! median's interval comes from order statistics (no assumption on the shape of the noise,
//! which on a VM is skewed: a stolen vCPU only ever makes a run slower).

use serde::Serialize;

/// Confidence of the reported intervals.
pub const CONFIDENCE: f64 = 0.95;

/// The smallest sample whose order-statistics interval of the median reaches 95 %: with
/// five pairs even [min, max] covers the median with only 1 − 2/2⁵ = 93.75 %.
pub const MIN_PAIRS_FOR_95: usize = 6;

/// The median of a sample (mean of the two middle values for an even count).
pub fn median(v: &[f64]) -> f64 {
    assert!(!v.is_empty(), "the median of an empty sample");
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// P(X ≤ k) for X ~ Binomial(n, 1/2).
fn binomial_half_cdf(n: usize, k: usize) -> f64 {
    // C(n, j) / 2^n summed in f64: exact enough for the n ≤ a few hundred of a bench.
    let mut term = 0.5f64.powi(n as i32); // C(n, 0) / 2^n
    let mut sum = term;
    for j in 1..=k.min(n) {
        term *= (n - j + 1) as f64 / j as f64;
        sum += term;
    }
    sum.min(1.0)
}

/// An interval of the median with its actual coverage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
    /// The probability that [lo, hi] covers the true median (order statistics: exact for
    /// any continuous distribution); below [`CONFIDENCE`] when the sample is too small.
    pub coverage: f64,
}

/// The distribution-free interval of the median: [x₍ₖ₎, x₍ₙ₊₁₋ₖ₎] of the sorted sample
/// with the largest k whose coverage 1 − 2·P(Bin(n, ½) ≤ k − 1) is still ≥ 95 %; for fewer
/// than [`MIN_PAIRS_FOR_95`] values, [min, max] and its (smaller) coverage.
pub fn median_interval(v: &[f64]) -> Interval {
    assert!(!v.is_empty(), "the interval of an empty sample");
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    let coverage_of = |k: usize| 1.0 - 2.0 * binomial_half_cdf(n, k - 1);
    let mut k = 1;
    while k < n.div_ceil(2) && coverage_of(k + 1) >= CONFIDENCE {
        k += 1;
    }
    Interval {
        lo: s[k - 1],
        hi: s[n - k],
        coverage: if n == 1 { 0.0 } else { coverage_of(k) },
    }
}

impl Interval {
    /// Whether the interval is a 95 % one and lies within ±`tol` (relative) of `center`.
    pub fn within(&self, center: f64, tol: f64) -> bool {
        self.coverage >= CONFIDENCE && self.lo >= center * (1.0 - tol) && self.hi <= center * (1.0 + tol)
    }
}

/// A target of a ratio.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    AtMost(f64),
    AtLeast(f64),
}

impl Target {
    /// The target as the table shows it.
    pub fn describe(&self) -> String {
        match self {
            Target::AtMost(x) => format!("<= {x}"),
            Target::AtLeast(x) => format!(">= {x}"),
        }
    }
}

/// What a figure says about its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Met,
    Missed,
    /// The 95 % interval straddles the target (or is not a 95 % interval: too few pairs).
    Inconclusive,
}

impl Verdict {
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Met => "met",
            Verdict::Missed => "missed",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// Met when the whole 95 % interval is on the target's side, missed when it is all on the
/// other side, inconclusive otherwise.
pub fn verdict(ci: &Interval, target: Target) -> Verdict {
    if ci.coverage < CONFIDENCE {
        return Verdict::Inconclusive;
    }
    let (good, bad) = match target {
        Target::AtMost(x) => (ci.hi <= x, ci.lo > x),
        Target::AtLeast(x) => (ci.lo >= x, ci.hi < x),
    };
    match (good, bad) {
        (true, _) => Verdict::Met,
        (_, true) => Verdict::Missed,
        _ => Verdict::Inconclusive,
    }
}

/// How many pairs a figure takes.
#[derive(Clone, Copy, Debug)]
pub struct StopRule {
    /// Pairs taken before the interval is first looked at.
    pub min_pairs: usize,
    /// The repetition budget.
    pub max_pairs: usize,
    /// Stop once the 95 % interval is within ±`tolerance` of the median (relative).
    pub tolerance: f64,
}

impl StopRule {
    /// Whether the pairs taken so far (`ratios`) are enough.
    pub fn done(&self, ratios: &[f64]) -> bool {
        let n = ratios.len();
        if n >= self.max_pairs {
            return true;
        }
        if n < self.min_pairs.max(1) {
            return false;
        }
        median_interval(ratios).within(median(ratios), self.tolerance)
    }
}

/// The CPU time counters of /proc/stat's first line, in ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CpuTicks {
    pub total: u64,
    pub steal: u64,
}

impl CpuTicks {
    /// The machine's counters now (zero where /proc/stat cannot be read: not Linux).
    pub fn now() -> CpuTicks {
        std::fs::read_to_string("/proc/stat")
            .ok()
            .and_then(|s| CpuTicks::parse(&s))
            .unwrap_or_default()
    }

    /// The aggregate `cpu` line: user nice system idle iowait irq softirq steal [guest …]
    /// (guest time is already inside user, so it is not added again).
    pub fn parse(proc_stat: &str) -> Option<CpuTicks> {
        let line = proc_stat.lines().find(|l| l.starts_with("cpu "))?;
        let f: Vec<u64> = line
            .split_whitespace()
            .skip(1)
            .take(8)
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        Some(CpuTicks {
            total: f.iter().sum(),
            steal: f.get(7).copied().unwrap_or(0),
        })
    }

    /// The fraction of CPU time the hypervisor gave to others between `self` and `later`.
    pub fn steal_fraction(&self, later: &CpuTicks) -> Option<f64> {
        let total = later.total.checked_sub(self.total)?;
        let steal = later.steal.checked_sub(self.steal)?;
        (total > 0).then(|| steal as f64 / total as f64)
    }
}

/// A ratio A/B measured in pairs: the figure `bench` reports for each target.
#[derive(Clone, Debug, Serialize)]
pub struct PairedRatio {
    /// Median of the per-pair ratios.
    pub median: f64,
    /// Its 95 % interval (order statistics).
    pub ci: Interval,
    pub pairs: usize,
    /// Whether the interval reached ±tolerance before the budget was spent.
    pub converged: bool,
    pub target: Option<Target>,
    pub verdict: Option<Verdict>,
    /// CPU steal over the pairs of this figure (fraction of all CPU time).
    pub steal: Option<f64>,
    pub ratios: Vec<f64>,
    pub a_s: Vec<f64>,
    pub b_s: Vec<f64>,
}

impl PairedRatio {
    /// The figure of the pairs (a[i], b[i]).
    pub fn from_pairs(
        a: Vec<f64>,
        b: Vec<f64>,
        rule: &StopRule,
        target: Option<Target>,
        steal: Option<f64>,
    ) -> PairedRatio {
        let ratios: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x / y).collect();
        let ci = median_interval(&ratios);
        let m = median(&ratios);
        PairedRatio {
            median: m,
            ci,
            pairs: ratios.len(),
            converged: ci.within(m, rule.tolerance),
            target,
            verdict: target.map(|t| verdict(&ci, t)),
            steal,
            ratios,
            a_s: a,
            b_s: b,
        }
    }

    /// `1.083 [1.061, 1.102] (12 pairs)`, with the verdict when there is a target.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{:.3} [{:.3}, {:.3}] ({} pairs{}",
            self.median,
            self.ci.lo,
            self.ci.hi,
            self.pairs,
            if self.ci.coverage < CONFIDENCE {
                format!(", only {:.0} % coverage", 100.0 * self.ci.coverage)
            } else if !self.converged {
                ", budget spent".to_string()
            } else {
                String::new()
            }
        );
        if let Some(st) = self.steal {
            s.push_str(&format!(", steal {:.1} %", 100.0 * st));
        }
        s.push(')');
        if let (Some(t), Some(v)) = (self.target, self.verdict) {
            s.push_str(&format!("  target {}: {}", t.describe(), v.as_str()));
        }
        s
    }
}

/// Measures A and B in pairs until `rule` is satisfied: pair i runs A then B for even i, B
/// then A for odd i. `a` and `b` return seconds (or any cost of one run).
pub fn measure_pairs(
    rule: &StopRule,
    target: Option<Target>,
    mut a: impl FnMut(usize) -> anyhow::Result<f64>,
    mut b: impl FnMut(usize) -> anyhow::Result<f64>,
) -> anyhow::Result<PairedRatio> {
    let before = CpuTicks::now();
    let (mut xa, mut xb, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    while !rule.done(&ratios) {
        let i = ratios.len();
        let (ta, tb) = if i % 2 == 0 {
            let ta = a(i)?;
            (ta, b(i)?)
        } else {
            let tb = b(i)?;
            (a(i)?, tb)
        };
        xa.push(ta);
        xb.push(tb);
        ratios.push(ta / tb);
    }
    let steal = before.steal_fraction(&CpuTicks::now());
    Ok(PairedRatio::from_pairs(xa, xb, rule, target, steal))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_interval_of_ten_values_is_the_second_and_ninth_order_statistic() {
        // n = 10: k = 2 covers 1 − 2·P(Bin ≤ 1) = 1 − 2·11/1024 = 0.9785; k = 3 only
        // 1 − 2·56/1024 = 0.8906.
        let v = [9.0, 1.0, 8.0, 2.0, 7.0, 3.0, 6.0, 4.0, 5.0, 10.0];
        let ci = median_interval(&v);
        assert_eq!((ci.lo, ci.hi), (2.0, 9.0));
        assert!(
            (ci.coverage - (1.0 - 22.0 / 1024.0)).abs() < 1e-12,
            "{}",
            ci.coverage
        );
        assert_eq!(median(&v), 5.5);
    }

    #[test]
    fn the_median_interval_of_a_hundred_values_has_ranks_40_and_61() {
        // The textbook ranks for n = 100 at 95 %: 40 and 61 (coverage 0.9648).
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let ci = median_interval(&v);
        assert_eq!((ci.lo, ci.hi), (40.0, 61.0));
        assert!(ci.coverage >= 0.95 && ci.coverage < 0.97, "{}", ci.coverage);
    }

    #[test]
    fn five_pairs_give_no_95_percent_interval_and_six_do() {
        let five = median_interval(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!((five.lo, five.hi), (1.0, 5.0));
        assert!((five.coverage - 0.9375).abs() < 1e-12);
        let six = median_interval(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!((six.coverage - (1.0 - 2.0 / 64.0)).abs() < 1e-12);
        assert_eq!(MIN_PAIRS_FOR_95, 6);
    }

    #[test]
    fn the_stopping_rule_waits_for_the_minimum_then_for_a_narrow_interval_then_the_budget() {
        let rule = StopRule {
            min_pairs: 6,
            max_pairs: 10,
            tolerance: 0.05,
        };
        let tight = [1.0, 1.01, 0.99, 1.02, 0.98, 1.0];
        assert!(!rule.done(&tight[..5]), "below the minimum");
        assert!(rule.done(&tight), "interval [0.98, 1.02] is within ±5 %");
        let wide = [1.0, 1.2, 0.8, 1.1, 0.9, 1.0];
        assert!(!rule.done(&wide), "interval [0.8, 1.2] is not");
        let spent: Vec<f64> = wide.iter().chain(&wide[..4]).copied().collect();
        assert!(rule.done(&spent), "ten pairs: the budget is spent");
    }

    #[test]
    fn a_verdict_is_given_only_when_the_interval_is_on_one_side_of_the_target() {
        let ci = |lo, hi| Interval {
            lo,
            hi,
            coverage: 0.97,
        };
        assert_eq!(verdict(&ci(1.00, 1.04), Target::AtMost(1.05)), Verdict::Met);
        assert_eq!(verdict(&ci(1.06, 1.10), Target::AtMost(1.05)), Verdict::Missed);
        assert_eq!(
            verdict(&ci(1.03, 1.07), Target::AtMost(1.05)),
            Verdict::Inconclusive
        );
        assert_eq!(verdict(&ci(1.95, 2.10), Target::AtLeast(1.9)), Verdict::Met);
        assert_eq!(verdict(&ci(1.60, 1.80), Target::AtLeast(1.9)), Verdict::Missed);
        assert_eq!(
            verdict(&ci(1.80, 2.00), Target::AtLeast(1.9)),
            Verdict::Inconclusive
        );
        let small = Interval {
            lo: 1.0,
            hi: 1.01,
            coverage: 0.9375,
        };
        assert_eq!(
            verdict(&small, Target::AtMost(1.05)),
            Verdict::Inconclusive,
            "too few pairs"
        );
    }

    #[test]
    fn pairs_alternate_their_order_and_stop_when_the_interval_is_narrow() {
        let rule = StopRule {
            min_pairs: 6,
            max_pairs: 50,
            tolerance: 0.05,
        };
        let order = std::cell::RefCell::new(String::new());
        let r = measure_pairs(
            &rule,
            Some(Target::AtMost(1.5)),
            |_| {
                order.borrow_mut().push('a');
                Ok(2.0)
            },
            |_| {
                order.borrow_mut().push('b');
                Ok(1.0)
            },
        )
        .unwrap();
        assert_eq!(r.pairs, 6);
        assert_eq!(order.borrow().as_str(), "abbaabbaabba");
        assert_eq!(r.median, 2.0);
        assert_eq!(r.verdict, Some(Verdict::Missed));
        assert!(r.converged);
    }

    #[test]
    fn steal_is_the_eighth_counter_over_the_sum_of_the_first_eight() {
        let a = CpuTicks::parse("cpu  100 0 50 800 10 0 0 40 7 0\ncpu0 1 2 3\n").unwrap();
        let b = CpuTicks::parse("cpu  200 0 100 1600 20 0 0 80 9 0\n").unwrap();
        assert_eq!(
            a,
            CpuTicks {
                total: 1000,
                steal: 40
            }
        );
        assert_eq!(a.steal_fraction(&b), Some(0.04));
        assert_eq!(b.steal_fraction(&a), None, "counters never go back");
    }
}
