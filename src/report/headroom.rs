//! How much of what slowing down can buy each clock method captures: at a method's cycle time T_m,
//! `headroom_captured = (J_const(T_m) − J_m) / (J_const(T_m) − J_oracle(T_m))`, with J the oracle's objective
//! (the mean of H over σ unless the oracle says otherwise), J_const the front of the constant slowdowns
//! (`constant` and its sweep, `constant_matched`, and `ns` as c = 1) and J_oracle the oracle's front (its
//! budget points, and `ns` at the nominal time, the only schedule that fast), both interpolated linearly in T.
//! `headroom_captured_moving` is the same share against the constant applied only while moving
//! (`constant_matched_moving` and `ns`), which spends none of its extra time standing still.
//! 1 means the method is as good as the best schedule found, 0 no better than a constant slowdown; the oracle
//! is an upper bound found by a local search, so values above 1 say that the search fell short there.
//! With a `floor` case, each method is also measured against the floor J_floor (`crate::methods::floor`), which
//! no run that tracks the path goes below at any cycle time: `gap_to_floor` = J_m − J_floor and
//! `floor_gap_closed` = (J_ns − J_m) / (J_ns − J_floor), the part of the null space's distance to the floor the
//! method closes; neither depends on a search.

use super::fronts::front;
use super::headroom_sensitivity::{self as sensitivity, OracleSensitivity};
use crate::methods::table::Family;
use crate::run::CaseResult;
use serde::Serialize;
use std::fmt::Write;

/// One clock method's headroom at its own cycle time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Headroom {
    pub method: String,
    /// its cycle time \[s\]
    pub cycle_time: f64,
    /// its objective and both fronts' at its cycle time
    pub objective: f64,
    pub constant: f64,
    pub oracle: f64,
    /// (J_const − J_m) / (J_const − J_oracle); NaN outside a front or without headroom
    pub headroom_captured: f64,
    /// the front of the constant applied only while moving (`constant_matched_moving`, and `ns`) at its cycle
    /// time, and the share against it; NaN without such cases
    pub constant_moving: f64,
    pub headroom_captured_moving: f64,
    /// the largest spread of the oracle's best values over its starts (`oracle_start_spread`; 0 with one start)
    pub oracle_spread: f64,
    /// 1 when every oracle case of the geometry ended its refinement by the rule (`oracle_converged`), 0 when
    /// one reached the cap; NaN without refinements
    pub oracle_converged: f64,
    /// `headroom_captured` with the oracle as its search would have left it at the coarse knots, after half of
    /// its evaluations, or from its worst start (`crate::report::headroom_sensitivity`)
    pub sensitivity: OracleSensitivity,
    /// the manifold floor of the geometry (`floor_h_mean_sigma`) and the objective of the run at α ≡ α_min;
    /// NaN without a `floor` case or when the objective is not `h_mean_sigma`
    pub floor: f64,
    pub slowest: f64,
    /// J_m − J_floor: how far the method is from the best any configuration on the path reaches
    pub gap_to_floor: f64,
    /// (J_ns − J_m) / (J_ns − J_floor): the fraction of the null space's distance to the floor the method closes
    pub floor_gap_closed: f64,
}

/// How far beyond a front's end (relative to the cycle time) a time still takes the end's value: the matched
/// constant and the oracle meet their budget within one control period, so a method's own cycle time can lie
/// just past them.
const END_TOLERANCE: f64 = 1e-3;

