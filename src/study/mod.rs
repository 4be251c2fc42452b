//! The study pipeline behind `run`, `all` and `check`: read every experiment file (with command-line
//! overrides), validate it and resolve its cases before simulating anything, run the cases in parallel (rayon
//! over cases, sequential inside a case; results in case order, so any thread count gives the same output),
//! write the reports, compare with the golden metrics.

pub mod experiment;
pub mod golden;
pub mod multiverse;
pub mod progress;
pub mod records;
pub mod resolve;
pub mod scenarios;
pub mod validate;

pub use crate::error::Error;
use crate::methods::table::{Driver, MethodTable};
use crate::robot::model::Model;
use crate::run::case::{Case, CaseSettings};
use crate::run::CaseResult;
use experiment::{ExperimentError, ExperimentFile};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use golden::{compare, read_golden, violation_table, Violation};

/// Largest experiment file read \[bytes\].
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// One experiment file, its robot and its resolved cases.
#[derive(Clone)]
pub struct LoadedExperiment {
    pub path: PathBuf,
    pub base: ExperimentFile,
    /// the settings of the file's own parameters (not a sweep point)
    pub settings: CaseSettings,
    pub cases: Vec<Case>,
    pub model: Model,
    /// the methods the file was resolved with (refinement points and cached records are resolved with them too)
    pub table: MethodTable,
}

/// `experiments/*.toml` in `dir`, sorted.
pub fn experiment_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| {
            Error::io(
                dir,
                format!(
                    "cannot list experiments: {e}; `tsbench init .` writes the example experiments"
                ),
            )
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Error::io(
            dir,
            "no experiment files (*.toml); `tsbench init .` writes the example experiments",
        ));
    }
    Ok(files)
}

/// A command-line override `dotted.key=value` (the value in TOML syntax: `0.5`, `"ts_hd"`, `[1, 2]`, `{k_h = 1}`).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
}

impl std::str::FromStr for Override {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = |message: String| Error::Override {
            text: s.to_string(),
            message,
        };
        let (key, value) = s
            .split_once('=')
            .ok_or_else(|| bad("allowed: dotted.key=value".into()))?;
        let key = key.trim();
        let bare = |p: &str| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if !key.split('.').all(bare) {
            return Err(bad(format!(
                "`{key}` is not a dotted key: allowed: parts of letters, digits, `_` and `-` joined by `.`"
            )));
        }
        let parsed: toml::Table = toml::from_str(&format!("v = {}", value.trim()))
            .map_err(|e| bad(format!("the value is not TOML: {}", e.message().trim())))?;
        Ok(Override {
            key: key.to_string(),
            value: parsed["v"].clone(),
        })
    }
}

/// Set `key = value` in `table`, creating intermediate tables.
pub fn apply_override(table: &mut toml::Table, o: &Override) -> Result<(), Error> {
    let mut parts: Vec<&str> = o.key.split('.').collect();
    let last = parts.pop().expect("non-empty key");
    let mut t = table;
    for p in parts {
        t = t
            .entry(p)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| Error::Override {
                text: override_text(o),
                message: format!("`{p}` is not a table"),
            })?;
    }
    t.insert(last.to_string(), o.value.clone());
    Ok(())
}

fn read_text(path: &Path) -> Result<String, ExperimentError> {
    crate::files::read_bounded(path, MAX_FILE_BYTES, "an experiment file").map_err(|message| {
        ExperimentError::Read {
            path: path.to_path_buf(),
            message,
        }
    })
}

/// Load, validate and resolve one file with the built-in methods.
pub fn load_experiment(path: &Path) -> Result<LoadedExperiment, Error> {
    load_experiment_with(path, &MethodTable::default(), &[])
}

/// Load, validate and resolve one file with `table` and `overrides`.
pub fn load_experiment_with(
    path: &Path,
    table: &MethodTable,
    overrides: &[Override],
) -> Result<LoadedExperiment, Error> {
    let text = read_text(path)?;
    load_experiment_text(path, &text, path.parent(), table, overrides)
}

