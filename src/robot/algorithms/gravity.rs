//! Generalised gravity g(q) [N·m]: RNEA with q̇ = q̈ = 0.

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
