//! What a reader sees first: the run's terminal summary, the one-screen summary of the report, and the legend of
//! the limit flags.

use crate::run::CaseResult;

/// The legend of the flags [`super::tables::table`] puts on the cases shown (empty when none is flagged).
pub fn flag_legend(cases: &[&CaseResult]) -> String {
    let count = |f: &dyn Fn(&CaseResult) -> bool| cases.iter().filter(|c| f(c)).count();
    let mut lines = Vec::new();
    let tau = count(&|c| c.metric("tau_limit_ratio_max") > 1.0);
    if tau > 0 {
        lines.push(format!(
            "**(τ > τ_max)**: {tau} of {} runs commanded more than a joint's URDF effort limit somewhere \
             (`tau_limit_ratio_max` > 1; nothing clips torques, so the result is not achievable on the real robot \
             as simulated: slow the path down or lower the gains)",
            cases.len()
        ));
    }
    let qd = count(&|c| c.metric("qd_limit_ratio_max") > 1.0);
    if qd > 0 {
        lines.push(format!(
            "**(q̇ > q̇_max)**: {qd} of {} runs moved a joint faster than its URDF velocity limit somewhere \
             (`qd_limit_ratio_max` > 1; nothing limits joint speeds: mostly the null space's self-motion, in the \
             rests and at the start of a segment, where it reconfigures for the new direction)",
            cases.len()
        ));
    }
    let q = count(&|c| c.metric("joint_limit_margin_min") < 0.0);
    if q > 0 {
        lines.push(format!(
            "**(q beyond a limit)**: {q} of {} runs moved a joint past its URDF position limit \
             (`joint_limit_margin_min` < 0; no controller avoids joint limits)",
            cases.len()
        ));
    }
    let fixed = count(&|c| c.metric("null_space_mobility") < crate::run::setup::IMMOBILE_CRITERION);
    if fixed > 0 {
        lines.push(format!(
            "**(criterion fixed in the null space)**: {fixed} of {} runs start where self-motion cannot change \
             the criterion (`null_space_mobility` below {:e})",
            cases.len(),
            crate::run::setup::IMMOBILE_CRITERION
        ));
    }
    lines.join("\n\n")
}

/// The line of `experiment` in the report's summary: TS_Hd − each other method over its runs at the file's own
/// parameters (no variant, no sweep point), see [`against_ts_hd`].
pub fn study_line(cases: &[CaseResult], experiment: &str) -> Option<String> {
    let runs: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.key.experiment == experiment && !c.is_variant() && c.key.sweep.is_empty())
        .collect();
    against_ts_hd(&runs, "kg")
}

/// `(n = k): other ±x unit at ±t s; …`: TS_Hd − each other method on the mean criterion over σ and the cycle
/// time, paired over `runs` (None without TS_Hd and another method).
pub fn against_ts_hd(runs: &[&CaseResult], unit: &str) -> Option<String> {
    let pairs = super::comparisons::compare(runs);
    let against: Vec<String> = pairs
        .iter()
        .filter(|p| p.metric == "h_mean_sigma" && (p.a == "ts_hd" || p.b == "ts_hd"))
        .map(|p| {
            let (other, sign) = if p.a == "ts_hd" {
                (&p.b, 1.0)
            } else {
                (&p.a, -1.0)
            };
            let time = pairs
                .iter()
                .find(|q| q.metric == "cycle_time" && q.a == p.a && q.b == p.b)
                .map(|q| format!(" at {:+.2} s", sign * q.mean_diff))
                .unwrap_or_default();
            format!("{other} {:+.4} {unit}{time}", sign * p.mean_diff)
        })
        .collect();
    let n = pairs.first().map(|p| p.n).unwrap_or(0);
    (!against.is_empty()).then(|| format!("(n = {n}): {}", against.join("; ")))
}

/// What a run prints when it ends, per experiment: per method the number of cases it ran (sweeps, variants and
/// scenarios included) and, over its runs at the file's own parameters, the median cycle time \[s\] and the median
/// mean criterion over σ; warnings for runs past an effort or position limit; and a last line with TS_Hd − each
/// other method (paired over the scenarios, or the one path).
pub fn summary(loaded: &[crate::study::LoadedExperiment], cases: &[CaseResult]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    for l in loaded {
        let all: Vec<&CaseResult> = cases
            .iter()
            .filter(|c| c.key.experiment == l.base.name)
            .collect();
        let mine: Vec<&CaseResult> = all
            .iter()
            .copied()
            .filter(|c| !c.is_variant() && c.key.sweep.is_empty())
            .collect();
        let mut methods: Vec<&str> = Vec::new();
        for c in &all {
            if !methods.contains(&c.key.method.as_str()) {
                methods.push(&c.key.method);
            }
        }
        if methods.is_empty() {
            continue;
        }
        let unit = if l.base.criterion == "reflected_mass" {
            "kg"
        } else {
            "criterion units"
        };
        let runs = mine.iter().filter(|c| c.key.method == methods[0]).count();
        let _ = writeln!(
            s,
            "{} ({} cases; medians over the {runs} run{} per method at the file's own parameters)\n  {:<26} {:>5} {:>22} {:>28}   in the figures",
            l.base.name,
            all.len(),
            if runs == 1 { "" } else { "s" },
            "method",
            "cases",
            "median cycle time [s]",
            format!("median mean H over σ [{unit}]")
        );
        for m in &methods {
            let median = |metric: &str| {
                let mut v: Vec<f64> = mine
                    .iter()
                    .filter(|c| c.key.method == *m)
                    .map(|c| c.metric(metric))
                    .filter(|x| x.is_finite())
                    .collect();
                v.sort_by(f64::total_cmp);
                super::median_of_sorted(&v)
            };
            let n = all.iter().filter(|c| c.key.method == *m).count();
            let _ = writeln!(
                s,
                "  {m:<26} {n:>5} {:>22.3} {:>28.4}   {}",
                median("cycle_time"),
                median("h_mean_sigma"),
                super::comparisons::method_label(m)
            );
        }
        for (what, flagged) in [
            (
                "commanded more than an effort limit (tau_limit_ratio_max > 1)",
                all.iter()
                    .filter(|c| c.metric("tau_limit_ratio_max") > 1.0)
                    .map(|c| c.id.as_str())
                    .collect::<Vec<_>>(),
            ),
            (
                "moved a joint faster than its velocity limit (qd_limit_ratio_max > 1)",
                all.iter()
                    .filter(|c| c.metric("qd_limit_ratio_max") > 1.0)
                    .map(|c| c.id.as_str())
                    .collect::<Vec<_>>(),
            ),
            (
                "moved a joint past its position limit (joint_limit_margin_min < 0)",
                all.iter()
                    .filter(|c| c.metric("joint_limit_margin_min") < 0.0)
                    .map(|c| c.id.as_str())
                    .collect::<Vec<_>>(),
            ),
        ] {
            if !flagged.is_empty() {
                let shown: Vec<&str> = flagged.iter().take(3).copied().collect();
                let _ = writeln!(
                    s,
                    "  warning: {} of {} cases {what}: {}{}",
                    flagged.len(),
                    all.len(),
                    shown.join(", "),
                    if flagged.len() > 3 { ", …" } else { "" }
                );
            }
        }
        if let Some(line) = against_ts_hd(&mine, unit) {
            let _ = writeln!(s, "  TS_Hd − other, mean H over σ {line}");
        }
    }
    s
}
