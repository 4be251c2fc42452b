//! Everything written from finished runs: metrics and traces, tables and README, figures, the paper's claims.

pub mod bootstrap;
pub mod calibration;
pub mod claim_core;
pub mod claims;
pub mod claims_hierarchy;
pub mod claims_single;
pub mod claims_tuned;
pub mod comparisons;
pub mod convergence;
pub mod evaluate;
pub mod fidelity;
pub mod figures;
pub mod front_figure;
pub mod fronts;
pub mod headroom;
pub mod headroom_sensitivity;
pub mod headroom_study;
pub mod html;
pub mod multiverse;
pub mod output;
pub mod summary;
pub mod tables;
pub mod ticks;
pub mod write;

/// The median of `values` sorted ascending (NaN for none).
pub fn median_of_sorted(values: &[f64]) -> f64 {
    match values.len() {
        0 => f64::NAN,
        m if m % 2 == 1 => values[m / 2],
        m => 0.5 * (values[m / 2 - 1] + values[m / 2]),
    }
}
