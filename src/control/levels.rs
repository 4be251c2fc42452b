//! All priority levels of a hierarchy evaluated at one configuration (paper Sec. V), and the probe that lets the
//! one manifold search ([`crate::control::hd_search`]) find H_{l,d} of one level.
//!
//! Levels: 0 = primary (Cartesian impedance), 1 … A = task-space criteria H_l = ½(x_l − x_l*)² of one position
//! coordinate of a frame, A + 1 = the configuration-space criterion (e.g. reflected mass). H_{l,d}: descent along
//! −q̇_{n,l} = −J̄_l^{M+} h_{n,l} keeping the task values of the levels above l fixed.

use crate::control::criteria::Criterion;
use crate::control::hd_search::{project_to_task, Probe, TaskProjection, CONVERGED_TASK_ERROR};
use crate::control::hierarchy::Hierarchy;
use crate::control::{orientation_error, TaskTerms};
use crate::error::NumericError;
use crate::robot::algorithms::{frame_jacobian, frame_placement};
use crate::robot::data::same_bits;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::{Cholesky, DMatrix, DVector, Matrix6, Vector3, Vector6, U6};
use serde::Deserialize;

/// Largest number of levels (primary + auxiliary + criterion) of one run.
pub const MAX_LEVELS: usize = 8;

/// An auxiliary task-space level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AuxLevel {
    pub frame: usize,
    /// position coordinate 0, 1, 2
    pub axis: usize,
    /// target of that coordinate \[m\]
    pub target: f64,
    /// how H_l measures the error e = x − target
    pub form: LevelCriterion,
}

/// Which velocity a task level's damping acts on.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LevelDamping {
    /// the local null-space velocity v_l = J̄_l q̇ (eq. 19): level l damps only its own motion
    #[default]
    Local,
    /// the level's task velocity J_l q̇, which includes the motion the levels above induce at level l
    Task,
}

/// The form of an auxiliary level's criterion H_l(e), e = x_l − target \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LevelCriterion {
    /// H = ½e² \[m²\]; ∂H/∂x = e
    HalfSquared,
    /// H = √(e² + δ²) − δ \[m\] with smoothing length δ \[m\] > 0: the distance |e| for |e| ≫ δ, smooth at e = 0
    /// (pseudo-Huber); ∂H/∂x = e / √(e² + δ²), of magnitude below 1
    Distance { smoothing: f64 },
}

impl LevelCriterion {
    /// (H, ∂H/∂x) at error e.
    pub fn value_and_slope(self, e: f64) -> (f64, f64) {
        match self {
            LevelCriterion::HalfSquared => (0.5 * e * e, e),
            LevelCriterion::Distance { smoothing } => {
                let r = (e * e + smoothing * smoothing).sqrt();
                (r - smoothing, e / r)
            }
        }
    }
}

/// All levels evaluated at one configuration. Level index l: 0 primary, 1..=A auxiliary task levels,
/// A+1 the criterion level.
#[derive(Clone)]
pub struct Levels {
    pub terms: TaskTerms,
    pub hier: Hierarchy,
    pub aux: Vec<AuxLevel>,
    /// H_l (index 0 unused)
    pub values: Vec<f64>,
    /// configuration-space gradients g_l (index 0 unused)
    pub grads: Vec<DVector<f64>>,
    /// task values x_l of the auxiliary levels (index 0 unused)
    pub x: Vec<f64>,
    jac6: DMatrix<f64>,
}

impl Levels {
    pub fn new(model: &Model, terms: TaskTerms, aux: Vec<AuxLevel>) -> Self {
        let n = model.nv;
        let mut dims = vec![terms.task.dim()];
        dims.extend(aux.iter().map(|_| 1));
        let levels = dims.len() + 1;
        Self {
            hier: Hierarchy::new(n, &dims),
            terms,
            aux,
            values: vec![0.0; levels],
            grads: (0..levels).map(|_| DVector::zeros(n)).collect(),
            x: vec![0.0; levels],
            jac6: DMatrix::zeros(6, n),
        }
    }

    pub fn criterion_level(&self) -> usize {
        self.aux.len() + 1
    }

