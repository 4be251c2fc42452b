//! H_d: the next constrained local minimum of H on the self-motion manifold of the current task pose, in the
//! direction of −h_n (paper Sec. III-D.3).
//!
//! Descent q ← q − δ Zᵀh_n (the M-metric null-space gradient), each trial followed by a task-space correction
//! q ← q + J^{M+} e (Newton steps back onto the pose), step δ adapted (×1.5 on success, ×0.5 on failure).
//! Warm start: the previous minimiser, projected onto the current pose, is used when it is not worse than the
//! current configuration. Bounded iterations; the outcome is a status, never a silent failure.

use crate::control::criteria::Criterion;
use crate::control::redundancy::NullSpace;
use crate::control::{orientation_error, TaskTerms};
use crate::error::NumericError;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::{DVector, Vector3, Vector6};

/// Settings (experiment table `[hd_search]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdSettings {
    /// descent iterations per control step (default 20)
    pub max_iter: usize,
    /// convergence when the null-space gradient |Z ∇Hᵀ| (orthonormal Z) falls below this [units of H per rad]
    /// (default 1e-4)
    pub tol: f64,
    /// initial step δ (default 1e-3)
    pub initial_step: f64,
    /// largest joint displacement |δ Zᵀh_n| of one trial [rad] (default 0.02)
    pub max_step: f64,
}

impl Default for HdSettings {
    fn default() -> Self {
        Self {
            max_iter: 20,
            tol: 1e-4,
            initial_step: 1e-3,
            max_step: 0.02,
        }
    }
}

/// Outcome of one search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HdStatus {
    Converged,
    /// iteration budget spent; the value is the best found so far (still a valid upper bound of the minimum)
    MaxIterations,
    /// a numerical failure on the way (singular task Jacobian, non-finite H)
    Failed,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdResult {
    /// H_d [units of H]
    pub value: f64,
    pub status: HdStatus,
    pub iterations: usize,
}

/// Warm-started search workspace.
pub struct HdSearch {
    pub settings: HdSettings,
    probe: TaskTerms,
    ns: NullSpace,
    q: DVector<f64>,
    q_trial: DVector<f64>,
    q_min: DVector<f64>,
    have_min: bool,
    grad: DVector<f64>,
    h: DVector<f64>,
    dq: DVector<f64>,
    step: f64,
    stationarity: f64,
}

impl HdSearch {
    pub fn new(model: &Model, terms: &TaskTerms, settings: HdSettings) -> Self {
        let n = model.nv;
        let probe = TaskTerms::new(model, terms.frame, terms.task);
        let ns = NullSpace::new(n, terms.task.dim());
        let r = ns.dim();
        Self {
            settings,
            probe,
            ns,
            q: DVector::zeros(n),
            q_trial: DVector::zeros(n),
            q_min: DVector::zeros(n),
            have_min: false,
            grad: DVector::zeros(n),
            h: DVector::zeros(r),
            dq: DVector::zeros(n),
            step: settings.initial_step,
            stationarity: f64::INFINITY,
        }
    }

