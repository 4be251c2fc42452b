//! The generated `reports/` directory: README.md (what ran, definitions, tables, claims, limitations),
//! metrics.csv, timings.json (machine dependent, never gated) and trade-off fronts.

pub use super::evaluate::{
    across_of, across_robots, calibrate, evaluate_calibrations, evaluate_claims,
    evaluate_comparisons, evaluate_study_headroom, has_intervals, ExperimentInfo, ReportContext,
};
use crate::report::claims;
use crate::run::CaseResult;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The metric-definitions table, generated from [`crate::run::metrics::DEFINITIONS`].
pub fn metric_definitions() -> String {
    let mut s = String::from("| metric | definition | unit |\n|---|---|---|\n");
    for d in crate::run::metrics::DEFINITIONS {
        let key = if d.per_segment {
            format!("`{}`, `{}@segK`", d.key, d.key)
        } else {
            format!("`{}`", d.key)
        };
        let _ = writeln!(s, "| {key} | {} | {} |", d.definition, d.unit);
    }
    s.push_str(
        "\nSuffix `@segK`: the metric over segment K only (K = 1… in path order). `{i}`: hierarchy level i, the \
         primary task being level 1. Means over σ, not over time, are the fair criterion average across methods \
         with different timing.\n",
    );
    s
}

const KNOWN_LIMITATIONS: &str = "\
- Simulation only: rigid bodies, no joint friction, no sensor noise, no torque ripple. The LWR carries a documented
  armature of 0.01 kg·m² per joint (see the repository README), which is a modelling choice, not an identified value.
- H_d is a local quantity: the next constrained minimum from the current configuration, found by a bounded,
  warm-started descent; steps that spend the iteration budget are counted in `hd_not_converged_count`.
- TS_GH probes the second difference at a fixed distance along Zᵀh_n/|Zᵀh_n| (the paper's Δt·|h_n| vanishes at an
  extremum). Its verdict \"concave\" fires on the whole concave flank of H, not only near a maximum.
- Gains are the ones in the experiment files; the comparison is only as fair as the shared controller allows.
- The energy tank (`run::energy`) is charged only through the scaling's own port P_α = α̇ ẋᵀΛx′ (slowing down
  while moving); it is not refilled from the impedance's dissipation as in Ferraguti et al., and it is integrated
  causally with the velocity at the start of each step (the trapezoid ledger of the same energy differs by the
  change of ẋ within a step, < 1 % of the injected energy here).
- Timings (`timings.json`) depend on the machine and are never gated.
";

fn fmt(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.4}")
    }
}

