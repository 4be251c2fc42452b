//! Axis tick labels of the figures.

/// A tick formatter for an axis from `lo` to `hi` with about ten ticks: enough digits that neighbouring ticks
/// differ (never two equal labels, never "-0"), scientific notation when the values are very small or large.
pub fn tick_format(lo: f64, hi: f64) -> impl Fn(f64) -> String {
    let span = (hi - lo).abs();
    let step = if span > 0.0 && span.is_finite() {
        span / 10.0
    } else {
        1.0
    };
    let magnitude = lo.abs().max(hi.abs());
    // digits after the point that resolve a tenth of the span, one more for the 2/5 steps ticks take
    let decimals = (-(step.log10().floor()) + 1.0).clamp(0.0, 12.0) as usize;
    let scientific = magnitude > 0.0 && !(1e-3..1e5).contains(&magnitude);
    let significant = ((magnitude / step).log10().ceil().max(0.0) as usize + 1).min(12);
    move |v: f64| {
        // a tick at zero up to rounding
        let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
        if scientific {
            format!("{v:.*e}", significant.saturating_sub(1))
        } else {
            format!("{v:.decimals$}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tick_format;

    /// Ticks as plotters places them: 1, 2 or 5 × 10^k steps over the range.
    fn ticks(lo: f64, hi: f64) -> Vec<f64> {
        let raw = (hi - lo) / 10.0;
        let p = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * p)
            .find(|s| *s >= raw)
            .unwrap();
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }

    #[test]
    fn neighbouring_ticks_never_share_a_label_and_zero_is_never_negative() {
        for (lo, hi) in [
            (5.5e-5, 6.5e-5),
            (-0.04, 0.04),
            (2.3321, 2.3365),
            (0.0, 15.0),
            (-1e-9, 1e-9),
            (1e6, 1.0001e6),
            (3.12, 3.13),
        ] {
            let f = tick_format(lo, hi);
            let labels: Vec<String> = ticks(lo, hi).into_iter().map(&f).collect();
            assert!(labels.len() >= 2, "{lo}..{hi}: {labels:?}");
            for w in labels.windows(2) {
                assert_ne!(w[0], w[1], "{lo}..{hi}: {labels:?}");
            }
            for l in &labels {
                let value: f64 = l.parse().unwrap();
                assert!(
                    !(value == 0.0 && l.starts_with('-')),
                    "{lo}..{hi}: {labels:?}"
                );
            }
        }
    }
}
