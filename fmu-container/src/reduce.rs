//! The outputs that reduce over every inner step: the run's claims so far, computed as the
//! study's metrics compute them (|n/d| of each pair; v outside (lo, hi), NaN included), so
//! that at the end of a run they equal the run's metrics.

use serde::{Deserialize, Serialize};

use crate::spec::OutputKind;

/// Columns of the inner master's row a reduction reads.
#[derive(Clone, Debug)]
pub(crate) enum Plan {
    MaxAbsRatio(Vec<(usize, usize)>),
    CountOutside(Vec<(usize, usize, usize)>),
}

/// A non-finite ratio counts as the largest finite one: an output stays finite (the export
/// layer refuses non-finite outputs), and the claim |n/d| < 1 fails as it should.
const NOT_FINITE: f64 = f64::MAX;

impl Plan {
    /// The plan of `kind` with `col` giving each inner variable's column; `None` for an
    /// output that is not a reduction.
    pub(crate) fn new(kind: &OutputKind, col: &impl Fn(&str) -> usize) -> Option<Plan> {
        match kind {
            OutputKind::MaxAbsRatio(p) => Some(Plan::MaxAbsRatio(
                p.iter().map(|[n, d]| (col(n), col(d))).collect(),
            )),
            OutputKind::CountOutside(t) => Some(Plan::CountOutside(
                t.iter().map(|[v, lo, hi]| (col(v), col(lo), col(hi))).collect(),
            )),
            OutputKind::Source(_) | OutputKind::Ratio(_) => None,
        }
    }

    /// `acc` updated with the point `row`.
    #[inline]
    pub(crate) fn fold(&self, acc: f64, row: &[f64]) -> f64 {
        match self {
            Plan::MaxAbsRatio(pairs) => pairs.iter().fold(acc, |m, &(n, d)| {
                let r = (row[n] / row[d]).abs();
                m.max(if r.is_finite() { r } else { NOT_FINITE })
            }),
            Plan::CountOutside(triples) => {
                let outside = triples
                    .iter()
                    .filter(|&&(v, lo, hi)| {
                        let (e, lo, hi) = (row[v], row[lo], row[hi]);
                        // negated so that NaN counts
                        !(lo < e && e < hi)
                    })
                    .count();
                acc + outside as f64
            }
        }
    }
}

/// The reductions' values so far (part of the container's FMU state).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Acc(pub(crate) Vec<f64>);

impl Acc {
    pub(crate) fn observe(&mut self, plans: &[Plan], row: &[f64]) {
        for (a, p) in self.0.iter_mut().zip(plans) {
            *a = p.fold(*a, row);
        }
    }
}