/// Markdown table: rows = cases of one experiment (sorted by id), columns = metrics.
pub fn table(cases: &[&CaseResult], columns: &[(String, String)]) -> String {
    let mut s = String::from("| case |");
    for (_, title) in columns {
        let _ = write!(s, " {title} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(columns.len()));
    s.push('\n');
    let mut sorted: Vec<&&CaseResult> = cases.iter().collect();
    sorted.sort_by(|a, b| a.id.cmp(&b.id));
    for c in sorted {
        let _ = write!(s, "| `{}`{} |", c.id, limit_flags(c));
        for (key, _) in columns {
            let _ = write!(
                s,
                " {} |",
                fmt(c.metrics.get(key).copied().unwrap_or(f64::NAN))
            );
        }
        s.push('\n');
    }
    let keys: Vec<String> = columns
        .iter()
        .map(|(key, title)| format!("{title}: `{key}`"))
        .collect();
    let _ = writeln!(
        s,
        "\nColumns and their metric keys (defined under Metrics): {}.",
        keys.join("; ")
    );
    let legend = super::summary::flag_legend(cases);
    if !legend.is_empty() {
        let _ = writeln!(s, "\n{legend}");
    }
    s
}

/// A run whose torque exceeded an effort limit, or whose joints left their position limits, somewhere (nothing
/// clips torques and no controller avoids joint limits), or whose criterion self-motion cannot change near the
/// start, is flagged.
fn limit_flags(c: &CaseResult) -> String {
    let mut flags = String::new();
    if c.metric("tau_limit_ratio_max") > 1.0 {
        flags.push_str(" (τ > τ_max)");
    }
    if c.metric("qd_limit_ratio_max") > 1.0 {
        flags.push_str(" (q̇ > q̇_max)");
    }
    if c.metric("joint_limit_margin_min") < 0.0 {
        flags.push_str(" (q beyond a limit)");
    }
    if c.metric("null_space_mobility") < crate::run::setup::IMMOBILE_CRITERION {
        flags.push_str(" (criterion fixed in the null space)");
    }
    flags
}

/// Columns of the per-experiment tables.
pub fn columns_for(first: &CaseResult, hierarchy: bool) -> Vec<(String, String)> {
    let c = |k: &str, t: &str| (k.to_string(), t.to_string());
    if hierarchy {
        return vec![
            c("cycle_time", "cycle [s]"),
            c("extra_time_pct", "extra [%]"),
            c("h2_mean_sigma", "H2 mean σ [m²]"),
            c("h2_gap_mean_sigma", "H2 gap to H2,d mean σ [m²]"),
            c("h3_mean_sigma", "m_u mean σ [kg]"),
            c("h3_gap_mean_sigma", "m_u gap to m_u,d mean σ [kg]"),
            c("h2_converge_time", "H2 conv. [s]"),
            c("h3_converge_time", "m_u conv. [s]"),
            c("h2_final", "H2 final [m²]"),
            c("h3_final", "m_u final [kg]"),
            c("path_dev_max", "path dev. [m]"),
            c("alpha_observed_min", "α min [–]"),
        ];
    }
    let mut cols = vec![
        c("cycle_time", "cycle [s]"),
        c("extra_time_pct", "extra [%]"),
        c("h_mean_sigma", "m_u mean σ [kg]"),
        c("hd_gap_mean_sigma", "gap to H_d [kg]"),
    ];
    for label in ["1→2", "1→3", "3→4"] {
        if let Some(k) = first.segment_labels.iter().position(|l| l == label) {
            cols.push((
                format!("h_mean_sigma@seg{}", k + 1),
                format!("m_u {label} [kg]"),
            ));
        }
    }
    cols.extend([
        c("hdot_pos_frac", "share of steps with Ḣ > 0 [–]"),
        c("path_dev_max", "path dev. [m]"),
        c("orient_dev_max", "orient. dev. [rad]"),
        c("track_err_max", "track err. [m]"),
        c("alpha_observed_min", "α min [–]"),
        c("time_at_alpha_min", "t at α_min [s]"),
        c(
            "hd_not_converged_count",
            "H_d searches out of iterations [–]",
        ),
    ]);
    cols
}

/// `case,metric,value` sorted by case then metric.
pub fn metrics_csv(cases: &[CaseResult]) -> String {
    let mut rows: BTreeMap<(&str, &str), f64> = BTreeMap::new();
    for c in cases {
        for (k, v) in &c.metrics {
            rows.insert((&c.id, k), *v);
        }
    }
    let mut s = String::from("case,metric,value\n");
    for ((c, k), v) in rows {
        let val = if v.is_finite() {
            format!("{v:?}")
        } else {
            String::new()
        };
        let _ = writeln!(s, "{c},{k},{val}");
    }
    s
}

/// `metrics_wide.csv`: one row per case (sorted by id), one column per metric (sorted by key; empty where a case
/// has no such metric or it is not finite), for tools that expect a table.
pub fn metrics_wide_csv(cases: &[CaseResult]) -> String {
    let keys: std::collections::BTreeSet<&str> = cases
        .iter()
        .flat_map(|c| c.metrics.keys().map(String::as_str))
        .collect();
    let mut sorted: Vec<&CaseResult> = cases.iter().collect();
    sorted.sort_by(|a, b| a.id.cmp(&b.id));
    let quote = |t: &str| {
        if t.contains([',', '"', '\n']) {
            format!("\"{}\"", t.replace('"', "\"\""))
        } else {
            t.to_string()
        }
    };
    let mut s = String::from("case");
    for k in &keys {
        s.push(',');
        s.push_str(&quote(k));
    }
    s.push('\n');
    for c in sorted {
        s.push_str(&quote(&c.id));
        for k in &keys {
            s.push(',');
            if let Some(v) = c.metrics.get(*k).filter(|v| v.is_finite()) {
                let _ = write!(s, "{v:?}");
            }
        }
        s.push('\n');
    }
    s
}

/// Per-step controller cost per case (machine dependent).
pub fn timings_json(cases: &[CaseResult]) -> String {
    let map: BTreeMap<&str, BTreeMap<&str, f64>> = cases
        .iter()
        .map(|c| {
            let mut t = BTreeMap::from([
                ("step_p50_us", c.step_cost_us[0]),
                ("step_p99_us", c.step_cost_us[1]),
                ("case_s", c.wall_seconds),
            ]);
            if let Some(o) = &c.oracle {
                t.insert("oracle_search_s", o.search_seconds);
            }
            (c.id.as_str(), t)
        })
        .collect();
    serde_json::to_string_pretty(&map).unwrap_or_default() + "\n"
}

/// Indices of the Pareto-optimal points (minimise both coordinates).
pub fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            let (xi, yi) = points[i];
            xi.is_finite()
                && yi.is_finite()
                && !points
                    .iter()
                    .enumerate()
                    .any(|(j, &(xj, yj))| j != i && xj <= xi && yj <= yi && (xj < xi || yj < yi))
        })
        .collect()
}

