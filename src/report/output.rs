//! The output directory of a study: every report written at once (through [`write::write_run`]), and `merge`,
//! which rebuilds one study's output from the outputs of its partial runs.

use super::write;
use crate::error::Error;
use crate::methods::table::MethodTable;
use crate::run::CaseResult;
use crate::study::{display_path, load_with, records, LoadedExperiment, Manifest};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `tsbench merge`: combine the outputs of partial runs of one study into exactly what one run writes.
/// Every directory must hold a manifest of the same files and overrides; a case found twice or not at all is an
/// error that names it.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<(), Error> {
    let table = MethodTable::default();
    let mut manifest: Option<Manifest> = None;
    for d in dirs {
        let path = d.join("study.json");
        let text = crate::files::read_bounded(&path, 1 << 24, "study.json").map_err(|e| {
            Error::io(
                &path,
                format!("{e} (not the output of `tsbench run --only/--shard`)"),
            )
        })?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| Error::io(&path, e))?;
        match &manifest {
            None => manifest = Some(m),
            Some(first) if *first == m => {}
            Some(_) => {
                return Err(Error::io(
                    &path,
                    format!(
                        "a different study (files or --set) than {}",
                        dirs[0].join("study.json").display()
                    ),
                ))
            }
        }
    }
    let manifest = manifest.ok_or_else(|| Error::io(out, "merge: no directories given"))?;
    let loaded = load_with(&manifest.files, &table, &manifest.overrides()?)?;
    let mut found: BTreeMap<String, (PathBuf, CaseResult)> = BTreeMap::new();
    for d in dirs {
        let results = d.join("results");
        for case in loaded.iter().flat_map(|l| l.cases.iter()) {
            let id = case.id();
            let record = records::read(&results, &records::file_name(&id), &table, false)
                .map_err(|e| Error::io(&results, e))?;
            if let Some(r) = record {
                if let Some((other, _)) = found.get(&id) {
                    return Err(Error::io(
                        d,
                        format!(
                            "case `{id}` is in both {} and {}",
                            other.display(),
                            d.display()
                        ),
                    ));
                }
                found.insert(id, (d.clone(), r));
            }
        }
    }
    let mut cases = Vec::new();
    let mut missing = Vec::new();
    for case in loaded.iter().flat_map(|l| l.cases.iter()) {
        match found.remove(&case.id()) {
            Some((_, r)) => cases.push(r),
            None => missing.push(case.id()),
        }
    }
    if !missing.is_empty() {
        return Err(Error::io(
            out,
            format!(
                "merge: {} case(s) missing from the directories: {}",
                missing.len(),
                missing.join(", ")
            ),
        ));
    }
    let record = RunRecord {
        command: "tsbench run".into(),
        experiments: loaded.iter().map(|l| l.base.name.clone()).collect(),
        overrides: manifest.overrides.clone(),
        only: Vec::new(),
        shard: None,
    };
    check_overwrite(out, &record, force)?;
    let _lock = write::claim_output(out).map_err(|e| Error::io(out, e))?;
    // shards run without traces keep no joint traces: the merged run then writes none either
    let without_traces = cases.iter().any(|c| c.joint_trace.is_empty());
    write_reports(out, &loaded, &cases, &record, None, without_traces)
}

/// What produced an output directory, kept as `run.json` in it: a later run may replace the directory only if
/// it is the same request (or with `--force`), so a run never silently overwrites another study's results.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunRecord {
    /// the command that wrote the directory (`tsbench run` also for a merge, which writes what one run writes)
    pub command: String,
    /// the experiments' names, in run order
    pub experiments: Vec<String>,
    /// the overrides, `key=value`
    pub overrides: Vec<String>,
    /// the `--only` patterns and the `--shard` (empty: the whole study)
    pub only: Vec<String>,
    pub shard: Option<String>,
}

/// The command recorded by `tsbench all`; like any other, it may replace only what the same request wrote (the
/// same experiments and overrides).
pub const ALL_COMMAND: &str = "cargo run --release -- all";

/// Refuse to write `record`'s results into `out` when `out` holds the metrics of a different request (another
/// command, other experiments, other overrides or another selection), unless `force`.
pub fn check_overwrite(out: &Path, record: &RunRecord, force: bool) -> Result<(), Error> {
    if force || !out.join("metrics.json").exists() {
        return Ok(());
    }
    let previous: Option<RunRecord> =
        crate::files::read_bounded(&out.join("run.json"), 1 << 20, "run.json")
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
    match previous {
        Some(p) if p == *record => Ok(()),
        Some(p) => Err(Error::io(
            out,
            format!(
                "holds the results of `{}` over {} ({} override(s){}); this run would replace them: \
                 allowed: another --out, or --force",
                p.command,
                p.experiments.join(", "),
                p.overrides.len(),
                if p.only.is_empty() && p.shard.is_none() { "" } else { ", a selection of cases" }
            ),
        )),
        None => Err(Error::io(
            out,
            "holds a metrics.json of unknown origin (no run.json); this run would replace it: allowed: another \
             --out, or --force",
        )),
    }
}

