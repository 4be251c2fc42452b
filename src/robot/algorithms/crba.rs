//! Composite rigid-body algorithm, in the world frame (as Pinocchio's CRBA with `Convention::WORLD`): the
//! joint-space inertia matrix M(q).
//!
//! With every quantity expressed at the world origin, composite inertias add without transforms and a force
//! needs no propagation up the tree: for joint i with world motion subspace S_i (axis a_i through p_i:
//! S_i = [a_i; p_i × a_i]; a prismatic joint along a_i: S_i = [0; a_i]) and composite inertia Y_i of its subtree, F_i = Y_i S_i and M_ji = S_jᵀ F_i for every
//! ancestor j of i (i included). Entries between joints on different branches are zero: `Data::new` writes them
//! and this function never touches them.

use super::kinematics::forward_kinematics;
use crate::robot::data::Data;
use crate::robot::model::{JointKind, Model};
use crate::robot::spatial::{Motion, OriginInertia};
use nalgebra::{DMatrix, DVector, Vector3};

/// Writes and returns `data.mass_matrix` (full, symmetric, armature on the diagonal) [kg·m²].
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &DVector<f64>) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    let n = model.nv;
    for i in 0..n {
        let x = &data.joint_world[i];
        data.composite_world[i] = OriginInertia::from_body(&model.inertias[i], x);
        let axis = x.rotation * model.axes[i].into_inner();
        data.motion_world[i] = match model.kinds[i] {
            JointKind::Revolute => Motion::new(axis, x.translation.cross(&axis)),
            JointKind::Prismatic => Motion::new(Vector3::zeros(), axis),
        };
    }
    for i in (0..n).rev() {
        if let Some(p) = model.parents[i] {
            let c = data.composite_world[i];
            data.composite_world[p].add_assign(&c);
        }
    }
    for i in 0..n {
        let f = data.composite_world[i].mul_motion(&data.motion_world[i]);
        for &j in &model.support[i] {
            let mji = data.motion_world[j].dot(&f);
            data.mass_matrix[(j, i)] = mji;
            data.mass_matrix[(i, j)] = mji;
        }
        data.mass_matrix[(i, i)] += model.armature[i];
    }
    &data.mass_matrix
}