/// `reports/README.md` from the cases and their claims and calibrations ([`evaluate_claims`],
/// [`evaluate_calibrations`]).
pub fn render_readme(
    ctx: &ReportContext,
    cases: &[CaseResult],
    claims_by_experiment: &std::collections::BTreeMap<String, Vec<claims::Claim>>,
    calibrations: &std::collections::BTreeMap<String, super::calibration::Calibration>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# tsbench reports\n");
    let _ = writeln!(
        s,
        "Generated by `{}` (tsbench {}). Do not edit: rerun the command.\n",
        ctx.command, ctx.version
    );
    let _ = writeln!(
        s,
        "## Summary\n\nPer study, TS_Hd − each other method on the mean reflected mass over σ [kg] and the cycle \
         time [s], paired over its runs at the file's own parameters (n: scenarios, or 1 for one path; the \
         tables below have the intervals where n ≥ {}). Lower is better.\n",
        super::comparisons::MIN_INTERVAL_N
    );
    for e in &ctx.experiments {
        if let Some(line) = super::summary::study_line(cases, &e.name) {
            let _ = writeln!(s, "- `{}` {line}", e.name);
        }
    }
    let everything: Vec<&CaseResult> = cases.iter().collect();
    let legend = super::summary::flag_legend(&everything);
    if !legend.is_empty() {
        let _ = writeln!(s, "\n{legend}");
    }
    let _ = writeln!(s, "\nExperiments:");
    for e in &ctx.experiments {
        let n = cases.iter().filter(|c| c.key.experiment == e.name).count();
        let _ = write!(
            s,
            "- `{}` ({}): {n} cases; robot `{}`, {} simulated joints",
            e.name,
            e.file,
            e.robot,
            e.joints.len()
        );
        if e.held.is_empty() {
            s.push('\n');
        } else {
            let _ = writeln!(
                s,
                "; held [rad or m]: {}",
                crate::robot::select::describe(&e.held)
            );
        }
    }
    let _ = writeln!(s, "\nFiles: `metrics.json` (deterministic metrics, gated by `tsbench check`), `metrics.csv` (the same, long: case, metric, value), `metrics_wide.csv` (one row per case, one column per metric), `claims.json` (the verdicts below), `comparisons.json` (the paired tables), `timings.json` (per-step controller cost, machine dependent, never gated), `report.html` (this report as one self-contained page: sortable tables, interactive fronts, the figures), `traces/` (per-case CSV with q, q̇, τ and the end-effector; units in `traces/columns.csv`; not committed), figures below.\n");
    let comparisons = evaluate_comparisons(ctx, cases);
    if !comparisons.is_empty() {
        let _ = writeln!(
            s,
            "## Paired comparisons: time scaling against the alternatives\n"
        );
        let _ = writeln!(
            s,
            "Paired over the scenarios of each study (the same random task for both methods; a study of one path \
             pairs its single runs): mean difference a − b with its 95 % confidence interval (percentile bootstrap \
             of the scenarios, {} resamples, fixed seed; none below n = {}), the share of scenarios where a is lower \
             (better: every metric here is lower-is-better) and n. All pairs are in `comparisons.json`.\n",
            super::comparisons::RESAMPLES,
            super::comparisons::MIN_INTERVAL_N
        );
        for (name, pairs) in &comparisons {
            let lead = if pairs.iter().any(|p| p.a == "ts_hd" || p.b == "ts_hd") {
                "ts_hd"
            } else {
                pairs.first().map(|p| p.a.as_str()).unwrap_or("")
            };
            let _ = writeln!(s, "### `{name}` (`{lead}` against every other method)\n");
            s.push_str(&super::comparisons::markdown(pairs, lead));
            let equal = format!("{lead}@equal_time");
            if pairs.iter().any(|p| p.a == equal) {
                let _ = writeln!(
                    s,
                    "\nAt equal cycle time: `{lead}`'s gain sweep interpolated, per scenario, at the other method's \
                     cycle time (n = scenarios whose cycle time the front covers):\n"
                );
                s.push_str(&super::comparisons::markdown(pairs, &equal));
            }
            if has_intervals(pairs) {
                let _ = writeln!(s, "\n![forest plot](forest_{name}.svg)\n");
            } else {
                s.push('\n');
            }
        }
        let across = across_robots(ctx, &comparisons);
        if across.iter().any(|r| r.robot != across[0].robot) {
            let headroom = evaluate_study_headroom(ctx, cases);
            let _ = writeln!(
                s,
                "### Across robots\n\nTS_Hd against equal time and each way of relaxing the task, on every robot's \
                 scenario study: mean of TS_Hd − other on the mean reflected mass over σ, 95 % interval, share of \
                 scenarios where TS_Hd is lower, n; and the share of the oracle's gain over a constant slowdown \
                 that TS_Hd captures at its cycle time, mean [95 % interval], n, where the study has the oracle \
                 (`comparisons.json`: `across_robots`).\n"
            );
            s.push_str(&super::comparisons::across_markdown(&across, &headroom));
            s.push('\n');
        }
    }
    if ctx.experiments.iter().any(|e| e.claims.is_some()) {
        claims_section(&mut s, ctx, claims_by_experiment, calibrations);
    }
    let with_variants: Vec<(String, Vec<super::fidelity::VariantInfo>)> = ctx
        .experiments
        .iter()
        .filter(|e| !e.variants.is_empty())
        .map(|e| (e.name.clone(), e.variants.clone()))
        .collect();
    if !with_variants.is_empty() {
        s.push_str(&super::fidelity::markdown(
            &with_variants,
            cases,
            claims_by_experiment,
        ));
    }
    experiment_sections(&mut s, ctx, cases);
    let _ = writeln!(s, "\n## Metrics\n\n{}", metric_definitions());
    let _ = writeln!(s, "## Known limitations\n\n{KNOWN_LIMITATIONS}");
    s
}

