//! The paper's claims, each evaluated from the simulated runs of one experiment (never asserted): claim, our
//! numbers, verdict. Every experiment that declares `claims = "single_task"` (claims 1–6) or
//! `claims = "hierarchy"` (claims 5 and 7) is evaluated with its own α_min and segment labels. Thresholds are
//! stated in the claim text so that a reader can disagree with them; every verdict can be recomputed from
//! `metrics.json` (and, for claims 4 and 5, the traces).

use crate::run::CaseResult;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which of the paper's claims an experiment tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimSet {
    /// Sec. IV, the LWR pick and place: claims 1–6
    SingleTask,
    /// Sec. V-B, the planar hierarchy: claims 5 and 7
    Hierarchy,
}

/// One row of a claims table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// "1" … "7", the paper's order
    pub id: String,
    pub claim: String,
    pub numbers: String,
    /// `Some(true)` holds, `Some(false)` does not, `None` not evaluated (cases missing)
    pub holds: Option<bool>,
}

/// Minimum relative reduction of the mean m_u over σ that counts as "lowers" in claim 2.
pub const MIN_REDUCTION: f64 = 0.01;
/// Relative difference of segment durations above which TS_G and TS_GH "differ" (claim 4).
pub const DURATION_TOL: f64 = 0.01;
/// Largest per-step change of α that counts as continuous (claim 5).
pub const MAX_ALPHA_STEP: f64 = 0.05;
/// Segments the paper discusses in claims 1–2.
const PAPER_SEGMENTS: [&str; 2] = ["1→3", "3→4"];
const TS: [&str; 3] = ["ts_g", "ts_gh", "ts_hd"];

/// The runs of one experiment.
struct Runs<'a> {
    cases: &'a [&'a CaseResult],
}

impl<'a> Runs<'a> {
    fn base(&self, method: &str) -> Option<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .find(|c| c.key.method == method && c.is_base())
    }
    /// The base run and every sweep point of a method.
    fn all(&self, method: &str) -> Vec<&'a CaseResult> {
        self.cases
            .iter()
            .copied()
            .filter(|c| c.key.method == method)
            .collect()
    }
}

fn row(id: &str, claim: &str, numbers: String, holds: Option<bool>) -> Claim {
    Claim {
        id: id.into(),
        claim: claim.into(),
        numbers,
        holds,
    }
}

fn missing(id: &str, claim: &str) -> Claim {
    row(id, claim, "cases not run".into(), None)
}

/// 1-based segment number (the `@segK` suffix) of a labelled segment.
fn seg(c: &CaseResult, label: &str) -> Option<usize> {
    c.segment_labels
        .iter()
        .position(|l| l == label)
        .map(|i| i + 1)
}

/// Evaluate the claims `set` on the cases of one experiment.
pub fn evaluate(set: ClaimSet, alpha_min: f64, cases: &[&CaseResult]) -> Vec<Claim> {
    let runs = Runs { cases };
    match set {
        ClaimSet::SingleTask => vec![
            claim1(&runs),
            claim2(&runs),
            claim3(&runs),
            claim4(&runs),
            claim5(&runs, alpha_min),
            claim6(&runs),
        ],
        ClaimSet::Hierarchy => vec![claim5(&runs, alpha_min), claim7(&runs)],
    }
}

fn claim1(r: &Runs) -> Claim {
    let text = "(1) NS without TS: m_u rises over the largest portion of the motion in all motion segments \
                (Ḣ > 0 on more than half of each segment's path progress σ, `hdot_pos_frac_sigma@segK`)";
    let Some(ns) = r.base("ns") else {
        return missing("1", text);
    };
    let fracs: Vec<(String, f64)> = (1..=ns.segment_labels.len())
        .map(|k| {
            (
                ns.segment_labels[k - 1].clone(),
                ns.metric(&format!("hdot_pos_frac_sigma@seg{k}")),
            )
        })
        .collect();
    let numbers = fracs
        .iter()
        .map(|(l, f)| format!("{l} {:.0} %", 100.0 * f))
        .collect::<Vec<_>>()
        .join(", ");
    row(
        "1",
        text,
        format!("Ḣ > 0 over σ: {numbers}"),
        Some(fracs.iter().all(|(_, f)| *f > 0.5)),
    )
}

