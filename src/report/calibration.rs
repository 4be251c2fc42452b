//! Calibration to the paper's own description of its figures (`[calibration]`). Each predicate encodes one
//! sentence of the paper as a check on one geometry's runs at the file's parameters. Every setting of the
//! `[multiverse]` design (the file's and each changed one: a documented, deterministic grid) is scored on the
//! calibration geometries (scenarios 0 … `geometries` − 1): a predicate is met when it holds on at least half of
//! them. The setting that meets the most predicates (ties: the file's own, then design order) is the calibrated
//! setting; the claims are judged at it on the other geometries only (out of sample, `multiverse::Across`).
//! Two predicates that no setting meets together are reported as a conflict: incompatible in this simulation,
//! within the design.

use super::claims_hierarchy::{ends_within, settles};
use crate::run::CaseResult;
use crate::study::experiment::{CalibrationConfig, Predicate, PredicateTest};
use serde::Serialize;
use std::collections::BTreeMap;

/// Share of the calibration geometries on which a predicate must hold to be met.
pub const MET_AT: f64 = 0.5;

/// One setting of the design, scored.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SettingScore {
    /// "file" or `<axis>=<value>`
    pub setting: String,
    /// the generated variant that runs it (None: the file's own runs)
    pub variant: Option<String>,
    /// per predicate id, the share of calibration geometries where it holds (NaN: not judged)
    pub shares: BTreeMap<String, f64>,
    /// predicates met
    pub met: usize,
}

/// The calibration of one experiment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Calibration {
    /// calibration geometries found among the runs (scenario ids below `geometries`)
    pub calibration_geometries: usize,
    /// the scenario id from which geometries are out of sample
    pub out_of_sample_from: usize,
    /// every predicate with the sentence it encodes
    pub predicates: Vec<(String, String)>,
    pub settings: Vec<SettingScore>,
    /// the calibrated setting
    pub chosen: String,
    pub chosen_variant: Option<String>,
    /// predicates the calibrated setting meets and misses
    pub met: Vec<String>,
    pub missed: Vec<String>,
    /// predicates no setting meets
    pub never_met: Vec<String>,
    /// pairs of predicates each met by some setting but never by the same one
    pub conflicts: Vec<[String; 2]>,
}

/// The base run of `method` among one geometry's cases.
fn base<'a>(cases: &[&'a CaseResult], method: &str) -> Option<&'a CaseResult> {
    cases
        .iter()
        .copied()
        .find(|c| c.key.method == method && c.key.sweep.is_empty())
}

