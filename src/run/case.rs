//! One case with every parameter typed and validated: what the step loop runs. Built from an experiment file in
//! one place (`crate::study::resolve`); the runner, the methods and the laws never see the file.

use crate::control::hd_search::HdSettings;
use crate::control::{ImpedanceGains, TaskSpace};
use crate::methods::table::{Driver, MethodInfo};
use crate::scaling::laws::Combine;
use nalgebra::{DVector, Matrix3, Vector3};

/// A runnable case: experiment, method, sweep point and everything resolved.
#[derive(Clone)]
pub struct Case {
    pub key: CaseKey,
    pub settings: CaseSettings,
    pub method: MethodInfo,
    pub driver: Driver,
    /// the method's resolved parameters (recorded with the result)
    pub params: serde_json::Value,
    /// draws rejected before this case's scenario (metric `scenario_redraws`), if it has one
    pub scenario_redraws: Option<usize>,
    /// the experiment's parameter tables as resolved (part of the cache key)
    pub fingerprint: String,
    /// the file (with overrides and its variant applied, before any sweep point) the case was expanded from:
    /// what a refinement point is resolved from
    pub source: std::sync::Arc<toml::Table>,
    /// the drawn scenario of a `[scenarios]` case
    pub scenario: Option<std::sync::Arc<Scenario>>,
}

/// What identifies a case: `<experiment>/<method>[/variant=<name>][/scenario=<k>][/<param>=<value>…]`.
#[derive(Clone, Debug, PartialEq, PartialOrd)]
pub struct CaseKey {
    pub experiment: String,
    pub method: String,
    /// a declared variant of the experiment (`[[variants]]`), None for the file's own choices
    pub variant: Option<String>,
    /// scenario index k of a `[scenarios]` study
    pub scenario: Option<usize>,
    /// sweep axes (dotted key, value), sorted by key; empty for the file's own parameters
    pub sweep: Vec<(String, f64)>,
}

impl CaseKey {
    /// The case id of metrics.json (`{value:?}` keeps every digit of a sweep value).
    pub fn id(&self) -> String {
        let mut s = format!("{}/{}", self.experiment, self.method);
        if let Some(v) = &self.variant {
            s.push_str(&format!("/variant={v}"));
        }
        if let Some(k) = self.scenario {
            s.push_str(&format!("/scenario={k}"));
        }
        for (axis, v) in &self.sweep {
            let short = axis.rsplit('.').next().unwrap_or(axis);
            s.push_str(&format!("/{short}={v:?}"));
        }
        s
    }
}

/// The settings shared by every method of an experiment (possibly changed by a sweep).
#[derive(Clone, Debug)]
pub struct CaseSettings {
    /// end-effector frame index and name
    pub frame: usize,
    pub ee: String,
    pub task: TaskSpace,
    /// criterion name (validated against the criteria registry)
    pub criterion: String,
    /// control period \[s\]
    pub dt: f64,
    /// physics substeps per control period
    pub substeps: usize,
    /// simulated time after the clock reaches the end of the path \[s\]
    pub settle_time: f64,
    pub path: PathSettings,
    pub impedance: ImpedanceGains,
    pub nullspace: NullSpaceGains,
    pub scaling: ScalingSettings,
    pub search: HdSettings,
    pub hierarchy: Option<HierarchySettings>,
}

impl CaseSettings {
    /// The clock of `path` under these settings: what an open-loop schedule's cycle time depends on.
    pub fn clock_model(
        &self,
        path: &crate::control::path::Path,
    ) -> crate::scaling::schedule::ClockModel {
        crate::scaling::schedule::ClockModel::of(
            path,
            self.dt,
            self.scaling.filter_time_constant,
            self.scaling.alpha_min,
            self.scaling.in_rests,
        )
    }
}

/// The path: named points in sequence order, timing and start configuration.
#[derive(Clone, Debug)]
pub struct PathSettings {
    /// (name, position \[m\]) in the order visited
    pub points: Vec<(String, Vector3<f64>)>,
    /// peak speed of every segment [m/s]
    pub peak_speed: f64,
    /// rest before each segment \[s\]
    pub rest: f64,
    /// constant orientation; None: that of the end-effector at `initial_q`
    pub orientation: Option<Matrix3<f64>>,
    /// seed of the inverse kinematics for the start configuration \[rad\]
    pub initial_q: DVector<f64>,
    /// move the start along the self-motion manifold to the local minimum of H first
    pub start_at_minimum: bool,
    /// when u switches to the next segment's direction
    pub u_switch: crate::control::path::DirectionSwitch,
}

/// Null-space (criterion level) gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullSpaceGains {
    /// gain on −∇Hᵀ [N·m per unit of ∇H]
    pub k_ns: f64,
    /// damping rate in the M metric, τ = −d_ns M q̇ [1/s]
    pub d_ns: f64,
}

/// What every clock method shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalingSettings {
    /// lower bound α_min ∈ (0, 1] [-]
    pub alpha_min: f64,
    /// time constant of the critically damped α filter \[s\]
    pub filter_time_constant: f64,
    /// probe distance of h′_n \[rad\]
    pub hess_step: f64,
    /// how h′_n probes the manifold
    pub hess_probe: crate::scaling::HessProbe,
    /// initial energy of the scaling's energy tank \[J\]
    pub tank_initial: f64,
    /// what the clock does during the rests before the segments
    pub in_rests: crate::control::path::RestClock,
}