    /// Evaluate at q (with q̇: full task terms for control; without: configuration terms only).
    pub fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        qd: Option<&DVector<f64>>,
        u: &Vector3<f64>,
    ) -> Result<(), NumericError> {
        match qd {
            Some(qd) => self.terms.update(model, q, qd)?,
            None => self.terms.update_mass_and_jacobian(model, q)?,
        }
        self.evaluate_task_values(model);
        self.evaluate_projections_and_criterion(model, crit, u, usize::MAX)
    }

    /// M, J and the task levels' projections at q, without the criterion level: what J̄_l of the task levels
    /// needs (the coupling's central differences).
    pub fn evaluate_task_levels(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
    ) -> Result<(), NumericError> {
        self.terms.update_mass_and_jacobian(model, q)?;
        self.evaluate_task_values(model);
        self.hier
            .update_projections(&self.terms.data.mass_matrix, self.criterion_level() - 1)
    }

    /// The first part of [`Levels::evaluate`] after the terms: the auxiliary levels' values, Jacobians and
    /// gradients, and M⁻¹ (what a projection onto the task values needs).
    fn evaluate_task_values(&mut self, model: &Model) {
        self.hier.jac[0].copy_from(&self.terms.jac);
        for (k, lvl) in self.aux.iter().enumerate() {
            let l = k + 1;
            frame_jacobian(model, &self.terms.data, lvl.frame, &mut self.jac6);
            let x = frame_placement(model, &self.terms.data, lvl.frame).translation[lvl.axis];
            let (h, slope) = lvl.form.value_and_slope(x - lvl.target);
            self.x[l] = x;
            self.values[l] = h;
            for c in 0..model.nv {
                self.hier.jac[l][(0, c)] = self.jac6[(lvl.axis, c)];
                self.grads[l][c] = slope * self.jac6[(lvl.axis, c)];
            }
        }
        self.hier.update_inverse_mass(&self.terms.data.mass_factor);
    }

    /// The rest of [`Levels::evaluate`] for the levels 0..=`up_to`: the hierarchy's projections, and the
    /// criterion if the criterion level is among them.
    fn evaluate_projections_and_criterion(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        u: &Vector3<f64>,
        up_to: usize,
    ) -> Result<(), NumericError> {
        self.hier
            .update_projections(&self.terms.data.mass_matrix, up_to)?;
        let last = self.criterion_level();
        if up_to >= last {
            self.values[last] = crit.evaluate(model, &mut self.terms, u, &mut self.grads[last])?;
        }
        Ok(())
    }
}

/// Probe of one level l ≥ 1 of a hierarchy for [`crate::control::hd_search::ManifoldSearch`]: descent
/// d = −J̄_l^{M+} h_{n,l}, stationarity |d|, projection onto the primary pose and the task values of the
/// auxiliary levels above l.
#[derive(Clone)]
pub struct LevelProbe {
    level: usize,
    levels: Levels,
    h: DVector<f64>,
    dq: DVector<f64>,
    stationarity: f64,
    primary_target: Se3,
    aux_targets: Vec<f64>,
    /// what `levels` hold for `evaluated_q` (and, when `Full`, for `evaluated_u`)
    evaluated_q: DVector<f64>,
    evaluated_u: Vector3<f64>,
    stage: Stage,
    /// the factor of J_s M⁻¹ J_sᵀ (identity-padded to 6×6) at the matrices held, once a projection needed it
    operator: Option<Cholesky<f64, U6>>,
    /// the auxiliary levels' task values at a chord point (index 0 unused)
    chord_x: Vec<f64>,
    /// projection workspace: the stacked rows J_s (6×n), M⁻¹J_sᵀ (n×6) and J_sᵀf (n)
    stacked: DMatrix<f64>,
    weighted: DMatrix<f64>,
    row_force: DVector<f64>,
}

/// How much of `Levels::evaluate` a probe's `levels` hold for its last configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    None,
    /// the task levels' Jacobians and M⁻¹ (a chord step's operator) of `evaluated_q`, while the kinematics
    /// in `levels.terms` are of another configuration
    Matrices,
    /// terms, the auxiliary levels' values and Jacobians, M⁻¹
    TaskValues,
    /// everything the probe's level needs (the criterion only for the criterion level)
    Full,
}

