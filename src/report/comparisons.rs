//! Paired comparisons over a scenario study: for every pair of methods (a, b) and each headline metric, the
//! per-scenario differences d_k = a_k − b_k, their mean, a 95 % confidence interval of the mean by the paired
//! percentile bootstrap (fixed seed, [`RESAMPLES`] resamples of the scenarios), the win rate (fraction of scenarios
//! with d_k < 0: lower is better for every headline metric) and n. Only scenarios where both runs have a finite
//! value count. A study of one path pairs its single runs (n = 1); below [`MIN_INTERVAL_N`] pairs no interval is
//! given (`ci95` is NaN, `null` in JSON): a bootstrap of so few differences says nothing.

use super::headroom_study::HeadroomSummary;
use crate::run::CaseResult;
use crate::study::scenarios::Stream;
use serde::Serialize;
use std::collections::BTreeMap;

/// Fewest paired differences for which an interval is computed.
pub const MIN_INTERVAL_N: usize = 5;

pub use super::bootstrap::{bootstrap_mean, BOOTSTRAP_SEED, RESAMPLES};
/// The metrics compared: mean m_u over σ, gap to H_d, cycle time, path deviation.
pub const HEADLINE: [&str; 4] = [
    "h_mean_sigma",
    "hd_gap_mean_sigma",
    "cycle_time",
    "path_dev_max",
];

/// The plain name and unit of a compared metric, as tables and figures show it.
pub fn plain_name(metric: &str) -> &'static str {
    match metric {
        "h_mean_sigma" => "mean reflected mass over σ [kg]",
        "hd_gap_mean_sigma" => "mean gap to H_d over σ [kg]",
        "cycle_time" => "cycle time [s]",
        "path_dev_max" => "largest path deviation [m]",
        _ => "",
    }
}