/// Priority levels between the primary task and the criterion (paper Sec. V).
#[derive(Clone, Debug, PartialEq)]
pub struct HierarchySettings {
    pub levels: Vec<LevelSettings>,
    /// w_2 … w_r of eq. 24
    pub weights: Vec<f64>,
    /// how the laws' α_i combine unless the method fixes it
    pub combine: Combine,
    /// convergence threshold of the criterion level [units of H]
    pub criterion_converge_eps: f64,
    /// feed forward −Λ̄_l J̄̇_l q̇ on the task levels (decouples them from the levels below)
    pub compensate_coupling: bool,
    /// the velocity the task levels' damping acts on
    pub level_damping: crate::control::levels::LevelDamping,
}

/// One auxiliary task level: H = ½(x − target)², x one world coordinate of a frame's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelSettings {
    pub frame: usize,
    /// 0 = x, 1 = y, 2 = z
    pub axis: usize,
    /// target of that coordinate \[m\]
    pub target: f64,
    /// gain on −(J̄^{M+})ᵀ∇H [N/m]
    pub k: f64,
    /// damping rate in the level's Λ̄ metric [1/s]
    pub d: f64,
    /// time-scaling gains of this level [1/m²], [s/m²]
    pub k_h: f64,
    pub k_hdot: f64,
    /// |H − H_d| below which the level counts as converged \[m²\]
    pub converge_eps: f64,
    /// H's form (units of the gains follow it, see [`crate::study::experiment::LevelConfig`])
    pub form: crate::control::levels::LevelCriterion,
}

impl Case {
    pub fn id(&self) -> String {
        self.key.id()
    }

    /// Control steps of one run at most: the whole path at α_min plus the settling time (and 10 to spare).
    pub fn max_steps(&self) -> usize {
        let st = &self.settings;
        let p = &st.path;
        let nominal = crate::control::path::nominal_duration(&p.points, p.peak_speed, p.rest);
        ((nominal / st.scaling.alpha_min + st.settle_time) / st.dt).ceil() as usize + 10
    }

    /// Physics steps of one run at most (control steps × substeps).
    fn run_bound(&self) -> f64 {
        self.max_steps() as f64 * self.settings.substeps as f64
    }

    /// Upper bound of the physics steps this case simulates (a matched constant runs up to 32 whole runs): the
    /// study-size estimate.
    pub fn cost_bound(&self) -> f64 {
        let runs = match &self.driver {
            Driver::Matched { .. } => 32.0,
            Driver::Oracle { params, .. } => params.max_evaluations as f64 + 2.0,
            _ => 1.0,
        };
        self.run_bound() * runs
    }

    /// Expected cost in the same unit, for scheduling and sharding: a matched constant typically needs 3 runs.
    pub fn expected_cost(&self) -> f64 {
        let runs = match &self.driver {
            Driver::Matched { .. } => 3.0,
            Driver::Oracle { params, .. } => params.max_evaluations as f64 + 2.0,
            _ => 1.0,
        };
        self.run_bound() * runs
    }

    /// Whether `other` is exactly the run this matched constant's reference would make: the reference method
    /// of the same experiment, scenario and sweep point, with identical settings and parameter tables (so its
    /// cycle time can be reused instead of simulated again).
    pub fn matched_reference_of(&self, other: &Case) -> bool {
        let Driver::Matched { reference_name, .. } = &self.driver else {
            return false;
        };
        other.key.method == *reference_name
            && other.key.experiment == self.key.experiment
            && other.key.variant == self.key.variant
            && other.key.scenario == self.key.scenario
            && other.key.sweep == self.key.sweep
            && other.fingerprint == self.fingerprint
            && format!("{:?}", other.settings) == format!("{:?}", self.settings)
    }
}

/// One drawn task of a `[scenarios]` study (see `crate::study::scenarios`).
#[derive(Clone, Debug)]
pub struct Scenario {
    pub points: Vec<(String, Vector3<f64>)>,
    pub orientation: Matrix3<f64>,
    /// IK solution at the first point (possibly moved along the self-motion for a random start) \[rad\]
    pub initial_q: DVector<f64>,
    pub start_at_minimum: bool,
    /// draws rejected before this one
    pub redraws: usize,
    /// drawn rest \[s\], peak speed [m/s] and first level's target \[m\] (None: the file's)
    pub rest: Option<f64>,
    pub peak_speed: Option<f64>,
    pub level_target: Option<f64>,
}

impl Scenario {
    /// The settings of this scenario on top of `base`.
    pub fn apply(&self, base: &CaseSettings) -> CaseSettings {
        let s = self;
        let mut st = base.clone();
        st.path.points = s.points.clone();
        st.path.orientation = Some(s.orientation);
        st.path.initial_q = s.initial_q.clone();
        st.path.start_at_minimum = s.start_at_minimum;
        if let Some(r) = s.rest {
            st.path.rest = r;
        }
        if let Some(v) = s.peak_speed {
            st.path.peak_speed = v;
        }
        if let (Some(t), Some(h)) = (s.level_target, st.hierarchy.as_mut()) {
            if let Some(first) = h.levels.first_mut() {
                first.target = t;
            }
        }
        st
    }
}
