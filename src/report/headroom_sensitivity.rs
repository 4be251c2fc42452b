//! How much a headroom share hangs on the oracle's search, beside its interval over tasks: the share recomputed
//! with each oracle case's value as its search would have left it
//! - **knots**: at the coarse level (before any refinement of the knots; NaN without refinement),
//! - **evaluations**: with every search (each start, each level) cut to the first half of its evaluations,
//! - **start**: moved up by the spread of its starts' best values (NaN with one start that found a feasible
//!   schedule).
//!
//! Each alternative value is at or above the oracle's best, so each alternative share is at or above the
//! reported one; a share that moves little under all three does not hang on where the search stopped.

use crate::run::block_search::feasible as is_feasible;
use crate::run::CaseResult;
use serde::Serialize;

/// A share under the three alternatives (see the module doc); NaN where not measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OracleSensitivity {
    pub knots: f64,
    pub evaluations: f64,
    pub start: f64,
}

impl OracleSensitivity {
    pub fn unmeasured() -> Self {
        Self {
            knots: f64::NAN,
            evaluations: f64::NAN,
            start: f64::NAN,
        }
    }

    pub fn values(&self) -> [f64; 3] {
        [self.knots, self.evaluations, self.start]
    }
}

/// An oracle case's objective under each alternative: [knots, evaluations, start] (NaN where not measured).
pub fn alternatives(c: &CaseResult, metric: &str) -> [f64; 3] {
    let Some(o) = c.oracle.as_ref() else {
        return [f64::NAN; 3];
    };
    // an infeasible schedule's objective is no value to compare
    let feasible = |v: f64| if is_feasible(v) { v } else { f64::NAN };
    let best = c.metric(metric);
    let knots = if o.levels.len() > 1 {
        o.levels[0].best_value
    } else {
        f64::NAN
    };
    // every search cut to the first half of its evaluations (one search when they are not recorded)
    let lengths = if o.searches.iter().sum::<usize>() == o.history.len() {
        o.searches.clone()
    } else {
        vec![o.history.len()]
    };
    let mut evaluations = f64::NAN;
    let mut from = 0;
    for n in lengths {
        let half = &o.history[from..from + n / 2];
        evaluations = half.iter().copied().fold(evaluations, f64::min);
        from += n;
    }
    let found: Vec<f64> = o
        .start_bests
        .iter()
        .copied()
        .filter(|v| is_feasible(*v))
        .collect();
    let start = if found.len() > 1 {
        let (lo, hi) = found
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        best + (hi - lo)
    } else {
        f64::NAN
    };
    [knots, evaluations, start].map(feasible)
}

/// The oracle's front under alternative `k` (0 knots, 1 evaluations, 2 start): its cases' alternative values
/// and `ns` at the nominal time, sorted by cycle time; empty when an oracle case did not measure it.
pub fn front(
    oracle: &[&CaseResult],
    ns: &[&CaseResult],
    metric: &str,
    k: usize,
) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    for c in oracle {
        let v = alternatives(c, metric)[k];
        if !v.is_finite() {
            return Vec::new();
        }
        pts.push((c.metric("cycle_time"), v));
    }
    pts.extend(
        ns.iter()
            .map(|c| (c.metric("cycle_time"), c.metric(metric)))
            .filter(|p| p.0.is_finite() && p.1.is_finite()),
    );
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    pts
}

// tested in `super::headroom` (its case builder)
