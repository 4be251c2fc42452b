//! `tsbench._tsbench.Model`: a robot model and its per-call workspace, for analysis next to other libraries
//! (kinematics, the rigid-body algorithms and the criteria at one state, as `tsbench model` prints them).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use tsbench::robot::algorithms;

/// A robot model and its workspace, for analysis next to other libraries.
#[pyclass(module = "tsbench._tsbench")]
pub struct Model {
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
        if name_or_path.contains("<robot") || name_or_path.contains('\n') {
            return Err(PyValueError::new_err(
                "name_or_path: looks like URDF text: allowed: a built-in robot name or the path of a URDF file \
                 (write the text to a file first)",
            ));
        }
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
