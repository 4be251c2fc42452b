//! Claim 7 of the hierarchy experiment (the paper's Sec. V-B) on the runs of one geometry.

use super::claim_core::*;
use crate::run::CaseResult;

/// (σ, t) after which |H_l − H_{l,d}| stays within `eps` for the rest of the run, level 2 (`second`) or the
/// criterion level, from the samples; σ = 1 when that happens only after the motion, NaN if never.
pub fn settles(c: &CaseResult, second: bool, eps: f64) -> (f64, f64) {
    let gap = |s: &crate::run::Sample| if second { level2_gap(s) } else { s.h - s.hd };
    let last_moving = c.samples.iter().rposition(|s| s.moving);
    let mut at = None;
    for (i, s) in c.samples.iter().enumerate().rev() {
        if gap(s).abs() <= eps {
            at = Some((i, s));
        } else {
            break;
        }
    }
    match at {
        None => (f64::NAN, f64::NAN),
        Some((i, s)) => {
            let sigma = if s.moving {
                s.sigma
            } else if last_moving.is_some_and(|m| i > m) {
                1.0
            } else {
                0.0
            };
            (sigma, s.t)
        }
    }
}

/// Whether a run ends within ε of H_{l,d} on level 2 and the criterion level (each level's `converge_eps`).
pub fn ends_within(c: &CaseResult) -> bool {
    let eps = [c.metric("h2_converge_eps"), c.metric("h3_converge_eps")];
    c.samples
        .last()
        .is_some_and(|s| level2_gap(s).abs() <= eps[0] && (s.h - s.hd).abs() <= eps[1])
}

/// H_2 − H_{2,d} of a sample (NaN without a second level).
fn level2_gap(s: &crate::run::Sample) -> f64 {
    match (s.h2, s.hd2) {
        (Some(h), Some(hd)) => h - hd,
        _ => f64::NAN,
    }
}

pub const CLAIM7: &str = "(7) both auxiliary levels converge to their local minima, and with time scaling they achieve \
                      better performance and converge faster: TS_Hd ends within ε of H_{l,d} on both levels, its \
                      mean gap over σ and its largest gap over σ ∈ [0.2, 0.95] are below NS's on both levels; \
                      the instant of convergence (in σ and in t) is shown for ε × 0.1 … 10";

pub fn claim7(r: &Runs) -> Eval {
    let (Some(n), Some(t)) = (r.base("ns"), r.base("ts_hd")) else {
        return missing();
    };
    let both =
        |c: &CaseResult, k: &str| [c.metric(&format!("h2_{k}")), c.metric(&format!("h3_{k}"))];
    let (gn, gt) = (both(n, "gap_mean_sigma"), both(t, "gap_mean_sigma"));
    let (bn, bt) = (both(n, "gap_max_band"), both(t, "gap_max_band"));
    let eps = [n.metric("h2_converge_eps"), n.metric("h3_converge_eps")];
    let closer = gt[0] < gn[0] && gt[1] < gn[1];
    let tighter = bt[0] < bn[0] && bt[1] < bn[1];
    // the convergence instant over an ε sweep: how often TS is earlier, in σ and in t
    let (mut earlier_sigma, mut earlier_time, mut total) = (0, 0, 0);
    for (level, second) in [(0, true), (1, false)] {
        for f in EPS_SWEEP {
            let (sn, tn) = settles(n, second, f * eps[level]);
            let (st, tt) = settles(t, second, f * eps[level]);
            total += 1;
            earlier_sigma += usize::from(st < sn || (st.is_finite() && sn.is_nan()));
            earlier_time += usize::from(tt < tn || (tt.is_finite() && tn.is_nan()));
        }
    }
    let ratio = (bt[0] / bn[0]).max(bt[1] / bn[1]);
    eval(
        format!(
            "mean gap over σ level 2: NS {:.2e} → TS {:.2e}, level 3: {:.4} → {:.4} kg; largest gap over σ ∈ [0.2, 0.95] level 2: {:.2e} → {:.2e}, level 3: {:.4} → {:.4} kg; both end within ε: NS {}, TS {}; TS converges earlier for {earlier_sigma} of {total} (level, ε) pairs in σ, {earlier_time} of {total} in t",
            gn[0], gt[0], gn[1], gt[1], bn[0], bt[0], bn[1], bt[1],
            if ends_within(n) { "yes" } else { "no" },
            if ends_within(t) { "yes" } else { "no" },
        ),
        Some(ends_within(t) && closer && tighter),
        ratio,
    )
}
