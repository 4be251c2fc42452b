//! Per-run workspace (Pinocchio's `Data`): every buffer an algorithm writes is allocated here once,
//! so that the per-step functions in [`crate::robot::algorithms`] never touch the heap.

use crate::robot::model::Model;
use crate::robot::spatial::{Force, Motion, OriginInertia, Se3};
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Debug)]
pub struct Data {
    /// placement of joint frame i in its parent body frame at the current q (`liMi`)
    pub joint_local: Vec<Se3>,
    /// placement of joint frame i in the world frame (`oMi`)
    pub joint_world: Vec<Se3>,
    /// body twists in body frames
    pub velocity: Vec<Motion>,
    /// body spatial accelerations in body frames
    pub acceleration: Vec<Motion>,
    /// body forces (RNEA) or subtree momenta (gradients) in body frames
    pub force: Vec<Force>,
    /// composite rigid-body inertias of the subtrees at the world origin (CRBA)
    pub composite_world: Vec<OriginInertia>,
    /// joint motion subspaces S_i at the world origin (CRBA)
    pub motion_world: Vec<Motion>,
    /// joint-space inertia matrix M(q) [kg·m²], full symmetric, armature included
    pub mass_matrix: DMatrix<f64>,
    /// lower Cholesky factor L of M (M = L Lᵀ), valid after [`crate::robot::algorithms::cholesky::factor_mass_matrix`]
    pub mass_factor: DMatrix<f64>,
    /// output of RNEA: τ [N·m]
    pub tau: DVector<f64>,
    /// nonlinear effects C(q,q̇)q̇ + g(q) [N·m]
    pub nle: DVector<f64>,
    /// gravity torque g(q) [N·m]
    pub gravity: DVector<f64>,
    /// joint acceleration from forward dynamics [rad/s²]
    pub ddq: DVector<f64>,
    /// scratch vector of length n
    pub scratch: DVector<f64>,
    /// faer workspace for M's factorisation, from `FAER_CHOLESKY_MIN_DOF` joints on
    pub faer_cholesky: Option<crate::robot::algorithms::faer_cholesky::FaerCholesky>,
    /// the q \[rad\] that `joint_local` and `joint_world` were computed at (NaN before the first pass): forward
    /// kinematics at the same q, bit for bit, is skipped
    pub kinematics_q: DVector<f64>,
}

impl Data {
    /// Make the next forward kinematics pass run whatever q it is given. The skip at an unchanged q is what a
    /// run gains when several consumers evaluate one configuration; a benchmark that times an algorithm at a
    /// fixed q calls this before each call, so that it times the whole pass, as a peer library does it.
    pub fn forget_kinematics(&mut self) {
        self.kinematics_q.fill(f64::NAN);
    }

    pub fn new(model: &Model) -> Self {
        let n = model.nv;
        Self {
            joint_local: vec![Se3::identity(); n],
            joint_world: vec![Se3::identity(); n],
            velocity: vec![Motion::zero(); n],
            acceleration: vec![Motion::zero(); n],
            force: vec![Force::zero(); n],
            composite_world: vec![OriginInertia::default(); n],
            motion_world: vec![Motion::zero(); n],
            mass_matrix: DMatrix::zeros(n, n),
            mass_factor: DMatrix::zeros(n, n),
            tau: DVector::zeros(n),
            nle: DVector::zeros(n),
            gravity: DVector::zeros(n),
            ddq: DVector::zeros(n),
            scratch: DVector::zeros(n),
            faer_cholesky: (n >= crate::robot::algorithms::faer_cholesky::FAER_CHOLESKY_MIN_DOF)
                .then(|| crate::robot::algorithms::faer_cholesky::FaerCholesky::new(n)),
            kinematics_q: DVector::from_element(n, f64::NAN),
        }
    }
}

/// Whether two vectors are equal bit for bit (the test of the exact evaluation caches; −0 and 0 differ).
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}
