//! J̇(q,q̇) q̇ of a frame: the frame's classical acceleration at q̈ = 0, world-aligned, linear part first.

use super::kinematics::{forward_kinematics, frame_placement};
use crate::robot::data::Data;
use crate::robot::model::Model;
use crate::robot::spatial::Motion;
use nalgebra::{DVector, Vector6};

/// Return J̇q̇ [m/s²; rad/s²] of `frame`. Runs forward kinematics and a velocity/acceleration pass with q̈ = 0
/// and no gravity (overwrites `data.velocity`, `data.acceleration`).
pub fn frame_jdot_qdot(
    model: &Model,
    data: &mut Data,
    frame: usize,
    q: &DVector<f64>,
    qd: &DVector<f64>,
) -> Vector6<f64> {
    forward_kinematics(model, data, q);
    frame_jdot_qdot_at_placements(model, data, frame, qd)
}

/// [`frame_jdot_qdot`] at the placements already in `data` (forward kinematics done at the current q).
pub fn frame_jdot_qdot_at_placements(
    model: &Model,
    data: &mut Data,
    frame: usize,
    qd: &DVector<f64>,
) -> Vector6<f64> {
    super::check_len("qd", qd.len(), model.nv);
    for i in 0..model.nv {
        let s = model.subspace(i);
        let sqd = s.scale(qd[i]);
        let (v_parent, a_parent) = match model.parents[i] {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), Motion::zero()),
        };
        let li = &data.joint_local[i];
        let v = li.act_inv_motion(&v_parent).add(&sqd);
        data.acceleration[i] = li.act_inv_motion(&a_parent).add(&v.cross_motion(&sqd));
        data.velocity[i] = v;
    }
    let f = &model.frames[frame];
    let Some(parent) = f.parent else {
        return Vector6::zeros();
    };
    let v = f.placement.act_inv_motion(&data.velocity[parent]);
    let a = f.placement.act_inv_motion(&data.acceleration[parent]);
    let r = frame_placement(model, data, frame).rotation;
    let lin = r * (a.linear + v.angular.cross(&v.linear));
    let ang = r * a.angular;
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}
