//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q,q̇)q̇ − g(q)) via CRBA, RNEA and a Cholesky solve.

use super::{cholesky, crba::crba, rnea::nonlinear_effects_at_placements};
use crate::error::NumericError;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::DVector;

/// Writes and returns `data.ddq` [rad/s²]; also leaves M, its factor and n(q,q̇) in `data`.
pub fn forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, NumericError> {
    super::check_len("tau", tau.len(), model.nv);
    crba(model, data, q);
    cholesky::factor_mass_matrix(data)?;
    // CRBA's forward kinematics at q serves RNEA too
    nonlinear_effects_at_placements(model, data, qd);
    data.ddq.copy_from(tau);
    data.ddq -= &data.nle;
    cholesky::cholesky_solve_in_place(&data.mass_factor, &mut data.ddq);
    if data.ddq.iter().any(|x| !x.is_finite()) {
        return Err(NumericError::NonFinite {
            what: "forward dynamics q̈",
        });
    }
    Ok(&data.ddq)
}
