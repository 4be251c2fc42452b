//! How much of what slowing down can buy each clock method captures: at a method's cycle time T_m,
//! `headroom_captured = (J_const(T_m) − J_m) / (J_const(T_m) − J_oracle(T_m))`, with J the oracle's objective
//! (the mean of H over σ unless the oracle says otherwise), J_const the front of the constant slowdowns
//! (`constant` and its sweep, `constant_matched`, and `ns` as c = 1) and J_oracle the oracle's front (its
//! budget points, and `ns` at the nominal time, the only schedule that fast), both interpolated linearly in T.
//! 1 means the method is as good as the best schedule found, 0 no better than a constant slowdown; the oracle
//! is an upper bound found by a local search, so values above 1 say that the search fell short there.

use crate::methods::table::Family;
use crate::run::CaseResult;
use serde::Serialize;
use std::fmt::Write;

/// One clock method's headroom at its own cycle time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Headroom {
    pub method: String,
    /// its cycle time [s]
    pub cycle_time: f64,
    /// its objective and both fronts' at its cycle time
    pub objective: f64,
    pub constant: f64,
    pub oracle: f64,
    /// (J_const − J_m) / (J_const − J_oracle); NaN outside a front or without headroom
    pub headroom_captured: f64,
}

/// (cycle time, objective) of `cases`, sorted by cycle time, duplicates and non-finite points dropped.
fn front(cases: &[&CaseResult], metric: &str) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| (c.metric("cycle_time"), c.metric(metric)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    pts
}

/// Linear interpolation on a front; NaN outside it.
fn at(front: &[(f64, f64)], t: f64) -> f64 {
    if front.len() < 2 || t < front[0].0 || t > front[front.len() - 1].0 {
        return f64::NAN;
    }
    let i = front.partition_point(|p| p.0 < t).clamp(1, front.len() - 1);
    let (a, b) = (front[i - 1], front[i]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

/// The headroom of every clock method of one experiment's own cases (no variants, no scenarios); empty
/// without oracle cases.
pub fn evaluate(cases: &[&CaseResult]) -> Vec<Headroom> {
    let own: Vec<&CaseResult> = cases
        .iter()
        .copied()
        .filter(|c| !c.is_variant() && c.key.scenario.is_none())
        .collect();
    let oracle: Vec<&CaseResult> = own
        .iter()
        .copied()
        .filter(|c| c.key.method == "oracle")
        .collect();
    let Some(first) = oracle.first() else {
        return Vec::new();
    };
    let metric = first
        .params
        .get("objective")
        .and_then(|v| v.as_str())
        .unwrap_or("h_mean_sigma")
        .to_string();
    let ns: Vec<&CaseResult> = own
        .iter()
        .copied()
        .filter(|c| c.key.method == "ns")
        .collect();
    let constant: Vec<&CaseResult> = own
        .iter()
        .copied()
        .filter(|c| c.key.method == "constant" || c.key.method == "constant_matched")
        .chain(ns.iter().copied())
        .collect();
    let oracle_front = front(
        &oracle.iter().copied().chain(ns).collect::<Vec<_>>(),
        &metric,
    );
    let constant_front = front(&constant, &metric);
    own.iter()
        .filter(|c| {
            c.is_base()
                && c.method.family == Family::Clock
                && !["constant", "constant_matched", "oracle"].contains(&c.key.method.as_str())
        })
        .map(|c| {
            let t = c.metric("cycle_time");
            let (jm, jc, jo) = (
                c.metric(&metric),
                at(&constant_front, t),
                at(&oracle_front, t),
            );
            let room = jc - jo;
            Headroom {
                method: c.key.method.clone(),
                cycle_time: t,
                objective: jm,
                constant: jc,
                oracle: jo,
                headroom_captured: if room > 0.0 {
                    (jc - jm) / room
                } else {
                    f64::NAN
                },
            }
        })
        .collect()
}

/// The markdown table of one experiment's headroom.
pub fn markdown(rows: &[Headroom]) -> String {
    let mut s = String::from(
        "| method | cycle time [s] | J [objective units] | constant front at that time | oracle front at that time | headroom captured |\n|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| `{}` | {:.2} | {:.4} | {:.4} | {:.4} | {} |",
            r.method,
            r.cycle_time,
            r.objective,
            r.constant,
            r.oracle,
            if r.headroom_captured.is_finite() {
                format!("{:.0} %", 100.0 * r.headroom_captured)
            } else if r.constant.is_finite() && r.oracle.is_finite() {
                "no headroom at this time".into()
            } else {
                "outside the fronts".into()
            }
        );
    }
    s
}
