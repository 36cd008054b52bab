//! When two instants are the same: one tolerance for every comparison of simulation times
//! (the importer's time grid and checks, the exporter's communication points, the network
//! FMU's fault windows and leader branches, the study's plots and campaign windows).

/// Relative tolerance of time comparisons: `a` and `b` are the same instant when
/// `|a - b| <= TOLERANCE · max(1, |a|, |b|)`.
///
/// Why 1e-9: times are computed as t_k = t0 + k·h, whose rounding error after 10⁹ steps of
/// any h is still below 1e-9 relative (2⁻⁵² ≈ 2.2e-16 per operation), while no step,
/// record interval or fault window a user writes is within 1e-9 of another one relative to
/// the time itself. It is also the tolerance fmpy and the FMI standard's examples use for
/// "the stop time is a multiple of the step".
pub const TOLERANCE: f64 = 1e-9;

/// `a` and `b` are the same instant (see [`TOLERANCE`]).
pub fn same_instant(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOLERANCE * a.abs().max(b.abs()).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::same_instant;

    #[test]
    fn the_thousandth_step_of_a_millisecond_is_one_second() {
        let t: f64 = (0..1000).map(|_| 1e-3).sum();
        assert_ne!(t, 1.0);
        assert!(same_instant(t, 1.0));
        assert!(!same_instant(1.0, 1.0 + 1e-6));
        assert!(same_instant(1e6, 1e6 + 1e-4));
        assert!(!same_instant(0.0, 2e-9));
    }
}
