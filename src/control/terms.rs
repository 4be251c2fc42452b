//! Per-step task-space terms at the measured state, computed once and shared by controller, criteria and laws:
//! M and its Cholesky factor, C q̇ + g, the task Jacobian J (m×n, selected rows of the frame Jacobian),
//! M⁻¹Jᵀ, Λ = (J M⁻¹ Jᵀ)⁻¹, the frame pose, twist and J̇q̇. Allocation-free after construction.

use crate::error::NumericError;
use crate::robot::algorithms::jdot_qdot::frame_jdot_qdot_at_placements;
use crate::robot::algorithms::{self, frame_jacobian, frame_placement};
use crate::robot::data::{same_bits, Data};
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Which rows of the frame's 6-D twist [v; ω] form the primary task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskSpace {
    /// position and orientation (m = 6)
    Pose,
    /// position only (m = 3)
    Position,
    /// x and y position in the plane (m = 2)
    PlanarXY,
}

impl TaskSpace {
    pub fn rows(&self) -> &'static [usize] {
        match self {
            TaskSpace::Pose => &[0, 1, 2, 3, 4, 5],
            TaskSpace::Position => &[0, 1, 2],
            TaskSpace::PlanarXY => &[0, 1],
        }
    }
    pub fn dim(&self) -> usize {
        self.rows().len()
    }
}

/// Workspace and results of [`TaskTerms::update`].
#[derive(Clone, Debug)]
pub struct TaskTerms {
    pub task: TaskSpace,
    pub frame: usize,
    pub data: Data,
    /// full 6×n frame Jacobian
    pub jac_full: DMatrix<f64>,
    /// task Jacobian, m×n
    pub jac: DMatrix<f64>,
    /// M⁻¹ Jᵀ, n×m
    pub minv_jt: DMatrix<f64>,
    /// Λ = (J M⁻¹ Jᵀ)⁻¹ in the top-left m×m block, identity elsewhere [kg, kg·m²]
    pub lambda: Matrix6<f64>,
    /// frame placement in the world
    pub pose: Se3,
    /// frame twist J_full q̇ [m/s; rad/s]
    pub twist: Vector6<f64>,
    /// J̇_full q̇ [m/s²; rad/s²]
    pub jdot_qdot: Vector6<f64>,
    /// the configuration q of the last update \[rad\]
    pub configuration: DVector<f64>,
    /// M, its factor, the pose and J are those of `configuration` (see [`TaskTerms::ensure_mass_and_jacobian`])
    mass_current: bool,
    col: DVector<f64>,
    /// the state (q, q̇) of the last [`TaskTerms::update`], with M's factor and n(q, q̇) there, kept apart from
    /// `data` (which probes at other q overwrite): the plant's first RK4 stage at that state reuses them
    at_state: AtState,
}

/// Copies of the terms the plant needs at one state (see [`TaskTerms::state_terms`]).
#[derive(Clone, Debug)]
struct AtState {
    /// set by the first update
    valid: bool,
    q: DVector<f64>,
    qd: DVector<f64>,
    mass_factor: DMatrix<f64>,
    nle: DVector<f64>,
}

impl TaskTerms {
    pub fn new(model: &Model, frame: usize, task: TaskSpace) -> Self {
        let n = model.nv;
        let m = task.dim();
        Self {
            task,
            frame,
            data: Data::new(model),
            jac_full: DMatrix::zeros(6, n),
            jac: DMatrix::zeros(m, n),
            minv_jt: DMatrix::zeros(n, m),
            lambda: Matrix6::identity(),
            pose: Se3::identity(),
            twist: Vector6::zeros(),
            jdot_qdot: Vector6::zeros(),
            configuration: DVector::zeros(n),
            mass_current: false,
            col: DVector::zeros(n),
            at_state: AtState {
                valid: false,
                q: DVector::zeros(n),
                qd: DVector::zeros(n),
                mass_factor: DMatrix::zeros(n, n),
                nle: DVector::zeros(n),
            },
        }
    }

    /// Compute every term at (q, q̇). Fails if M or J M⁻¹ Jᵀ is not positive definite (singular task).
    pub fn update(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> Result<(), NumericError> {
        self.update_configuration(model, q)?;
        let d = &mut self.data;
        // one kinematics pass: CRBA's (inside update_configuration) serves every term below
        algorithms::gravity::gravity_from_composites(model, d);
        algorithms::rnea::nonlinear_effects_at_placements(model, d, qd);
        self.jdot_qdot = frame_jdot_qdot_at_placements(model, d, self.frame, qd);
        for i in 0..6 {
            self.twist[i] = (0..model.nv).map(|j| self.jac_full[(i, j)] * qd[j]).sum();
        }
        let kept = &mut self.at_state;
        kept.valid = true;
        kept.q.copy_from(q);
        kept.qd.copy_from(qd);
        kept.mass_factor.copy_from(&self.data.mass_factor);
        kept.nle.copy_from(&self.data.nle);
        Ok(())
    }

    /// M's factor and n(q, q̇) at the state of the last [`TaskTerms::update`], for the plant
    /// ([`crate::sim::Simulator::step_with`]); None before the first update.
    pub fn state_terms(&self) -> Option<crate::sim::StateTerms<'_>> {
        let k = &self.at_state;
        k.valid.then_some(crate::sim::StateTerms {
            q: k.q.as_slice(),
            qd: k.qd.as_slice(),
            mass_factor: &k.mass_factor,
            nle: &k.nle,
        })
    }

