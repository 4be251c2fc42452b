//! The percentile bootstrap of a mean, seeded: the intervals of the paired comparisons and of the headroom.

use crate::study::scenarios::Stream;

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 2000;
/// Seed of the bootstrap streams (one stream per pair and metric).
pub const BOOTSTRAP_SEED: u64 = 20_261_215;

/// Mean and percentile-bootstrap 95 % interval of the mean of `d`.
pub fn bootstrap_mean(d: &[f64], stream: &mut Stream) -> (f64, [f64; 2]) {
    let n = d.len();
    let mean = d.iter().sum::<f64>() / n as f64;
    let mut means: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            (0..n)
                .map(|_| d[(stream.next_u64() % n as u64) as usize])
                .sum::<f64>()
                / n as f64
        })
        .collect();
    means.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| means[((RESAMPLES - 1) as f64 * p).round() as usize];
    (mean, [at(0.025), at(0.975)])
}
