//! Generalised gravity g(q) [N·m]: RNEA with q̇ = q̈ = 0, or, right after CRBA, from its composite inertias: the
//! gravity wrench of the subtree of joint i about the world origin is W_i = [h_i × g; m_i g] (m_i, h_i = m_i c_i
//! its mass and first moment), and the torque that holds it is g_i = −S_iᵀ W_i.

use super::kinematics::forward_kinematics;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::DVector;

/// Writes and returns `data.gravity`.
pub fn gravity<'a>(model: &Model, data: &'a mut Data, q: &DVector<f64>) -> &'a DVector<f64> {
    forward_kinematics(model, data, q);
    super::rnea::passes(model, data, |_| 0.0, |_| 0.0);
    data.gravity.copy_from(&data.tau);
    &data.gravity
}

/// [`gravity`] from the composite inertias and motion subspaces CRBA left in `data` (requires
/// [`super::crba()`] at the current q); O(n). Writes and returns `data.gravity`.
pub fn gravity_from_composites<'a>(model: &Model, data: &'a mut Data) -> &'a DVector<f64> {
    let g = model.gravity;
    for i in 0..model.nv {
        let y = &data.composite_world[i];
        let s = &data.motion_world[i];
        let wrench = crate::robot::spatial::Force {
            angular: y.first_moment.cross(&g),
            linear: g * y.mass,
        };
        data.gravity[i] = -s.dot(&wrench);
    }
    &data.gravity
}