fn claim2(r: &Runs) -> Claim {
    let text = "(2) every TS law lowers the mean m_u over σ on 1→3 and 3→4 (by at least 1 % against NS), at the \
                price of extra cycle time";
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing("2", text);
    };
    let Some(segs) = PAPER_SEGMENTS
        .iter()
        .map(|l| seg(ns, l))
        .collect::<Option<Vec<_>>>()
    else {
        return missing("2", text);
    };
    let key = |k: usize| format!("h_mean_sigma@seg{k}");
    let mut nums = vec![format!(
        "NS: {} kg",
        segs.iter()
            .map(|k| format!("{:.3}", ns.metric(&key(*k))))
            .collect::<Vec<_>>()
            .join(" / ")
    )];
    let mut short = Vec::new();
    let mut slower = true;
    for (m, t) in TS.iter().zip(&ts) {
        let mut parts = Vec::new();
        for (k, label) in segs.iter().zip(PAPER_SEGMENTS) {
            let (base, v) = (ns.metric(&key(*k)), t.metric(&key(*k)));
            let reduction = 1.0 - v / base;
            parts.push(format!("{v:.3} ({:+.1} %)", -100.0 * reduction));
            if reduction.is_nan() || reduction < MIN_REDUCTION {
                short.push(format!("{m} on {label}"));
            }
        }
        slower &= t.metric("cycle_time") > ns.metric("cycle_time");
        nums.push(format!(
            "{m}: {} kg, +{:.0} % time",
            parts.join(" / "),
            t.metric("extra_time_pct")
        ));
    }
    if !short.is_empty() {
        nums.push(format!("below 1 %: {}", short.join(", ")));
    }
    row("2", text, nums.join("; "), Some(short.is_empty() && slower))
}

/// A gain sweep's front: (cycle time, gap) sorted by cycle time, the linear interpolant at `t`.
fn front(cases: &[&CaseResult]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| (c.metric("cycle_time"), c.metric("hd_gap_mean_sigma")))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    pts
}

fn interpolate(front: &[(f64, f64)], t: f64) -> f64 {
    let i = front.partition_point(|p| p.0 < t).clamp(1, front.len() - 1);
    let (a, b) = (front[i - 1], front[i]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

/// Fraction of the cycle times both fronts cover at which `a`'s gap is below `b`'s (101 grid points), and the
/// overlap; None if they do not overlap.
pub fn lower_fraction(a: &[(f64, f64)], b: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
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
            interpolate(a, t) < interpolate(b, t)
        })
        .count();
    Some((below as f64 / n as f64, lo, hi))
}

fn claim3(r: &Runs) -> Claim {
    let text = "(3) TS_Hd keeps m_u closest to H_d at equal cycle time: over every cycle time both gain-sweep \
                fronts cover, its mean gap to H_d over σ is below TS_G's and TS_GH's (fronts linearly \
                interpolated)";
    let hd = front(&r.all("ts_hd"));
    let mut nums = Vec::new();
    let mut holds = true;
    for m in ["ts_g", "ts_gh"] {
        let other = front(&r.all(m));
        match lower_fraction(&hd, &other) {
            Some((f, lo, hi)) => {
                holds &= f == 1.0;
                nums.push(format!(
                    "vs {m}: lower on {:.0} % of {lo:.2}–{hi:.2} s",
                    100.0 * f
                ));
            }
            None => return missing("3", text),
        }
    }
    row("3", text, nums.join("; "), Some(holds))
}

/// σ at which TS_GH first saw h′_n < 0 on segment k (0-based; 0 for its rest), if it did.
fn first_concave_sigma(gh: &CaseResult, k: usize) -> Option<f64> {
    gh.samples
        .iter()
        .find(|s| s.segment == k && s.curvature < 0.0)
        .map(|s| s.sigma)
}

fn claim4(r: &Runs) -> Claim {
    let text = "(4) TS_G and TS_GH coincide except where a segment passes near a constrained local maximum \
                (segment durations within 1 %; 'near a maximum': TS_GH's h′_n < 0 on the segment or the rest \
                before it; the σ where that starts is shown)";
    let (Some(g), Some(gh)) = (r.base("ts_g"), r.base("ts_gh")) else {
        return missing("4", text);
    };
    let n = g.segment_labels.len();
    let differing: Vec<usize> = (1..=n)
        .filter(|k| {
            let (a, b) = (
                g.metric(&format!("duration@seg{k}")),
                gh.metric(&format!("duration@seg{k}")),
            );
            (a - b).abs() > DURATION_TOL * a.max(b)
        })
        .collect();
    let concave: Vec<(usize, f64)> = (1..=n)
        .filter_map(|k| first_concave_sigma(gh, k - 1).map(|s| (k, s)))
        .collect();
    let label = |k: usize| g.segment_labels[k - 1].clone();
    let list = |v: Vec<String>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    row(
        "4",
        text,
        format!(
            "segments that differ: {}; h′_n < 0 on: {}; {:.2} s in all",
            list(differing.iter().map(|k| label(*k)).collect()),
            list(
                concave
                    .iter()
                    .map(|(k, s)| format!("{} (from σ = {s:.2})", label(*k)))
                    .collect()
            ),
            gh.metric("concave_time")
        ),
        Some(
            differing
                .iter()
                .all(|k| concave.iter().any(|(c, _)| c == k)),
        ),
    )
}

