//! The front door: load experiments, run them, read or write the results.
//!
//! ```
//! let text = r#"
//! name = "doc_4r"
//! robot = "planar4r"
//! task = "planar_xy"
//! dt = 0.002
//! methods = ["ns", "ts_hd"]
//! path = { points = [{ name = "a", position = [0.85, 0.35, 0.0] }, { name = "b", position = [0.85, -0.05, 0.0] }], sequence = ["a", "b"], peak_speed = 0.4, rest = 0.0, initial_q_deg = [135.0, -90.0, -45.0, -45.0] }
//! impedance = { k_pos = 500.0, k_rot = 0.0, zeta = 0.7 }
//! nullspace = { k_ns = 0.5, d_ns = 5.0 }
//! scaling = { alpha_min = 0.3, filter_time_constant = 0.02, laws = { ts_hd = { k_h = 10.0, k_hdot = 5.0 } } }
//! "#;
//! let experiment = tsbench::Experiment::from_toml_str(text, &[])?;
//! assert_eq!(experiment.case_ids(), ["doc_4r/ns", "doc_4r/ts_hd"]);
//! let study = experiment.run(&tsbench::RunOptions::default())?;
//! let (ns, ts_hd) = (&study.metrics()["doc_4r/ns"], &study.metrics()["doc_4r/ts_hd"]);
//! // TS_Hd slows the path down and lowers the mean reflected mass over σ
//! assert!(ts_hd["cycle_time"] > ns["cycle_time"]);
//! assert!(ts_hd["h_mean_sigma"] < ns["h_mean_sigma"]);
//! # Ok::<(), tsbench::Error>(())
//! ```

pub mod tools;

use crate::error::Error;
use crate::methods::table::MethodTable;
use crate::report::output::{check_overwrite, write_reports, RunRecord};
use crate::run::case::Case;
use crate::run::CaseResult;
use crate::study::{self, LoadedExperiment, Override, Shard};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One or more experiment files (or TOML texts), validated and expanded into their cases; nothing has run yet.
pub struct Experiment {
    loaded: Vec<LoadedExperiment>,
    overrides: Vec<Override>,
    files: Vec<PathBuf>,
}

/// What [`Experiment::check_against`] found.
#[derive(Clone, Debug)]
pub struct CheckOutcome {
    pub cases: usize,
    /// metrics compared
    pub metrics: usize,
    /// metrics outside tolerance or missing
    pub violations: usize,
    /// case, metric, old, new, difference of each violation
    pub table: String,
}

/// How to run an [`Experiment`]. Defaults: every case, all cores, no progress bar, no cache.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// only the cases matching these ids or globs (`*`, `?`); empty: every case
    pub only: Vec<String>,
    /// the k-th of N cost-balanced parts of the study
    pub shard: Option<Shard>,
    /// worker threads (None: one per core); the results do not depend on it
    pub threads: Option<usize>,
    /// draw a progress bar on stderr
    pub progress: bool,
    /// reuse finished cases from this directory and store new ones there
    pub cache: Option<PathBuf>,
    /// run a study larger than [`study::MAX_STUDY_STEPS`] physics steps
    pub allow_large: bool,
    /// set from another thread to stop the run: cases not started are skipped and the run returns
    /// [`Error::Cancelled`]
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// keep no joint traces in the results, and no samples of sweep points (their metrics stay): for a study
    /// written without traces, whose report then checks claim 5 on the runs at the file's parameters
    pub drop_joint_traces: bool,
}

/// The finished cases of a run, in case order.
pub struct Study {
    loaded: Vec<LoadedExperiment>,
    results: Vec<CaseResult>,
    record: RunRecord,
    manifest: Option<study::Manifest>,
}

/// Where `write_reports` may write, and who asks.
#[derive(Clone, Debug, Default)]
pub struct WriteOptions {
    /// replace a directory that holds another study's results
    pub force: bool,
    /// the command recorded in `run.json` and the report (default `tsbench` library run)
    pub command: Option<String>,
    /// write no `traces/` (a large study: about 3 MB per case; metrics are unchanged)
    pub skip_traces: bool,
}

fn parse_overrides(overrides: &[&str]) -> Result<Vec<Override>, Error> {
    overrides.iter().map(|s| s.parse()).collect()
}

impl Experiment {
    /// Load one experiment file; `overrides` are `dotted.key=value` (TOML values), as `--set` takes them.
    ///
    /// ```
    /// let overrides = [r#"methods=["ts_hd"]"#, "sweeps=[]", "variants=[]"];
    /// let e = tsbench::Experiment::from_path("experiments/planar4r_hierarchy.toml", &overrides)?;
    /// assert_eq!(e.case_ids(), ["planar4r_hierarchy/ts_hd"]);
    /// let bad = tsbench::Experiment::from_path("experiments/planar4r_hierarchy.toml", &["dt=-1.0"]);
    /// assert!(bad.err().unwrap().to_string().contains("`dt`"));
    /// # Ok::<(), tsbench::Error>(())
    /// ```
    pub fn from_path(path: impl AsRef<Path>, overrides: &[&str]) -> Result<Self, Error> {
        Self::from_paths(&[path.as_ref().to_path_buf()], overrides)
    }

