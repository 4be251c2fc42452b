//! H_d: the next constrained local minimum of a criterion on the self-motion manifold that keeps the higher
//! priority levels' task values fixed, in the direction of the level's descent (paper Sec. III-D.3 and eq. 22).
//!
//! One search, [`ManifoldSearch`], with one step control for every level: descent q ← q + δ d (d the level's
//! descent direction), each trial followed by [`project_to_task`] back onto the fixed task values (a trial it
//! cannot bring back is rejected). Step control is an interpolating line search (Nocedal & Wright 2006, §3.5):
//! every trial fits the quadratic model H(δ) ≈ H + sδ + ½κ|d|²δ² (s = ∇H·d the slope, κ the curvature per
//! squared joint displacement), the next trial is the model's minimiser −s/(κ|d|²) (after a rejection clamped
//! to [δ/10, δ/2]; δ doubled while the fit is not convex), and κ is kept across control steps with the warm
//! start, so a tracked minimum typically costs one trial per step. Two safeguards keep that memory from
//! collapsing the step: κ is fitted only to changes of H above rounding, and a control step's first trial is
//! never below `initial_step`. The joint displacement of a trial is capped by `max_step`. Warm start: the
//! previous minimiser, projected onto the current task values, is used when it is not worse than the current
//! configuration. Bounded iterations; the outcome is a status, never a silent failure.
//!
//! What differs between levels is the [`Probe`]: [`PoseProbe`] for a single auxiliary criterion (d = −Zᵀh_n on
//! the null space of the primary task, stationarity |Z∇Hᵀ| with orthonormal Z) and
//! [`crate::control::levels::LevelProbe`] for one level of a hierarchy (d = −J̄_i^{M+}h_{n,i}, stationarity |d|).