    /// Only the configuration-dependent terms (M and its factor, pose, J, M⁻¹Jᵀ, Λ): what a probe at another q
    /// needs for a criterion or a projection. Velocity terms (C q̇ + g, g, twist, J̇q̇) are left as they were.
    pub fn update_configuration(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
    ) -> Result<(), NumericError> {
        self.update_mass_and_jacobian(model, q)?;
        self.update_task_inertia(model)
    }

    /// M⁻¹Jᵀ and Λ from the M factor and J in place (the second half of [`TaskTerms::update_configuration`]).
    pub fn update_task_inertia(&mut self, model: &Model) -> Result<(), NumericError> {
        let d = &mut self.data;
        let rows = self.task.rows();
        for r in 0..rows.len() {
            for j in 0..model.nv {
                self.col[j] = self.jac[(r, j)];
            }
            algorithms::cholesky::cholesky_solve_in_place(&d.mass_factor, &mut self.col);
            self.minv_jt.set_column(r, &self.col);
        }
        let mut lambda_inv = Matrix6::identity();
        for a in 0..rows.len() {
            for b in 0..rows.len() {
                lambda_inv[(a, b)] = (0..model.nv)
                    .map(|j| self.jac[(a, j)] * self.minv_jt[(j, b)])
                    .sum();
            }
        }
        self.lambda = super::task_matrices::inverse_spd(&lambda_inv, rows.len()).ok_or(
            NumericError::Singular {
                what: "J M^-1 J^T",
                value: 0.0,
            },
        )?;
        if self.lambda.iter().any(|x| !x.is_finite()) {
            return Err(NumericError::NonFinite {
                what: "operational-space inertia",
            });
        }
        Ok(())
    }

    /// M and its factor, the pose and J at q, without M⁻¹Jᵀ and Λ: what a criterion and a null-space basis need
    /// at a probe point (the searches' trial points). Fails if M is not positive definite.
    pub fn update_mass_and_jacobian(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
    ) -> Result<(), NumericError> {
        self.configuration.copy_from(q);
        self.mass_current = false;
        let d = &mut self.data;
        algorithms::crba(model, d, q);
        algorithms::factor_mass_matrix(d)?;
        frame_jacobian(model, d, self.frame, &mut self.jac_full);
        self.pose = frame_placement(model, d, self.frame);
        for (r, &row) in self.task.rows().iter().enumerate() {
            for j in 0..model.nv {
                self.jac[(r, j)] = self.jac_full[(row, j)];
            }
        }
        self.mass_current = true;
        Ok(())
    }

    /// Only the frame pose at q (forward kinematics): what a projection needs to see whether it has converged.
    /// M and J are no longer those of `configuration` afterwards.
    pub fn update_pose(&mut self, model: &Model, q: &DVector<f64>) {
        self.mass_current = false;
        algorithms::forward_kinematics(model, &mut self.data, q);
        self.pose = frame_placement(model, &self.data, self.frame);
    }

    /// [`TaskTerms::update_mass_and_jacobian`] unless the last configuration update was at exactly this `q`
    /// (bitwise), as after a projection that converged there: the probe's evaluation then reuses it.
    pub fn ensure_mass_and_jacobian(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
    ) -> Result<(), NumericError> {
        if self.holds_mass_and_jacobian_at(q) {
            return Ok(());
        }
        self.update_mass_and_jacobian(model, q)
    }

    /// Whether M, its factor, the pose and J are those of exactly this `q` (bitwise).
    pub fn holds_mass_and_jacobian_at(&self, q: &DVector<f64>) -> bool {
        self.mass_current && same_bits(self.configuration.as_slice(), q.as_slice())
    }

    /// τ ← Nᵀ τ with the dynamically consistent projector Nᵀ = I − Jᵀ Λ J M⁻¹ (removes any task-space effect).
    pub fn project_null_space(&self, tau: &mut DVector<f64>) {
        let m = self.task.dim();
        let n = tau.len();
        // y = J M⁻¹ τ = (M⁻¹Jᵀ)ᵀ τ;  z = Λ y;  τ −= Jᵀ z
        let mut y = Vector6::zeros();
        for r in 0..m {
            y[r] = (0..n).map(|j| self.minv_jt[(j, r)] * tau[j]).sum();
        }
        let z = self.lambda * y;
        for j in 0..n {
            tau[j] -= (0..m).map(|r| self.jac[(r, j)] * z[r]).sum::<f64>();
        }
    }
}