/// Whether `test` holds on one geometry (None: a run or a segment it needs is missing).
pub fn holds(test: &PredicateTest, cases: &[&CaseResult]) -> Option<bool> {
    let ns = base(cases, "ns")?;
    let laws: Vec<&CaseResult> = cases
        .iter()
        .copied()
        .filter(|c| c.key.method.starts_with("ts_") && c.key.sweep.is_empty())
        .collect();
    let k = |label: &str| -> Option<usize> {
        ns.segment_labels
            .iter()
            .position(|l| l == label)
            .map(|i| i + 1)
    };
    let m = |c: &CaseResult, name: &str, seg: usize| c.metric(&format!("{name}@seg{seg}"));
    let all = |f: &dyn Fn(&CaseResult) -> Option<bool>| -> Option<bool> {
        if laws.is_empty() {
            return None;
        }
        laws.iter()
            .map(|c| f(c))
            .collect::<Option<Vec<bool>>>()
            .map(|v| v.iter().all(|x| *x))
    };
    match test {
        PredicateTest::NsGapSmallest { segment, among } => {
            let own = m(ns, "hd_gap_mean_sigma", k(segment)?);
            among
                .iter()
                .map(|l| k(l).map(|j| own < m(ns, "hd_gap_mean_sigma", j)))
                .collect::<Option<Vec<bool>>>()
                .map(|v| v.iter().all(|x| *x))
        }
        PredicateTest::DurationRatioAtMost { segment, max } => {
            let j = k(segment)?;
            all(&|c| Some(m(c, "duration", j) <= max * m(ns, "duration", j)))
        }
        PredicateTest::GapClosedAtLeast { segments, min } => {
            let js: Vec<usize> = segments.iter().map(|l| k(l)).collect::<Option<_>>()?;
            all(&|c| {
                Some(js.iter().all(|j| {
                    let closed = (m(ns, "h_mean_sigma", *j) - m(c, "h_mean_sigma", *j))
                        / m(ns, "hd_gap_mean_sigma", *j);
                    closed >= *min
                }))
            })
        }
        PredicateTest::ExtraTimeExceeds {
            segments,
            reference,
        } => {
            let js: Vec<usize> = segments.iter().map(|l| k(l)).collect::<Option<_>>()?;
            let r = k(reference)?;
            all(&|c| {
                let extra = |j: usize| m(c, "duration", j) - m(ns, "duration", j);
                Some(js.iter().all(|j| extra(*j) > extra(r)))
            })
        }
        PredicateTest::ConcaveFrom {
            segment,
            method,
            sigma,
        } => {
            let c = base(cases, method)?;
            let seg = k(segment)? - 1;
            let first = c
                .samples
                .iter()
                .find(|s| s.segment == seg && s.curvature.is_some_and(|h| h < 0.0))
                .map(|s| s.sigma);
            Some(first.is_some_and(|s| s <= *sigma))
        }
        PredicateTest::LevelsConverge { methods } => methods
            .iter()
            .map(|m| base(cases, m).map(ends_within))
            .collect::<Option<Vec<bool>>>()
            .map(|v| v.iter().all(|x| *x)),
        PredicateTest::GapBelow { method, than } => {
            let (a, b) = (base(cases, method)?, base(cases, than)?);
            let gap = |c: &CaseResult, l: u8| c.metric(&format!("h{l}_gap_mean_sigma"));
            Some([2, 3].iter().all(|l| gap(a, *l) < gap(b, *l)))
        }
        PredicateTest::SettlesSooner { method, than } => {
            let (a, b) = (base(cases, method)?, base(cases, than)?);
            Some([true, false].iter().all(|second| {
                let eps = b.metric(if *second {
                    "h2_converge_eps"
                } else {
                    "h3_converge_eps"
                });
                let (ta, tb) = (settles(a, *second, eps).1, settles(b, *second, eps).1);
                ta < tb || (ta.is_finite() && tb.is_nan())
            }))
        }
    }
}

/// The share of `geometries` where `p` holds (NaN when it is judged on none).
fn share(p: &Predicate, geometries: &[(Option<usize>, Vec<&CaseResult>)]) -> f64 {
    let judged: Vec<bool> = geometries
        .iter()
        .filter_map(|(_, g)| holds(&p.test, g))
        .collect();
    if judged.is_empty() {
        return f64::NAN;
    }
    judged.iter().filter(|h| **h).count() as f64 / judged.len() as f64
}

/// Score the file's setting and every generated variant, `(axis, value label, variant name)`, on the
/// calibration geometries and choose one.
pub fn calibrate(
    cfg: &CalibrationConfig,
    cases: &[&CaseResult],
    variants: &[(String, String, String)],
) -> Calibration {
    let mut settings: Vec<(String, Option<String>)> = vec![("file".into(), None)];
    settings.extend(
        variants
            .iter()
            .map(|(a, v, name)| (format!("{a}={v}"), Some(name.clone()))),
    );
    let in_sample = |variant: Option<&str>| -> Vec<(Option<usize>, Vec<&CaseResult>)> {
        super::claims::geometries(cases, variant)
            .into_iter()
            .filter(|(k, _)| k.is_some_and(|k| k < cfg.geometries))
            .collect()
    };
    let n_cal = in_sample(None).len();
    let scores: Vec<SettingScore> = settings
        .into_iter()
        .map(|(setting, variant)| {
            let groups = in_sample(variant.as_deref());
            let shares: BTreeMap<String, f64> = cfg
                .predicates
                .iter()
                .map(|p| (p.id.clone(), share(p, &groups)))
                .collect();
            let met = shares.values().filter(|s| **s >= MET_AT).count();
            SettingScore {
                setting,
                variant,
                shares,
                met,
            }
        })
        .collect();
    let best = scores
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.met.cmp(&b.1.met).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i)
        .unwrap_or(0);
    let ids: Vec<String> = cfg.predicates.iter().map(|p| p.id.clone()).collect();
    let is_met = |s: &SettingScore, id: &str| s.shares.get(id).is_some_and(|x| *x >= MET_AT);
    let chosen = &scores[best];
    let never_met: Vec<String> = ids
        .iter()
        .filter(|id| !scores.iter().any(|s| is_met(s, id)))
        .cloned()
        .collect();
    let mut conflicts = Vec::new();
    for (i, a) in ids.iter().enumerate() {
        for b in &ids[i + 1..] {
            let each = scores.iter().any(|s| is_met(s, a)) && scores.iter().any(|s| is_met(s, b));
            let together = scores.iter().any(|s| is_met(s, a) && is_met(s, b));
            if each && !together {
                conflicts.push([a.clone(), b.clone()]);
            }
        }
    }
    Calibration {
        calibration_geometries: n_cal,
        out_of_sample_from: cfg.geometries,
        predicates: cfg
            .predicates
            .iter()
            .map(|p| (p.id.clone(), p.cites.clone()))
            .collect(),
        chosen: chosen.setting.clone(),
        chosen_variant: chosen.variant.clone(),
        met: ids
            .iter()
            .filter(|id| is_met(chosen, id))
            .cloned()
            .collect(),
        missed: ids
            .iter()
            .filter(|id| !is_met(chosen, id))
            .cloned()
            .collect(),
        never_met,
        conflicts,
        settings: scores,
    }
}

