//! The priority stack of a run: the primary task, the auxiliary task levels (none for a single auxiliary task)
//! and the criterion level. Per step it evaluates every auxiliary level (H_l, ∇H_l, H_{l,d}, the law inputs) and,
//! once the method has decided, composes the controller torque.
//!
//! The single-task stack is the hierarchy with no auxiliary task levels; it keeps its cheaper, equivalent
//! arithmetic: the criterion torque −k∇Hᵀ − d M q̇ through the dynamically consistent projector Nᵀ (equal to
//! J̄_rᵀF_r of the minimal last level), Z from the primary Jacobian, and h′_n for the laws that need it.

use super::case::CaseSettings;
use crate::control::criteria::Criterion;
use crate::control::hd_search::{
    HdResult, HdSearch, HdSettings, HdStatus, ManifoldSearch, StartPoint,
};
use crate::control::impedance::{TaskReference, Wrench};
use crate::control::levels::{AuxLevel, LevelDamping, LevelProbe, Levels, MAX_LEVELS};
use crate::control::redundancy::NullSpace;
use crate::control::{ImpedanceGains, TaskTerms};
use crate::error::NumericError;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use crate::scaling::laws::LawInputs;
use crate::scaling::{sync_error, CurvatureProbe, MinimalCurvature};
use nalgebra::{DVector, Vector3};

/// Counters of the H_d searches of a run.
#[derive(Clone, Copy, Debug, Default)]
pub struct SearchCounts {
    pub failed: f64,
    pub not_converged: f64,
}

impl SearchCounts {
    pub(super) fn record(&mut self, r: &HdResult) {
        match r.status {
            HdStatus::Converged => {}
            HdStatus::MaxIterations => self.not_converged += 1.0,
            HdStatus::Failed => self.failed += 1.0,
        }
    }
}

/// Per-level gains of an auxiliary level l (index 0 unused).
#[derive(Clone, Copy, Debug, Default)]
pub struct LevelGains {
    /// drive gain k and damping rate d of the level's control
    pub k: f64,
    pub d: f64,
    /// time-scaling gains (the criterion level takes the law's)
    pub k_h: f64,
    pub k_hdot: f64,
}

/// One auxiliary task (criterion on the primary task's null space).
#[derive(Clone)]
pub struct SingleStack {
    pub terms: TaskTerms,
    ns: NullSpace,
    search: HdSearch,
    curvature: MinimalCurvature,
    pub grad: DVector<f64>,
    h_n: DVector<f64>,
    /// −Zᵀh_n, the search's descent direction at the measured q
    descent: DVector<f64>,
    tau_ns: DVector<f64>,
    tau_crit: DVector<f64>,
    /// H and H_d of the last evaluation
    last_h: f64,
    last_hd: f64,
    /// criterion gain and damping rate (see [`CaseSettings::nullspace`])
    k_ns: f64,
    d_ns: f64,
    /// run the H_d search every step (off: H_d is NaN, for runs that do not use it)
    hd_search: bool,
    /// compute the law inputs (h_n, e_Ḣ, the search's start); off for an open-loop schedule, which reads none
    law_inputs: bool,
}

/// A hierarchy with auxiliary task levels between the primary task and the criterion.
#[derive(Clone)]
pub struct LevelStack {
    pub levels: Levels,
    pub(super) searches: Vec<ManifoldSearch<LevelProbe>>,
    /// gains of levels 1..=last (index 0 unused)
    pub gains: Vec<LevelGains>,
    pub(super) v: Vec<DVector<f64>>,
    pub(super) scratch: Vec<DVector<f64>>,
    pub(super) h_n: Vec<DVector<f64>>,
    /// a level's descent direction at the measured q (the start of its search)
    pub(super) descent: DVector<f64>,
    pub(super) tau_aux: DVector<f64>,
    pub(super) tau_last: DVector<f64>,
    pub(super) tau_free: DVector<f64>,
    /// H_{l,d} of the last step (NaN until searched)
    pub hd: [f64; MAX_LEVELS],
    /// compensate the inter-level coupling J̄̇_l q̇ of the task levels (see [`LevelStack::coupling`])
    pub(super) compensate: bool,
    /// damp the task levels' task velocities J_l q̇ instead of their local velocities v_l
    pub(super) damp_task_velocity: bool,
    /// the velocity each level's damping acts on (v_l, or J_l q̇ for task levels under task damping)
    pub(super) damped: Vec<DVector<f64>>,
    /// the levels at q ± ε q̇ (for J̄̇_l q̇ by central differences along the motion)
    pub(super) ahead: Levels,
    pub(super) behind: Levels,
    pub(super) probe_q: DVector<f64>,
    /// −J̄̇_l q̇ of the task levels (index 0 and the criterion level unused)
    pub(super) coupling: Vec<DVector<f64>>,
    /// run the H_{l,d} searches every step (off: every H_{l,d} is NaN, for runs that do not use them)
    pub(super) hd_search: bool,
}

