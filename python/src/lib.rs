//! `tsbench._tsbench`: the Python bindings of the front door (`Experiment`, `Study`), the method table and the
//! robot model. The typed, documented Python API is `tsbench/__init__.py`; this module stays thin.

use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use tsbench::robot::algorithms;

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
        let o: Vec<&str> = overrides.iter().map(String::as_str).collect();
        let inner = tsbench::Experiment::from_paths(&paths, &o).map_err(py_err)?;
        Ok(Self { inner })
    }

    /// Load an experiment from TOML text.
    #[staticmethod]
    fn from_toml(text: &str, overrides: Vec<String>) -> PyResult<Self> {
        let o: Vec<&str> = overrides.iter().map(String::as_str).collect();
        let inner = tsbench::Experiment::from_toml_str(text, &o).map_err(py_err)?;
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
        threads: Option<usize>,
        progress: bool,
    ) -> PyResult<Study> {
        let options = tsbench::RunOptions {
            only: only.unwrap_or_default(),
            threads,
            progress,
            ..Default::default()
        };
        let inner = py
            .allow_threads(|| self.inner.run(&options))
            .map_err(py_err)?;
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
        d.set_item("t", col(&|x| x.t))?;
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
        d.set_item("tau_frac", col(&|x| x.tau_frac))?;
        d.set_item("qmargin", col(&|x| x.qmargin))?;
        d.set_item("h2", col(&|x| opt(x.h2)))?;
        d.set_item("hd2", col(&|x| opt(x.hd2)))?;
        d.set_item("curvature", col(&|x| opt(x.curvature)))?;
        d.set_item("tank", col(&|x| opt(x.tank)))?;
        Ok(d)
    }

    /// Write every report into `directory` (refused over another study's results unless `force`).
    #[pyo3(signature = (directory, force = false))]
    fn write_reports(&self, py: Python<'_>, directory: PathBuf, force: bool) -> PyResult<()> {
        let options = tsbench::WriteOptions {
            force,
            command: Some("tsbench (Python)".into()),
        };
        py.allow_threads(|| self.inner.write_reports(&directory, &options))
            .map_err(py_err)
    }
}

/// The method table: name, family, what it does, its parameter table and that table's defaults (JSON text).
#[pyfunction]
fn methods() -> Vec<(String, String, String, Option<String>, String)> {
    tsbench::methods::table::builtin()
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

/// A robot model and its workspace, for analysis next to other libraries.
#[pyclass(module = "tsbench._tsbench")]
struct Model {
    model: tsbench::Model,
    data: tsbench::Data,
}

impl Model {
    fn q(&self, q: Vec<f64>) -> PyResult<nalgebra::DVector<f64>> {
        if q.len() != self.model.nv || q.iter().any(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "q: {} values: allowed: {} finite values (robot `{}`)",
                q.len(),
                self.model.nv,
                self.model.name
            )));
        }
        Ok(nalgebra::DVector::from_vec(q))
    }

    fn frame(&self, name: &str) -> PyResult<usize> {
        self.model.frame_id(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "robot `{}` has no frame `{name}`; frames: {}",
                self.model.name,
                self.model.frame_names()
            ))
        })
    }
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

#[pymethods]
impl Model {
    /// A built-in robot by name or a URDF file, with joints held at values by `locked`.
    #[staticmethod]
    #[pyo3(signature = (name_or_path, locked = None))]
    fn load(
        name_or_path: &str,
        locked: Option<std::collections::BTreeMap<String, f64>>,
    ) -> PyResult<Self> {
        let model =
            tsbench::robot::urdf::load_robot_from(name_or_path, None, &locked.unwrap_or_default())
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let data = tsbench::Data::new(&model);
        Ok(Self { model, data })
    }

    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }

    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names.clone()
    }

    /// M(q) [kg·m²], armature included.
    fn mass_matrix(&mut self, q: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
        let q = self.q(q)?;
        Ok(rows(algorithms::crba(&self.model, &mut self.data, &q)))
    }

    /// The 6×n Jacobian of `frame` (linear rows first, world-aligned axes at the frame origin).
    fn jacobian(&mut self, q: Vec<f64>, frame: &str) -> PyResult<Vec<Vec<f64>>> {
        let (q, f) = (self.q(q)?, self.frame(frame)?);
        algorithms::forward_kinematics(&self.model, &mut self.data, &q);
        let mut j = nalgebra::DMatrix::zeros(6, self.model.nv);
        algorithms::frame_jacobian(&self.model, &self.data, f, &mut j);
        Ok(rows(&j))
    }

    /// The reflected mass m_u [kg] of `frame` along `u` (normalised) and its gradient ∂m_u/∂q.
    fn reflected_mass(
        &mut self,
        q: Vec<f64>,
        u: [f64; 3],
        frame: &str,
    ) -> PyResult<(f64, Vec<f64>)> {
        let (q, f) = (self.q(q)?, self.frame(frame)?);
        let u = nalgebra::Vector3::from(u);
        if !(u.norm() > 0.0 && u.iter().all(|x| x.is_finite())) {
            return Err(PyValueError::new_err(
                "u: allowed: a finite non-zero direction",
            ));
        }
        let u = u.normalize();
        algorithms::crba(&self.model, &mut self.data, &q);
        algorithms::factor_mass_matrix(&mut self.data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut j = nalgebra::DMatrix::zeros(6, self.model.nv);
        algorithms::frame_jacobian(&self.model, &self.data, f, &mut j);
        let mut grad = nalgebra::DVector::zeros(self.model.nv);
        let m =
            algorithms::reflected_mass_gradient(&self.model, &mut self.data, f, &j, &u, &mut grad)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((m, grad.iter().copied().collect()))
    }
}

#[pymodule]
fn _tsbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Experiment>()?;
    m.add_class::<Study>()?;
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
