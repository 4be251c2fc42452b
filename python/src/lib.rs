//! `tsbench._tsbench`: the Python bindings of the front door (`Experiment`, `Study`), the method table and the
//! robot model. The typed, documented Python API is `tsbench/__init__.py`; this module stays thin.

mod model;

use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use tsbench::methods::table::{
    Driver, Family, MethodInfo, MethodTable, ResolveInput, Resolved, Runs,
};
use tsbench::scaling::laws::{LawGains, LawInputs, TimeScalingLaw};
use tsbench::scaling::ScalingParams;

/// A law registered from Python: its callable, its default parameters and its method-table entry.
struct Registered {
    func: Arc<Py<PyAny>>,
    defaults: BTreeMap<String, f64>,
    entry: MethodInfo,
}

/// The laws registered from Python, by name.
static LAWS: Mutex<BTreeMap<String, Registered>> = Mutex::new(BTreeMap::new());

/// The built-in methods and every law registered from Python.
fn method_table() -> MethodTable {
    let laws = LAWS.lock().unwrap_or_else(|e| e.into_inner());
    laws.values()
        .fold(MethodTable::default(), |t, r| t.with(r.entry))
}

/// A time-scaling law whose α command is a Python callable `fn(inputs, params) -> float`. The shared α filter
/// and α_min apply as for every law; an exception (or a non-finite α) ends the case with its message.
struct PythonLaw {
    func: Arc<Py<PyAny>>,
    params: BTreeMap<String, f64>,
    /// `params` as a Python dict, built at the first call (under the GIL) and passed to every call
    params_dict: std::sync::OnceLock<Py<PyDict>>,
    failure: Mutex<Option<String>>,
}

impl PythonLaw {
    fn call(&self, p: &ScalingParams, x: &LawInputs) -> PyResult<f64> {
        Python::with_gil(|py| {
            let inputs = PyDict::new(py);
            inputs.set_item("h", x.h)?;
            inputs.set_item("h_d", x.h_d)?;
            inputs.set_item("minimal_gradient_norm", x.minimal_gradient_norm)?;
            inputs.set_item("e_hdot", x.e_hdot)?;
            inputs.set_item("curvature", x.curvature)?;
            inputs.set_item("time", x.time)?;
            inputs.set_item("clock_remaining", x.clock_remaining)?;
            // the gains in force for this level (a hierarchy has its own per level)
            inputs.set_item("k_h", p.k_h)?;
            inputs.set_item("k_hdot", p.k_hdot)?;
            inputs.set_item("alpha_min", p.alpha_min)?;
            if self.params_dict.get().is_none() {
                let params = PyDict::new(py);
                for (k, v) in &self.params {
                    params.set_item(k, *v)?;
                }
                let _ = self.params_dict.set(params.unbind());
            }
            let params = self.params_dict.get().map(|d| d.bind(py).clone());
            self.func.call1(py, (inputs, params))?.extract::<f64>(py)
        })
    }
}

