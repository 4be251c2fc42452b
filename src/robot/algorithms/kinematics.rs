//! Forward kinematics: joint placements `liMi` and `oMi` at q.

use crate::robot::data::Data;
use crate::robot::model::{JointKind, Model};
use crate::robot::spatial::Se3;
use nalgebra::{DVector, Matrix3};

/// Fill `data.joint_local` and `data.joint_world` for configuration `q` \[rad\]; nothing to do if they already
/// hold this q (bitwise equal to `data.kinematics_q`: NaN never matches, and ±0 count as different, so a skip
/// only ever returns what the pass would have written). `data` belongs to `model`, as everywhere.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    super::check_len("q", q.len(), model.nv);
    if data
        .kinematics_q
        .iter()
        .zip(q.iter())
        .all(|(held, new)| held.to_bits() == new.to_bits() && !new.is_nan())
    {
        return;
    }
    data.kinematics_q.copy_from(q);
    for i in 0..model.nv {
        let axis = &model.axes[i];
        let local = if model.kinds[i] == JointKind::Prismatic {
            let placement = &model.joint_placements[i];
            Se3::new(
                placement.rotation,
                placement.translation + placement.rotation * (axis.into_inner() * q[i]),
            )
        } else if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
            compose_rotation_about_z(&model.joint_placements[i], q[i])
        } else {
            model.joint_placements[i].compose(&Se3::from_axis_angle(axis, q[i]))
        };
        data.joint_local[i] = local;
        data.joint_world[i] = match model.parents[i] {
            Some(p) => data.joint_world[p].compose(&local),
            None => local,
        };
    }
}

/// `placement · Rot_z(angle)` (the joints of every shipped robot turn about their own z): the general
/// `compose(from_axis_angle(z, angle))` without the products by the zeros and ones of Rot_z. Each entry is
/// the general product's sum in its order, with the terms that are exactly ±0 left out.
fn compose_rotation_about_z(placement: &Se3, angle: f64) -> Se3 {
    let (s, c) = angle.sin_cos();
    // Rot_z as the general axis-angle formula gives it for u = (0, 0, 1)
    let (r01, r10) = (0.0 - s, 0.0 + s);
    let p = &placement.rotation;
    let mut rotation = Matrix3::zeros();
    for i in 0..3 {
        rotation[(i, 0)] = p[(i, 0)] * c + p[(i, 1)] * r10;
        rotation[(i, 1)] = p[(i, 0)] * r01 + p[(i, 1)] * c;
        rotation[(i, 2)] = p[(i, 2)];
    }
    Se3::new(rotation, placement.translation)
}

/// World placement `oMf` of frame `frame` (requires [`forward_kinematics`] at the current q).
#[inline]
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> Se3 {
    let f = &model.frames[frame];
    match f.parent {
        Some(j) => data.joint_world[j].compose(&f.placement),
        None => f.placement,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Unit, Vector3};

    #[test]
    fn rotation_about_z_equals_the_general_axis_angle_composition() {
        // == on f64 treats ±0 as equal: the left-out terms may only change the sign of an exact zero
        let z = Unit::new_normalize(Vector3::z());
        for (k, angle) in [0.0, -0.0, 1e-300, 0.3, -1.7, 3.0, 12.5]
            .into_iter()
            .enumerate()
        {
            let placement =
                Se3::from_xyz_rpy([0.1, -0.2, 0.3 * k as f64], [0.4, -0.5 * k as f64, 0.6]);
            let general = placement.compose(&Se3::from_axis_angle(&z, angle));
            let fast = compose_rotation_about_z(&placement, angle);
            assert_eq!(fast.rotation, general.rotation, "angle {angle}");
            assert_eq!(fast.translation, general.translation, "angle {angle}");
        }
    }

    #[test]
    fn a_repeated_configuration_keeps_exactly_what_a_fresh_pass_computes() {
        let model = crate::robot::urdf::load_robot("lwr4").unwrap();
        let mut held = Data::new(&model);
        let q = |v: [f64; 7]| DVector::from_column_slice(&v);
        let a = q([0.1, -0.4, 0.3, 1.2, -0.7, 0.5, 0.2]);
        let a_neg_zero = q([-0.0, -0.4, 0.3, 1.2, -0.7, 0.5, 0.2]);
        let a_zero = q([0.0, -0.4, 0.3, 1.2, -0.7, 0.5, 0.2]);
        let b = q([0.1, -0.4, 0.3, 1.2, -0.7, 0.5, 0.2 + 1e-15]);
        // repeats, a change in the last bit of one joint, ±0, and back
        for (step, conf) in [&a, &a, &b, &a, &a_zero, &a_neg_zero, &a_neg_zero, &a]
            .into_iter()
            .enumerate()
        {
            forward_kinematics(&model, &mut held, conf);
            let mut fresh = Data::new(&model);
            forward_kinematics(&model, &mut fresh, conf);
            for i in 0..model.nv {
                for (x, y) in [
                    (&held.joint_world[i], &fresh.joint_world[i]),
                    (&held.joint_local[i], &fresh.joint_local[i]),
                ] {
                    let bits = |s: &Se3| {
                        s.rotation
                            .iter()
                            .chain(s.translation.iter())
                            .map(|v| v.to_bits())
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(bits(x), bits(y), "step {step}, joint {i}");
                }
            }
        }
        // the skip does happen at an unchanged q, and `forget_kinematics` undoes it
        let right = held.joint_world[6];
        held.joint_world[6] = Se3::identity();
        forward_kinematics(&model, &mut held, &a);
        assert_eq!(held.joint_world[6].translation, Se3::identity().translation);
        held.forget_kinematics();
        forward_kinematics(&model, &mut held, &a);
        assert_eq!(held.joint_world[6].translation, right.translation);
        // a NaN configuration is never taken for the held one
        let nan = q([f64::NAN; 7]);
        forward_kinematics(&model, &mut held, &nan);
        forward_kinematics(&model, &mut held, &a);
        let mut fresh = Data::new(&model);
        forward_kinematics(&model, &mut fresh, &a);
        assert_eq!(
            held.joint_world[6].translation,
            fresh.joint_world[6].translation
        );
    }
}