/// Load, validate and resolve the experiment `text`, named `path` in messages; a relative robot path is taken
/// against `base_dir`.
pub fn load_experiment_text(
    path: &Path,
    text: &str,
    base_dir: Option<&Path>,
    table: &MethodTable,
    overrides: &[Override],
) -> Result<LoadedExperiment, Error> {
    let mut raw: toml::Table = toml::from_str(text).map_err(|e| {
        let (line, col) = e
            .span()
            .map(|s| experiment::line_col(text, s.start))
            .unwrap_or((0, 0));
        ExperimentError::Parse {
            path: path.to_path_buf(),
            message: format!("line {line}, column {col}: {}", e.message().trim()),
        }
    })?;
    for o in overrides {
        apply_override(&mut raw, o).map_err(|e| ExperimentError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    }
    let located = if overrides.is_empty() {
        Some(text)
    } else {
        None
    };
    let base = resolve::parse_file(path, &raw, located)?;
    resolve::check_file(path, &base, table)?;
    let selection = crate::robot::select::Selection {
        ee: Some(base.ee.clone()),
        joints: base.joints.clone(),
    };
    let mut model = crate::robot::urdf::load_robot_selected(
        &base.robot,
        base_dir,
        &base.locked_joints,
        &selection,
    )
    .map_err(|e| ExperimentError::Model {
        path: path.to_path_buf(),
        source: e,
    })?;
    if let Some(arm) = &base.armature {
        let bad_armature = |message: String| ExperimentError::Invalid {
            path: path.to_path_buf(),
            key: "armature".into(),
            message,
        };
        let values = arm
            .resolve(&model.joint_names, Some(0.0))
            .map_err(bad_armature)?;
        if values.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err(bad_armature(format!(
                "{values:?}: allowed: finite values ≥ 0 [kg·m²], one per simulated joint ({})",
                model.joint_names.join(", ")
            ))
            .into());
        }
        model.armature = values;
    }
    let settings = resolve::settings(path, &base, &model)?;
    let cases = resolve::cases(path, &raw, &base, &model, table)?;
    Ok(LoadedExperiment {
        path: path.to_path_buf(),
        base,
        settings,
        cases,
        model,
        table: table.clone(),
    })
}

/// Load, validate and expand every file; nothing is simulated if any file is bad.
pub fn load(paths: &[PathBuf]) -> Result<Vec<LoadedExperiment>, Error> {
    load_with(paths, &MethodTable::default(), &[])
}

/// [`load`] with a method table of one's own and command-line overrides.
pub fn load_with(
    paths: &[PathBuf],
    table: &MethodTable,
    overrides: &[Override],
) -> Result<Vec<LoadedExperiment>, Error> {
    let mut out: Vec<LoadedExperiment> = Vec::new();
    for path in paths {
        push_unique(&mut out, load_experiment_with(path, table, overrides)?)?;
    }
    Ok(out)
}

/// Append `l` unless its name is taken by an experiment already in `out`.
pub fn push_unique(out: &mut Vec<LoadedExperiment>, l: LoadedExperiment) -> Result<(), Error> {
    if let Some(other) = out.iter().find(|o| o.base.name == l.base.name) {
        return Err(ExperimentError::Invalid {
            path: l.path.clone(),
            key: "name".into(),
            message: format!(
                "`{}` is already used by {}",
                l.base.name,
                other.path.display()
            ),
        }
        .into());
    }
    out.push(l);
    Ok(())
}

/// Largest study (Σ over cases of control steps × physics substeps) run without `--allow-large`: about an hour
/// of the LWR on one core.
pub const MAX_STUDY_STEPS: f64 = 2e8;