impl LevelProbe {
    /// `levels.evaluate` at (q, u), reusing what the last evaluation at exactly this q (bitwise) left: the
    /// whole evaluation, or the task values a converged projection computed there.
    fn evaluate_levels(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<(), NumericError> {
        if self.stage == Stage::Full
            && same_bits(self.evaluated_u.as_slice(), u.as_slice())
            && same_bits(self.evaluated_q.as_slice(), q.as_slice())
        {
            return Ok(());
        }
        self.evaluate_task_values(model, q)?;
        // what follows replaces a full evaluation at another u
        self.stage = Stage::TaskValues;
        let level = self.level;
        self.levels
            .evaluate_projections_and_criterion(model, crit, u, level)?;
        self.evaluated_u = *u;
        self.stage = Stage::Full;
        Ok(())
    }

    /// The task values at q for a projection (reusing any evaluation at exactly this q).
    fn evaluate_task_values(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
    ) -> Result<(), NumericError> {
        if self.holds_task_values_at(q) {
            return Ok(());
        }
        self.stage = Stage::None;
        self.operator = None;
        self.levels.terms.update_mass_and_jacobian(model, q)?;
        self.levels.evaluate_task_values(model);
        self.evaluated_q.copy_from(q);
        self.stage = Stage::TaskValues;
        Ok(())
    }

    fn holds_task_values_at(&self, q: &DVector<f64>) -> bool {
        matches!(self.stage, Stage::TaskValues | Stage::Full)
            && same_bits(self.evaluated_q.as_slice(), q.as_slice())
    }

    pub fn new(model: &Model, like: &Levels, level: usize) -> Self {
        let n = model.nv;
        let terms = TaskTerms::new(model, like.terms.frame, like.terms.task);
        let levels = Levels::new(model, terms, like.aux.clone());
        let m = levels.hier.dims[level];
        Self {
            level,
            levels,
            h: DVector::zeros(m),
            dq: DVector::zeros(n),
            stationarity: f64::INFINITY,
            primary_target: Se3::identity(),
            aux_targets: vec![0.0; like.aux.len() + 1],
            evaluated_q: DVector::zeros(n),
            evaluated_u: Vector3::zeros(),
            stage: Stage::None,
            operator: None,
            chord_x: vec![0.0; like.aux.len() + 1],
            stacked: DMatrix::zeros(6, n),
            weighted: DMatrix::zeros(n, 6),
            row_force: DVector::zeros(n),
        }
    }
}

impl Probe for LevelProbe {
    fn eval(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        self.evaluate_levels(model, crit, q, u)?;
        let l = self.level;
        self.levels
            .hier
            .minimal_gradient(l, &self.levels.grads[l], &mut self.h);
        self.levels.hier.descent(l, &self.h, &mut self.dq);
        self.stationarity = self.dq.norm();
        let v = self.levels.values[l];
        if !v.is_finite() {
            return Err(NumericError::NonFinite {
                what: "level criterion",
            });
        }
        Ok(v)
    }

    fn direction(&self) -> &DVector<f64> {
        &self.dq
    }

    fn stationarity(&self) -> f64 {
        self.stationarity
    }

    fn slope(&self) -> f64 {
        self.levels.grads[self.level].dot(&self.dq)
    }

    fn fix_task(&mut self, target: &Se3, task_values: Option<&[f64]>) {
        self.primary_target = *target;
        let k = self.aux_targets.len();
        let values = task_values.unwrap_or(&self.levels.x);
        self.aux_targets.copy_from_slice(&values[..k]);
    }

    fn project(
        &mut self,
        model: &Model,
        _crit: &dyn Criterion,
        _u: &Vector3<f64>,
        q: &mut DVector<f64>,
    ) -> Result<bool, NumericError> {
        let mut target = LevelTarget {
            probe: self,
            e: Vector6::zeros(),
            rows: 0,
            last_norm: f64::INFINITY,
        };
        project_to_task(model, &mut target, q, LEVEL_PROJECTION_STEPS, f64::INFINITY)
    }
}

/// Largest number of corrections of a level projection (chord steps contract linearly, see
/// [`CHORD_CONTRACTION`]).
pub const LEVEL_PROJECTION_STEPS: usize = 10;

/// A level projection takes a simplified Newton (chord) step with the operator M⁻¹J_sᵀ(J_s M⁻¹J_sᵀ)⁻¹ of the
/// probe's last evaluated configuration while each step shrinks |e| at least by this factor, and evaluates
/// M and the Jacobians at the current point otherwise (Deuflhard, Newton Methods for Nonlinear Problems, 2004,
/// §2.1.4): near the manifold a chord step costs one forward kinematics instead of M, its factor, M⁻¹ and
/// the Jacobians.
pub const CHORD_CONTRACTION: f64 = 0.05;

/// The primary pose and the task values of the levels above `probe.level`, stacked (at most 6 rows).
struct LevelTarget<'a> {
    probe: &'a mut LevelProbe,
    e: Vector6<f64>,
    rows: usize,
    /// |e| at the previous point of this projection
    last_norm: f64,
}

impl LevelTarget<'_> {
    /// e of the stacked task rows from the pose in `terms` and the auxiliary values of a full evaluation
    /// (`held`) or of a chord point; returns |e|.
    fn stacked_error(&mut self, held: bool) -> f64 {
        let p = &*self.probe;
        let t = &p.levels.terms;
        let x = if held { &p.levels.x } else { &p.chord_x };
        let ep = p.primary_target.translation - t.pose.translation;
        let eo = orientation_error(&p.primary_target.rotation, &t.pose.rotation);
        let full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        self.e = Vector6::zeros();
        let mut rows = 0;
        for &r in t.task.rows() {
            self.e[rows] = full[r];
            rows += 1;
        }
        for l in 1..p.level {
            self.e[rows] = p.aux_targets[l] - x[l];
            rows += 1;
        }
        self.rows = rows;
        self.e.norm()
    }

    fn row(&self, a: usize, c: usize) -> f64 {
        let t = &self.probe.levels.terms;
        let m0 = t.task.dim();
        if a < m0 {
            t.jac[(a, c)]
        } else {
            self.probe.levels.hier.jac[a - m0 + 1][(0, c)]
        }
    }
}