/// Markdown: the predicates, each setting's shares and the choice.
pub fn markdown(c: &Calibration) -> String {
    let mut s = format!(
        "Calibration (`[calibration]`) on {} geometries (scenarios below {}); a predicate is met where it holds \
         on at least {:.0} % of them. Calibrated setting: **{}**, meeting {} of {} ({}); missed: {}. Claims at \
         the calibrated setting are judged on the scenarios from {} on (out of sample).\n\n",
        c.calibration_geometries,
        c.out_of_sample_from,
        100.0 * MET_AT,
        c.chosen,
        c.met.len(),
        c.predicates.len(),
        if c.met.is_empty() { "none".into() } else { c.met.join(", ") },
        if c.missed.is_empty() { "none".into() } else { c.missed.join(", ") },
        c.out_of_sample_from
    );
    if !c.never_met.is_empty() {
        s.push_str(&format!(
            "No setting of the design meets {}.\n",
            c.never_met.join(", ")
        ));
    }
    if !c.conflicts.is_empty() {
        let pairs: Vec<String> = c
            .conflicts
            .iter()
            .map(|p| format!("{} / {}", p[0], p[1]))
            .collect();
        s.push_str(&format!(
            "Incompatible in this simulation (each met by some setting, never together): {}.\n",
            pairs.join("; ")
        ));
    }
    s.push_str("\n| predicate | the paper's sentence |");
    for st in &c.settings {
        s.push_str(&format!(" {} |", st.setting));
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(c.settings.len()));
    s.push('\n');
    for (id, cites) in &c.predicates {
        s.push_str(&format!("| `{id}` | {cites} |"));
        for st in &c.settings {
            let x = st.shares.get(id).copied().unwrap_or(f64::NAN);
            if x.is_nan() {
                s.push_str(" – |");
            } else {
                let mark = if x >= MET_AT { "**" } else { "" };
                s.push_str(&format!(" {mark}{:.0} %{mark} |", 100.0 * x));
            }
        }
        s.push('\n');
    }
    s.push_str("| predicates met | |");
    for st in &c.settings {
        s.push_str(&format!(" {} |", st.met));
    }
    s.push('\n');
    s
}

/// The predicates one geometry meets and misses (the caption of `figure` in a file of one geometry).
pub fn caption(cfg: &CalibrationConfig, cases: &[&CaseResult], figure: &str) -> String {
    let own: Vec<&CaseResult> = cases.iter().copied().filter(|c| !c.is_variant()).collect();
    let mut met = Vec::new();
    let mut missed = Vec::new();
    let mut unjudged = Vec::new();
    for p in &cfg.predicates {
        match holds(&p.test, &own) {
            Some(true) => met.push(format!("`{}`", p.id)),
            Some(false) => missed.push(format!("`{}`", p.id)),
            None => unjudged.push(format!("`{}`", p.id)),
        }
    }
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let mut s = format!(
        "Against the paper's description of {figure} (`[calibration]` predicates): meets {}; misses {}",
        list(&met),
        list(&missed)
    );
    if !unjudged.is_empty() {
        s.push_str(&format!(
            "; not judged (a run or segment it names is missing) {}",
            list(&unjudged)
        ));
    }
    s.push('.');
    s
}
