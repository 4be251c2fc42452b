//! Claims 1–6 of the single-task experiment (the paper's Sec. IV), each on the runs of one geometry.

use super::claim_core::*;
use super::fronts;
use crate::run::CaseResult;

pub const CLAIM1: &str = "(1) NS without TS: m_u rises over the largest portion of the motion in all motion segments \
                      (Ḣ > 0 on more than half of each segment's path progress σ, `hdot_pos_frac_sigma@segK`)";

pub fn claim1(r: &Runs) -> Eval {
    let Some(ns) = r.base("ns") else {
        return missing();
    };
    let fracs: Vec<(String, f64)> = r
        .judged(ns)
        .into_iter()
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
    let least = fracs.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
    eval(
        format!("Ḣ > 0 over σ: {numbers}"),
        Some(fracs.iter().all(|(_, f)| *f > 0.5)),
        least,
    )
}

pub const CLAIM2: &str = "(2) every TS law lowers m_u significantly on 1→3 and 3→4, at the price of extra cycle time: \
                      each law closes at least 25 % of NS's mean gap to H_d over σ on both segments \
                      ((h_NS − h_TS) / gap_NS with h the mean m_u over σ; a quarter of the way from NS to m_u,d is \
                      the least a reader of Fig. 3 would call a significant decrease, and a share does not \
                      depend on how close NS already is to H_d) and takes longer than NS (the decrease in grams, \
                      and each law's share at matched extra time read off its sweep, shown beside)";

/// The segment numbers of the paper's 1→3 and 3→4 in `ns`'s path (None if one is missing).
fn paper_segments(ns: &CaseResult) -> Option<Vec<usize>> {
    PAPER_SEGMENTS.iter().map(|l| seg(ns, l)).collect()
}

pub fn claim2(r: &Runs) -> Eval {
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing();
    };
    let Some(segs) = paper_segments(ns) else {
        return missing();
    };
    let h = |c: &CaseResult, k: usize| c.metric(&format!("h_mean_sigma@seg{k}"));
    let gap = |c: &CaseResult, k: usize| c.metric(&format!("hd_gap_mean_sigma@seg{k}"));
    let mut nums = vec![format!(
        "NS: m_u {} kg, gap to H_d {} kg",
        segs.iter()
            .map(|k| format!("{:.3}", h(ns, *k)))
            .collect::<Vec<_>>()
            .join(" / "),
        segs.iter()
            .map(|k| format!("{:.4}", gap(ns, *k)))
            .collect::<Vec<_>>()
            .join(" / ")
    )];
    let mut short = Vec::new();
    let mut slower = true;
    let mut least = f64::INFINITY;
    for (m, t) in TS.iter().zip(&ts) {
        let mut parts = Vec::new();
        for (k, label) in segs.iter().zip(PAPER_SEGMENTS) {
            let closed = (h(ns, *k) - h(t, *k)) / gap(ns, *k);
            least = least.min(if closed.is_nan() {
                f64::NEG_INFINITY
            } else {
                closed
            });
            parts.push(format!(
                "{:.3} kg ({:.0} % closed, {:+.1} g)",
                h(t, *k),
                100.0 * closed,
                1e3 * (h(t, *k) - h(ns, *k))
            ));
            if closed.is_nan() || closed < MIN_GAP_CLOSED {
                short.push(format!("{m} on {label}"));
            }
        }
        slower &= t.metric("cycle_time") > ns.metric("cycle_time");
        nums.push(format!(
            "{m}: {}, +{:.0} % time",
            parts.join(" / "),
            t.metric("extra_time_pct")
        ));
    }
    if !short.is_empty() {
        nums.push(format!("below 25 %: {}", short.join(", ")));
    }
    nums.push(matched_time(r, ns, &ts, &segs));
    eval(nums.join("; "), Some(short.is_empty() && slower), least)
}

pub const CLAIM2_TUNED: &str = "(2) with every law at its best on each geometry: as above, each law's run the one of the \
                                same grid of gains as claim 3_tuned's (the same number of runs per law) that closes \
                                the most of NS's gap on the worse of 1→3 and 3→4, among its runs slower than NS";