/// Refuse a study whose estimated size exceeds [`MAX_STUDY_STEPS`] unless `allow_large`.
pub fn check_study_size(loaded: &[LoadedExperiment], allow_large: bool) -> Result<(), Error> {
    let total: f64 = loaded
        .iter()
        .flat_map(|l| l.cases.iter())
        .map(|c| c.cost_bound())
        .sum();
    if allow_large || total <= MAX_STUDY_STEPS {
        return Ok(());
    }
    let (file, worst) = loaded
        .iter()
        .flat_map(|l| l.cases.iter().map(move |c| (l, c)))
        .max_by(|a, b| a.1.cost_bound().total_cmp(&b.1.cost_bound()))
        .map(|(l, c)| (l.path.display().to_string(), c.id()))
        .unwrap_or_default();
    Err(Error::TooLarge {
        file: file.into(),
        steps: total,
        largest_case: worst,
        limit: MAX_STUDY_STEPS,
    })
}

/// `--shard k/N`: the k-th (1-based) of N parts of a study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: allowed: k/N with 1 ≤ k ≤ N, e.g. 1/2");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Whether `id` matches a pattern: the id itself, or a glob with `*` (any run) and `?` (one character).
pub fn matches(pattern: &str, id: &str) -> bool {
    fn go(p: &[char], s: &[char]) -> bool {
        match p.split_first() {
            None => s.is_empty(),
            Some(('*', rest)) => (0..=s.len()).any(|k| go(rest, &s[k..])),
            Some(('?', rest)) => !s.is_empty() && go(rest, &s[1..]),
            Some((c, rest)) => s.first() == Some(c) && go(rest, &s[1..]),
        }
    }
    let p: Vec<char> = pattern.chars().collect();
    let s: Vec<char> = id.chars().collect();
    go(&p, &s)
}

/// Keep the cases selected by `--only` patterns (every pattern must match a case) and by `--shard`: cases are
/// dealt to the N shards longest first (expected cost, ties in run order) onto the least loaded shard, so the
/// split is balanced and the same on every machine; run order is kept inside each shard.
pub fn select(
    loaded: &mut [LoadedExperiment],
    only: &[String],
    shard: Option<Shard>,
) -> Result<(), Error> {
    if !only.is_empty() {
        for p in only {
            if !loaded
                .iter()
                .any(|l| l.cases.iter().any(|c| matches(p, &c.id())))
            {
                return Err(Error::Selection {
                    option: "--only",
                    value: p.clone(),
                    message: "matches no case (`tsbench cases` lists them)".into(),
                });
            }
        }
        for l in loaded.iter_mut() {
            l.cases.retain(|c| {
                let id = c.id();
                only.iter().any(|p| matches(p, &id))
            });
        }
    }
    if let Some(sh) = shard {
        let mut all: Vec<(usize, usize, f64)> = loaded
            .iter()
            .enumerate()
            .flat_map(|(e, l)| {
                l.cases
                    .iter()
                    .enumerate()
                    .map(move |(i, c)| (e, i, c.expected_cost()))
            })
            .collect();
        all.sort_by(|a, b| b.2.total_cmp(&a.2).then((a.0, a.1).cmp(&(b.0, b.1))));
        let mut load: Vec<f64> = vec![0.0; sh.count];
        let mut mine = std::collections::BTreeSet::new();
        for (e, i, cost) in all {
            let target = (0..sh.count)
                .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
                .expect("count ≥ 1");
            load[target] += cost;
            if target + 1 == sh.index {
                mine.insert((e, i));
            }
        }
        for (e, l) in loaded.iter_mut().enumerate() {
            let mut i = 0;
            l.cases.retain(|_| {
                let keep = mine.contains(&(e, i));
                i += 1;
                keep
            });
        }
    }
    Ok(())
}

/// The case ids in run order with their expected cost, as `tsbench cases --json` prints them.
pub fn cases_json(loaded: &[LoadedExperiment]) -> String {
    let rows: Vec<serde_json::Value> = loaded
        .iter()
        .flat_map(|l| l.cases.iter())
        .map(|c| serde_json::json!({"id": c.id(), "experiment": c.key.experiment, "cost": c.expected_cost()}))
        .collect();
    serde_json::to_string_pretty(&rows).unwrap_or_else(|_| "[]".into())
}

