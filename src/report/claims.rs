//! The paper's claims, each evaluated from the simulated runs (never asserted): claim, our numbers, verdict.
//! Thresholds are stated in the claim text so a reader can disagree with them.

use crate::run::CaseResult;

/// One row of the claims table.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    pub claim: String,
    pub numbers: String,
    /// `Some(true)` holds, `Some(false)` does not, `None` not evaluated (cases missing)
    pub holds: Option<bool>,
}

const LWR: &str = "lwr_pick_place";
const R4: &str = "planar4r_hierarchy";
const TS: [&str; 3] = ["ts_g", "ts_gh", "ts_hd"];

fn find<'a>(cases: &'a [CaseResult], exp: &str, method: &str) -> Option<&'a CaseResult> {
    cases
        .iter()
        .find(|c| c.key.experiment == exp && c.key.method == method && c.is_base())
}

fn metric(c: &CaseResult, key: &str) -> f64 {
    c.metrics.get(key).copied().unwrap_or(f64::NAN)
}

/// Segment number (1-based, as in the metric suffix) of a labelled segment.
fn seg(c: &CaseResult, label: &str) -> Option<usize> {
    c.segment_labels
        .iter()
        .position(|l| l == label)
        .map(|i| i + 1)
}

fn missing(claim: &str) -> Claim {
    Claim {
        claim: claim.into(),
        numbers: "cases not run".into(),
        holds: None,
    }
}

/// Every claim, in the paper's order.
pub fn evaluate(cases: &[CaseResult]) -> Vec<Claim> {
    let mut out = Vec::new();
    claims_on_the_lwr_segments(cases, &mut out);
    claims_on_whole_runs(cases, &mut out);
    out
}

/// The LWR's NS run, its three TS runs and the segment numbers of 1→3 and 3→4.
type LwrRuns<'a> = (
    Option<&'a CaseResult>,
    Vec<Option<&'a CaseResult>>,
    Option<(Option<usize>, Option<usize>)>,
);

fn lwr_runs(cases: &[CaseResult]) -> LwrRuns<'_> {
    let ns = find(cases, LWR, "ns");
    let ts: Vec<Option<&CaseResult>> = TS.iter().map(|m| find(cases, LWR, m)).collect();
    let segs = ns.map(|n| (seg(n, "1→3"), seg(n, "3→4")));
    (ns, ts, segs)
}

/// Claims (1)–(4): per segment of the LWR path.
fn claims_on_the_lwr_segments(cases: &[CaseResult], out: &mut Vec<Claim>) {
    let (ns, ts, segs) = lwr_runs(cases);

    let c1 = "(1) NS without TS: m_u rises over most of 1→3 and 3→4 (Ḣ > 0 on more than half of the moving steps)";
    match (ns, segs) {
        (Some(n), Some((Some(a), Some(b)))) => {
            let fa = metric(n, &format!("hdot_pos_frac@seg{a}"));
            let fb = metric(n, &format!("hdot_pos_frac@seg{b}"));
            out.push(Claim {
                claim: c1.into(),
                numbers: format!(
                    "Ḣ > 0 on {:.0} % of 1→3, {:.0} % of 3→4",
                    100.0 * fa,
                    100.0 * fb
                ),
                holds: Some(fa > 0.5 && fb > 0.5),
            });
        }
        _ => out.push(missing(c1)),
    }

    let c2 = "(2) every TS law lowers the mean m_u over σ on 1→3 and 3→4, at the price of extra cycle time";
    match (ns, segs, ts.iter().all(|t| t.is_some())) {
        (Some(n), Some((Some(a), Some(b))), true) => {
            let mut nums = vec![format!(
                "NS: {:.3} / {:.3} kg",
                metric(n, &format!("h_mean_sigma@seg{a}")),
                metric(n, &format!("h_mean_sigma@seg{b}"))
            )];
            let mut holds = true;
            for (m, t) in TS.iter().zip(&ts) {
                let t = t.unwrap();
                let (ha, hb) = (
                    metric(t, &format!("h_mean_sigma@seg{a}")),
                    metric(t, &format!("h_mean_sigma@seg{b}")),
                );
                let extra = metric(t, "extra_time_pct");
                holds &= ha < metric(n, &format!("h_mean_sigma@seg{a}"))
                    && hb < metric(n, &format!("h_mean_sigma@seg{b}"))
                    && metric(t, "cycle_time") > metric(n, "cycle_time");
                nums.push(format!("{m}: {ha:.3} / {hb:.3} kg, +{extra:.0} % time"));
            }
            out.push(Claim {
                claim: c2.into(),
                numbers: nums.join("; "),
                holds: Some(holds),
            });
        }
        _ => out.push(missing(c2)),
    }

    let c3 = "(3) TS_Hd keeps m_u closest to H_d (smallest mean gap over σ of the three laws, whole path)";
    if ts.iter().all(|t| t.is_some()) {
        let gaps: Vec<f64> = ts
            .iter()
            .map(|t| metric(t.unwrap(), "hd_gap_mean_sigma"))
            .collect();
        let best = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
        out.push(Claim {
            claim: c3.into(),
            numbers: TS
                .iter()
                .zip(&gaps)
                .map(|(m, g)| format!("{m}: {g:.4} kg"))
                .collect::<Vec<_>>()
                .join(", "),
            holds: Some(gaps[2] <= best),
        });
    } else {
        out.push(missing(c3));
    }

    let c4 = "(4) TS_G and TS_GH coincide except where a segment starts near a local maximum (segment durations within 1 %)";
    match (ts[0], ts[1]) {
        (Some(g), Some(gh)) => {
            let nseg = g.segment_labels.len();
            let differing: Vec<String> = (1..=nseg)
                .filter(|k| {
                    let (a, b) = (
                        metric(g, &format!("duration@seg{k}")),
                        metric(gh, &format!("duration@seg{k}")),
                    );
                    (a - b).abs() > 0.01 * a.max(b)
                })
                .map(|k| g.segment_labels[k - 1].clone())
                .collect();
            out.push(Claim {
                claim: c4.into(),
                numbers: format!(
                    "segments that differ: {}; TS_GH saw h′_n < 0 for {:.2} s",
                    if differing.is_empty() {
                        "none".to_string()
                    } else {
                        differing.join(", ")
                    },
                    metric(gh, "concave_time")
                ),
                holds: Some(differing.len() <= 1),
            });
        }
        _ => out.push(missing(c4)),
    }
}

