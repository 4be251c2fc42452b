//! A study's headroom: each clock method's `headroom_captured` (`super::headroom`) per scenario, summarised over
//! the scenarios with a percentile-bootstrap interval, beside the same share against the constant while moving,
//! the distance to the floor, the share under each alternative of the oracle's search and how many scenarios'
//! oracles converged in their refinement.

use super::headroom::{of_geometry, share_cell};
use crate::run::CaseResult;
use serde::Serialize;
use std::fmt::Write;

/// A method's headroom over the scenarios of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeadroomSummary {
    pub method: String,
    /// scenarios where both fronts cover the method's cycle time and there is headroom
    pub n: usize,
    pub mean: f64,
    /// percentile bootstrap of the mean over the scenarios, 95 %
    pub ci95: [f64; 2],
    pub median: f64,
    /// the same against the constant applied only while moving (n 0 and NaN without such cases)
    pub moving: ShareSummary,
    /// J_m − J_floor over the scenarios with a floor [objective units] (n 0 without `floor` cases)
    pub gap_to_floor: ShareSummary,
    /// (J_ns − J_m) / (J_ns − J_floor) over the same scenarios
    pub floor_gap_closed: ShareSummary,
    /// the share's mean over the scenarios under each alternative of the oracle's search (knots,
    /// evaluations, start; n 0 where not measured)
    pub sensitivity: [ShareSummary; 3],
    /// of the `n` scenarios, those whose oracle converged in its refinement and those where that is measured
    pub converged: [usize; 2],
}

/// A share over scenarios: how many, the mean with its 95 % bootstrap interval, the median.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShareSummary {
    pub n: usize,
    pub mean: f64,
    pub ci95: [f64; 2],
    pub median: f64,
}

impl ShareSummary {
    /// No values: n 0, everything NaN.
    pub fn empty() -> Self {
        Self {
            n: 0,
            mean: f64::NAN,
            ci95: [f64::NAN; 2],
            median: f64::NAN,
        }
    }
}

/// Mean (bootstrap interval) and median of `v`.
fn summarise(v: &[f64]) -> ShareSummary {
    let mut stream = crate::study::scenarios::Stream::new(super::bootstrap::BOOTSTRAP_SEED, 0);
    let (mean, ci95) = if v.is_empty() {
        (f64::NAN, [f64::NAN; 2])
    } else {
        super::bootstrap::bootstrap_mean(v, &mut stream)
    };
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    ShareSummary {
        n: v.len(),
        mean,
        ci95,
        median: super::median_of_sorted(&sorted),
    }
}

/// The headroom of every clock method per scenario of a study, summarised over the scenarios; empty without
/// oracle cases.
pub fn evaluate_study(cases: &[&CaseResult]) -> Vec<HeadroomSummary> {
    let mut scenarios: Vec<usize> = cases
        .iter()
        .filter(|c| !c.is_variant())
        .filter_map(|c| c.key.scenario)
        .collect();
    scenarios.sort();
    scenarios.dedup();
    let mut per: std::collections::BTreeMap<String, [Vec<f64>; 8]> = Default::default();
    for k in scenarios {
        let group: Vec<&CaseResult> = cases
            .iter()
            .copied()
            .filter(|c| !c.is_variant() && c.key.scenario == Some(k))
            .collect();
        for h in of_geometry(&group) {
            let lists = per.entry(h.method.clone()).or_default();
            let [knots, evaluations, start] = h.sensitivity.values();
            let values = [
                h.headroom_captured,
                h.headroom_captured_moving,
                h.gap_to_floor,
                h.floor_gap_closed,
                knots,
                evaluations,
                start,
                if h.headroom_captured.is_finite() {
                    h.oracle_converged
                } else {
                    f64::NAN
                },
            ];
            for (list, v) in lists.iter_mut().zip(values) {
                if v.is_finite() {
                    list.push(v);
                }
            }
        }
    }
    per.into_iter()
        .map(
            |(method, [v, w, gap, closed, knots, evaluations, start, converged])| {
                let s = summarise(&v);
                HeadroomSummary {
                    method,
                    n: s.n,
                    mean: s.mean,
                    ci95: s.ci95,
                    median: s.median,
                    moving: summarise(&w),
                    gap_to_floor: summarise(&gap),
                    floor_gap_closed: summarise(&closed),
                    sensitivity: [
                        summarise(&knots),
                        summarise(&evaluations),
                        summarise(&start),
                    ],
                    converged: [
                        converged.iter().filter(|&&c| c == 1.0).count(),
                        converged.len(),
                    ],
                }
            },
        )
        .collect()
}

/// The markdown table of a study's headroom.
pub fn study_markdown(rows: &[HeadroomSummary]) -> String {
    let mut s = String::from(
        "| method | scenarios | mean headroom captured (95 % interval) | median | mean with the oracle at coarse knots; half its evaluations; its worst start | against the constant while moving: mean (95 % interval), median, n | J − floor: mean (95 % interval), n | share of the null space's distance to the floor closed: mean (95 % interval) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = &r.moving;
        let moving = if m.n > 0 {
            format!(
                "{:.0} % [{:.0}, {:.0} %], {:.0} %, {}",
                100.0 * m.mean,
                100.0 * m.ci95[0],
                100.0 * m.ci95[1],
                100.0 * m.median,
                m.n
            )
        } else {
            "–".into()
        };
        let (g, c) = (&r.gap_to_floor, &r.floor_gap_closed);
        let (gap, closed) = if g.n > 0 {
            (
                format!(
                    "{:.4} [{:.4}, {:.4}], {}",
                    g.mean, g.ci95[0], g.ci95[1], g.n
                ),
                format!(
                    "{:.0} % [{:.0}, {:.0} %]",
                    100.0 * c.mean,
                    100.0 * c.ci95[0],
                    100.0 * c.ci95[1]
                ),
            )
        } else {
            ("–".into(), "–".into())
        };
        let scenarios = match r.converged {
            [_, 0] => r.n.to_string(),
            [k, m] => format!("{} (oracle converged on {k} of {m})", r.n),
        };
        let _ = writeln!(
            s,
            "| `{}` | {scenarios} | {:.0} % [{:.0}, {:.0} %] | {:.0} % | {} | {moving} | {gap} | {closed} |",
            r.method,
            100.0 * r.mean,
            100.0 * r.ci95[0],
            100.0 * r.ci95[1],
            100.0 * r.median,
            sensitivity_with_n(&r.sensitivity, r.n),
        );
    }
    s
}

/// The three sensitivity means, each followed by its own n where it differs from the share's (the start's is
/// measured only where more than one start found a feasible schedule).
fn sensitivity_with_n(sensitivity: &[ShareSummary; 3], n: usize) -> String {
    sensitivity
        .each_ref()
        .map(|s| {
            let cell = share_cell(s.mean);
            if s.n > 0 && s.n != n {
                format!("{cell} (n = {})", s.n)
            } else {
                cell
            }
        })
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensitivity_over_fewer_scenarios_names_its_n() {
        let share = |n, mean| ShareSummary {
            n,
            mean,
            ci95: [mean; 2],
            median: mean,
        };
        let s = [share(10, 0.5), share(10, 0.49), share(7, 0.65)];
        assert_eq!(sensitivity_with_n(&s, 10), "50 %; 49 %; 65 % (n = 7)");
        let unmeasured = [share(10, 0.5), ShareSummary::empty(), ShareSummary::empty()];
        assert_eq!(sensitivity_with_n(&unmeasured, 10), "50 %; –; –");
    }
}
