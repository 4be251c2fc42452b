//! Mechanical energy: kinetic T = ½ q̇ᵀ M q̇ and potential U = −Σ mᵢ gᵀ cᵢ (world centres of mass).

use super::kinematics::forward_kinematics;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::DVector;

/// Kinetic energy \[J\] from `data.mass_matrix` (requires CRBA at the current q).
pub fn kinetic_energy(data: &Data, qd: &DVector<f64>) -> f64 {
    let m = &data.mass_matrix;
    let n = qd.len();
    0.5 * (0..n)
        .map(|i| qd[i] * (0..n).map(|j| m[(i, j)] * qd[j]).sum::<f64>())
        .sum::<f64>()
}

/// Potential energy \[J\] relative to the base origin; runs forward kinematics.
pub fn potential_energy(model: &Model, data: &mut Data, q: &DVector<f64>) -> f64 {
    forward_kinematics(model, data, q);
    (0..model.nv)
        .map(|i| {
            let y = &model.inertias[i];
            -y.mass
                * model
                    .gravity
                    .dot(&data.joint_world[i].transform_point(&y.com))
        })
        .sum()
}