/// Everything a report needs to know about the experiments of a study.
fn report_context<'a>(
    loaded: &[LoadedExperiment],
    command: &'a str,
) -> crate::report::tables::ReportContext<'a> {
    crate::report::tables::ReportContext {
        command,
        version: env!("CARGO_PKG_VERSION"),
        experiments: loaded
            .iter()
            .map(|l| crate::report::tables::ExperimentInfo {
                name: l.base.name.clone(),
                file: display_path(&l.path),
                hierarchy: l.base.hierarchy.is_some(),
                claims: l.base.claims,
                alpha_min: l.settings.scaling.alpha_min,
                scenarios: l.base.scenarios.is_some(),
                robot: l.base.robot.clone(),
                joints: l.model.joint_names.clone(),
                held: l.model.held.clone(),
                variants: l
                    .base
                    .variants
                    .iter()
                    .map(|v| crate::report::fidelity::VariantInfo {
                        name: v.name.clone(),
                        set: v.set.iter().map(|(k, x)| format!("{k} = {x}")).collect(),
                        deviation: v.deviation.clone(),
                        why: v.why.clone(),
                        show: v.show.clone(),
                        paper: v.paper,
                        claims: v.claims,
                        axis: v.axis.clone(),
                        generated: v.generated,
                    })
                    .collect(),
                multiverse: l.base.multiverse.clone(),
                calibration: l.base.calibration.clone(),
                sweeps: l.base.sweeps.clone(),
            })
            .collect(),
    }
}

/// Write `text` as `dir/name`.
fn write_file(dir: &Path, name: &str, text: String) -> Result<(), String> {
    std::fs::write(dir.join(name), text).map_err(|e| format!("{name}: {e}"))
}

fn pretty(v: &impl serde::Serialize) -> Result<String, String> {
    serde_json::to_string_pretty(v)
        .map(|t| t + "\n")
        .map_err(|e| e.to_string())
}

/// `headroom.json`: per experiment, the share of the oracle's gain each clock method captures.
fn write_headroom(
    dir: &Path,
    loaded: &[LoadedExperiment],
    cases: &[CaseResult],
) -> Result<(), String> {
    let headroom: BTreeMap<String, serde_json::Value> = loaded
        .iter()
        .filter_map(|l| {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == l.base.name)
                .collect();
            let value = if l.base.scenarios.is_some() {
                let rows = crate::report::headroom_study::evaluate_study(&mine);
                (!rows.is_empty()).then(|| serde_json::json!({ "over_scenarios": rows }))
            } else {
                let rows = crate::report::headroom::evaluate(&mine);
                (!rows.is_empty()).then(|| serde_json::json!(rows))
            };
            value.map(|v| (l.base.name.clone(), v))
        })
        .collect();
    if headroom.is_empty() {
        return Ok(());
    }
    write_file(dir, "headroom.json", pretty(&headroom)?)
}

/// `oracle_<experiment>.json`: the best knots and the convergence history of every oracle case.
fn write_oracles(
    dir: &Path,
    loaded: &[LoadedExperiment],
    cases: &[CaseResult],
) -> Result<(), String> {
    for l in loaded {
        let found: Vec<serde_json::Value> = cases
            .iter()
            .filter(|c| c.key.experiment == l.base.name)
            .filter_map(|c| {
                c.oracle.as_ref().map(|o| {
                    serde_json::json!({
                        "id": c.id,
                        "budget": c.metric("oracle_budget"),
                        "objective_start": c.metric("oracle_objective_start"),
                        "objective_best": c.metric("oracle_objective_best"),
                        "knot_times": o.knot_times,
                        "knots_delta": o.knots_delta,
                        "shift": o.shift,
                        "segment_offsets": o.segment_offsets,
                        "levels": o.levels,
                        "start_bests": o.start_bests,
                        "history": o.history,
                        "searches": o.searches,
                    })
                })
            })
            .collect();
        if !found.is_empty() {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| c.key.experiment == l.base.name && c.oracle.is_some())
                .collect();
            let objective = mine
                .first()
                .and_then(|c| c.params.get("objective"))
                .and_then(|v| v.as_str())
                .unwrap_or("h_mean_sigma")
                .to_string();
            crate::report::convergence::oracle_convergence(
                &dir.join(format!("oracle_convergence_{}.svg", l.base.name)),
                &mine,
                &objective,
            )
            .map_err(|e| format!("oracle convergence of {}: {e}", l.base.name))?;
            write_file(
                dir,
                &format!("oracle_{}.json", l.base.name),
                pretty(&found)?,
            )?;
        }
    }
    Ok(())
}

