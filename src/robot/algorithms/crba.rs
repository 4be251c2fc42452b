//! Composite rigid-body algorithm (Featherstone 2008, Table 6.2): the joint-space inertia matrix M(q).

use super::kinematics::forward_kinematics;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::{DMatrix, DVector};

/// Writes and returns `data.mass_matrix` (full, symmetric, armature on the diagonal) [kg·m²].
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &DVector<f64>) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    let n = model.nv;
    data.composite.copy_from_slice(&model.inertias);
    for i in (0..n).rev() {
        // F = I_i^c S_i, carried up the tree: M_ji = S_jᵀ F for every ancestor j.
        let s = crate::robot::spatial::Motion::new(
            model.axes[i].into_inner(),
            nalgebra::Vector3::zeros(),
        );
        let mut f = data.composite[i].mul_motion(&s);
        data.mass_matrix[(i, i)] = model.axes[i].dot(&f.angular) + model.armature[i];
        let mut j = i;
        while let Some(p) = model.parents[j] {
            f = data.joint_local[j].act_force(&f);
            j = p;
            let mji = model.axes[j].dot(&f.angular);
            data.mass_matrix[(j, i)] = mji;
            data.mass_matrix[(i, j)] = mji;
        }
        if let Some(p) = model.parents[i] {
            let c = data.joint_local[i].act_inertia(&data.composite[i]);
            data.composite[p] = data.composite[p].add(&c);
        }
    }
    // Entries between joints on different branches stay zero.
    for i in 0..n {
        for j in 0..i {
            if !model.supports(j, i) {
                data.mass_matrix[(i, j)] = 0.0;
                data.mass_matrix[(j, i)] = 0.0;
            }
        }
    }
    &data.mass_matrix
}