use crate::control::criteria::Criterion;
use crate::control::redundancy::NullSpace;
use crate::control::{orientation_error, TaskTerms};
use crate::error::NumericError;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::{DVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Settings (experiment table `[hd_search]`), validated by [`HdSettings::validate`].
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct HdSettings {
    /// descent iterations per control step (default 20)
    pub max_iter: usize,
    /// convergence when the level's stationarity measure falls below this [units of H per rad] (default 1e-4)
    pub tol: f64,
    /// initial step δ, and the least first step of every control step's search (default 1e-3)
    pub initial_step: f64,
    /// largest joint displacement of one trial \[rad\] (default 0.02)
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

impl HdSettings {
    /// Every value must make the search terminate and move: `max_iter` ≥ 1, the others finite and > 0.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_iter == 0 {
            return Err("max_iter = 0: allowed: an integer ≥ 1".into());
        }
        for (k, v) in [
            ("tol", self.tol),
            ("initial_step", self.initial_step),
            ("max_step", self.max_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{k} = {v}: allowed: a finite number > 0"));
            }
        }
        Ok(())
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

/// The level-specific part of the search.
pub trait Probe {
    /// H at `q`; leaves the descent direction and the stationarity measure at `q`.
    fn eval(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError>;
    /// Descent direction at the last evaluated point.
    fn direction(&self) -> &DVector<f64>;
    /// Stationarity measure at the last evaluated point (compared with `tol`).
    fn stationarity(&self) -> f64;
    /// Slope of H along the descent direction at the last evaluated point, ∇H·d (≤ 0).
    fn slope(&self) -> f64;
    /// Fix the task values to keep: the primary pose `target`, and for a hierarchy probe its higher auxiliary
    /// levels' values `task_values` (index = level, 0 unused), or when `None` those at the last evaluated point.
    fn fix_task(&mut self, target: &Se3, task_values: Option<&[f64]>);
    /// Move `q` back onto the fixed task values; whether they were reached (|e| < [`CONVERGED_TASK_ERROR`]).
    fn project(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        u: &Vector3<f64>,
        q: &mut DVector<f64>,
    ) -> Result<bool, NumericError>;
}

/// What a probe's evaluation gives at the search's start configuration (see [`ManifoldSearch::find_from`]).
#[derive(Clone, Copy, Debug)]
pub struct StartPoint<'a> {
    /// H [units of H]
    pub h: f64,
    /// descent direction d
    pub direction: &'a DVector<f64>,
    /// stationarity measure (compared with `tol`)
    pub stationarity: f64,
    /// ∇H·d
    pub slope: f64,
    /// the auxiliary levels' task values at the start (index = level, 0 unused; empty for a single task)
    pub task_values: &'a [f64],
}

/// Warm-started search workspace around one probe.
#[derive(Clone)]
pub struct ManifoldSearch<P: Probe> {
    pub settings: HdSettings,
    pub probe: P,
    q: DVector<f64>,
    q_trial: DVector<f64>,
    q_min: DVector<f64>,
    have_min: bool,
    step: f64,
    /// descent direction, stationarity and slope ∇H·d at the current point `q`
    direction: DVector<f64>,
    stationarity: f64,
    slope: f64,
    /// curvature of H along the search per squared joint displacement [units of H / rad²], from the last
    /// trial's quadratic fit (NaN until known; kept across control steps like the warm start)
    curvature: f64,
}

/// The search of a single auxiliary criterion on the null space of the primary task.
pub type HdSearch = ManifoldSearch<PoseProbe>;

impl HdSearch {
    pub fn new(model: &Model, terms: &TaskTerms, settings: HdSettings) -> Self {
        ManifoldSearch::with_probe(model, PoseProbe::new(model, terms), settings)
    }
}

impl<P: Probe> ManifoldSearch<P> {
    pub fn with_probe(model: &Model, probe: P, settings: HdSettings) -> Self {
        let n = model.nv;
        Self {
            settings,
            probe,
            q: DVector::zeros(n),
            q_trial: DVector::zeros(n),
            q_min: DVector::zeros(n),
            have_min: false,
            step: settings.initial_step,
            direction: DVector::zeros(n),
            stationarity: f64::INFINITY,
            slope: 0.0,
            curvature: f64::NAN,
        }
    }

    /// Configuration of the last minimum found (valid after a successful [`ManifoldSearch::find`]).
    pub fn minimiser(&self) -> &DVector<f64> {
        &self.q_min
    }

    /// Forget the warm start (e.g. when the criterion direction changes).
    pub fn reset(&mut self) {
        self.have_min = false;
        self.curvature = f64::NAN;
    }

    /// Search from `q_now` on the manifold of the primary pose `target` (and, for a hierarchy level, the
    /// higher levels' values at `q_now`), for direction `u`.
    pub fn find(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        target: &Se3,
        u: &Vector3<f64>,
    ) -> HdResult {
        self.find_from(model, crit, q_now, target, u, None)
    }

    /// [`ManifoldSearch::find`] with the probe's values at `q_now` given by the caller, who computed them
    /// with the same arithmetic (the control step evaluates the criterion there anyway), instead of evaluated
    /// again.
    pub fn find_from(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        target: &Se3,
        u: &Vector3<f64>,
        start: Option<StartPoint>,
    ) -> HdResult {
        match self.find_inner(model, crit, q_now, target, u, start) {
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

    /// Keep the probe's direction and stationarity as the current point's (a rejected trial then needs no
    /// second evaluation of the current point).
    fn keep_current_point(&mut self) {
        self.direction.copy_from(self.probe.direction());
        self.stationarity = self.probe.stationarity();
        self.slope = self.probe.slope();
    }

    /// The step δ of the next trial: the minimiser −s/(κ|d|²) of the quadratic model when its curvature is
    /// known and positive, else the kept step.
    fn model_step(&self) -> f64 {
        let d2 = self.direction.norm_squared();
        let k = self.curvature * d2;
        if k > 0.0 && self.slope < 0.0 {
            -self.slope / k
        } else {
            self.step
        }
    }

    /// H at the stored current point (`trial = false`) or trial point.
    fn eval_stored(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        u: &Vector3<f64>,
        trial: bool,
    ) -> Result<f64, NumericError> {
        let q = if trial { &self.q_trial } else { &self.q };
        self.probe.eval(model, crit, q, u)
    }

    fn find_inner(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        target: &Se3,
        u: &Vector3<f64>,
        start: Option<StartPoint>,
    ) -> Result<HdResult, NumericError> {
        self.q.copy_from(q_now);
        let mut h_cur = match start {
            Some(s) => {
                if !s.h.is_finite() {
                    return Err(NumericError::NonFinite {
                        what: "criterion at the search start",
                    });
                }
                self.direction.copy_from(s.direction);
                self.stationarity = s.stationarity;
                self.slope = s.slope;
                s.h
            }
            None => {
                let h = self.eval_stored(model, crit, u, false)?;
                self.keep_current_point();
                h
            }
        };
        self.probe.fix_task(target, start.map(|s| s.task_values));
        if self.have_min {
            self.q_trial.copy_from(&self.q_min);
            // a warm start is a point of the manifold or nothing
            let reached = self.probe.project(model, crit, u, &mut self.q_trial)?;
            let inside = reached && within_limits(model, &self.q_trial);
            if let Some(Ok(hw)) = inside.then(|| self.eval_stored(model, crit, u, true)) {
                if hw <= h_cur {
                    self.q.copy_from(&self.q_trial);
                    h_cur = hw;
                    self.keep_current_point();
                }
            }
        }
        // the kept model starts the step, never below the initial step: a curvature overestimated by an
        // earlier control step must not shrink every first trial towards the machine-precision stop
        self.step = self.model_step().max(self.settings.initial_step);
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
            let d2 = self.direction.norm_squared();
            let delta = self
                .step
                .min(self.settings.max_step / d2.sqrt().max(f64::MIN_POSITIVE));
            self.q_trial.copy_from(&self.q);
            self.q_trial.axpy(delta, &self.direction, 1.0);
            // a trial the projection cannot bring back onto the manifold is rejected unevaluated
            let reached = self.probe.project(model, crit, u, &mut self.q_trial)?;
            let inside = within_limits(model, &self.q_trial);
            let trial = if reached {
                self.eval_stored(model, crit, u, true)
            } else {
                Err(NumericError::NonFinite {
                    what: "projection onto the task values did not converge",
                })
            };
            // quadratic model along the search, H(δ) ≈ H + sδ + ½κ|d|²δ², fitted to this trial (interpolating
            // line search, Nocedal & Wright 2006, §3.5); its curvature sets the next step
            // (only from a change of H above rounding: a fit to noise has no curvature in it)
            let fitted = match trial {
                Ok(hn) if (hn - h_cur).abs() > RESOLVABLE * h_cur.abs().max(f64::MIN_POSITIVE) => {
                    2.0 * (hn - h_cur - self.slope * delta) / (delta * delta * d2)
                }
                _ => f64::NAN,
            };
            match trial {
                Ok(hn) if hn < h_cur && inside => {
                    // accepted: the trial's direction and stationarity become the current point's
                    self.q.copy_from(&self.q_trial);
                    h_cur = hn;
                    self.keep_current_point();
                    self.curvature = fitted;
                    self.step = if fitted > 0.0 {
                        self.model_step()
                    } else {
                        2.0 * delta
                    };
                }
                _ => {
                    // rejected: the current point (and its kept direction) stays; shrink the step to the
                    // model's minimiser, which lies below δ/2 after a rise, kept above δ/10
                    self.step = if inside && fitted > 0.0 {
                        self.curvature = fitted;
                        (-self.slope / (fitted * d2)).clamp(0.1 * delta, 0.5 * delta)
                    } else {
                        0.5 * delta
                    };
                    if self.step * d2.sqrt() < 1e-12 {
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

/// Probe of a single auxiliary criterion: descent −Zᵀh_n on null(J) of the primary task.
#[derive(Clone)]
pub struct PoseProbe {
    terms: TaskTerms,
    ns: NullSpace,
    grad: DVector<f64>,
    h: DVector<f64>,
    dq: DVector<f64>,
    stationarity: f64,
    target: Se3,
}

impl PoseProbe {
    pub fn new(model: &Model, terms: &TaskTerms) -> Self {
        let n = model.nv;
        let ns = NullSpace::new(n, terms.task.dim());
        let r = ns.dim();
        Self {
            terms: TaskTerms::new(model, terms.frame, terms.task),
            ns,
            grad: DVector::zeros(n),
            h: DVector::zeros(r),
            dq: DVector::zeros(n),
            stationarity: f64::INFINITY,
            target: Se3::identity(),
        }
    }
}

impl Probe for PoseProbe {
    fn eval(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        self.terms.ensure_mass_and_jacobian(model, q)?;
        let hv = crit.evaluate(model, &mut self.terms, u, &mut self.grad)?;
        self.ns.update(&self.terms)?;
        self.ns.minimal_gradient(&self.grad, &mut self.h);
        self.ns.descent(&self.h, &mut self.dq);
        self.stationarity = self.ns.gradient_norm(&self.grad);
        if !hv.is_finite() {
            return Err(NumericError::NonFinite { what: "criterion" });
        }
        Ok(hv)
    }

    fn direction(&self) -> &DVector<f64> {
        &self.dq
    }

    fn stationarity(&self) -> f64 {
        self.stationarity
    }

    fn slope(&self) -> f64 {
        self.grad.dot(&self.dq)
    }

    fn fix_task(&mut self, target: &Se3, _task_values: Option<&[f64]>) {
        self.target = *target;
    }

    fn project(
        &mut self,
        model: &Model,
        _crit: &dyn Criterion,
        _u: &Vector3<f64>,
        q: &mut DVector<f64>,
    ) -> Result<bool, NumericError> {
        let mut pose = PoseTarget::new(&mut self.terms, &self.target).with_chord_below(CHORD_BELOW);
        project_to_task(model, &mut pose, q, POSE_PROJECTION_STEPS, f64::INFINITY)
    }
}

/// Task error and Newton correction of one projection problem (see [`project_to_task`]).
pub trait TaskProjection {
    /// Evaluate at `q`; return |e| of the stacked task error. An implementation may skip what only
    /// [`TaskProjection::correct`] needs when |e| < [`CONVERGED_TASK_ERROR`].
    fn error(&mut self, model: &Model, q: &DVector<f64>) -> Result<f64, NumericError>;
    /// q ← q + scale · M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹ e at the last evaluated point.
    fn correct(&mut self, q: &mut DVector<f64>, scale: f64) -> Result<(), NumericError>;
}

/// The primary task pose as a projection target: e = (position error, orientation error) in the task rows.
pub struct PoseTarget<'a> {
    pub terms: &'a mut TaskTerms,
    pub target: &'a Se3,
    e: Vector6<f64>,
    /// |e| [task units] below which a step keeps the M⁻¹Jᵀ and Λ of an earlier step of the same projection
    /// (simplified Newton); 0: a full Newton step every time
    chord_below: f64,
    /// M⁻¹Jᵀ and Λ in `terms` were computed by this projection
    have_matrix: bool,
}

/// |e| below which the searches' pose projections take simplified (chord) Newton steps: near the manifold
/// the weighted pseudo-inverse of the step's first point contracts the error by about the joint displacement
/// since then (≈ 1e-4 per step), so a chord step costs one forward kinematics instead of M, its factor and J
/// (Deuflhard, Newton Methods for Nonlinear Problems, 2004, §2.1.4).
pub const CHORD_BELOW: f64 = 1e-6;

/// Largest number of corrections of a search's pose projection (Newton steps, then chord steps below
/// [`CHORD_BELOW`]); a trial that needs more is rejected.
pub const POSE_PROJECTION_STEPS: usize = 6;

impl<'a> PoseTarget<'a> {
    pub fn new(terms: &'a mut TaskTerms, target: &'a Se3) -> Self {
        Self {
            terms,
            target,
            e: Vector6::zeros(),
            chord_below: 0.0,
            have_matrix: false,
        }
    }

    /// Take chord steps once |e| < `below` (see [`CHORD_BELOW`]).
    pub fn with_chord_below(self, below: f64) -> Self {
        Self {
            chord_below: below,
            ..self
        }
    }
}

impl TaskProjection for PoseTarget<'_> {
    fn error(&mut self, model: &Model, q: &DVector<f64>) -> Result<f64, NumericError> {
        // the pose first: a converged projection needs neither M⁻¹Jᵀ nor Λ at its last point; at the point of
        // the last evaluation (a warm start from the previous minimiser) M, J and the pose are all there
        let held = self.terms.holds_mass_and_jacobian_at(q);
        if !held {
            self.terms.update_pose(model, q);
        }
        let ep = self.target.translation - self.terms.pose.translation;
        let eo = orientation_error(&self.target.rotation, &self.terms.pose.rotation);
        let full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        self.e = Vector6::zeros();
        for (a, &r) in self.terms.task.rows().iter().enumerate() {
            self.e[a] = full[r];
        }
        let norm = self.e.norm();
        let chord = self.have_matrix && norm < self.chord_below;
        if norm >= CONVERGED_TASK_ERROR && !chord {
            if held {
                self.terms.update_task_inertia(model)?;
            } else {
                self.terms.update_configuration(model, q)?;
            }
            self.have_matrix = true;
        }
        Ok(norm)
    }

    fn correct(&mut self, q: &mut DVector<f64>, scale: f64) -> Result<(), NumericError> {
        let f = self.terms.lambda * self.e;
        let m = self.terms.task.dim();
        for i in 0..q.len() {
            q[i] += scale
                * (0..m)
                    .map(|a| self.terms.minv_jt[(i, a)] * f[a])
                    .sum::<f64>();
        }
        Ok(())
    }
}

/// Task error |e| below which [`project_to_task`] stops.
pub const CONVERGED_TASK_ERROR: f64 = 1e-12;

/// Newton steps q ← q + s·M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹e onto a task target, at most `iterations`, with s = min(1,
/// `max_error`/|e|) (pass ∞ for full steps). Shared by the initial inverse kinematics, every H_d search and the
/// level searches. Returns whether |e| < 1e-12 was reached.
pub fn project_to_task(
    model: &Model,
    target: &mut impl TaskProjection,
    q: &mut DVector<f64>,
    iterations: usize,
    max_error: f64,
) -> Result<bool, NumericError> {
    for _ in 0..iterations {
        let norm = target.error(model, q)?;
        if norm < CONVERGED_TASK_ERROR {
            return Ok(true);
        }
        target.correct(q, (max_error / norm).min(1.0))?;
    }
    Ok(false)
}

/// Relative change of H below which a trial says nothing about the curvature (rounding of H).
const RESOLVABLE: f64 = 1e3 * f64::EPSILON;

/// Margin kept from the joint position limits by the searches \[rad\].
pub const LIMIT_MARGIN: f64 = 0.05;

/// Whether every joint lies inside its limits shrunk by [`LIMIT_MARGIN`]: the searches look for the next
/// minimum of H on the part of the self-motion manifold the robot can reach.
pub fn within_limits(model: &Model, q: &DVector<f64>) -> bool {
    (0..model.nv).all(|i| {
        q[i] >= model.lower_limits[i] + LIMIT_MARGIN && q[i] <= model.upper_limits[i] - LIMIT_MARGIN
    })
}