impl TimeScalingLaw for PythonLaw {
    /// e_H as TS_Hd defines it (the α command itself comes from Python).
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        tsbench::scaling::laws::ts_hd::DesiredValue.criterion_error(x)
    }

    fn command(&self, p: &ScalingParams, x: &LawInputs) -> f64 {
        let failed = |m: String| {
            let mut f = self.failure.lock().unwrap_or_else(|e| e.into_inner());
            f.get_or_insert(m);
            1.0
        };
        match self.call(p, x) {
            Ok(alpha) if alpha.is_finite() => alpha.clamp(p.alpha_min, 1.0),
            Ok(alpha) => failed(format!(
                "the Python law returned α = {alpha}: allowed: a finite number"
            )),
            Err(e) => failed(format!("the Python law raised {e}")),
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

/// Resolve a Python law: its defaults overridden by the experiment's `[scaling.laws.<name>]` (numbers only);
/// `k_h` and `k_hdot` are required from one or the other.
fn resolve_python_law(r: &ResolveInput) -> Result<Resolved, String> {
    let laws = LAWS.lock().unwrap_or_else(|e| e.into_inner());
    let law = laws
        .get(r.name)
        .ok_or_else(|| format!("no Python law `{}` is registered", r.name))?;
    let mut params = law.defaults.clone();
    if let Some(t) = r.table {
        let t = t.as_table().ok_or("allowed: a table of numbers")?;
        for (k, v) in t {
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .ok_or_else(|| format!("`{k}` = {v}: allowed: a number"))?;
            params.insert(k.clone(), x);
        }
    }
    let gain = |k: &str| {
        params
            .get(k)
            .copied()
            .ok_or_else(|| format!("`{k}` is required (in the table or the law's params)"))
    };
    let gains = LawGains {
        k_h: gain("k_h")?,
        k_hdot: gain("k_hdot")?,
    };
    gains.validate()?;
    // an Arc, so that resolving (also from a worker thread, for refinement points) never waits for the GIL
    let func = law.func.clone();
    Ok(Resolved {
        driver: Driver::Law {
            law: Arc::new(PythonLaw {
                func,
                params: params.clone(),
                params_dict: std::sync::OnceLock::new(),
                failure: Mutex::new(None),
            }),
            gains,
            combine: None,
        },
        params: serde_json::to_value(&params).unwrap_or_default(),
    })
}

/// Register `func(inputs, params) -> α` as the time-scaling law `name` (parameters `[scaling.laws.<name>]`,
/// defaults `params`); it runs by name in experiments, sweeps and scenario studies like a built-in law.
#[pyfunction]
#[pyo3(signature = (name, func, params = None, replace = false))]
fn register_law(
    name: String,
    func: Py<PyAny>,
    params: Option<BTreeMap<String, f64>>,
    replace: bool,
) -> PyResult<()> {
    let ok = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok || tsbench::methods::table::builtin().get(&name).is_some() {
        return Err(PyValueError::new_err(format!(
            "register_law: `{name}`: allowed: a new name of letters, digits and `_` (not a built-in method)"
        )));
    }
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let entry = MethodInfo {
        name: leak(name.clone()),
        family: Family::Clock,
        label: leak(name.clone()),
        colour: (90, 90, 90),
        doc: "a time-scaling law written in Python",
        params_key: Some(leak(format!("scaling.laws.{name}"))),
        runs: Runs::Everywhere,
        resolve: resolve_python_law,
        defaults: || "k_h, k_hdot and the law's own parameters".into(),
    };
    let mut laws = LAWS.lock().unwrap_or_else(|e| e.into_inner());
    if laws.contains_key(&name) && !replace {
        return Err(PyValueError::new_err(format!(
            "register_law: `{name}` is already registered: allowed: a new name, or replace=True"
        )));
    }
    laws.insert(
        name,
        Registered {
            func: Arc::new(func),
            defaults: params.unwrap_or_default(),
            entry,
        },
    );
    Ok(())
}

/// Most worker pools kept at once: a run with another thread count than these builds a new pool and drops the
/// oldest (its threads end once the runs using it are done), so the threads a process holds stay bounded.
const KEPT_POOLS: usize = 3;

thread_local! {
    /// This worker's Python thread state, registered when it started (released when it ends).
    static THREAD_STATE: std::cell::Cell<Option<(pyo3::ffi::PyGILState_STATE, *mut pyo3::ffi::PyThreadState)>> =
        const { std::cell::Cell::new(None) };
}

/// Worker pools whose threads each keep one Python thread state for their whole life, so that a Python law's
/// call takes the GIL without creating and destroying a thread state every control step (`PyGILState_Ensure`
/// on a thread without one allocates it, and its release frees it again). At most [`KEPT_POOLS`] pools are
/// kept (by thread count, the least recently used dropped first); an idle worker holds no GIL.
fn attached_pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = pools.iter().position(|(n, _)| *n == threads) {
        let entry = pools.remove(i);
        let pool = entry.1.clone();
        pools.push(entry);
        return Ok(pool);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("{WORKER_PREFIX}{i}"))
        .start_handler(|_| {
            // SAFETY: the interpreter is initialised (this module is loaded); the state is created with the
            // GIL and the GIL is given back at once; the thread state stays registered for this thread
            let state = unsafe {
                let gil = pyo3::ffi::PyGILState_Ensure();
                (gil, pyo3::ffi::PyEval_SaveThread())
            };
            THREAD_STATE.with(|c| c.set(Some(state)));
        })
        .exit_handler(|_| {
            if let Some((gil, state)) = THREAD_STATE.with(|c| c.take()) {
                // SAFETY: the pair registered by the start handler on this very thread, released once
                unsafe {
                    pyo3::ffi::PyEval_RestoreThread(state);
                    pyo3::ffi::PyGILState_Release(gil);
                }
            }
        })
        .build()
        .map_err(|e| PyValueError::new_err(format!("threads = {threads}: {e}")))?;
    let pool = Arc::new(pool);
    pools.push((threads, pool.clone()));
    if pools.len() > KEPT_POOLS {
        pools.remove(0);
    }
    Ok(pool)
}

/// The names of the workers' threads start with this (a study started from one of them would wait for itself).
const WORKER_PREFIX: &str = "tsbench-worker-";

/// The thread count of a run: `threads` (an int in 1 … [`tsbench::max_threads`]) or one per core.
fn thread_count(threads: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    let max = tsbench::max_threads();
    let Some(t) = threads.filter(|t| !t.is_none()) else {
        return Ok(std::thread::available_parallelism().map_or(1, |n| n.get()));
    };
    let allowed = || {
        PyValueError::new_err(format!(
            "threads = {}: allowed: an int in 1 … {max} (8 per core of this machine) or None",
            t.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if t.is_instance_of::<pyo3::types::PyBool>() {
        return Err(allowed());
    }
    match t.extract::<i64>() {
        Ok(n) if n >= 1 && n as u64 <= max as u64 => Ok(n as usize),
        _ => Err(allowed()),
    }
}

/// `key=value` overrides, parsed as the CLI parses `--set`.
fn parse_overrides(overrides: &[String]) -> PyResult<Vec<tsbench::study::Override>> {
    overrides
        .iter()
        .map(|s| s.parse().map_err(py_err))
        .collect()
}

/// A tsbench error as the Python exception its cause calls for, with the CLI's message.
fn py_err(e: tsbench::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Experiments loaded and validated; nothing has run yet.
#[pyclass(module = "tsbench._tsbench", frozen)]
struct Experiment {
    inner: tsbench::Experiment,
}

#[pymethods]
impl Experiment {
    /// Load experiment files; `overrides` are `dotted.key=value` strings (TOML values).
    #[staticmethod]
    fn from_files(paths: Vec<PathBuf>, overrides: Vec<String>) -> PyResult<Self> {
        let o = parse_overrides(&overrides)?;
        let inner = tsbench::Experiment::load(&paths, &o, &method_table()).map_err(py_err)?;
        Ok(Self { inner })
    }

    /// Load an experiment from TOML text.
    #[staticmethod]
    fn from_toml(text: &str, overrides: Vec<String>) -> PyResult<Self> {
        let o = parse_overrides(&overrides)?;
        let inner =
            tsbench::Experiment::from_toml_str_with(text, &o, &method_table()).map_err(py_err)?;
        Ok(Self { inner })
    }

    /// The case ids in run order.
    fn cases(&self) -> Vec<String> {
        self.inner.case_ids()
    }

    /// Run the cases with the GIL released; results do not depend on `threads`.
    #[pyo3(signature = (only = None, threads = None, progress = false))]
    fn run(
        &self,
        py: Python<'_>,
        only: Option<Vec<String>>,
        threads: Option<Bound<'_, PyAny>>,
        progress: bool,
    ) -> PyResult<Study> {
        if std::thread::current()
            .name()
            .is_some_and(|n| n.starts_with(WORKER_PREFIX))
        {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "Experiment.run: called from inside a running study (a law or callback started a study): \
                 allowed: start studies from the program, not from a law",
            ));
        }
        if only.as_ref().is_some_and(|o| o.is_empty()) {
            return Err(PyValueError::new_err(
                "only = []: selects no case: allowed: None (every case) or a non-empty list of case ids or globs",
            ));
        }
        let threads = thread_count(threads.as_ref())?;
        let cancel = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let pool = attached_pool(threads)?;
        let options = tsbench::RunOptions {
            only: only.unwrap_or_default(),
            threads: None,
            progress,
            cancel: Some(cancel.clone()),
            ..Default::default()
        };
        // the study runs on its own thread and reports its end over a channel; this one checks for Ctrl-C (and
        // other signals) every 20 ms meanwhile and stops the study when one arrives: cases not started are
        // skipped, and running ones end at their next control step
        let (result, interrupt) = py.allow_threads(|| {
            std::thread::scope(|s| {
                let (done, finished) = std::sync::mpsc::channel::<()>();
                let study = s.spawn(move || {
                    let result = pool.install(|| self.inner.run(&options));
                    let _ = done.send(());
                    result
                });
                let mut interrupt = None;
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    finished.recv_timeout(std::time::Duration::from_millis(20))
                {
                    if interrupt.is_none() {
                        if let Err(e) = Python::with_gil(|py| py.check_signals()) {
                            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
                            interrupt = Some(e);
                        }
                    }
                }
                let result = study.join().unwrap_or_else(|_| {
                    Err(tsbench::Error::Io {
                        path: PathBuf::from("<study>"),
                        message: "the study thread panicked (a bug: please report it)".into(),
                    })
                });
                (result, interrupt)
            })
        });
        if let Some(e) = interrupt {
            return Err(e);
        }
        let inner = result.map_err(py_err)?;
        Ok(Study { inner })
    }
}

/// The finished cases of a run.
#[pyclass(module = "tsbench._tsbench", frozen)]
struct Study {
    inner: tsbench::Study,
}

#[pymethods]
impl Study {
    /// One dict per case: `case` (its id) and every metric.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .results()
            .iter()
            .map(|r| {
                let d = PyDict::new(py);
                d.set_item("case", &r.id)?;
                for (k, v) in &r.metrics {
                    d.set_item(k, *v)?;
                }
                Ok(d)
            })
            .collect()
    }

    /// The trace of one case: column name → values per control step (NaN where a column does not apply).
    fn trace<'py>(&self, py: Python<'py>, case_id: &str) -> PyResult<Bound<'py, PyDict>> {
        let r = self
            .inner
            .result(case_id)
            .ok_or_else(|| PyKeyError::new_err(format!("no case `{case_id}` in this study")))?;
        let d = PyDict::new(py);
        let s = &r.samples;
        let col = |f: &dyn Fn(&tsbench::run::Sample) -> f64| s.iter().map(f).collect::<Vec<f64>>();
        let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
        d.set_item("time", col(&|x| x.t))?;
        d.set_item("clock", col(&|x| x.clock))?;
        d.set_item("segment", col(&|x| (x.segment + 1) as f64))?;
        d.set_item("moving", col(&|x| f64::from(u8::from(x.moving))))?;
        d.set_item("sigma", col(&|x| x.sigma))?;
        d.set_item("alpha", col(&|x| x.alpha))?;
        d.set_item("h", col(&|x| x.h))?;
        d.set_item("hd", col(&|x| x.hd))?;
        d.set_item("hdot", col(&|x| x.hdot))?;
        d.set_item("path_dev", col(&|x| x.path_dev))?;
        d.set_item("orient_dev", col(&|x| x.orient_dev))?;
        d.set_item("track_err", col(&|x| x.track_err))?;
        d.set_item("lag", col(&|x| x.lag))?;
        d.set_item("tau_frac", col(&|x| x.tau_frac))?;
        d.set_item("qd_frac", col(&|x| x.qd_frac))?;
        d.set_item("qmargin", col(&|x| x.qmargin))?;
        d.set_item("ref_speed", col(&|x| x.ref_speed))?;
        d.set_item("h2", col(&|x| opt(x.h2)))?;
        d.set_item("hd2", col(&|x| opt(x.hd2)))?;
        d.set_item("curvature", col(&|x| opt(x.curvature)))?;
        d.set_item("tank", col(&|x| opt(x.tank)))?;
        for (k, axis) in ["ee_x", "ee_y", "ee_z"].iter().enumerate() {
            d.set_item(*axis, col(&|x| x.ee[k]))?;
        }
        // the joint columns of traces/<case>.csv: q_<joint>, qd_<joint>, tau_<joint>
        let names = self
            .inner
            .experiments()
            .iter()
            .find(|l| l.base.name == r.key.experiment)
            .map(|l| l.model.joint_names.clone())
            .unwrap_or_default();
        let n = names.len();
        if n > 0 && r.joint_trace.len() == 3 * n * s.len() {
            for (block, prefix) in ["q", "qd", "tau"].iter().enumerate() {
                for (j, name) in names.iter().enumerate() {
                    let values: Vec<f64> = r
                        .joint_trace
                        .chunks_exact(3 * n)
                        .map(|row| f64::from(row[block * n + j]))
                        .collect();
                    d.set_item(format!("{prefix}_{name}"), values)?;
                }
            }
        }
        Ok(d)
    }

    /// Write every report into `directory` (refused over another study's results unless `force`).
    #[pyo3(signature = (directory, force = false))]
    fn write_reports(&self, py: Python<'_>, directory: PathBuf, force: bool) -> PyResult<()> {
        let options = tsbench::WriteOptions {
            force,
            command: Some("tsbench (Python)".into()),
            skip_traces: false,
        };
        py.allow_threads(|| self.inner.write_reports(&directory, &options))
            .map_err(py_err)
    }
}