    /// Load several experiment files (their names must differ).
    pub fn from_paths(paths: &[PathBuf], overrides: &[&str]) -> Result<Self, Error> {
        Self::load(paths, &parse_overrides(overrides)?, &MethodTable::default())
    }

    /// Load files with parsed overrides and a method table of one's own (built-ins plus
    /// [`MethodTable::with`] entries).
    pub fn load(
        paths: &[PathBuf],
        overrides: &[Override],
        table: &MethodTable,
    ) -> Result<Self, Error> {
        Ok(Self {
            loaded: study::load_with(paths, table, overrides)?,
            overrides: overrides.to_vec(),
            files: paths.to_vec(),
        })
    }

    /// Load an experiment from TOML text; a relative robot path is taken against the current directory.
    pub fn from_toml_str(text: &str, overrides: &[&str]) -> Result<Self, Error> {
        Self::from_toml_str_with(text, &parse_overrides(overrides)?, &MethodTable::default())
    }

    /// [`Experiment::from_toml_str`] with parsed overrides and a method table of one's own.
    pub fn from_toml_str_with(
        text: &str,
        overrides: &[Override],
        table: &MethodTable,
    ) -> Result<Self, Error> {
        let label = Path::new("<toml string>");
        if text.len() as u64 > study::MAX_FILE_BYTES {
            return Err(crate::error::ExperimentError::Read {
                path: label.to_path_buf(),
                message: format!(
                    "{} bytes: allowed: at most {} bytes, as for an experiment file",
                    text.len(),
                    study::MAX_FILE_BYTES
                ),
            }
            .into());
        }
        let l = study::load_experiment_text(label, text, None, table, overrides)?;
        Ok(Self {
            loaded: vec![l],
            overrides: overrides.to_vec(),
            files: Vec::new(),
        })
    }

    /// The cases in run order.
    pub fn cases(&self) -> impl Iterator<Item = &Case> {
        self.loaded.iter().flat_map(|l| l.cases.iter())
    }

    /// The case ids in run order (`<experiment>/<method>[/variant=…][/scenario=…][/<param>=<value>…]`).
    pub fn case_ids(&self) -> Vec<String> {
        self.cases().map(|c| c.id()).collect()
    }

    /// The experiments, each with its robot model, settings and cases.
    pub fn experiments(&self) -> &[LoadedExperiment] {
        &self.loaded
    }

    /// The cases `only` (ids or globs) and `shard` select, in run order, as `tsbench cases` lists them: ids, or
    /// with `json` one JSON array of {id, experiment, expected cost}.
    pub fn selected_cases(
        &self,
        only: &[String],
        shard: Option<Shard>,
        json: bool,
    ) -> Result<String, Error> {
        let mut loaded = self.loaded.clone();
        study::select(&mut loaded, only, shard)?;
        Ok(if json {
            study::cases_json(&loaded)
        } else {
            loaded
                .iter()
                .flat_map(|l| l.cases.iter().map(|c| c.id() + "\n"))
                .collect()
        })
    }

    /// Compare the metrics of `study` (a run of this experiment) with the golden `metrics.json` at `golden`, each
    /// metric within the tolerances of its experiment file (`tsbench check`).
    pub fn check_against(&self, study: &Study, golden: &Path) -> Result<CheckOutcome, Error> {
        let reference = study::read_golden(golden).map_err(|e| Error::io(golden, e))?;
        let tolerance = |case: &str, metric: &str| {
            self.loaded
                .iter()
                .find(|l| case.split('/').next() == Some(l.base.name.as_str()))
                .map(|l| l.base.tolerance(metric))
                .unwrap_or_default()
        };
        let cases = study.results();
        let violations = study::compare(&reference, cases, tolerance);
        Ok(CheckOutcome {
            cases: cases.len(),
            metrics: cases.iter().map(|c| c.metrics.len()).sum(),
            table: study::violation_table(&violations),
            violations: violations.len(),
        })
    }

    /// What a run of `loaded` with `options` records in its output directory.
    fn record(&self, loaded: &[LoadedExperiment], options: &RunOptions) -> RunRecord {
        RunRecord {
            command: "tsbench (library)".into(),
            experiments: loaded.iter().map(|l| l.base.name.clone()).collect(),
            overrides: self.overrides.iter().map(study::override_text).collect(),
            only: options.only.clone(),
            shard: options.shard.map(|s| format!("{}/{}", s.index, s.count)),
        }
    }