#[derive(Clone)]
pub enum Stack {
    Single(Box<SingleStack>),
    Levels(Box<LevelStack>),
}

impl Stack {
    /// The stack of `settings` (criterion-level gains `k_ns`, `d_ns` from the null-space settings).
    pub fn new(model: &Model, settings: &CaseSettings) -> Self {
        let n = model.nv;
        let terms = TaskTerms::new(model, settings.frame, settings.task);
        match &settings.hierarchy {
            None => {
                let ns = NullSpace::new(n, settings.task.dim());
                let r = ns.dim();
                Stack::Single(Box::new(SingleStack {
                    search: HdSearch::new(model, &terms, settings.search),
                    curvature: MinimalCurvature::new(model, &terms),
                    ns,
                    grad: DVector::zeros(n),
                    h_n: DVector::zeros(r),
                    descent: DVector::zeros(n),
                    tau_ns: DVector::zeros(n),
                    tau_crit: DVector::zeros(n),
                    last_h: f64::NAN,
                    last_hd: f64::NAN,
                    k_ns: settings.nullspace.k_ns,
                    d_ns: settings.nullspace.d_ns,
                    hd_search: true,
                    law_inputs: true,
                    terms,
                }))
            }
            Some(h) => {
                let aux: Vec<AuxLevel> = h
                    .levels
                    .iter()
                    .map(|l| AuxLevel {
                        frame: l.frame,
                        axis: l.axis,
                        target: l.target,
                        form: l.form,
                    })
                    .collect();
                let levels = Levels::new(model, terms, aux);
                let last = levels.criterion_level();
                let searches = (1..=last)
                    .map(|l| {
                        ManifoldSearch::with_probe(
                            model,
                            LevelProbe::new(model, &levels, l),
                            settings.search,
                        )
                    })
                    .collect();
                let mut gains = vec![LevelGains::default()];
                gains.extend(h.levels.iter().map(|l| LevelGains {
                    k: l.k,
                    d: l.d,
                    k_h: l.k_h,
                    k_hdot: l.k_hdot,
                }));
                gains.push(LevelGains {
                    k: settings.nullspace.k_ns,
                    d: settings.nullspace.d_ns,
                    ..Default::default()
                });
                let per_level = |levels: &Levels| -> Vec<DVector<f64>> {
                    levels
                        .hier
                        .dims
                        .iter()
                        .map(|&m| DVector::zeros(m))
                        .collect()
                };
                let probe_levels = || {
                    Levels::new(
                        model,
                        TaskTerms::new(model, settings.frame, settings.task),
                        levels.aux.clone(),
                    )
                };
                Stack::Levels(Box::new(LevelStack {
                    compensate: h.compensate_coupling,
                    damp_task_velocity: h.level_damping == LevelDamping::Task,
                    damped: per_level(&levels),
                    ahead: probe_levels(),
                    behind: probe_levels(),
                    probe_q: DVector::zeros(n),
                    coupling: per_level(&levels),
                    searches,
                    gains,
                    v: per_level(&levels),
                    scratch: per_level(&levels),
                    h_n: per_level(&levels),
                    descent: DVector::zeros(n),
                    tau_aux: DVector::zeros(n),
                    tau_last: DVector::zeros(n),
                    tau_free: DVector::zeros(n),
                    hd: [f64::NAN; MAX_LEVELS],
                    hd_search: true,
                    levels,
                }))
            }
        }
    }