/// Claim (2) with each law's best run of its grid (the runs of `r`; a tuned group holds the declared grid).
pub fn claim2_tuned(r: &Runs) -> Eval {
    let Some(ns) = r.base("ns") else {
        return missing();
    };
    let Some(segs) = paper_segments(ns) else {
        return missing();
    };
    let h = |c: &CaseResult, k: usize| c.metric(&format!("h_mean_sigma@seg{k}"));
    let gap = |k: usize| ns.metric(&format!("hd_gap_mean_sigma@seg{k}"));
    // the share closed on the worse segment (a NaN share counts as none)
    let worse = |c: &CaseResult| {
        segs.iter()
            .map(|k| (h(ns, *k) - h(c, *k)) / gap(*k))
            .map(|f| if f.is_nan() { f64::NEG_INFINITY } else { f })
            .fold(f64::INFINITY, f64::min)
    };
    let mut nums = Vec::new();
    let mut least = f64::INFINITY;
    for m in TS {
        let runs = r.all(m);
        let best = runs
            .iter()
            .filter(|c| c.metric("cycle_time") > ns.metric("cycle_time"))
            .map(|c| (worse(c), *c))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let Some((f, c)) = best else {
            least = f64::NEG_INFINITY;
            nums.push(format!("{m}: none of {} runs slower than NS", runs.len()));
            continue;
        };
        least = least.min(f);
        nums.push(format!(
            "{m}: {:.0} % at best of {} runs ({}; +{:.0} % time)",
            100.0 * f,
            runs.len(),
            segs.iter()
                .map(|k| format!("{:+.1} g", 1e3 * (h(c, *k) - h(ns, *k))))
                .collect::<Vec<_>>()
                .join(" / "),
            c.metric("extra_time_pct")
        ));
    }
    eval(nums.join("; "), Some(least >= MIN_GAP_CLOSED), least)
}

/// Claim 2 at matched extra time: each law's share of NS's gap closed on `segs`, read off the lower envelope of
/// its sweep (cycle time, mean m_u over σ on the segment) at the cycle time of the law whose own gains are the
/// fastest, so every law is compared at the same extra time (not part of the verdict).
fn matched_time(r: &Runs, ns: &CaseResult, ts: &[&CaseResult], segs: &[usize]) -> String {
    let at = ts
        .iter()
        .map(|c| c.metric("cycle_time"))
        .fold(f64::INFINITY, f64::min);
    let extra = 100.0 * (at / ns.metric("cycle_time") - 1.0);
    let mut parts = Vec::new();
    for m in TS {
        let mut each = Vec::new();
        for k in segs {
            let env =
                fronts::lower_envelope(&fronts::front(&r.all(m), &format!("h_mean_sigma@seg{k}")));
            let covered = env.len() >= 2 && env[0].0 <= at && at <= env[env.len() - 1].0;
            let gap = ns.metric(&format!("hd_gap_mean_sigma@seg{k}"));
            let h_ns = ns.metric(&format!("h_mean_sigma@seg{k}"));
            each.push(if covered {
                let h = fronts::interpolate(&env, at);
                format!(
                    "{:.0} % ({:+.1} g)",
                    100.0 * (h_ns - h) / gap,
                    1e3 * (h - h_ns)
                )
            } else {
                "outside its front".into()
            });
        }
        parts.push(format!("{m} {}", each.join(" / ")));
    }
    format!(
        "at matched extra time +{extra:.0} % (sweep envelopes): {}",
        parts.join(", ")
    )
}

pub const CLAIM3: &str = "(3) TS_Hd keeps m_u closest to H_d at equal cycle time: over every cycle time both gain-sweep \
                      fronts cover, its mean gap to H_d over σ is below TS_G's and TS_GH's (each front the lower \
                      envelope of its sweep points, linear between them; also given within 2 % and 5 % of NS's \
                      gap, and on the sweeps joined as they are)";

pub const CLAIM3_TOLERANT: &str =
    "(3) as above, with a tolerance: TS_Hd's envelope counts as lower where it is below the \
                               other law's plus the stated fraction of NS's mean gap to H_d over σ";

pub const CLAIM3_TUNED: &str = "(3) with every law at its best on each geometry: as above, each law's front the lower \
                                envelope of the same grid of gains on every geometry (its K_H sweep and the file's K_H, \
                                each at every K_Ḣ of the design: the same number of runs per law)";

/// Claim (3) on the envelopes with a tolerance of `tol` × NS's gap.
pub fn claim3_within(r: &Runs, tol: f64) -> Eval {
    let ns_gap = r
        .base("ns")
        .map_or(f64::NAN, |c| c.metric("hd_gap_mean_sigma"));
    let raw = |m: &str| fronts::lower_envelope(&fronts::front(&r.all(m), "hd_gap_mean_sigma"));
    let hd = raw("ts_hd");
    let mut nums = Vec::new();
    let mut least = f64::INFINITY;
    for m in ["ts_g", "ts_gh"] {
        let Some((f, lo, hi)) = fronts::lower_fraction(&hd, &raw(m), tol * ns_gap) else {
            return missing();
        };
        least = least.min(f);
        nums.push(format!(
            "vs {m}: lower or within {:.4} kg on {:.0} % of {lo:.2}–{hi:.2} s",
            tol * ns_gap,
            100.0 * f
        ));
    }
    eval(nums.join("; "), Some(least == 1.0), least)
}