/// Run every case of every experiment (parallel over cases, deterministic order).
pub fn run_cases(loaded: &[LoadedExperiment], progress: bool) -> Result<Vec<CaseResult>, Error> {
    run_cases_cached(loaded, progress, None, true)
}

/// [`run_cases`] with a cache directory: a case whose record (keyed by [`records::cache_key`]) is there is
/// read instead of simulated, and every simulated case is stored as soon as it finishes. With `refine`, the
/// sweeps that ask for it get their refinement points after the declared cases ran (a whole run only: a
/// selection of cases cannot see whole fronts).
pub fn run_cases_cached(
    loaded: &[LoadedExperiment],
    progress: bool,
    cache: Option<&Path>,
    refine: bool,
) -> Result<Vec<CaseResult>, Error> {
    run_cases_cancellable(loaded, progress, cache, refine, None, false)
}

/// [`run_cases_cached`] that another thread can stop by setting `cancel`: cases not started by then are not run,
/// cases running stop at their next control step, and the study ends with [`Error::Cancelled`]. With
/// `drop_joint_traces` each result keeps no joint trace, and a sweep point no samples either (its metrics are
/// kept; the report of a study written without traces reads samples only of the runs at the file's parameters,
/// so claim 5 is checked on those): a sweep-heavy study then holds about a third of the memory.
pub fn run_cases_cancellable(
    loaded: &[LoadedExperiment],
    progress: bool,
    cache: Option<&Path>,
    refine: bool,
    cancel: Option<&std::sync::Arc<std::sync::atomic::AtomicBool>>,
    drop_joint_traces: bool,
) -> Result<Vec<CaseResult>, Error> {
    // the first file's methods: a study's files are loaded with one table
    let table = loaded.first().map(|l| l.table.clone()).unwrap_or_default();
    let jobs: Vec<(&LoadedExperiment, &Case)> = loaded
        .iter()
        .flat_map(|l| l.cases.iter().map(move |c| (l, c)))
        .collect();
    let bar = progress::Progress::new(jobs.len(), progress);
    // Two rounds: every other case first, then the matched constants, which reuse the cycle time of their
    // reference case when it ran in the first round (the same number a rerun would give: runs are
    // deterministic). Longest jobs first within a round, one job per task; results are put back in case order,
    // so the output does not depend on the schedule.
    let matched = |i: &usize| matches!(jobs[*i].1.driver, Driver::Matched { .. });
    let mut first: Vec<usize> = (0..jobs.len()).filter(|i| !matched(i)).collect();
    first.sort_by(|&a, &b| {
        let cost = |i: usize| jobs[i].1.expected_cost();
        cost(b).total_cmp(&cost(a)).then(a.cmp(&b))
    });
    let shared = Shared {
        cache,
        table: &table,
        bar: &bar,
        cancel,
        drop_joint_traces,
    };
    let run_one_round =
        |jobs: &[Job], order: &[usize], done: &[(usize, Result<CaseResult, Error>)]| {
            run_round(jobs, order, done, &shared)
        };
    let mut indexed = run_one_round(&jobs, &first, &[]);
    let second: Vec<usize> = (0..jobs.len()).filter(matched).collect();
    indexed.extend(run_one_round(&jobs, &second, &indexed));
    indexed.sort_by_key(|(i, _)| *i);
    let results: Vec<Result<CaseResult, Error>> = indexed.into_iter().map(|(_, r)| r).collect();
    let mut results: Vec<CaseResult> = results.into_iter().collect::<Result<_, _>>()?;
    if refine {
        let mut cases: Vec<(usize, &Case)> = loaded
            .iter()
            .enumerate()
            .flat_map(|(li, l)| l.cases.iter().map(move |c| (li, c)))
            .collect();
        let rounds = loaded
            .iter()
            .filter(|l| l.base.sweeps.iter().any(|s| s.refine))
            .map(|l| l.base.refine.rounds)
            .max()
            .unwrap_or(0);
        let mut added: Vec<Vec<(usize, Case)>> = Vec::new();
        for round in 0..rounds {
            let new = refinement_points(loaded, &cases, &results, round, &table)?;
            if new.is_empty() {
                break;
            }
            bar.inc_length(new.len() as u64);
            let round_jobs: Vec<Job> = new.iter().map(|(li, c)| (&loaded[*li], c)).collect();
            let mut order: Vec<usize> = (0..round_jobs.len()).collect();
            order.sort_by(|&a, &b| {
                let cost = |i: usize| round_jobs[i].1.expected_cost();
                cost(b).total_cmp(&cost(a)).then(a.cmp(&b))
            });
            let mut out = run_one_round(&round_jobs, &order, &[]);
            out.sort_by_key(|(i, _)| *i);
            for (_, r) in out {
                results.push(r?);
            }
            added.push(new);
            // the cases of this round are templates of the next one
            cases = loaded
                .iter()
                .enumerate()
                .flat_map(|(li, l)| l.cases.iter().map(move |c| (li, c)))
                .chain(added.iter().flatten().map(|(li, c)| (*li, c)))
                .collect();
        }
    }
    bar.finish();
    Ok(results)
}

