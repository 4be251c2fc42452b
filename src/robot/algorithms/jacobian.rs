//! Frame Jacobian, 6×n, linear rows first, world-aligned axes at the frame origin (LOCAL_WORLD_ALIGNED).
//!
//! Column j of a revolute joint with world axis z_j through p_j: [z_j × (p_f − p_j); z_j]; of a prismatic joint:
//! [z_j; 0]; zero for joints that do not move the frame.

use super::kinematics::frame_placement;
use crate::robot::data::Data;
use crate::robot::model::{JointKind, Model};
use nalgebra::{DMatrix, Vector3};

/// World axis of joint j (requires forward kinematics).
#[inline]
pub fn joint_axis_world(model: &Model, data: &Data, j: usize) -> Vector3<f64> {
    data.joint_world[j].rotation * model.axes[j].into_inner()
}

/// Write the frame Jacobian into `out` (6×n). Requires [`super::forward_kinematics`] at the current q.
pub fn frame_jacobian(model: &Model, data: &Data, frame: usize, out: &mut DMatrix<f64>) {
    assert_eq!(out.shape(), (6, model.nv), "Jacobian buffer must be 6×n");
    out.fill(0.0);
    let p = frame_placement(model, data, frame).translation;
    if let Some(parent) = model.frames[frame].parent {
        for &j in &model.support[parent] {
            let z = joint_axis_world(model, data, j);
            if model.kinds[j] == JointKind::Prismatic {
                for r in 0..3 {
                    out[(r, j)] = z[r];
                }
                continue;
            }
            let lin = z.cross(&(p - data.joint_world[j].translation));
            for r in 0..3 {
                out[(r, j)] = lin[r];
                out[(r + 3, j)] = z[r];
            }
        }
    }
}
