//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, Table 5.1), in body frames.
//! τ = M(q) q̈ + C(q,q̇) q̇ + g(q), armature included as diag(armature) q̈.

use super::kinematics::forward_kinematics;
use crate::robot::data::Data;
use crate::robot::model::{JointKind, Model};
use crate::robot::spatial::Motion;
use nalgebra::{DVector, Vector3};

/// Inverse dynamics; writes and returns `data.tau` [N·m].
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    qdd: &DVector<f64>,
) -> &'a DVector<f64> {
    super::check_len("qd", qd.len(), model.nv);
    super::check_len("qdd", qdd.len(), model.nv);
    forward_kinematics(model, data, q);
    passes(model, data, |i| qd[i], |i| qdd[i]);
    for i in 0..model.nv {
        data.tau[i] += model.armature[i] * qdd[i];
    }
    &data.tau
}

/// Nonlinear effects n(q,q̇) = C(q,q̇)q̇ + g(q); writes and returns `data.nle` [N·m].
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qd: &DVector<f64>,
) -> &'a DVector<f64> {
    forward_kinematics(model, data, q);
    nonlinear_effects_at_placements(model, data, qd)
}

/// [`nonlinear_effects`] at the placements already in `data` (forward kinematics done at the current q).
pub fn nonlinear_effects_at_placements<'a>(
    model: &Model,
    data: &'a mut Data,
    qd: &DVector<f64>,
) -> &'a DVector<f64> {
    super::check_len("qd", qd.len(), model.nv);
    passes(model, data, |i| qd[i], |_| 0.0);
    data.nle.copy_from(&data.tau);
    &data.nle
}

/// Forward and backward RNEA passes at the placements already in `data`; result in `data.tau`.
pub(crate) fn passes(
    model: &Model,
    data: &mut Data,
    qd: impl Fn(usize) -> f64,
    qdd: impl Fn(usize) -> f64,
) {
    // Gravity enters as a fictitious upward acceleration of the base.
    let a_base = Motion::new(Vector3::zeros(), -model.gravity);
    for i in 0..model.nv {
        let s = model.subspace(i);
        let sqd = s.scale(qd(i));
        let (v_parent, a_parent) = match model.parents[i] {
            Some(p) => (data.velocity[p], data.acceleration[p]),
            None => (Motion::zero(), a_base),
        };
        let li = &data.joint_local[i];
        let v = li.act_inv_motion(&v_parent).add(&sqd);
        let a = li
            .act_inv_motion(&a_parent)
            .add(&s.scale(qdd(i)))
            .add(&v.cross_motion(&sqd));
        let y = &model.inertias[i];
        data.force[i] = y.mul_motion(&a).add(&v.cross_force(&y.mul_motion(&v)));
        data.velocity[i] = v;
        data.acceleration[i] = a;
    }
    for i in (0..model.nv).rev() {
        // Sᵀf: the moment about a revolute axis, the force along a prismatic one
        data.tau[i] = match model.kinds[i] {
            JointKind::Revolute => model.axes[i].dot(&data.force[i].angular),
            JointKind::Prismatic => model.axes[i].dot(&data.force[i].linear),
        };
        if let Some(p) = model.parents[i] {
            let f = data.joint_local[i].act_force(&data.force[i]);
            data.force[p] = data.force[p].add(&f);
        }
    }
}