/// Linear interpolation on a front; NaN outside it (beyond [`END_TOLERANCE`] of its ends).
fn at(front: &[(f64, f64)], t: f64) -> f64 {
    if front.len() < 2 {
        return f64::NAN;
    }
    let (first, last) = (front[0], front[front.len() - 1]);
    if t < first.0 {
        return if t >= first.0 * (1.0 - END_TOLERANCE) {
            first.1
        } else {
            f64::NAN
        };
    }
    if t > last.0 {
        return if t <= last.0 * (1.0 + END_TOLERANCE) {
            last.1
        } else {
            f64::NAN
        };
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
    of_geometry(&own)
}

/// The headroom of every clock method among the cases of one geometry (the base runs; sweeps make the fronts).
pub(super) fn of_geometry(own: &[&CaseResult]) -> Vec<Headroom> {
    let own: Vec<&CaseResult> = own.to_vec();
    let oracle: Vec<&CaseResult> = own
        .iter()
        .copied()
        .filter(|c| c.key.method == "oracle")
        .collect();
    let floor_case = own.iter().copied().find(|c| c.key.method == "floor");
    if oracle.is_empty() && floor_case.is_none() {
        return Vec::new();
    }
    let metric = oracle
        .first()
        .and_then(|c| c.params.get("objective"))
        .and_then(|v| v.as_str())
        .unwrap_or("h_mean_sigma")
        .to_string();
    let (floor, slowest) = match floor_case {
        Some(c) if metric == "h_mean_sigma" => (c.metric("floor_h_mean_sigma"), c.metric(&metric)),
        _ => (f64::NAN, f64::NAN),
    };
    let ns_objective = own
        .iter()
        .find(|c| c.key.method == "ns" && c.key.sweep.is_empty())
        .map_or(f64::NAN, |c| c.metric(&metric));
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
        &oracle
            .iter()
            .copied()
            .chain(ns.iter().copied())
            .collect::<Vec<_>>(),
        &metric,
    );
    let alternative_fronts: Vec<Vec<(f64, f64)>> = (0..3)
        .map(|k| sensitivity::front(&oracle, &ns, &metric, k))
        .collect();
    let constant_front = front(&constant, &metric);
    let moving_front = front(
        &own.iter()
            .copied()
            .filter(|c| c.key.method == "constant_matched_moving" || c.key.method == "ns")
            .collect::<Vec<_>>(),
        &metric,
    );
    let has_moving = own
        .iter()
        .any(|c| c.key.method == "constant_matched_moving");
    let spread = oracle
        .iter()
        .map(|c| c.metric("oracle_start_spread"))
        .filter(|s| s.is_finite())
        .fold(0.0, f64::max);
    let converged = oracle
        .iter()
        .map(|c| c.metric("oracle_converged"))
        .filter(|v| v.is_finite())
        .reduce(f64::min)
        .unwrap_or(f64::NAN);
    let share = |jc: f64, jm: f64, jo: f64| {
        if jc - jo > 0.0 {
            (jc - jm) / (jc - jo)
        } else {
            f64::NAN
        }
    };
    own.iter()
        .filter(|c| {
            c.key.sweep.is_empty()
                && c.method.family == Family::Clock
                && ![
                    "constant",
                    "constant_matched",
                    "constant_matched_moving",
                    "oracle",
                    "floor",
                ]
                .contains(&c.key.method.as_str())
        })
        .map(|c| {
            let t = c.metric("cycle_time");
            let (jm, jc, jo) = (
                c.metric(&metric),
                at(&constant_front, t),
                at(&oracle_front, t),
            );
            let jmove = if has_moving {
                at(&moving_front, t)
            } else {
                f64::NAN
            };
            Headroom {
                method: c.key.method.clone(),
                cycle_time: t,
                objective: jm,
                constant: jc,
                oracle: jo,
                headroom_captured: share(jc, jm, jo),
                constant_moving: jmove,
                headroom_captured_moving: share(jmove, jm, jo),
                oracle_spread: spread,
                oracle_converged: converged,
                sensitivity: if oracle.is_empty() {
                    OracleSensitivity::unmeasured()
                } else {
                    let alt = |k: usize| share(jc, jm, at(&alternative_fronts[k], t));
                    OracleSensitivity {
                        knots: alt(0),
                        evaluations: alt(1),
                        start: alt(2),
                    }
                },
                floor,
                slowest,
                gap_to_floor: jm - floor,
                floor_gap_closed: if ns_objective - floor > 0.0 {
                    (ns_objective - jm) / (ns_objective - floor)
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
        "| method | cycle time [s] | J [objective units] | constant front at that time | oracle front at that time | headroom captured | the same with the oracle at coarse knots; half its evaluations; its worst start | constant while moving | headroom captured against it | J − floor (floor; α ≡ α_min run) | share of the null space's distance to the floor closed |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let share = |h: f64, jc: f64, jo: f64| {
        if h.is_finite() {
            format!("{:.0} %", 100.0 * h)
        } else if jc.is_finite() && jo.is_finite() {
            "no headroom at this time".into()
        } else {
            "outside the fronts".into()
        }
    };
    for r in rows {
        // a global check that disagrees by more than 1 % of the headroom makes the share soft: say so
        let room = r.constant - r.oracle;
        let soft = if room > 0.0 && r.oracle_spread > 0.01 * room {
            format!(
                " (oracle starts spread {:.0} % of the headroom)",
                100.0 * r.oracle_spread / room
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| `{}` | {:.2} | {:.4} | {:.4} | {} | {}{soft} | {} | {} | {} | {} | {} |",
            r.method,
            r.cycle_time,
            r.objective,
            r.constant,
            if r.oracle.is_finite() {
                format!("{:.4}", r.oracle)
            } else {
                "–".into()
            },
            share(r.headroom_captured, r.constant, r.oracle),
            sensitivity_cell(&r.sensitivity.values()),
            if r.constant_moving.is_finite() {
                format!("{:.4}", r.constant_moving)
            } else {
                "–".into()
            },
            if r.constant_moving.is_finite() {
                share(r.headroom_captured_moving, r.constant_moving, r.oracle)
            } else {
                "–".into()
            },
            if r.floor.is_finite() {
                format!("{:.4} ({:.4}; {:.4})", r.gap_to_floor, r.floor, r.slowest)
            } else {
                "–".into()
            },
            if r.floor_gap_closed.is_finite() {
                format!("{:.0} %", 100.0 * r.floor_gap_closed)
            } else {
                "–".into()
            },
        );
    }
    s
}

/// "a %; b %; c %" of three shares, "–" for one not measured.
fn sensitivity_cell(v: &[f64; 3]) -> String {
    v.map(share_cell).join("; ")
}

/// "a %" of one share, "–" when it is not measured.
pub(super) fn share_cell(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0} %", 100.0 * x)
    } else {
        "–".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::CaseKey;

    fn case(method: &str, sweep: Option<f64>, t: f64, j: f64) -> CaseResult {
        let table = crate::methods::table::builtin();
        let info = *table.get(method).expect("a built-in method");
        let key = CaseKey {
            experiment: "e".into(),
            method: method.into(),
            variant: None,
            scenario: None,
            sweep: sweep
                .map(|v| vec![("x".to_string(), v)])
                .unwrap_or_default(),
        };
        CaseResult {
            id: key.id(),
            key,
            method: info,
            params: serde_json::json!({ "objective": "h_mean_sigma" }),
            samples: Vec::new(),
            joint_trace: Vec::new(),
            metrics: [
                ("cycle_time".to_string(), t),
                ("h_mean_sigma".to_string(), j),
            ]
            .into(),
            segment_labels: Vec::new(),
            q_start: Vec::new(),
            q_end: Vec::new(),
            step_cost_us: [0.0; 2],
            wall_seconds: 0.0,
            energy: None,
            oracle: None,
        }
    }

    #[test]
    fn the_sensitivity_reads_the_levels_the_history_and_the_starts() {
        use crate::report::headroom_sensitivity::alternatives;
        use crate::run::result::{OracleLevel, OracleRecord};
        let mut c = case("oracle", None, 6.0, 1.0);
        let level = |knots_per_segment, evaluations, best_value| OracleLevel {
            knots_per_segment,
            evaluations,
            budget: evaluations,
            rounds: 1,
            best_value,
        };
        c.oracle = Some(OracleRecord {
            knots_delta: vec![],
            shift: 0.0,
            segment_offsets: vec![],
            knot_times: vec![],
            history: vec![1.5, 1.4, 1.3, 1.2, 1.35, 1.1, 1.05, 1.0],
            searches: vec![],
            levels: vec![level(8, 6, 1.1), level(15, 2, 1.0)],
            start_bests: vec![1.1, 1.15],
            search_seconds: 0.0,
        });
        let a = alternatives(&c, "h_mean_sigma");
        assert_eq!(a[..2], [1.1, 1.2]);
        assert!((a[2] - 1.05).abs() < 1e-12);
        // two searches of 6 and 2 evaluations, each cut to its first half: 1.5 … 1.3, then 1.05
        c.oracle.as_mut().unwrap().searches = vec![6, 2];
        assert_eq!(alternatives(&c, "h_mean_sigma")[1], 1.05);
        let o = c.oracle.as_mut().unwrap();
        o.searches.clear();
        o.levels.truncate(1);
        o.start_bests.truncate(1);
        let a = alternatives(&c, "h_mean_sigma");
        assert!(a[0].is_nan() && a[2].is_nan() && a[1] == 1.2);
    }

    #[test]
    fn headroom_interpolates_both_fronts_at_the_methods_cycle_time() {
        // constant front J = 3 − 0.1 T, oracle front J = 2.8 − 0.1 T (both through ns at T = 6)
        let cases = [
            case("ns", None, 6.0, 2.4),
            case("constant_matched", None, 8.0, 2.2),
            case("constant", None, 10.0, 2.0),
            case("oracle", None, 8.0, 2.0),
            case("oracle", Some(20.0), 10.0, 1.8),
            case("ts_hd", None, 9.0, 2.0),
            case("ts_g", None, 12.0, 1.5),
        ];
        let refs: Vec<&CaseResult> = cases.iter().collect();
        let rows = evaluate(&refs);
        let hd = rows.iter().find(|r| r.method == "ts_hd").unwrap();
        // at 9 s: constant 2.1, oracle 1.9, TS_Hd 2.0 → half the headroom
        assert!((hd.constant - 2.1).abs() < 1e-12 && (hd.oracle - 1.9).abs() < 1e-12);
        assert!((hd.headroom_captured - 0.5).abs() < 1e-12);
        let g = rows.iter().find(|r| r.method == "ts_g").unwrap();
        assert!(g.headroom_captured.is_nan(), "beyond both fronts");
        assert!(!rows
            .iter()
            .any(|r| r.method == "oracle" || r.method == "constant"));
        // just past a front's end (one control period) still counts
        assert!((at(&[(6.0, 2.4), (8.0, 2.2)], 8.001) - 2.2).abs() < 1e-12);
        assert!(at(&[(6.0, 2.4), (8.0, 2.2)], 8.1).is_nan());
        assert!(
            hd.headroom_captured_moving.is_nan(),
            "no constant while moving"
        );
    }

    #[test]
    fn the_constant_while_moving_is_a_second_baseline() {
        // the constant while moving is lower than the scaled-rest one at 9 s: 2.05 against 2.1
        let cases = [
            case("ns", None, 6.0, 2.4),
            case("constant_matched", None, 9.0, 2.1),
            case("constant_matched_moving", None, 9.0, 2.05),
            case("oracle", None, 9.0, 1.9),
            case("ts_hd", None, 9.0, 2.0),
        ];
        let refs: Vec<&CaseResult> = cases.iter().collect();
        let hd = evaluate(&refs)
            .into_iter()
            .find(|r| r.method == "ts_hd")
            .unwrap();
        assert!((hd.headroom_captured - 0.5).abs() < 1e-12);
        assert!((hd.constant_moving - 2.05).abs() < 1e-12);
        // (2.05 − 2.0) / (2.05 − 1.9) = 1/3
        assert!((hd.headroom_captured_moving - 1.0 / 3.0).abs() < 1e-12);
    }
}
