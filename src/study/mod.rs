//! The study pipeline behind `run`, `all` and `check`: load and validate every experiment before simulating,
//! run the cases in parallel (rayon over cases, sequential inside a case; results in case order, so any
//! thread count gives the same output), write the reports, compare with the golden metrics.

pub mod experiment;

use crate::robot::model::Model;
use crate::run::CaseResult;
use crate::study::experiment::{Case, ExperimentError, ExperimentFile, Tolerance};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One experiment file, its robot and its expanded cases.
pub struct LoadedExperiment {
    pub path: PathBuf,
    pub base: ExperimentFile,
    pub cases: Vec<Case>,
    pub model: Model,
}

/// `experiments/*.toml` in `dir`, sorted.
pub fn experiment_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: cannot list experiments: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no experiment files (*.toml)", dir.display()));
    }
    Ok(files)
}

/// Load, validate and expand every file; nothing is simulated if any file is bad.
pub fn load(paths: &[PathBuf]) -> Result<Vec<LoadedExperiment>, String> {
    let mut out: Vec<LoadedExperiment> = Vec::new();
    for path in paths {
        let (base, cases) = ExperimentFile::load_cases(path).map_err(|e| e.to_string())?;
        let mut model = crate::robot::urdf::load_robot(&base.robot).map_err(|e| {
            ExperimentError::Model {
                path: path.clone(),
                source: e,
            }
            .to_string()
        })?;
        if let Some(arm) = &base.armature {
            if arm.len() != model.nv || arm.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!(
                    "{}: `armature`: needs {} finite values ≥ 0 [kg·m²], got {:?}",
                    path.display(),
                    model.nv,
                    arm
                ));
            }
            model.armature = arm.clone();
        }
        if let Some(other) = out.iter().find(|l| l.base.name == base.name) {
            return Err(format!(
                "{}: `name`: `{}` is already used by {}",
                path.display(),
                base.name,
                other.path.display()
            ));
        }
        out.push(LoadedExperiment {
            path: path.clone(),
            base,
            cases,
            model,
        });
    }
    Ok(out)
}

/// Run every case of every experiment (parallel over cases, deterministic order).
pub fn run_cases(loaded: &[LoadedExperiment], progress: bool) -> Result<Vec<CaseResult>, String> {
    let jobs: Vec<(&LoadedExperiment, &Case)> = loaded
        .iter()
        .flat_map(|l| l.cases.iter().map(move |c| (l, c)))
        .collect();
    let bar = if progress {
        let b = indicatif::ProgressBar::new(jobs.len() as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases {elapsed} {msg}")
        {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // Longest jobs first (constant_matched runs a search over whole runs), one job per task; results are put
    // back in case order, so the output does not depend on the schedule.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| (jobs[i].1.method != "constant_matched", i));
    let mut indexed: Vec<(usize, Result<CaseResult, String>)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&i| {
            let (l, case) = jobs[i];
            let r = crate::run::run(&case.exp, &l.model, &case.method, &l.path)
                .map(|mut r| {
                    r.id = case.id.clone();
                    r
                })
                .map_err(|e| format!("{}: {e}", case.id));
            bar.inc(1);
            (i, r)
        })
        .collect();
    indexed.sort_by_key(|(i, _)| *i);
    let results: Vec<Result<CaseResult, String>> = indexed.into_iter().map(|(_, r)| r).collect();
    bar.finish_and_clear();
    results.into_iter().collect()
}

/// A path relative to the crate root when it lies inside it (reports must not depend on the checkout).
pub fn display_path(p: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
    };
    abs.strip_prefix(root)
        .map(|r| r.display().to_string())
        .unwrap_or_else(|_| p.display().to_string())
}

fn git_revision() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Write metrics, traces, figures, fronts, metrics.csv, timings.json and README.md into `out` atomically.
pub fn write_reports(
    out: &Path,
    loaded: &[LoadedExperiment],
    cases: &[CaseResult],
    command: &str,
) -> Result<(), String> {
    let ctx = crate::report::tables::ReportContext {
        command,
        revision: git_revision(),
        experiments: loaded
            .iter()
            .map(|l| {
                (
                    l.base.name.clone(),
                    display_path(&l.path),
                    l.base.hierarchy.is_some(),
                )
            })
            .collect(),
    };
    crate::report::write::write_run(out, cases, |dir| {
        let w = |name: &str, text: String| {
            std::fs::write(dir.join(name), text).map_err(|e| format!("{name}: {e}"))
        };
        w("metrics.csv", crate::report::tables::metrics_csv(cases))?;
        w("timings.json", crate::report::tables::timings_json(cases))?;
        w(
            "README.md",
            crate::report::tables::render_readme(&ctx, cases),
        )?;
        for l in loaded {
            let prefix = format!("{}/", l.base.name);
            let mine: Vec<&CaseResult> =
                cases.iter().filter(|c| c.id.starts_with(&prefix)).collect();
            crate::report::figures::experiment_figures(dir, &l.base, &l.model, &mine)
                .map_err(|e| format!("figures of {}: {e}", l.base.name))?;
        }
        Ok(())
    })
}

/// One metric outside its tolerance (or a case/metric present on one side only).
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub case: String,
    pub metric: String,
    pub old: Option<f64>,
    pub new: Option<f64>,
}