    /// The primary task terms at the measured state.
    pub fn terms(&self) -> &TaskTerms {
        match self {
            Stack::Single(s) => &s.terms,
            Stack::Levels(s) => &s.levels.terms,
        }
    }

    /// Number of auxiliary levels driven by the laws (1 for a single auxiliary task).
    pub fn aux_levels(&self) -> usize {
        match self {
            Stack::Single(_) => 1,
            Stack::Levels(s) => s.levels.criterion_level(),
        }
    }

    /// Whether the H_d searches run (on by default; off for evaluations that never read H_d).
    pub fn set_hd_search(&mut self, on: bool) {
        match self {
            Stack::Single(s) => s.hd_search = on,
            Stack::Levels(s) => s.hd_search = on,
        }
    }

    /// Whether the law inputs are computed (on by default; off for a driver that reads none of them, an open-loop
    /// schedule: the torque, the samples and the metrics do not depend on them). Single task only.
    pub fn set_law_inputs(&mut self, on: bool) {
        if let Stack::Single(s) = self {
            s.law_inputs = on;
        }
    }

    /// Forget the warm starts of every search (the criterion's direction changed).
    pub fn reset_searches(&mut self) {
        match self {
            Stack::Single(s) => s.search.reset(),
            Stack::Levels(s) => s.searches.iter_mut().for_each(|x| x.reset()),
        }
    }

    /// Criterion value, H_d and gradient of the criterion level after [`Stack::evaluate`].
    pub fn criterion(&self) -> (f64, f64, &DVector<f64>) {
        match self {
            Stack::Single(s) => (s.last_h, s.last_hd, &s.grad),
            Stack::Levels(s) => {
                let l = s.levels.criterion_level();
                (s.levels.values[l], s.hd[l], &s.levels.grads[l])
            }
        }
    }

    /// Evaluate every auxiliary level at (q, q̇) for direction `u`: `inputs[k]` are the law inputs of auxiliary
    /// level k + 1 (h′_n only when `curvature_step` is given, single task only).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        u: &Vector3<f64>,
        curvature_step: Option<CurvatureProbe>,
        counts: &mut SearchCounts,
        inputs: &mut [LawInputs; MAX_LEVELS],
    ) -> Result<(), StackError> {
        match self {
            Stack::Single(s) => s.evaluate(model, crit, q, qd, u, curvature_step, counts, inputs),
            Stack::Levels(s) => s
                .evaluate(model, crit, q, qd, u, counts, inputs)
                .map_err(StackError::Terms),
        }
    }

    /// Controller torque for the decided reference and null-space blend S; `criterion_on` = the auxiliary
    /// levels are driven (off for `nominal`: damping only).
    pub fn torque(
        &mut self,
        gains: &ImpedanceGains,
        reference: &TaskReference,
        blend: f64,
        qd: &DVector<f64>,
        criterion_on: bool,
        tau: &mut DVector<f64>,
    ) -> Wrench {
        match self {
            Stack::Single(s) => s.torque(gains, reference, blend, qd, criterion_on, tau),
            Stack::Levels(s) => s.torque(gains, reference, blend, qd, criterion_on, tau),
        }
    }

    /// Start configuration: the local minimum of the criterion on the start pose's manifold (500 iterations).
    pub fn start_minimum(
        &self,
        model: &Model,
        crit: &dyn Criterion,
        settings: HdSettings,
        q0: &DVector<f64>,
        start: &Se3,
        u: &Vector3<f64>,
    ) -> (HdResult, DVector<f64>) {
        let settings = HdSettings {
            max_iter: 500,
            ..settings
        };
        match self {
            Stack::Single(s) => {
                let mut search = HdSearch::new(model, &s.terms, settings);
                let r = search.find(model, crit, q0, start, u);
                (r, search.minimiser().clone())
            }
            Stack::Levels(s) => {
                let l = s.levels.criterion_level();
                let probe = LevelProbe::new(model, &s.levels, l);
                let mut search = ManifoldSearch::with_probe(model, probe, settings);
                let r = search.find(model, crit, q0, start, u);
                (r, search.minimiser().clone())
            }
        }
    }
}