pub fn claim3(r: &Runs) -> Eval {
    let ns_gap = r
        .base("ns")
        .map_or(f64::NAN, |c| c.metric("hd_gap_mean_sigma"));
    let raw = |m: &str| fronts::front(&r.all(m), "hd_gap_mean_sigma");
    let hd = fronts::lower_envelope(&raw("ts_hd"));
    let mut nums = Vec::new();
    let mut holds = true;
    let mut least = f64::INFINITY;
    for m in ["ts_g", "ts_gh"] {
        let other = fronts::lower_envelope(&raw(m));
        let Some((f, lo, hi)) = fronts::lower_fraction(&hd, &other, 0.0) else {
            return missing();
        };
        let within =
            |tol: f64| fronts::lower_fraction(&hd, &other, tol * ns_gap).map_or(f64::NAN, |v| v.0);
        let joined = fronts::lower_fraction(&raw("ts_hd"), &raw(m), 0.0).map_or(f64::NAN, |v| v.0);
        holds &= f == 1.0;
        least = least.min(f);
        nums.push(format!(
            "vs {m}: lower on {:.0} % of {lo:.2}–{hi:.2} s (within 2 % of NS's gap {:.0} %, 5 % {:.0} %; sweeps \
             joined as they are {:.0} %)",
            100.0 * f,
            100.0 * within(0.02),
            100.0 * within(0.05),
            100.0 * joined
        ));
    }
    let rising: Vec<String> = ["ts_hd", "ts_g", "ts_gh"]
        .iter()
        .map(|m| {
            let f = raw(m);
            format!("{m} {} of {}", fronts::rising_points(&f), f.len())
        })
        .collect();
    nums.push(format!(
        "points above the envelope (a front that rises with cycle time): {}",
        rising.join(", ")
    ));
    let widest = ["ts_hd", "ts_g", "ts_gh"]
        .iter()
        .flat_map(|m| {
            raw(m)
                .windows(2)
                .map(|w| w[1].0 - w[0].0)
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    nums.push(format!(
        "widest gap between neighbouring sweep points {widest:.2} s"
    ));
    eval(nums.join("; "), Some(holds), least)
}

/// σ at which TS_GH first saw h′_n < 0 on segment k (0-based; 0 for its rest), if it did.
fn first_concave_sigma(gh: &CaseResult, k: usize) -> Option<f64> {
    gh.samples
        .iter()
        .find(|s| s.segment == k && s.curvature.is_some_and(|c| c < 0.0))
        .map(|s| s.sigma)
}

pub const CLAIM4: &str = "(4) the performance of TS_G and TS_GH is identical for all motion segments except 3→4 \
                      (segment durations within 1 %; where TS_GH's h′_n < 0 is shown as the mechanism)";

pub fn claim4(r: &Runs) -> Eval {
    let (Some(g), Some(gh)) = (r.base("ts_g"), r.base("ts_gh")) else {
        return missing();
    };
    let n = g.segment_labels.len();
    let differing: Vec<usize> = r
        .judged(g)
        .into_iter()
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
    let others = differing.iter().filter(|k| label(**k) != "3→4").count();
    eval(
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
        Some(others == 0),
        others as f64,
    )
}

pub const CLAIM5: &str = "(5) α stays in [α_min, 1] and is continuous while the robot moves (largest per-step change \
                      between moving samples < 0.05; the paper's path has no rests, and under \
                      `scaling.in_rests = \"nominal\"` the clock steps between 1 and the law's α at a rest's ends, \
                      where the reference stands still) — by construction: the command is clipped and filtered, so \
                      this is a check, not evidence";

pub fn claim5(r: &Runs, alpha_min: f64) -> Eval {
    let ts: Vec<&CaseResult> = r
        .cases
        .iter()
        .copied()
        .filter(|c| c.key.method.starts_with("ts_") && !c.samples.is_empty())
        .collect();
    if ts.is_empty() {
        return missing();
    }
    let alphas = || ts.iter().flat_map(|c| c.samples.iter().map(|s| s.alpha));
    let lo = alphas().fold(f64::INFINITY, f64::min);
    let hi = alphas().fold(f64::NEG_INFINITY, f64::max);
    let jump = ts
        .iter()
        .flat_map(|c| {
            c.samples
                .windows(2)
                .filter(|w| w[0].moving && w[1].moving)
                .map(|w| (w[1].alpha - w[0].alpha).abs())
        })
        .fold(0.0, f64::max);
    eval(
        format!(
            "by construction; α ∈ [{lo:.3}, {hi:.3}] over {} TS runs (α_min = {alpha_min}), largest step change {jump:.4}",
            ts.len()
        ),
        Some(lo >= alpha_min - 1e-12 && hi <= 1.0 && jump < MAX_ALPHA_STEP),
        jump,
    )
}

pub const CLAIM6: &str =
    "(6) time scaling leaves the geometry alone: path_dev_max of every TS law ≤ 2 × that of NS \
                      (along-path lag and its time shown beside)";

pub fn claim6(r: &Runs) -> Eval {
    let (Some(ns), Some(ts)) = (
        r.base("ns"),
        TS.iter().map(|m| r.base(m)).collect::<Option<Vec<_>>>(),
    ) else {
        return missing();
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
    let ratio = ts
        .iter()
        .map(|c| c.metric("path_dev_max") / base)
        .fold(0.0, f64::max);
    eval(
        nums.join("; "),
        Some(ts.iter().all(|c| c.metric("path_dev_max") <= 2.0 * base)),
        ratio,
    )
}