    /// H at `q`; leaves ∇H, h_n and the descent direction dq = −Zᵀh_n.
    fn eval(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        self.probe.update_configuration(model, q)?;
        let hv = crit.evaluate(model, &mut self.probe, u, &mut self.grad)?;
        self.ns.update(&self.probe)?;
        self.ns.minimal_gradient(&self.grad, &mut self.h);
        self.ns.lift(&self.h, &mut self.dq);
        self.dq *= -1.0;
        // |Z ∇Hᵀ| with orthonormal Z: the Euclidean null-space gradient, independent of the basis
        self.stationarity = (0..self.ns.dim())
            .map(|a| {
                self.ns
                    .z
                    .row(a)
                    .iter()
                    .zip(self.grad.iter())
                    .map(|(z, g)| z * g)
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt();
        if !hv.is_finite() {
            return Err(NumericError::NonFinite { what: "criterion" });
        }
        Ok(hv)
    }

    /// H at `self.q` (or `self.q_trial` if `trial`), leaving the direction there.
    fn eval_stored(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        u: &Vector3<f64>,
        trial: bool,
    ) -> Result<f64, NumericError> {
        let q = std::mem::take(if trial {
            &mut self.q_trial
        } else {
            &mut self.q
        });
        let r = self.eval(model, crit, &q, u);
        *(if trial {
            &mut self.q_trial
        } else {
            &mut self.q
        }) = q;
        r
    }

    /// Newton steps q_trial ← q_trial + J^{M+} e onto the task pose `target`.
    fn project(&mut self, model: &Model, target: &Se3) -> Result<(), NumericError> {
        for _ in 0..4 {
            self.probe.update_configuration(model, &self.q_trial)?;
            let ep = target.translation - self.probe.pose.translation;
            let eo = orientation_error(&target.rotation, &self.probe.pose.rotation);
            let e_full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
            let rows = self.probe.task.rows();
            let mut e = Vector6::zeros();
            for (a, &r) in rows.iter().enumerate() {
                e[a] = e_full[r];
            }
            if e.norm() < 1e-12 {
                break;
            }
            let f = self.probe.lambda * e;
            for i in 0..self.q_trial.len() {
                self.q_trial[i] += (0..rows.len())
                    .map(|a| self.probe.minv_jt[(i, a)] * f[a])
                    .sum::<f64>();
            }
        }
        Ok(())
    }

    /// Configuration of the last minimum found (valid after a successful [`HdSearch::find`]).
    pub fn minimiser(&self) -> &DVector<f64> {
        &self.q_min
    }

    /// Forget the warm start (e.g. when the criterion direction changes).
    pub fn reset(&mut self) {
        self.have_min = false;
    }

    /// Search from `q_now` on the manifold of the task pose `target`, for direction `u`.
    pub fn find(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        target: &Se3,
        u: &Vector3<f64>,
    ) -> HdResult {
        match self.find_inner(model, crit, q_now, target, u) {
            Ok(r) => r,
            Err(_) => {
                self.have_min = false;
                HdResult {
                    value: f64::NAN,
                    status: HdStatus::Failed,
                    iterations: 0,
                }
            }
        }
    }

    fn find_inner(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        target: &Se3,
        u: &Vector3<f64>,
    ) -> Result<HdResult, NumericError> {
        self.q.copy_from(q_now);
        let mut h_cur = self.eval(model, crit, q_now, u)?;
        if self.have_min {
            self.q_trial.copy_from(&self.q_min);
            self.project(model, target)?;
            let inside = within_limits(model, &self.q_trial);
            match self.eval_stored(model, crit, u, true) {
                Ok(hw) if hw <= h_cur && inside => {
                    self.q.copy_from(&self.q_trial);
                    h_cur = hw;
                }
                _ => h_cur = self.eval_stored(model, crit, u, false)?,
            }
        }
        let mut iterations = 0;
        let status = loop {
            if self.stationarity < self.settings.tol {
                break HdStatus::Converged;
            }
            if iterations == self.settings.max_iter {
                break HdStatus::MaxIterations;
            }
            iterations += 1;
            // cap the joint displacement so that a trial cannot jump over a ridge into another valley
            let dq_norm = self.dq.norm();
            self.step = self
                .step
                .min(self.settings.max_step / dq_norm.max(f64::MIN_POSITIVE));
            self.q_trial.copy_from(&self.q);
            self.q_trial.axpy(self.step, &self.dq, 1.0);
            self.project(model, target)?;
            let inside = within_limits(model, &self.q_trial);
            match self.eval_stored(model, crit, u, true) {
                Ok(hn) if hn < h_cur && inside => {
                    // accepted; the direction and stationarity now belong to the new point
                    self.q.copy_from(&self.q_trial);
                    h_cur = hn;
                    self.step *= 2.0;
                }
                _ => {
                    // rejected: restore the direction at the current point and shrink the step
                    self.eval_stored(model, crit, u, false)?;
                    self.step *= 0.5;
                    if self.step * self.dq.norm() < 1e-12 {
                        // no decrease possible at machine precision: stationary
                        break HdStatus::Converged;
                    }
                }
            }
        };
        self.q_min.copy_from(&self.q);
        self.have_min = true;
        Ok(HdResult {
            value: h_cur,
            status,
            iterations,
        })
    }
}

/// Margin kept from the joint position limits by the searches [rad].
pub const LIMIT_MARGIN: f64 = 0.05;

/// Whether every joint lies inside its limits shrunk by [`LIMIT_MARGIN`]: the searches look for the next
/// minimum of H on the part of the self-motion manifold the robot can reach.
pub fn within_limits(model: &Model, q: &DVector<f64>) -> bool {
    (0..model.nv).all(|i| {
        q[i] >= model.lower_limits[i] + LIMIT_MARGIN && q[i] <= model.upper_limits[i] - LIMIT_MARGIN
    })
}