/// Rounds a refinement value to three significant digits (readable, deterministic case ids).
fn three_digits(v: f64) -> f64 {
    format!("{v:.2e}").parse().unwrap_or(v)
}

/// The refinement points of one round: for every sweep with `refine = true` (and rounds of its file's `[refine]`
/// left), per variant and scenario, a point between each two neighbouring values whose cycle times differ by
/// more than `max_gap`.
/// `cases[i]` is the case of `results[i]` with the index of its experiment.
fn refinement_points(
    loaded: &[LoadedExperiment],
    cases: &[(usize, &Case)],
    results: &[CaseResult],
    round: usize,
    table: &MethodTable,
) -> Result<Vec<(usize, Case)>, Error> {
    type Group<'a> = BTreeMap<(Option<String>, Option<usize>), Vec<(f64, f64, &'a Case)>>;
    let mut new = Vec::new();
    for (li, l) in loaded.iter().enumerate() {
        let r = l.base.refine;
        for sweep in l.base.sweeps.iter().filter(|s| s.refine) {
            let Some(axis) = sweep.axes.keys().next() else {
                continue;
            };
            if round >= r.rounds {
                continue;
            }
            let mut groups: Group = BTreeMap::new();
            for ((i, case), result) in cases.iter().zip(results) {
                if *i != li || case.key.method != sweep.method {
                    continue;
                }
                let value = match case.key.sweep.as_slice() {
                    [] => experiment::get_dotted(&case.source, axis),
                    [(a, v)] if a == axis => Some(*v),
                    _ => None,
                };
                let t = result.metric("cycle_time");
                if let Some(v) = value.filter(|_| t.is_finite()) {
                    groups
                        .entry((case.key.variant.clone(), case.key.scenario))
                        .or_default()
                        .push((v, t, case));
                }
            }
            for points in groups.values_mut() {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                points.dedup_by(|a, b| a.0 == b.0);
                for w in points.windows(2) {
                    let ((a, ta, template), (b, tb, _)) = (w[0], w[1]);
                    if (tb - ta).abs() <= r.max_gap {
                        continue;
                    }
                    let mid = if a > 0.0 && b > 0.0 {
                        (a * b).sqrt()
                    } else {
                        0.5 * (a + b)
                    };
                    let v = three_digits(mid);
                    if v <= a || v >= b {
                        continue;
                    }
                    let c = resolve::refined_point(&l.path, &l.model, table, template, axis, v)?;
                    new.push((li, c));
                }
            }
        }
    }
    Ok(new)
}

type Job<'a> = (&'a LoadedExperiment, &'a Case);