/// Claims (5)–(7): over whole runs and the 4R hierarchy.
fn claims_on_whole_runs(cases: &[CaseResult], out: &mut Vec<Claim>) {
    let (ns, ts, _) = lwr_runs(cases);
    let c5 = "(5) α stays in [α_min, 1] and is continuous (largest per-step change < 0.05)";
    let all_ts: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.key.method.starts_with("ts_"))
        .collect();
    if all_ts.is_empty() {
        out.push(missing(c5));
    } else {
        let lo = all_ts
            .iter()
            .flat_map(|c| c.samples.iter().map(|s| s.alpha))
            .fold(f64::INFINITY, f64::min);
        let hi = all_ts
            .iter()
            .flat_map(|c| c.samples.iter().map(|s| s.alpha))
            .fold(f64::NEG_INFINITY, f64::max);
        let jump = all_ts
            .iter()
            .flat_map(|c| {
                c.samples
                    .windows(2)
                    .map(|w| (w[1].alpha - w[0].alpha).abs())
            })
            .fold(0.0, f64::max);
        let alpha_min = 0.3;
        out.push(Claim {
            claim: c5.into(),
            numbers: format!(
                "α ∈ [{lo:.3}, {hi:.3}] over {} TS runs, largest step change {jump:.4}",
                all_ts.len()
            ),
            holds: Some(lo >= alpha_min - 1e-12 && hi <= 1.0 && jump < 0.05),
        });
    }

    let c6 =
        "(6) time scaling leaves the geometry alone: path_dev_max of every TS law ≤ 2 × that of NS";
    match (ns, ts.iter().all(|t| t.is_some())) {
        (Some(n), true) => {
            let base = metric(n, "path_dev_max");
            let devs: Vec<f64> = ts
                .iter()
                .map(|t| metric(t.unwrap(), "path_dev_max"))
                .collect();
            out.push(Claim {
                claim: c6.into(),
                numbers: format!(
                    "NS {:.1} µm; {}",
                    base * 1e6,
                    TS.iter()
                        .zip(&devs)
                        .map(|(m, d)| format!("{m} {:.1} µm", d * 1e6))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                holds: Some(devs.iter().all(|d| *d <= 2.0 * base)),
            });
        }
        _ => out.push(missing(c6)),
    }

    let c7 = "(7) 4R: both auxiliary levels converge to their local minima, and faster with time scaling (mean gap over σ lower, convergence at an earlier σ or time)";
    match (find(cases, R4, "ns"), find(cases, R4, "ts_hd")) {
        (Some(n), Some(t)) => {
            let conv = |c: &CaseResult| {
                metric(c, "h2_converge_time").is_finite()
                    && metric(c, "h3_converge_time").is_finite()
            };
            let closer = metric(t, "h2_gap_mean_sigma") < metric(n, "h2_gap_mean_sigma")
                && metric(t, "h3_gap_mean_sigma") < metric(n, "h3_gap_mean_sigma");
            let earlier_time = metric(t, "h2_converge_time") < metric(n, "h2_converge_time")
                && metric(t, "h3_converge_time") < metric(n, "h3_converge_time");
            out.push(Claim {
                claim: c7.into(),
                numbers: format!(
                    "gap over σ level 2: NS {:.2e} → TS {:.2e} m², level 3: {:.4} → {:.4} kg; converged at t = {:.2}/{:.2} s (NS) vs {:.2}/{:.2} s (TS), σ = {:.2}/{:.2} vs {:.2}/{:.2}",
                    metric(n, "h2_gap_mean_sigma"),
                    metric(t, "h2_gap_mean_sigma"),
                    metric(n, "h3_gap_mean_sigma"),
                    metric(t, "h3_gap_mean_sigma"),
                    metric(n, "h2_converge_time"),
                    metric(n, "h3_converge_time"),
                    metric(t, "h2_converge_time"),
                    metric(t, "h3_converge_time"),
                    metric(n, "h2_converge_sigma"),
                    metric(n, "h3_converge_sigma"),
                    metric(t, "h2_converge_sigma"),
                    metric(t, "h3_converge_sigma"),
                ),
                holds: Some(conv(n) && conv(t) && closer && earlier_time),
            });
        }
        _ => out.push(missing(c7)),
    }
}

/// Markdown table of the claims.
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