fn claim5(r: &Runs, alpha_min: f64) -> Claim {
    let text = "(5) α stays in [α_min, 1] and is continuous (largest per-step change < 0.05) — by construction: \
                the command is clipped and filtered";
    let ts: Vec<&CaseResult> = r
        .cases
        .iter()
        .copied()
        .filter(|c| c.key.method.starts_with("ts_"))
        .collect();
    if ts.is_empty() {
        return missing("5", text);
    }
    let alphas = || ts.iter().flat_map(|c| c.samples.iter().map(|s| s.alpha));
    let lo = alphas().fold(f64::INFINITY, f64::min);
    let hi = alphas().fold(f64::NEG_INFINITY, f64::max);
    let jump = ts
        .iter()
        .flat_map(|c| {
            c.samples
                .windows(2)
                .map(|w| (w[1].alpha - w[0].alpha).abs())
        })
        .fold(0.0, f64::max);
    row(
        "5",
        text,
        format!(
            "by construction; α ∈ [{lo:.3}, {hi:.3}] over {} TS runs (α_min = {alpha_min}), largest step change {jump:.4}",
            ts.len()
        ),
        Some(lo >= alpha_min - 1e-12 && hi <= 1.0 && jump < MAX_ALPHA_STEP),
    )
}

fn claim6(r: &Runs) -> Claim {
    let text = "(6) time scaling leaves the geometry alone: path_dev_max of every TS law ≤ 2 × that of NS \
                (along-path lag and its time shown beside)";
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing("6", text);
    };
    let show = |m: &str, c: &CaseResult| {
        format!(
            "{m} {:.1} µm (lag {:.1} mm, {:.1} ms)",
            c.metric("path_dev_max") * 1e6,
            c.metric("lag_max") * 1e3,
            c.metric("lag_time_max") * 1e3
        )
    };
    let base = ns.metric("path_dev_max");
    let mut nums = vec![show("NS", ns)];
    nums.extend(TS.iter().zip(&ts).map(|(m, c)| show(m, c)));
    row(
        "6",
        text,
        nums.join("; "),
        Some(ts.iter().all(|c| c.metric("path_dev_max") <= 2.0 * base)),
    )
}

fn claim7(r: &Runs) -> Claim {
    let text = "(7) both auxiliary levels converge to their local minima; with time scaling they achieve better \
                performance (lower mean gap over σ) and converge faster — judged along the path (σ at \
                convergence; 1 = only after the motion); the time is shown too";
    let (Some(n), Some(t)) = (r.base("ns"), r.base("ts_hd")) else {
        return missing("7", text);
    };
    let both =
        |c: &CaseResult, k: &str| [c.metric(&format!("h2_{k}")), c.metric(&format!("h3_{k}"))];
    let converged = |c: &CaseResult| both(c, "converge_time").iter().all(|v| v.is_finite());
    let (gn, gt) = (both(n, "gap_mean_sigma"), both(t, "gap_mean_sigma"));
    let (sn, st) = (both(n, "converge_sigma"), both(t, "converge_sigma"));
    let (tn, tt) = (both(n, "converge_time"), both(t, "converge_time"));
    let closer = gt[0] < gn[0] && gt[1] < gn[1];
    let earlier_sigma = st[0] < sn[0] && st[1] < sn[1];
    let earlier_time = tt[0] < tn[0] && tt[1] < tn[1];
    row(
        "7",
        text,
        format!(
            "gap over σ level 2: NS {:.2e} → TS {:.2e} m², level 3: {:.4} → {:.4} kg; converged at σ = {:.2}/{:.2} (NS) vs {:.2}/{:.2} (TS){}; at t = {:.2}/{:.2} s vs {:.2}/{:.2} s{}",
            gn[0], gt[0], gn[1], gt[1], sn[0], sn[1], st[0], st[1],
            if earlier_sigma { " (earlier)" } else { " (not earlier)" },
            tn[0], tn[1], tt[0], tt[1],
            if earlier_time { " (earlier)" } else { " (not earlier)" },
        ),
        Some(converged(n) && converged(t) && closer && earlier_sigma),
    )
}

/// Markdown table of one experiment's claims.
pub fn markdown(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | our numbers | holds |\n|---|---|---|\n");
    for c in claims {
        let verdict = match c.holds {
            Some(true) => "yes",
            Some(false) => "**no**",
            None => "not evaluated",
        };
        s.push_str(&format!("| {} | {} | {} |\n", c.claim, c.numbers, verdict));
    }
    s
}

/// `claims.json`: `{"<experiment>": [{"id", "claim", "numbers", "holds"}, …]}`, experiments sorted.
pub fn json(claims: &BTreeMap<String, Vec<Claim>>) -> String {
    serde_json::to_string_pretty(claims).unwrap_or_else(|_| "{}".into()) + "\n"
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
        let (f, lo, hi) = lower_fraction(&a, &b).unwrap();
        assert_eq!((lo, hi), (8.0, 16.0));
        assert!((0.45..0.6).contains(&f), "{f}");
        assert_eq!(lower_fraction(&a, &a[..1]), None, "one point is no front");
        assert_eq!(lower_fraction(&a[..3], &b), None, "no overlap");
        assert!((interpolate(&a, 6.5) - 0.5 * (1.0 / 6.0 + 1.0 / 7.0)).abs() < 1e-15);
    }
}