/// What every job of a run shares.
struct Shared<'a> {
    cache: Option<&'a Path>,
    table: &'a MethodTable,
    bar: &'a progress::Progress,
    cancel: Option<&'a std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// drop each result's joint trace, and a sweep point's samples, as soon as it is stored (bounds the memory
    /// of a large study)
    drop_joint_traces: bool,
}

/// Run the jobs `order` (indices into `jobs`) in parallel; a matched constant looks for its reference among
/// `done`.
fn run_round(
    jobs: &[Job],
    order: &[usize],
    done: &[(usize, Result<CaseResult, Error>)],
    shared: &Shared,
) -> Vec<(usize, Result<CaseResult, Error>)> {
    let Shared {
        cache,
        table,
        bar,
        cancel,
        drop_joint_traces,
    } = *shared;
    order
        .par_iter()
        .with_max_len(1)
        .map(|&i| {
            if cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
                return (i, Err(Error::Cancelled));
            }
            let (l, case) = jobs[i];
            let reference_cycle_time = done.iter().find_map(|(j, r)| match r {
                Ok(r) if case.matched_reference_of(jobs[*j].1) => {
                    r.metrics.get("cycle_time").copied()
                }
                _ => None,
            });
            let key = cache.map(|_| records::cache_key(case));
            let cached = match (cache, &key) {
                (Some(dir), Some(k)) => records::read(dir, k, table).ok().flatten(),
                _ => None,
            };
            let flag = cancel.cloned();
            let run = || {
                let started = std::time::Instant::now();
                crate::run::cancel::with_flag(flag, || {
                    crate::run::run_given_reference(&l.model, case, reference_cycle_time)
                })
                .map(|mut r| {
                    r.wall_seconds = started.elapsed().as_secs_f64();
                    r
                })
            };
            let r = match cached {
                Some(r) => Ok(r),
                None => match run() {
                    Err(crate::run::RunError::Cancelled { .. }) => {
                        bar.inc();
                        return (i, Err(Error::Cancelled));
                    }
                    other => other,
                }
                .map_err(|e| {
                    let partial = match &e {
                        crate::run::RunError::Numeric { partial_trace, .. } => {
                            partial_trace.clone()
                        }
                        _ => None,
                    };
                    (e.to_string(), partial)
                })
                .and_then(|r| {
                    if let (Some(dir), Some(k)) = (cache, &key) {
                        records::write(dir, k, &r).map_err(|e| (e, None))?;
                    }
                    Ok(r)
                })
                .map_err(|(message, partial_trace)| Error::Case {
                    case: case.id(),
                    file: l.path.clone(),
                    message,
                    partial_trace,
                }),
            };
            bar.inc();
            let r = r.map(|mut r| {
                if drop_joint_traces {
                    r.joint_trace = Vec::new();
                    if !r.key.sweep.is_empty() {
                        r.samples = Vec::new();
                    }
                }
                r
            });
            (i, r)
        })
        .collect()
}

/// A path relative to the current directory when it lies inside it (reports must not depend on the checkout's
/// location).
pub fn display_path(p: &Path) -> String {
    let Ok(cwd) = std::env::current_dir() else {
        return p.display().to_string();
    };
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        cwd.join(p)
    };
    abs.strip_prefix(&cwd)
        .map(|r| r.display().to_string())
        .unwrap_or_else(|_| p.display().to_string())
}

/// What a partial run (`--only`, `--shard`) records so that `tsbench merge` can rebuild the whole study.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub files: Vec<PathBuf>,
    /// the `--set` overrides, `key=value`
    pub overrides: Vec<String>,
}

impl Manifest {
    pub fn overrides(&self) -> Result<Vec<Override>, Error> {
        self.overrides.iter().map(|s| s.parse()).collect()
    }
}

/// `override` back as `key=value`.
pub fn override_text(o: &Override) -> String {
    format!("{}={}", o.key, o.value)
}