/// The paper's claims of every experiment that declares them, and Fig. 4 under a variant marked `paper`.
fn claims_section(
    s: &mut String,
    ctx: &ReportContext,
    claims_by_experiment: &std::collections::BTreeMap<String, Vec<claims::Claim>>,
    calibrations: &std::collections::BTreeMap<String, super::calibration::Calibration>,
) {
    let _ = writeln!(s, "## The paper's claims\n");
    let _ = writeln!(
        s,
        "Each experiment that declares `claims` is evaluated with its own α_min and segments, under the file's own \
         choices (variant `file`) and under every declared variant with `claims = true`. The criterion direction u \
         follows the current motion and keeps the last motion's direction through a rest \
         (`path.u_switch = \"motion_start\"`) unless an experiment says otherwise. On a family of geometries \
         (`[scenarios]`) a claim is judged per geometry; the row gives the share of geometries where it holds, \
         its 95 % Wilson interval and the median of its headline number (`claims.json`: `fraction`, `ci95`, `n`, \
         `median`, `worst`), and the numbers of the worst geometry. A family's verdict is *holds* when the \
         interval lies above ½, *fails* when it lies below ½, *undecided* otherwise. Claims true by construction \
         (5) are checked and never counted as evidence.\n"
    );
    for (name, rows) in claims_by_experiment {
        let _ = writeln!(s, "### `{name}`\n");
        s.push_str(&claims::markdown(rows));
        s.push('\n');
        let across = across_of(rows);
        if !across.is_empty() {
            let _ = writeln!(
                s,
                "Across the choices the paper leaves open (`[multiverse]`, changed one at a time around the file's \
                 setting; * marks the file's own value). Sensitivity: per axis value, the share of geometries where \
                 the claim holds when only that choice changes (the start axis splits the family by its start). \
                 Robustness: over geometries, the mean share of the design's settings under which it holds, with a \
                 95 % bootstrap interval. Verdict: *holds* (≥ 80 % at the calibrated setting out of sample, or at \
                 the file's setting without a calibration, and no axis value below 50 %), *fails* (≤ 20 % and no \
                 axis value above 50 %), otherwise *depends on* the axes whose values fall on both sides of 50 %.\n"
            );
            if let Some(c) = calibrations.get(name) {
                s.push_str(&super::calibration::markdown(c));
                s.push('\n');
            }
            s.push_str(&super::multiverse::markdown(&across, rows));
            let _ = writeln!(s, "\n![claims across the design](multiverse_{name}.svg)\n");
        }
    }
    for e in &ctx.experiments {
        for v in e
            .variants
            .iter()
            .filter(|v| v.paper && e.hierarchy && !e.scenarios)
        {
            let _ = writeln!(
                s,
                "Fig. 4 of `{}` under the variant that follows the paper's text most closely, `{}` ({}):\n\n\
                 ![Fig. 4, paper variant](fig4_{}_{}.svg)\n",
                e.name,
                v.name,
                v.set.join(", "),
                e.name,
                v.name
            );
        }
    }
}

