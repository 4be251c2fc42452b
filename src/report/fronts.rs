//! Trade-off fronts of a gain sweep: points (cycle time, value), their lower envelope, and the comparison of
//! two fronts at equal cycle time.
//!
//! A sweep's points joined as they are can rise with cycle time (more time, a worse gap: a gain past its
//! best). A law at its best is its **lower envelope**: the points no other point beats with less or equal time
//! (the Pareto-optimal ones, each below every point of shorter cycle time), joined linearly, so the envelope
//! falls with cycle time. Claim (3) compares envelopes.

use crate::run::CaseResult;

/// A sweep's points (cycle time, `metric`) sorted by cycle time, non-finite points and repeated times dropped.
pub fn front(cases: &[&CaseResult], metric: &str) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| (c.metric("cycle_time"), c.metric(metric)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    pts
}

/// The linear interpolant of a front at `t` (extrapolated beyond its ends).
pub fn interpolate(front: &[(f64, f64)], t: f64) -> f64 {
    let i = front.partition_point(|p| p.0 < t).clamp(1, front.len() - 1);
    let (a, b) = (front[i - 1], front[i]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

/// Fraction of the cycle times both fronts cover at which `a`'s value is below `b`'s plus `tolerance` (101 grid
/// points), and the overlap; None if they do not overlap.
pub fn lower_fraction(
    a: &[(f64, f64)],
    b: &[(f64, f64)],
    tolerance: f64,
) -> Option<(f64, f64, f64)> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let lo = a[0].0.max(b[0].0);
    let hi = a[a.len() - 1].0.min(b[b.len() - 1].0);
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return None;
    }
    let n = 101;
    let below = (0..n)
        .filter(|i| {
            let t = lo + (hi - lo) * (*i as f64) / (n - 1) as f64;
            interpolate(a, t) < interpolate(b, t) + tolerance
        })
        .count();
    Some((below as f64 / n as f64, lo, hi))
}

/// The lower envelope of a front sorted by cycle time: the points below every point of shorter cycle time.
pub fn lower_envelope(front: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut best = f64::INFINITY;
    front
        .iter()
        .copied()
        .filter(|p| {
            let keep = p.1 < best;
            best = best.min(p.1);
            keep
        })
        .collect()
}

/// How many points of a front lie above its lower envelope (0: the front falls with cycle time throughout).
pub fn rising_points(front: &[(f64, f64)]) -> usize {
    front.len() - lower_envelope(front).len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_time_comparison_interpolates_both_fronts_over_their_overlap() {
        // a: gap 1/t, b: gap 1/t + 0.01 on [8, 12] and − 0.01 on (12, 16]: a is lower on the first half only
        let a: Vec<(f64, f64)> = (6..=16).map(|t| (t as f64, 1.0 / t as f64)).collect();
        let b: Vec<(f64, f64)> = (8..=18)
            .map(|t| {
                (
                    t as f64,
                    1.0 / t as f64 + if t <= 12 { 0.01 } else { -0.01 },
                )
            })
            .collect();
        let (f, lo, hi) = lower_fraction(&a, &b, 0.0).unwrap();
        assert_eq!((lo, hi), (8.0, 16.0));
        assert!((0.45..0.6).contains(&f), "{f}");
        assert_eq!(
            lower_fraction(&a, &a[..1], 0.0),
            None,
            "one point is no front"
        );
        assert_eq!(lower_fraction(&a[..3], &b, 0.0), None, "no overlap");
        assert!((interpolate(&a, 6.5) - 0.5 * (1.0 / 6.0 + 1.0 / 7.0)).abs() < 1e-15);
    }

    #[test]
    fn the_envelope_drops_points_beaten_by_a_faster_one_and_tolerance_counts() {
        let f = [
            (6.0, 0.09),
            (7.0, 0.05),
            (8.0, 0.06),
            (9.0, 0.04),
            (10.0, 0.045),
        ];
        assert_eq!(
            lower_envelope(&f),
            vec![(6.0, 0.09), (7.0, 0.05), (9.0, 0.04)]
        );
        assert_eq!(rising_points(&f), 2);
        // a front just above another: never lower, always within a tolerance larger than the offset
        let a: Vec<(f64, f64)> = f.iter().map(|p| (p.0, p.1 + 0.001)).collect();
        assert_eq!(lower_fraction(&a, &f, 0.0).unwrap().0, 0.0);
        assert_eq!(lower_fraction(&a, &f, 0.002).unwrap().0, 1.0);
    }
}
