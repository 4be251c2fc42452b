//! Forward kinematics: joint placements `liMi` and `oMi` at q.

use crate::robot::data::Data;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::DVector;

/// Fill `data.joint_local` and `data.joint_world` for configuration `q` [rad].
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &DVector<f64>) {
    super::check_len("q", q.len(), model.nv);
    for i in 0..model.nv {
        let local = model.joint_placements[i].compose(&Se3::from_axis_angle(&model.axes[i], q[i]));
        data.joint_local[i] = local;
        data.joint_world[i] = match model.parents[i] {
            Some(p) => data.joint_world[p].compose(&local),
            None => local,
        };
    }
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
