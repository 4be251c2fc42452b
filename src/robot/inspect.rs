//! `tsbench model`: every dynamics term of a robot at one state, for inspection (`--json` for machines).

use crate::robot::algorithms::{self, frame_jacobian, frame_placement};
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;

/// The `--json` object; its keys are part of the interface.
#[derive(Clone, Debug, Serialize)]
pub struct ModelReport {
    pub robot: String,
    pub n: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub gravity_acceleration: [f64; 3],
    pub mass_matrix: Vec<Vec<f64>>,
    pub gravity: Vec<f64>,
    pub nonlinear_effects: Vec<f64>,
    pub jacobian: Vec<Vec<f64>>,
    pub ee_position: [f64; 3],
    pub ee_rotation: Vec<Vec<f64>>,
    /// reflected mass along `direction` \[kg\]; `null` if the direction cannot be moved (infinite)
    pub reflected_mass: Option<f64>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// Evaluate the report. `direction` must be a unit vector; `q`, `qd` have length n (checked by the caller).
pub fn inspect(
    model: &Model,
    frame: usize,
    q: &[f64],
    qd: &[f64],
    direction: Vector3<f64>,
) -> Result<ModelReport, crate::error::NumericError> {
    let mut data = Data::new(model);
    let q = DVector::from_column_slice(q);
    let qd = DVector::from_column_slice(qd);
    algorithms::gravity(model, &mut data, &q);
    algorithms::nonlinear_effects(model, &mut data, &q, &qd);
    algorithms::crba(model, &mut data, &q);
    let mut jac = DMatrix::zeros(6, model.nv);
    frame_jacobian(model, &data, frame, &mut jac);
    let pose = frame_placement(model, &data, frame);
    let reflected = match algorithms::factor_mass_matrix(&mut data) {
        Ok(()) => algorithms::reflected_mass(&mut data, &jac, &direction).ok(),
        Err(e) => return Err(e),
    };
    Ok(ModelReport {
        robot: model.name.clone(),
        n: model.nv,
        q: q.iter().copied().collect(),
        qd: qd.iter().copied().collect(),
        gravity_acceleration: model.gravity.into(),
        mass_matrix: rows(&data.mass_matrix),
        gravity: data.gravity.iter().copied().collect(),
        nonlinear_effects: data.nle.iter().copied().collect(),
        jacobian: rows(&jac),
        ee_position: pose.translation.into(),
        ee_rotation: (0..3)
            .map(|r| pose.rotation.row(r).iter().copied().collect())
            .collect(),
        reflected_mass: reflected,
    })
}

impl ModelReport {
    /// The first output that is not finite (NaN or overflow), if any; the reflected mass may be infinite.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let rows_finite = |m: &[Vec<f64>]| m.iter().all(|r| finite(r));
        [
            ("mass_matrix", rows_finite(&self.mass_matrix)),
            ("gravity", finite(&self.gravity)),
            ("nonlinear_effects", finite(&self.nonlinear_effects)),
            ("jacobian", rows_finite(&self.jacobian)),
            ("ee_position", finite(&self.ee_position)),
            ("ee_rotation", rows_finite(&self.ee_rotation)),
        ]
        .into_iter()
        .find(|(_, ok)| !ok)
        .map(|(k, _)| k)
    }
}

/// Human-readable summary.
pub fn render_text(r: &ModelReport) -> String {
    use std::fmt::Write;
    let v = |x: &[f64]| {
        x.iter()
            .map(|a| format!("{a:>10.5}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "robot {} ({} joints), gravity [{}] m/s²",
        r.robot,
        r.n,
        v(&r.gravity_acceleration)
    );
    let _ = writeln!(s, "q   [rad]   {}", v(&r.q));
    let _ = writeln!(s, "qd  [rad/s] {}", v(&r.qd));
    let _ = writeln!(s, "M(q) [kg·m²]");
    for row in &r.mass_matrix {
        let _ = writeln!(s, "  {}", v(row));
    }
    let _ = writeln!(s, "g(q)       [N·m] {}", v(&r.gravity));
    let _ = writeln!(s, "C(q,qd)qd+g [N·m] {}", v(&r.nonlinear_effects));
    let _ = writeln!(s, "J (6×n, linear rows first, world-aligned at the EE)");
    for row in &r.jacobian {
        let _ = writeln!(s, "  {}", v(row));
    }
    let _ = writeln!(s, "EE position [m] {}", v(&r.ee_position));
    let _ = writeln!(s, "EE rotation (world from ee)");
    for row in &r.ee_rotation {
        let _ = writeln!(s, "  {}", v(row));
    }
    match r.reflected_mass {
        Some(m) => {
            let _ = writeln!(s, "reflected mass [kg] {m:.6}");
        }
        None => {
            let _ = writeln!(s, "reflected mass [kg] infinite (direction not reachable)");
        }
    }
    s
}