/// The method table: name, family, what it does, its parameter table and that table's defaults (JSON text).
#[pyfunction]
fn methods() -> Vec<(String, String, String, Option<String>, String)> {
    method_table()
        .entries()
        .iter()
        .map(|m| {
            (
                m.name.to_string(),
                m.family.describe().to_string(),
                m.doc.to_string(),
                m.params_key.map(str::to_string),
                (m.defaults)().to_string(),
            )
        })
        .collect()
}

/// Most worker threads a run takes on this machine.
#[pyfunction]
fn max_threads() -> usize {
    tsbench::max_threads()
}

/// `tsbench list` as JSON text: robots, criteria, methods and the experiments of `experiments_dir`.
#[pyfunction]
fn catalogue(py: Python<'_>, experiments_dir: PathBuf) -> PyResult<String> {
    let c = py.allow_threads(|| tsbench::catalogue(&experiments_dir));
    serde_json::to_string(&c).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `tsbench model --json` plus the simulated and held joints, as JSON text.
#[pyfunction]
#[pyo3(signature = (robot, ee = None, q = None, qd = None, joints = None, locked = None, direction = None))]
fn inspect_model(
    robot: String,
    ee: Option<String>,
    q: Option<Vec<f64>>,
    qd: Option<Vec<f64>>,
    joints: Option<Vec<String>>,
    locked: Option<std::collections::BTreeMap<String, f64>>,
    direction: Option<[f64; 3]>,
) -> PyResult<String> {
    let query = tsbench::ModelQuery {
        robot,
        ee,
        joints,
        locked: locked.unwrap_or_default(),
        q,
        qd,
        direction,
        gravity: None,
    };
    let i = tsbench::inspect_model(&query).map_err(py_err)?;
    serde_json::to_string(&i).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `tsbench merge`.
#[pyfunction]
#[pyo3(signature = (dirs, out, force = false))]
fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: PathBuf, force: bool) -> PyResult<()> {
    py.allow_threads(|| tsbench::merge(&dirs, &out, force))
        .map_err(py_err)
}

/// `tsbench init`: the files written.
#[pyfunction]
#[pyo3(signature = (directory, force = false))]
fn init(directory: PathBuf, force: bool) -> PyResult<Vec<PathBuf>> {
    tsbench::write_examples(&directory, force).map_err(py_err)
}

#[pymodule]
fn _tsbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Experiment>()?;
    m.add_class::<Study>()?;
    m.add_class::<model::Model>()?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(register_law, m)?)?;
    m.add_function(wrap_pyfunction!(max_threads, m)?)?;
    m.add_function(wrap_pyfunction!(catalogue, m)?)?;
    m.add_function(wrap_pyfunction!(inspect_model, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(init, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