/// Per experiment: its table, figures and headroom (a scenario study: its case count and headroom).
fn experiment_sections(s: &mut String, ctx: &ReportContext, cases: &[CaseResult]) {
    for e in &ctx.experiments {
        let (name, hierarchy) = (&e.name, &e.hierarchy);
        let mine: Vec<&CaseResult> = cases
            .iter()
            .filter(|c| &c.key.experiment == name && !c.is_variant())
            .collect();
        let Some(first) = mine.first() else { continue };
        if e.scenarios {
            // a scenario study is summarised by its comparisons; its per-case metrics are in metrics.json
            let _ = writeln!(s, "\n## `{name}`\n\n{} cases over scenarios; see the scenario study above and `metrics.json`.\n", mine.len());
            let flagged: Vec<String> = mine
                .iter()
                .filter(|c| !limit_flags(c).is_empty())
                .map(|c| format!("`{}`{}", c.id, limit_flags(c)))
                .collect();
            if !flagged.is_empty() {
                let _ = writeln!(
                    s,
                    "Cases over an effort or velocity limit (max_i |τ_i| / τ_max,i > 1, max_i |q̇_i| / q̇_max,i > 1), beyond a joint's position limit \
                     (torques are never clipped and no controller avoids joint limits), or whose criterion \
                     self-motion cannot change near the start (`null_space_mobility` < 1e-6): {}.\n",
                    flagged.join(", ")
                );
            }
            let study = super::headroom_study::evaluate_study(&mine);
            if !study.is_empty() {
                let _ = writeln!(
                    s,
                    "Headroom captured per scenario, (J_const − J_m) / (J_const − J_oracle) at the method's cycle \
                     time, over the scenarios (`headroom.json`):\n"
                );
                s.push_str(&super::headroom_study::study_markdown(&study));
                s.push('\n');
            }
            continue;
        }
        let _ = writeln!(s, "\n## `{name}`\n");
        s.push_str(&table(&mine, &columns_for(first, *hierarchy)));
        if *hierarchy {
            let _ = writeln!(s, "\n![Fig. 4: the paper's variants](fig4_{name}.svg)\n");
        } else {
            let _ = writeln!(s, "\n![Fig. 3: the paper's variants](fig3_{name}.svg)\n");
        }
        let cal = ctx
            .experiments
            .iter()
            .find(|e| &e.name == name)
            .and_then(|e| e.calibration.as_ref());
        if let Some(cal) = cal {
            let figure = if *hierarchy { "Fig. 4" } else { "Fig. 3" };
            let _ = writeln!(s, "{}\n", super::calibration::caption(cal, &mine, figure));
        }
        let _ = writeln!(
            s,
            "The same layout for the baselines and ablations (NS as the reference):\n\n![baselines](baselines_{name}.svg)\n"
        );
        let _ = writeln!(
            s,
            "Trade-off fronts (Pareto-optimal points ringed):\n\n![fronts](fronts_{name}.svg)\n"
        );
        let headroom = super::headroom::evaluate(&mine);
        if !headroom.is_empty() {
            let _ = writeln!(
                s,
                "Headroom: how much of what slowing down can buy each clock method captures at its own cycle \
                 time, (J_const − J_m) / (J_const − J_oracle), J the oracle's objective, the fronts of the \
                 constant slowdowns and of the offline oracle interpolated in cycle time; and how far each is \
                 from the floor, the mean over σ of the lowest H any configuration on the path reaches \
                 (`floor`, `headroom.json`):\n"
            );
            s.push_str(&super::headroom::markdown(&headroom));
            let searches: Vec<String> = mine
                .iter()
                .filter(|c| c.oracle.is_some())
                .map(|c| format!("`{}` {:.0}", c.id, c.metric("oracle_evaluations")))
                .collect();
            if !searches.is_empty() {
                let _ = writeln!(
                    s,
                    "\nOracle searches, evaluations each (whole closed-loop runs; their wall-clock time on the \
                     machine that ran them is `oracle_search_s` in `timings.json`): {}.",
                    searches.join(", ")
                );
            }
            if let Some(f) = mine.iter().find(|c| c.key.method == "floor") {
                let _ = writeln!(
                    s,
                    "\nFloor (`floor`): {:.4} kg (start sensitivity {:.1e} kg); the run at α ≡ α_min: {:.4} kg in \
                     {:.2} s. The shortest cycle time along the track of H_d at the URDF's effort and velocity \
                     limits (TOPP-RA per segment, rests nominal): {:.3} s (grid effect {:.3} s), the left end of \
                     the fronts (dashed).",
                    f.metric("floor_h_mean_sigma"),
                    f.metric("floor_start_sensitivity"),
                    f.metric("h_mean_sigma"),
                    f.metric("cycle_time"),
                    f.metric("min_cycle_time_hd_track"),
                    f.metric("min_cycle_time_grid_effect"),
                );
            }
            s.push('\n');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_marks_the_non_dominated_points() {
        let pts = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 1.0),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto(&pts), vec![0, 1, 3]);
    }
}
