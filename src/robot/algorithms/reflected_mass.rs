//! Reflected mass (Khatib 1995) of a frame along a unit direction u, and its analytic gradient.
//!
//! m_u(q) = 1 / λ_u(q),  λ_u = uᵀ J_v M⁻¹ J_vᵀ u, with J_v the translational rows of the frame Jacobian.
//! (This is not the inverse of a block of the 6×6 operational-space inertia Λ.)
//!
//! Gradient, with w = M⁻¹ J_vᵀ u:  ∂λ/∂q_k = 2 uᵀ (∂J_v/∂q_k) w − wᵀ (∂M/∂q_k) w,  ∂m_u/∂q_k = −λ⁻² ∂λ/∂q_k.
//! * ∂J_v/∂q_k for the world-aligned Jacobian of a revolute chain, column j: z_k × J_v,j if joint k moves
//!   joint j (k ⪯ j), else z_j × J_v,k (j ≺ k ⪯ frame), else 0.
//! * wᵀ(∂M/∂q_k)w = ∂(2T(q,w))/∂q_k = −2 (S_k ×ₘ v_k)ᵀ h_k, with v_k the twist of body k at joint velocity w and
//!   h_k the momentum of the subtree of k (rotating that subtree about S_k changes only its relative motion).
//!
//! Preconditions: forward kinematics, CRBA and [`super::factor_mass_matrix`] at q; `jacobian` = the frame
//! Jacobian at q. Both functions overwrite `data.scratch`; the gradient also `data.velocity` and `data.force`.

use super::jacobian::joint_axis_world;
use crate::error::NumericError;
use crate::robot::data::Data;
use crate::robot::model::{JointKind, Model};
use nalgebra::{DMatrix, DVector, Vector3};

/// Leaves w = M⁻¹ J_vᵀ u in `data.scratch`; returns λ_u [1/kg].
fn inverse_mass(
    data: &mut Data,
    jacobian: &DMatrix<f64>,
    u: &Vector3<f64>,
) -> Result<f64, NumericError> {
    let n = jacobian.ncols();
    for j in 0..n {
        data.scratch[j] = jacobian[(0, j)] * u.x + jacobian[(1, j)] * u.y + jacobian[(2, j)] * u.z;
    }
    super::cholesky::cholesky_solve_in_place(&data.mass_factor, &mut data.scratch);
    let mut lambda = 0.0;
    for j in 0..n {
        lambda += (jacobian[(0, j)] * u.x + jacobian[(1, j)] * u.y + jacobian[(2, j)] * u.z)
            * data.scratch[j];
    }
    if !lambda.is_finite() {
        return Err(NumericError::NonFinite {
            what: "reflected mass",
        });
    }
    if lambda <= f64::MIN_POSITIVE {
        // u is not reachable by the frame's linear velocity: infinite reflected mass.
        return Err(NumericError::Singular {
            what: "u J_v M^-1 J_v^T u",
            value: lambda,
        });
    }
    Ok(lambda)
}

/// Reflected mass m_u \[kg\] along unit direction `u`.
pub fn reflected_mass(
    data: &mut Data,
    jacobian: &DMatrix<f64>,
    u: &Vector3<f64>,
) -> Result<f64, NumericError> {
    Ok(1.0 / inverse_mass(data, jacobian, u)?)
}

/// Reflected mass m_u \[kg\] and its gradient ∂m_u/∂q [kg/rad] written into `grad`.
pub fn reflected_mass_gradient(
    model: &Model,
    data: &mut Data,
    frame: usize,
    jacobian: &DMatrix<f64>,
    u: &Vector3<f64>,
    grad: &mut DVector<f64>,
) -> Result<f64, NumericError> {
    let n = model.nv;
    super::check_len("gradient", grad.len(), n);
    let lambda = inverse_mass(data, jacobian, u)?;
    grad.fill(0.0);
    let Some(parent) = model.frames[frame].parent else {
        return Ok(1.0 / lambda);
    };

    // Kinetic-energy term: twists at joint velocity w, then subtree momenta.
    for i in 0..n {
        let s = model.subspace(i);
        let v_parent = model.parents[i]
            .map(|p| data.velocity[p])
            .unwrap_or_default();
        let v = data.joint_local[i]
            .act_inv_motion(&v_parent)
            .add(&s.scale(data.scratch[i]));
        data.force[i] = model.inertias[i].mul_motion(&v);
        data.velocity[i] = v;
    }
    for i in (0..n).rev() {
        let s = model.subspace(i);
        grad[i] = 2.0 * s.cross_motion(&data.velocity[i]).dot(&data.force[i]); // = −wᵀ(∂M/∂q_i)w
        if let Some(p) = model.parents[i] {
            let h = data.joint_local[i].act_force(&data.force[i]);
            data.force[p] = data.force[p].add(&h);
        }
    }

    // Jacobian term over the chain that moves the frame.
    let chain = &model.support[parent];
    for (a, &k) in chain.iter().enumerate() {
        let zk = joint_axis_world(model, data, k);
        let jk = Vector3::new(jacobian[(0, k)], jacobian[(1, k)], jacobian[(2, k)]);
        let mut acc = 0.0;
        for (b, &j) in chain.iter().enumerate() {
            let jj = Vector3::new(jacobian[(0, j)], jacobian[(1, j)], jacobian[(2, j)]);
            // ∂J_v,j/∂q_k: a revolute k turns column j of a joint it moves; a revolute j sees the frame move by
            // column k of a joint after it; a translation changes neither axes nor lever arms
            let d = if b >= a {
                if model.kinds[k] == JointKind::Prismatic {
                    continue;
                }
                zk.cross(&jj)
            } else {
                if model.kinds[j] == JointKind::Prismatic {
                    continue;
                }
                joint_axis_world(model, data, j).cross(&jk)
            };
            acc += data.scratch[j] * u.dot(&d);
        }
        grad[k] += 2.0 * acc;
    }
    let scale = -1.0 / (lambda * lambda);
    for k in 0..n {
        grad[k] *= scale;
    }
    Ok(1.0 / lambda)
}