/// The label a method has in the figures (`TS_Hd`, `NS`, …; `… at equal time` for an equal-time pair); the name
/// itself for a method outside the built-in table.
pub fn method_label(name: &str) -> String {
    let (base, equal) = match name.strip_suffix("@equal_time") {
        Some(b) => (b, true),
        None => (name, false),
    };
    let table = crate::methods::table::builtin();
    let label = table
        .get(base)
        .map(|m| m.label.to_string())
        .unwrap_or_else(|| base.to_string());
    if equal {
        format!("{label} at equal time")
    } else {
        label
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pair {
    pub a: String,
    pub b: String,
    pub metric: String,
    pub mean_diff: f64,
    pub ci95: [f64; 2],
    pub win_rate: f64,
    pub n: usize,
}

impl Pair {
    /// The pair of the paired differences `d` = a − b (non-empty), bootstrapped on its own stream.
    fn of_differences(a: String, b: &str, metric: &str, d: &[f64], stream_id: u64) -> Self {
        let (mean, ci) = if d.len() >= MIN_INTERVAL_N {
            bootstrap_mean(d, &mut Stream::new(BOOTSTRAP_SEED, stream_id))
        } else {
            (d.iter().sum::<f64>() / d.len() as f64, [f64::NAN; 2])
        };
        Pair {
            a,
            b: b.to_string(),
            metric: metric.into(),
            mean_diff: mean,
            ci95: ci,
            win_rate: d.iter().filter(|x| **x < 0.0).count() as f64 / d.len() as f64,
            n: d.len(),
        }
    }
}

/// Every pair of the methods of one study, paired by scenario (a study of one path: its single runs; methods in
/// run order; sweep points left out).
pub fn compare(cases: &[&CaseResult]) -> Vec<Pair> {
    let runs: Vec<&CaseResult> = cases
        .iter()
        .copied()
        .filter(|c| c.key.sweep.is_empty())
        .collect();
    let mut methods: Vec<&str> = Vec::new();
    for c in &runs {
        if !methods.contains(&c.key.method.as_str()) {
            methods.push(&c.key.method);
        }
    }
    let by: BTreeMap<(&str, Option<usize>), &CaseResult> = runs
        .iter()
        .map(|c| ((c.key.method.as_str(), c.key.scenario), *c))
        .collect();
    let scenarios: Vec<Option<usize>> = {
        let mut v: Vec<Option<usize>> = runs.iter().map(|c| c.key.scenario).collect();
        v.sort();
        v.dedup();
        v
    };
    let mut out = Vec::new();
    let mut stream_id = 0u64;
    for (i, a) in methods.iter().enumerate() {
        for b in &methods[i + 1..] {
            for metric in HEADLINE {
                stream_id += 1;
                let d: Vec<f64> = scenarios
                    .iter()
                    .filter_map(|k| {
                        let (x, y) = (by.get(&(*a, *k))?, by.get(&(*b, *k))?);
                        let diff = x.metric(metric) - y.metric(metric);
                        diff.is_finite().then_some(diff)
                    })
                    .collect();
                if d.is_empty() {
                    continue;
                }
                out.push(Pair::of_differences(
                    a.to_string(),
                    b,
                    metric,
                    &d,
                    stream_id,
                ));
            }
        }
    }
    out
}

/// Linear interpolation on a front sorted by cycle time; None outside it (no extrapolation).
fn on_front(front: &[(f64, f64)], t: f64) -> Option<f64> {
    if front.len() < 2 || t < front[0].0 || t > front[front.len() - 1].0 {
        return None;
    }
    let i = front.partition_point(|p| p.0 < t).clamp(1, front.len() - 1);
    let (a, b) = (front[i - 1], front[i]);
    Some(if b.0 == a.0 {
        a.1
    } else {
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    })
}

/// Equal-cost comparisons: for every method F with a gain sweep in the study, per scenario its front (cycle
/// time → metric over its base run and sweep points) is interpolated at each other method's cycle time, and
/// d_k = F(T_b,k) − b_k; pairs are named `F@equal_time`. Scenarios where T_b,k lies outside F's front are left
/// out (no extrapolation), so n says how many tasks the front covers.
pub fn compare_equal_time(cases: &[&CaseResult]) -> Vec<Pair> {
    let in_study: Vec<&CaseResult> = cases.to_vec();
    let mut swept: Vec<&str> = Vec::new();
    let mut others: Vec<&str> = Vec::new();
    for c in &in_study {
        let m = c.key.method.as_str();
        if !c.key.sweep.is_empty() && !swept.contains(&m) {
            swept.push(m);
        }
        if c.key.sweep.is_empty() && !others.contains(&m) {
            others.push(m);
        }
    }
    let scenarios: Vec<Option<usize>> = {
        let mut v: Vec<Option<usize>> = in_study.iter().map(|c| c.key.scenario).collect();
        v.sort();
        v.dedup();
        v
    };
    let mut out = Vec::new();
    let mut stream_id = 1u64 << 32;
    for f in &swept {
        for b in others.iter().filter(|b| *b != f) {
            for metric in ["h_mean_sigma", "hd_gap_mean_sigma"] {
                stream_id += 1;
                let d: Vec<f64> = scenarios
                    .iter()
                    .filter_map(|k| {
                        let mut front: Vec<(f64, f64)> = in_study
                            .iter()
                            .filter(|c| c.key.method == *f && c.key.scenario == *k)
                            .map(|c| (c.metric("cycle_time"), c.metric(metric)))
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .collect();
                        front.sort_by(|x, y| x.0.total_cmp(&y.0));
                        let other = in_study.iter().find(|c| {
                            c.key.method == *b && c.key.scenario == *k && c.key.sweep.is_empty()
                        })?;
                        let at = on_front(&front, other.metric("cycle_time"))?;
                        let diff = at - other.metric(metric);
                        diff.is_finite().then_some(diff)
                    })
                    .collect();
                if d.is_empty() {
                    continue;
                }
                out.push(Pair::of_differences(
                    format!("{f}@equal_time"),
                    b,
                    metric,
                    &d,
                    stream_id,
                ));
            }
        }
    }
    out
}

/// `comparisons.json`: `{"<experiment>": {"pairs": [...], "headroom": [...]}}` (`headroom` where the study
/// has oracle cases), and `across_robots` (`rows`, and `headroom_captured`: TS_Hd's per robot) when the studies
/// cover more than one robot.
pub fn json(
    all: &BTreeMap<String, Vec<Pair>>,
    across: &[RobotRow],
    headroom: &BTreeMap<String, Vec<HeadroomSummary>>,
) -> String {
    let mut wrapped: BTreeMap<String, serde_json::Value> = all
        .iter()
        .map(|(k, v)| {
            let value = match headroom.get(k) {
                Some(h) => serde_json::json!({ "pairs": v, "headroom": h }),
                None => serde_json::json!({ "pairs": v }),
            };
            (k.clone(), value)
        })
        .collect();
    if across.iter().any(|r| r.robot != across[0].robot) {
        let per_robot = robot_headroom(across, headroom);
        let value = if per_robot.is_empty() {
            serde_json::json!({ "rows": across })
        } else {
            serde_json::json!({ "rows": across, "headroom_captured": per_robot })
        };
        wrapped.insert("across_robots".into(), value);
    }
    serde_json::to_string_pretty(&wrapped).unwrap_or_else(|_| "{}".into()) + "\n"
}

/// TS_Hd's headroom on one robot's scenario study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotHeadroom {
    pub experiment: String,
    pub robot: String,
    #[serde(flatten)]
    pub summary: HeadroomSummary,
}

/// TS_Hd's headroom summary of each study in the cross-robot rows that has one, in the rows' order.
fn robot_headroom(
    across: &[RobotRow],
    headroom: &BTreeMap<String, Vec<HeadroomSummary>>,
) -> Vec<RobotHeadroom> {
    let mut experiments: Vec<(&str, &str)> = across
        .iter()
        .map(|r| (r.experiment.as_str(), r.robot.as_str()))
        .collect();
    experiments.dedup();
    experiments
        .into_iter()
        .filter_map(|(e, robot)| {
            let h = headroom.get(e)?.iter().find(|h| h.method == "ts_hd")?;
            Some(RobotHeadroom {
                experiment: e.to_string(),
                robot: robot.to_string(),
                summary: h.clone(),
            })
        })
        .collect()
}

/// The methods TS_Hd is compared with in the cross-robot table: equal time, and each way of relaxing the task.
pub const ACROSS_ROBOTS: [&str; 4] = [
    "constant_matched",
    "qp_scaling",
    "qp_relax",
    "priority_switch",
];

/// One row of the cross-robot table: on one robot's scenario study, TS_Hd − `other` on the mean reflected mass
/// over σ (mean, 95 % interval, share of scenarios where TS_Hd is lower, n).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotRow {
    pub experiment: String,
    pub robot: String,
    pub other: String,
    pub metric: String,
    pub mean_diff: f64,
    pub ci95: [f64; 2],
    pub win_rate: f64,
    pub n: usize,
}

