//! Forward dynamics q̈ = M(q)⁻¹ (τ − C(q,q̇)q̇ − g(q)) via CRBA, RNEA and a Cholesky solve.

use super::{cholesky, crba::crba, rnea::nonlinear_effects_at_placements};
use crate::error::NumericError;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::{DMatrix, DVector};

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
    finite_ddq(data)
}

/// [`forward_dynamics`] from M's factor L and n(q, q̇) already computed at the state (by the same functions):
/// q̈ = L⁻ᵀL⁻¹(τ − n), the same bits. Writes and returns `data.ddq`; M, its factor and n in `data` are left as
/// they were.
pub fn forward_dynamics_with<'a>(
    data: &'a mut Data,
    mass_factor: &DMatrix<f64>,
    nle: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<&'a DVector<f64>, NumericError> {
    super::check_len("tau", tau.len(), nle.len());
    data.ddq.copy_from(tau);
    data.ddq -= nle;
    cholesky::cholesky_solve_in_place(mass_factor, &mut data.ddq);
    finite_ddq(data)
}

fn finite_ddq(data: &mut Data) -> Result<&DVector<f64>, NumericError> {
    if data.ddq.iter().any(|x| !x.is_finite()) {
        return Err(NumericError::NonFinite {
            what: "forward dynamics q̈",
        });
    }
    Ok(&data.ddq)
}
