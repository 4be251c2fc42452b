//! The study pipeline behind `run`, `all` and `check`: read every experiment file (with command-line
//! overrides), validate it and resolve its cases before simulating anything, run the cases in parallel (rayon
//! over cases, sequential inside a case; results in case order, so any thread count gives the same output),
//! write the reports, compare with the golden metrics.

pub mod dotted;
pub mod execute;
pub mod expand;
pub mod experiment;
pub mod golden;
pub mod multiverse;
pub mod progress;
pub mod records;
pub mod resolve;
pub mod scenarios;
pub mod validate;

pub use crate::error::Error;
use crate::methods::table::MethodTable;
use crate::robot::model::Model;
use crate::run::case::{Case, CaseSettings};
use experiment::{ExperimentError, ExperimentFile};
use std::path::{Path, PathBuf};

pub use execute::{run_cases, run_cases_cached, run_cases_cancellable};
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
            .map(|s| dotted::line_col(text, s.start))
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
    let cases = expand::cases(path, &raw, &base, &model, table)?;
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