/// The cross-robot rows of every scenario study in `all` (`robot_of` names each study's robot), TS_Hd as a.
pub fn across_robots(
    all: &BTreeMap<String, Vec<Pair>>,
    robot_of: impl Fn(&str) -> String,
) -> Vec<RobotRow> {
    let mut rows = Vec::new();
    for (experiment, pairs) in all {
        for other in ACROSS_ROBOTS {
            let metric = "h_mean_sigma";
            let found = pairs.iter().find(|p| {
                p.metric == metric
                    && ((p.a == "ts_hd" && p.b == other) || (p.a == other && p.b == "ts_hd"))
            });
            let Some(p) = found else { continue };
            let (mean_diff, ci95, win_rate) = if p.a == "ts_hd" {
                (p.mean_diff, p.ci95, p.win_rate)
            } else {
                (-p.mean_diff, [-p.ci95[1], -p.ci95[0]], 1.0 - p.win_rate)
            };
            rows.push(RobotRow {
                experiment: experiment.clone(),
                robot: robot_of(experiment),
                other: other.to_string(),
                metric: metric.into(),
                mean_diff,
                ci95,
                win_rate,
                n: p.n,
            });
        }
    }
    rows
}

/// The cross-robot table: one row per robot, one column per compared method, and TS_Hd's headroom captured
/// (a column only when some study has the oracle).
pub fn across_markdown(
    rows: &[RobotRow],
    headroom: &BTreeMap<String, Vec<HeadroomSummary>>,
) -> String {
    let per_robot = robot_headroom(rows, headroom);
    let mut s = String::from("| robot (study) |");
    for m in ACROSS_ROBOTS {
        s.push_str(&format!(" TS_Hd − {} |", method_label(m)));
    }
    if !per_robot.is_empty() {
        s.push_str(" TS_Hd headroom captured |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(ACROSS_ROBOTS.len() + usize::from(!per_robot.is_empty())));
    s.push('\n');
    let mut experiments: Vec<&str> = rows.iter().map(|r| r.experiment.as_str()).collect();
    experiments.dedup();
    for e in experiments {
        let robot = rows
            .iter()
            .find(|r| r.experiment == e)
            .map(|r| r.robot.as_str());
        s.push_str(&format!("| {} (`{e}`) |", robot.unwrap_or("")));
        for m in ACROSS_ROBOTS {
            match rows.iter().find(|r| r.experiment == e && r.other == m) {
                Some(r) => s.push_str(&format!(
                    " {:+.4} [{:+.4}, {:+.4}] kg, {:.0} %, n = {} |",
                    r.mean_diff,
                    r.ci95[0],
                    r.ci95[1],
                    100.0 * r.win_rate,
                    r.n
                )),
                None => s.push_str(" – |"),
            }
        }
        if !per_robot.is_empty() {
            match per_robot.iter().find(|h| h.experiment == e) {
                Some(h) => s.push_str(&format!(
                    " {:.2} [{:.2}, {:.2}], n = {} |",
                    h.summary.mean, h.summary.ci95[0], h.summary.ci95[1], h.summary.n
                )),
                None => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    s
}

/// The README table of the pairs whose first method is `lead` (the main comparison).
pub fn markdown(pairs: &[Pair], lead: &str) -> String {
    let mut s = String::from(
        "| a | b | metric | mean a − b [95 % CI] | share where a is lower | n |\n|---|---|---|---|---|---|\n",
    );
    for p in pairs.iter().filter(|p| p.a == lead || p.b == lead) {
        // always show the lead method as a
        let (a, b, sign) = if p.a == lead {
            (&p.a, &p.b, 1.0)
        } else {
            (&p.b, &p.a, -1.0)
        };
        let (lo, hi) = if sign > 0.0 {
            (p.ci95[0], p.ci95[1])
        } else {
            (-p.ci95[1], -p.ci95[0])
        };
        let win = if sign > 0.0 {
            p.win_rate
        } else {
            1.0 - p.win_rate
        };
        let scale = lo.abs().max(hi.abs()).max(p.mean_diff.abs());
        let f = |x: f64| {
            if scale < 1e-2 && scale > 0.0 {
                format!("{x:+.2e}")
            } else {
                format!("{x:+.4}")
            }
        };
        let interval = if p.n >= MIN_INTERVAL_N {
            format!(" [{}, {}]", f(lo), f(hi))
        } else {
            String::new()
        };
        s.push_str(&format!(
            "| {} | {} | {} (`{}`) | {}{interval} | {:.0} % | {} |\n",
            method_label(a),
            method_label(b),
            plain_name(&p.metric),
            p.metric,
            f(sign * p.mean_diff),
            100.0 * win,
            p.n
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bootstrap_covers_the_mean_and_is_reproducible() {
        let d: Vec<f64> = (0..40).map(|k| 1.0 + ((k * 7) % 11) as f64 * 0.1).collect();
        let (m1, ci1) = bootstrap_mean(&d, &mut Stream::new(1, 2));
        let (m2, ci2) = bootstrap_mean(&d, &mut Stream::new(1, 2));
        assert_eq!((m1, ci1), (m2, ci2));
        assert!(ci1[0] < m1 && m1 < ci1[1]);
        // the interval of the mean is about ±2 standard errors
        let sd = (d.iter().map(|x| (x - m1).powi(2)).sum::<f64>() / 39.0).sqrt();
        let half = 0.5 * (ci1[1] - ci1[0]);
        let se = sd / (40f64).sqrt();
        assert!(
            (1.5 * se..2.5 * se).contains(&half),
            "half width {half}, se {se}"
        );
        // fronts interpolate inside and never extrapolate
        let front = [(1.0, 10.0), (3.0, 6.0)];
        assert_eq!(on_front(&front, 2.0), Some(8.0));
        assert_eq!(on_front(&front, 0.5), None);
        assert_eq!(on_front(&front, 3.5), None);
        // a constant difference has a zero-width interval
        assert_eq!(
            bootstrap_mean(&[0.5; 5], &mut Stream::new(3, 4)).1,
            [0.5, 0.5]
        );
    }

    #[test]
    fn the_headroom_of_each_study_goes_into_comparisons_json_and_the_robot_table() {
        let row = |experiment: &str, robot: &str| RobotRow {
            experiment: experiment.into(),
            robot: robot.into(),
            other: "constant_matched".into(),
            metric: "h_mean_sigma".into(),
            mean_diff: -0.01,
            ci95: [-0.02, -0.005],
            win_rate: 0.9,
            n: 10,
        };
        let across = [row("a_scenarios", "lwr4"), row("b_scenarios", "panda")];
        let summary = |method: &str, mean: f64| HeadroomSummary {
            method: method.into(),
            n: 10,
            mean,
            ci95: [mean - 0.1, mean + 0.1],
            median: mean,
            moving: crate::report::headroom_study::ShareSummary::empty(),
            gap_to_floor: crate::report::headroom_study::ShareSummary::empty(),
            floor_gap_closed: crate::report::headroom_study::ShareSummary::empty(),
            sensitivity: std::array::from_fn(|_| {
                crate::report::headroom_study::ShareSummary::empty()
            }),
            converged: [0, 0],
        };
        let headroom: BTreeMap<String, Vec<HeadroomSummary>> = [(
            "a_scenarios".to_string(),
            vec![summary("ts_g", 0.8), summary("ts_hd", 0.6)],
        )]
        .into();
        let all: BTreeMap<String, Vec<Pair>> = [
            ("a_scenarios".to_string(), Vec::new()),
            ("b_scenarios".to_string(), Vec::new()),
        ]
        .into();
        let v: serde_json::Value = serde_json::from_str(&json(&all, &across, &headroom)).unwrap();
        assert_eq!(v["a_scenarios"]["headroom"][1]["method"], "ts_hd");
        assert!(
            v["b_scenarios"].get("headroom").is_none(),
            "no oracle, no headroom"
        );
        let per_robot = v["across_robots"]["headroom_captured"].as_array().unwrap();
        assert_eq!(per_robot.len(), 1);
        assert_eq!(per_robot[0]["robot"], "lwr4");
        assert_eq!(per_robot[0]["mean"], 0.6);
        let table = across_markdown(&across, &headroom);
        assert!(table.contains("TS_Hd headroom captured"), "{table}");
        assert!(table.contains("0.60 [0.50, 0.70], n = 10"), "{table}");
        // without any oracle the table keeps its four columns
        assert!(!across_markdown(&across, &BTreeMap::new()).contains("headroom"));
    }
}