impl TaskProjection for LevelTarget<'_> {
    fn error(&mut self, model: &Model, q: &DVector<f64>) -> Result<f64, NumericError> {
        let p = &mut *self.probe;
        let held = p.holds_task_values_at(q);
        if !held {
            // kinematics first: a converged point needs no matrices, a chord step those of `evaluated_q`
            p.levels.terms.update_pose(model, q);
            if p.stage != Stage::None {
                p.stage = Stage::Matrices;
            }
            for (k, lvl) in p.levels.aux.iter().enumerate() {
                p.chord_x[k + 1] =
                    frame_placement(model, &p.levels.terms.data, lvl.frame).translation[lvl.axis];
            }
        }
        let norm = self.stacked_error(held);
        let p = &mut *self.probe;
        if !held && norm >= CONVERGED_TASK_ERROR {
            let chord = p.stage == Stage::Matrices && norm <= CHORD_CONTRACTION * self.last_norm;
            if !chord {
                p.evaluate_task_values(model, q)?;
            }
        }
        self.last_norm = norm;
        Ok(norm)
    }

    fn correct(&mut self, q: &mut DVector<f64>, scale: f64) -> Result<(), NumericError> {
        let n = q.len();
        let rows = self.rows;
        let factor = match self.probe.operator.take() {
            Some(factor) => factor,
            None => self.factor_operator(n)?,
        };
        let f = factor.solve(&self.e);
        let p = &mut *self.probe;
        p.operator = Some(factor);
        let minv = &p.levels.hier.minv;
        for k in 0..n {
            p.row_force[k] = (0..rows).map(|a| p.stacked[(a, k)] * f[a]).sum();
        }
        for i in 0..n {
            q[i] += scale * (0..n).map(|k| minv[(i, k)] * p.row_force[k]).sum::<f64>();
        }
        Ok(())
    }
}

impl LevelTarget<'_> {
    /// J_s (into the probe's workspace) and the factor of J_s M⁻¹ J_sᵀ at the matrices the probe holds (a chord
    /// step reuses both).
    fn factor_operator(&mut self, n: usize) -> Result<Cholesky<f64, U6>, NumericError> {
        let rows = self.rows;
        // the stacked rows J_s once, then W = M⁻¹J_sᵀ; every sum keeps the order of the written-out
        // ΣᵢJ_s(a,i) Σₖ M⁻¹(i,k) J_s(b,k)
        for a in 0..rows {
            for c in 0..n {
                let v = self.row(a, c);
                self.probe.stacked[(a, c)] = v;
            }
        }
        let p = &mut *self.probe;
        let minv = &p.levels.hier.minv;
        for b in 0..rows {
            for i in 0..n {
                p.weighted[(i, b)] = (0..n).map(|k| minv[(i, k)] * p.stacked[(b, k)]).sum();
            }
        }
        let mut a_mat = Matrix6::<f64>::identity();
        for a in 0..rows {
            for b in 0..rows {
                a_mat[(a, b)] = (0..n).map(|i| p.stacked[(a, i)] * p.weighted[(i, b)]).sum();
            }
        }
        a_mat.cholesky().ok_or(NumericError::Singular {
            what: "stacked J M⁻¹ Jᵀ",
            value: 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::LevelCriterion;

    #[test]
    fn level_criteria_have_the_slope_of_their_value_and_the_distance_tends_to_abs_e() {
        let forms = [
            LevelCriterion::HalfSquared,
            LevelCriterion::Distance { smoothing: 0.01 },
        ];
        for form in forms {
            for e in [-0.3, -0.02, -1e-3, 0.0, 5e-4, 0.01, 0.2] {
                let h = 1e-7;
                let (plus, minus) = (form.value_and_slope(e + h).0, form.value_and_slope(e - h).0);
                let (value, slope) = form.value_and_slope(e);
                assert!(
                    ((plus - minus) / (2.0 * h) - slope).abs() < 1e-6,
                    "{form:?} at {e}"
                );
                assert!(value >= 0.0 && (e != 0.0 || value == 0.0));
            }
        }
        let d = LevelCriterion::Distance { smoothing: 0.01 };
        // |e| − δ ≤ H ≤ |e| and H → |e| − δ far from the plane; at the plane H = 0 with slope 0
        for e in [0.05, 0.2, -1.0] {
            let h = d.value_and_slope(e).0;
            assert!(h <= e.abs() && h >= e.abs() - 0.01);
        }
        assert_eq!(d.value_and_slope(0.0), (0.0, 0.0));
        assert!((d.value_and_slope(-1.0).1 + 1.0).abs() < 1e-4);
    }
}