/// A numerical failure while evaluating the stack, with the stage it happened in.
#[derive(Debug)]
pub enum StackError {
    Terms(NumericError),
    Criterion(NumericError),
    Curvature(NumericError),
}

impl std::fmt::Display for StackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StackError::Terms(e) => write!(f, "{e}"),
            StackError::Criterion(e) => write!(f, "criterion: {e}"),
            StackError::Curvature(e) => write!(f, "h'_n: {e}"),
        }
    }
}

impl SingleStack {
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        u: &Vector3<f64>,
        curvature_step: Option<CurvatureProbe>,
        counts: &mut SearchCounts,
        inputs: &mut [LawInputs; MAX_LEVELS],
    ) -> Result<(), StackError> {
        self.terms.update(model, q, qd).map_err(StackError::Terms)?;
        let h = crit
            .evaluate(model, &mut self.terms, u, &mut self.grad)
            .map_err(StackError::Criterion)?;
        if !self.law_inputs && !self.hd_search && curvature_step.is_none() {
            self.last_h = h;
            self.last_hd = f64::NAN;
            inputs[0] = LawInputs {
                h,
                h_d: f64::NAN,
                ..Default::default()
            };
            return Ok(());
        }
        self.ns.update(&self.terms).map_err(StackError::Terms)?;
        self.ns.minimal_gradient(&self.grad, &mut self.h_n);
        let (hdot_x, hdot_ns) = self.ns.hdot_split(&self.terms, &self.grad, qd);
        let pose = self.terms.pose;
        // the search starts where this step already evaluated the criterion, with the same arithmetic as
        // its probe (same q, same terms code): nothing to evaluate again
        self.ns.descent(&self.h_n, &mut self.descent);
        let start = StartPoint {
            h,
            direction: &self.descent,
            stationarity: self.ns.gradient_norm(&self.grad),
            slope: self.grad.dot(&self.descent),
            task_values: &[],
        };
        let hd_value = if self.hd_search {
            let hd = self.search.find_from(model, crit, q, &pose, u, Some(start));
            counts.record(&hd);
            hd.value
        } else {
            f64::NAN
        };
        let curvature = match curvature_step {
            Some(probe) => self
                .curvature
                .evaluate(model, crit, &self.ns, &self.h_n, q, &pose, h, probe, u)
                .map_err(StackError::Curvature)?,
            None => 0.0,
        };
        self.last_h = h;
        self.last_hd = hd_value;
        inputs[0] = LawInputs {
            h,
            h_d: hd_value,
            minimal_gradient_norm: self.h_n.norm(),
            e_hdot: sync_error(hdot_x, hdot_ns),
            curvature,
            ..Default::default()
        };
        Ok(())
    }

    fn torque(
        &mut self,
        gains: &ImpedanceGains,
        reference: &TaskReference,
        blend: f64,
        qd: &DVector<f64>,
        criterion_on: bool,
        tau: &mut DVector<f64>,
    ) -> Wrench {
        let (k_ns, d_ns) = (self.k_ns, self.d_ns);
        let n = tau.len();
        let mm = &self.terms.data.mass_matrix;
        for j in 0..n {
            let damping: f64 = (0..n).map(|k| mm[(j, k)] * qd[k]).sum();
            self.tau_ns[j] = -d_ns * damping
                - if criterion_on {
                    k_ns * self.grad[j]
                } else {
                    0.0
                };
        }
        self.tau_crit.copy_from(&self.tau_ns);
        let w = gains.torque(&self.terms, reference, &mut self.tau_ns, tau);
        if blend > 0.0 {
            // projector blend N_H = (1 − S) Nᵀ + S I: add back S times the part the projector removed
            for j in 0..n {
                tau[j] += blend * (self.tau_crit[j] - self.tau_ns[j]);
            }
        }
        w
    }
}