/// Read a golden `metrics.json`; `null` values are NaN.
pub fn read_golden(path: &Path) -> Result<BTreeMap<String, BTreeMap<String, f64>>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let raw: BTreeMap<String, BTreeMap<String, Option<f64>>> = serde_json::from_str(&text)
        .map_err(|e| {
            format!(
                "{}: not a metrics file ({{case: {{metric: number}}}}): line {}, column {}: {e}",
                path.display(),
                e.line(),
                e.column()
            )
        })?;
    Ok(raw
        .into_iter()
        .map(|(c, m)| {
            (
                c,
                m.into_iter()
                    .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
                    .collect(),
            )
        })
        .collect())
}

/// Compare fresh results with the golden metrics: |new − old| ≤ atol + rtol·|old| per metric (tolerances from
/// the experiment files), NaN equals NaN, missing or extra cases and metrics are violations.
pub fn compare(
    golden: &BTreeMap<String, BTreeMap<String, f64>>,
    cases: &[CaseResult],
    tolerance: impl Fn(&str, &str) -> Tolerance,
) -> Vec<Violation> {
    let mut out = Vec::new();
    let fresh: BTreeMap<&str, &BTreeMap<String, f64>> =
        cases.iter().map(|c| (c.id.as_str(), &c.metrics)).collect();
    let ids: std::collections::BTreeSet<&str> = golden
        .keys()
        .map(|s| s.as_str())
        .chain(fresh.keys().copied())
        .collect();
    for id in ids {
        match (golden.get(id), fresh.get(id)) {
            (Some(old), Some(new)) => {
                let keys: std::collections::BTreeSet<&String> =
                    old.keys().chain(new.keys()).collect();
                for k in keys {
                    let (o, n) = (old.get(k).copied(), new.get(k).copied());
                    let ok = match (o, n) {
                        (Some(o), Some(n)) if o.is_nan() && n.is_nan() => true,
                        (Some(o), Some(n)) => {
                            let t = tolerance(id, k);
                            (n - o).abs() <= t.atol + t.rtol * o.abs()
                        }
                        _ => false,
                    };
                    if !ok {
                        out.push(Violation {
                            case: id.into(),
                            metric: k.clone(),
                            old: o,
                            new: n,
                        });
                    }
                }
            }
            (Some(_), None) => out.push(Violation {
                case: id.into(),
                metric: "(case missing from the fresh run)".into(),
                old: None,
                new: None,
            }),
            (None, Some(_)) => out.push(Violation {
                case: id.into(),
                metric: "(case not in the golden file)".into(),
                old: None,
                new: None,
            }),
            (None, None) => {}
        }
    }
    out
}

/// The violation table printed by `tsbench check`.
pub fn violation_table(v: &[Violation]) -> String {
    let f = |x: Option<f64>| x.map(|x| format!("{x:.6e}")).unwrap_or_else(|| "–".into());
    let mut s = format!(
        "{:<55} {:<28} {:>14} {:>14} {:>12}\n",
        "case", "metric", "old", "new", "diff"
    );
    for x in v {
        let diff = match (x.old, x.new) {
            (Some(o), Some(n)) => format!("{:.3e}", n - o),
            _ => "–".into(),
        };
        s.push_str(&format!(
            "{:<55} {:<28} {:>14} {:>14} {:>12}\n",
            x.case,
            x.metric,
            f(x.old),
            f(x.new),
            diff
        ));
    }
    s
}