/// The figures of every single-geometry experiment, and Fig. 4 under each variant marked `paper`.
fn write_figures(
    dir: &Path,
    loaded: &[LoadedExperiment],
    cases: &[CaseResult],
) -> Result<(), String> {
    for l in loaded.iter().filter(|l| l.base.scenarios.is_none()) {
        let mine: Vec<&CaseResult> = cases
            .iter()
            .filter(|c| c.key.experiment == l.base.name && !c.is_variant())
            .collect();
        crate::report::figures::experiment_figures(dir, &l.base.name, &l.settings, &l.model, &mine)
            .and_then(|()| {
                crate::report::front_figure::experiment_fronts(
                    dir,
                    &l.base.name,
                    &l.settings,
                    &mine,
                )
            })
            .map_err(|e| format!("figures of {}: {e}", l.base.name))?;
        let Some(h) = &l.settings.hierarchy else {
            continue;
        };
        for v in l.base.variants.iter().filter(|v| v.paper) {
            let mine: Vec<&CaseResult> = cases
                .iter()
                .filter(|c| {
                    c.key.experiment == l.base.name
                        && c.key.variant.as_ref() == Some(&v.name)
                        && c.key.sweep.is_empty()
                        && c.key.scenario.is_none()
                        && crate::report::figures::PAPER_FIG4.contains(&c.key.method.as_str())
                })
                .collect();
            crate::report::figures::fig4(
                &dir.join(format!("fig4_{}_{}.svg", l.base.name, v.name)),
                &l.model,
                l.settings.frame,
                &mine,
                h.levels.first().map(|x| x.target).unwrap_or(0.0),
            )
            .map_err(|e| format!("Fig. 4 of {} under {}: {e}", l.base.name, v.name))?;
        }
    }
    Ok(())
}

/// Write metrics, traces, figures, fronts, metrics.csv, timings.json, README.md and `run.json` (`record`) into
/// `out` atomically; a partial run (`manifest`) also keeps the lossless records `tsbench merge` reads.
pub fn write_reports(
    out: &Path,
    loaded: &[LoadedExperiment],
    cases: &[CaseResult],
    record: &RunRecord,
    manifest: Option<&Manifest>,
    skip_traces: bool,
) -> Result<(), Error> {
    let ctx = report_context(loaded, &record.command);
    let calibrations = crate::report::tables::evaluate_calibrations(&ctx, cases);
    let claims = crate::report::tables::evaluate_claims(&ctx, cases, &calibrations);
    let comparisons = crate::report::tables::evaluate_comparisons(&ctx, cases);
    let joint_names = |c: &CaseResult| {
        loaded
            .iter()
            .find(|l| l.base.name == c.key.experiment)
            .map(|l| l.model.joint_names.clone())
            .unwrap_or_default()
    };
    write::write_run(out, cases, joint_names, !skip_traces, |dir| {
        write_file(
            dir,
            "metrics.csv",
            crate::report::tables::metrics_csv(cases),
        )?;
        write_file(
            dir,
            "metrics_wide.csv",
            crate::report::tables::metrics_wide_csv(cases),
        )?;
        write_file(dir, "run.json", pretty(record)?)?;
        if let Some(m) = manifest {
            write_file(dir, "study.json", pretty(m)?)?;
            for c in cases {
                records::write(
                    &dir.join("results"),
                    &records::file_name(&c.id),
                    c,
                    skip_traces,
                )?;
            }
        }
        write_file(dir, "claims.json", crate::report::claims::json(&claims))?;
        if !calibrations.is_empty() {
            write_file(dir, "calibration.json", pretty(&calibrations)?)?;
        }
        for (name, rows) in &claims {
            let across = crate::report::tables::across_of(rows);
            if !across.is_empty() {
                crate::report::multiverse::figure(
                    &dir.join(format!("multiverse_{name}.svg")),
                    &format!("{name}: the claims across the choices the paper leaves open"),
                    &across,
                )
                .map_err(|e| format!("multiverse figure of {name}: {e}"))?;
            }
        }
        let across = crate::report::tables::across_robots(&ctx, &comparisons);
        let headroom = crate::report::tables::evaluate_study_headroom(&ctx, cases);
        write_file(
            dir,
            "comparisons.json",
            crate::report::comparisons::json(&comparisons, &across, &headroom),
        )?;
        for (name, pairs) in comparisons
            .iter()
            .filter(|(_, p)| crate::report::tables::has_intervals(p))
        {
            crate::report::figures::forest(&dir.join(format!("forest_{name}.svg")), pairs, "ts_hd")
                .map_err(|e| format!("forest plot of {name}: {e}"))?;
        }
        write_file(
            dir,
            "timings.json",
            crate::report::tables::timings_json(cases),
        )?;
        write_headroom(dir, loaded, cases)?;
        write_oracles(dir, loaded, cases)?;
        write_file(
            dir,
            "README.md",
            crate::report::tables::render_readme(&ctx, cases, &claims, &calibrations),
        )?;
        write_figures(dir, loaded, cases)?;
        // last: it embeds the figures written above
        write_file(
            dir,
            "report.html",
            crate::report::html::render(&ctx, cases, dir),
        )
    })
    .map_err(|e| Error::io(out, e))
}