    /// Check, before anything runs, that a run with `options` may write its reports into `dir` with `write`
    /// (what [`Study::write_reports`] checks again at the end).
    pub fn check_output(
        &self,
        dir: impl AsRef<Path>,
        options: &RunOptions,
        write: &WriteOptions,
    ) -> Result<(), Error> {
        let mut loaded = self.loaded.clone();
        study::select(&mut loaded, &options.only, options.shard)?;
        let mut record = self.record(&loaded, options);
        if let Some(c) = &write.command {
            record.command = c.clone();
        }
        check_overwrite(dir.as_ref(), &record, write.force)?;
        let dir = dir.as_ref();
        crate::report::write::claim_output(dir).map_err(|e| Error::io(dir, e))?;
        check_run_options(options)
    }

    /// Run the cases (in parallel over cases; the results do not depend on the thread count).
    pub fn run(&self, options: &RunOptions) -> Result<Study, Error> {
        check_run_options(options)?;
        let mut loaded = self.loaded.clone();
        study::select(&mut loaded, &options.only, options.shard)?;
        study::check_study_size(&loaded, options.allow_large)?;
        let whole = options.only.is_empty() && options.shard.is_none();
        let run = || {
            study::run_cases_cancellable(
                &loaded,
                options.progress,
                options.cache.as_deref(),
                whole,
                options.cancel.as_ref(),
                options.drop_joint_traces,
            )
        };
        let results = match options.threads {
            None => run()?,
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::Selection {
                    option: "--threads",
                    value: n.to_string(),
                    message: e.to_string(),
                })?
                .install(run)?,
        };
        let record = self.record(&loaded, options);
        // a partial run of files keeps what `tsbench merge` needs
        let manifest = (!whole && !self.files.is_empty()).then(|| study::Manifest {
            files: self.files.clone(),
            overrides: record.overrides.clone(),
        });
        Ok(Study {
            loaded,
            results,
            record,
            manifest,
        })
    }
}

/// Most worker threads a run takes: 8 per core of this machine (more only adds threads that wait).
pub fn max_threads() -> usize {
    8 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The settings of a run that can be checked before anything is simulated: the thread count and the cache.
fn check_run_options(options: &RunOptions) -> Result<(), Error> {
    if let Some(n) = options.threads {
        let max = max_threads();
        if n == 0 || n > max {
            return Err(Error::Selection {
                option: "--threads",
                value: n.to_string(),
                message: format!("allowed: 1 … {max} (8 per core of this machine)"),
            });
        }
    }
    if let Some(cache) = &options.cache {
        let refuse = |message: String| Error::Selection {
            option: "--cache",
            value: cache.display().to_string(),
            message,
        };
        if std::fs::symlink_metadata(cache).is_ok() && std::fs::metadata(cache).is_err() {
            return Err(refuse(
                "cannot be resolved (a symbolic link loop?): allowed: a directory or a path that does not exist"
                    .into(),
            ));
        }
        if cache.exists() && !cache.is_dir() {
            return Err(refuse(
                "exists and is not a directory: allowed: a directory or a path that does not exist"
                    .into(),
            ));
        }
        std::fs::create_dir_all(cache).map_err(|e| refuse(format!("cannot be created: {e}")))?;
        let probe = cache.join(format!(".tsbench-probe-{}", std::process::id()));
        std::fs::create_dir(&probe)
            .and_then(|_| std::fs::remove_dir(&probe))
            .map_err(|e| refuse(format!("is not writable: {e}")))?;
    }
    Ok(())
}

impl Study {
    /// Every finished case, in case order.
    pub fn results(&self) -> &[CaseResult] {
        &self.results
    }

    /// One finished case by id.
    pub fn result(&self, id: &str) -> Option<&CaseResult> {
        self.results.iter().find(|r| r.id == id)
    }

    /// `{case id: {metric: value}}`, as `metrics.json` holds it.
    pub fn metrics(&self) -> BTreeMap<&str, &BTreeMap<String, f64>> {
        self.results
            .iter()
            .map(|r| (r.id.as_str(), &r.metrics))
            .collect()
    }

    /// The experiments the cases came from.
    pub fn experiments(&self) -> &[LoadedExperiment] {
        &self.loaded
    }

    /// Write every report into `dir` at once (a failure leaves `dir` as it was). A directory holding the results
    /// of another request is refused unless `options.force`.
    pub fn write_reports(
        &self,
        dir: impl AsRef<Path>,
        options: &WriteOptions,
    ) -> Result<(), Error> {
        let dir = dir.as_ref();
        let mut record = self.record.clone();
        if let Some(c) = &options.command {
            record.command = c.clone();
        }
        check_overwrite(dir, &record, options.force)?;
        let _lock = crate::report::write::claim_output(dir).map_err(|e| Error::io(dir, e))?;
        write_reports(
            dir,
            &self.loaded,
            &self.results,
            &record,
            self.manifest.as_ref(),
            options.skip_traces,
        )
    }

    /// A few lines per experiment: per method (the file's own parameters, over its scenarios), the number of
    /// cases, the median cycle time and the median mean reflected mass over σ.
    pub fn summary(&self) -> String {
        crate::report::summary::summary(&self.loaded, &self.results)
    }
}
