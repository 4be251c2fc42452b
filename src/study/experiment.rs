//! Experiment files (TOML). Every key is listed here; unknown keys are errors naming the file and the key.

use crate::control::{ImpedanceGains, TaskSpace};
use crate::scaling::search::HdSettings;
use crate::scaling::ScalingParams;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every method an experiment may name: `nominal`, `ns`, the time-scaling laws (`crate::scaling::laws::REGISTRY`; with a
/// `[hierarchy]`: `ts_hd` and `ts_hd_weighted`) and the baselines (`crate::methods::REGISTRY`).
pub fn allowed_methods(hierarchy: bool) -> Vec<&'static str> {
    let mut v = vec!["nominal", "ns"];
    if hierarchy {
        v.extend(["ts_hd", "ts_hd_weighted"]);
    } else {
        v.extend(crate::scaling::laws::names());
    }
    v.extend(crate::methods::names());
    v
}

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("{path}: cannot read: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}`: {message}")]
    Invalid {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("{path}: {source}")]
    Model {
        path: PathBuf,
        source: crate::error::ModelError,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// experiment name (the first part of every case id)
    pub name: String,
    /// robot name or URDF path
    pub robot: String,
    /// end-effector frame (default `ee`)
    #[serde(default = "default_ee")]
    pub ee: String,
    /// control period [s]
    pub dt: f64,
    /// physics substeps per control period
    #[serde(default = "one")]
    pub substeps: usize,
    /// reflected rotor inertia per joint [kg·m²]
    #[serde(default)]
    pub armature: Option<Vec<f64>>,
    /// primary task: "pose", "position" or "planar_xy"
    pub task: String,
    /// criterion name
    #[serde(default = "default_criterion")]
    pub criterion: String,
    /// simulated time after the clock reaches the end of the path [s]
    #[serde(default)]
    pub settle_time: f64,
    /// method ids to run
    pub methods: Vec<String>,
    pub path: PathConfig,
    pub impedance: ImpedanceConfig,
    pub nullspace: NullspaceConfig,
    pub scaling: ScalingConfig,
    #[serde(default)]
    pub hd_search: HdConfig,
    /// priority levels between the primary task and the criterion (paper Sec. V); absent: one auxiliary task
    #[serde(default)]
    pub hierarchy: Option<HierarchyConfig>,
    /// parameter sweeps: each expands into one case per point of the Cartesian product of its axes
    #[serde(default)]
    pub sweeps: Vec<SweepConfig>,
    /// parameters of the baselines (all optional, documented defaults)
    #[serde(default)]
    pub baselines: BaselinesConfig,
    /// regression tolerances of `tsbench check`: `default` and per metric name (suffix `@segK` ignored)
    #[serde(default)]
    pub tolerances: BTreeMap<String, Tolerance>,
}

/// Baseline parameters (SPEC §8); every key optional.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct BaselinesConfig {
    pub constant: ConstantConfig,
    pub constant_matched: ConstantMatchedConfig,
    pub qp_scaling: QpScalingConfig,
    pub qp_relax: QpRelaxConfig,
    pub priority_switch: PrioritySwitchConfig,
}

/// α ≡ c.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstantConfig {
    /// constant scaling c ∈ [α_min, 1] (default 0.7)
    pub c: f64,
}
impl Default for ConstantConfig {
    fn default() -> Self {
        Self { c: 0.7 }
    }
}

/// α ≡ c with c chosen so the cycle time equals that of `reference`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstantMatchedConfig {
    /// method whose cycle time is matched (default `ts_hd`)
    pub reference: String,
    /// cycle-time tolerance of the search [s] (default 1e-3)
    pub tol: f64,
}
impl Default for ConstantMatchedConfig {
    fn default() -> Self {
        Self {
            reference: "ts_hd".into(),
            tol: 1e-3,
        }
    }
}

/// See `tsbench_baselines::qp_scaling` (defaults there; α_min is `scaling.alpha_min`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpScalingConfig {
    pub epsilon: f64,
    pub w_s: f64,
    pub w_xi: f64,
    pub gamma: f64,
    pub k_p: f64,
    pub k_h: f64,
    pub s_rate: f64,
    pub limit_gain: f64,
}
impl Default for QpScalingConfig {
    fn default() -> Self {
        let d = tsbench_baselines::qp_scaling::QpScalingParams::default();
        Self {
            epsilon: d.epsilon,
            w_s: d.w_s,
            w_xi: d.w_xi,
            gamma: d.gamma,
            k_p: d.k_p,
            k_h: d.k_h,
            s_rate: d.s_rate,
            limit_gain: d.limit_gain,
        }
    }
}

/// See `tsbench_baselines::qp_relax` (full slack).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpRelaxConfig {
    pub epsilon: f64,
    pub w_delta: f64,
    pub w_xi: f64,
    pub gamma: f64,
    pub k_p: f64,
    pub k_h: f64,
    pub limit_gain: f64,
}
impl Default for QpRelaxConfig {
    fn default() -> Self {
        let d = tsbench_baselines::qp_relax::QpRelaxParams::default();
        Self {
            epsilon: d.epsilon,
            w_delta: d.w_delta,
            w_xi: d.w_xi,
            gamma: d.gamma,
            k_p: d.k_p,
            k_h: d.k_h,
            limit_gain: d.limit_gain,
        }
    }
}

/// Priority switching: activation from e_H = H − H_d with hysteresis, rate limit and smoothstep.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrioritySwitchConfig {
    /// switch on when e_H exceeds this [units of H] (default 0.1)
    pub e_on: f64,
    /// switch off when e_H falls below this (< e_on) (default 0.03)
    pub e_off: f64,
    /// activation rate limit [1/s] (default 4)
    pub rate: f64,
    /// weight of the criterion slack in ordering C's first stage and of the primary slack (see baselines)
    pub w_delta: f64,
    pub epsilon: f64,
    pub gamma: f64,
    pub k_p: f64,
    pub k_h: f64,
    pub limit_gain: f64,
}
impl Default for PrioritySwitchConfig {
    fn default() -> Self {
        let d = tsbench_baselines::qp_relax::QpRelaxParams::default();
        Self {
            e_on: 0.1,
            e_off: 0.03,
            rate: 4.0,
            w_delta: d.w_delta,
            epsilon: d.epsilon,
            gamma: d.gamma,
            k_p: d.k_p,
            k_h: d.k_h,
            limit_gain: d.limit_gain,
        }
    }
}

/// One sweep: a method and axes `"dotted.key" = [values]` (any numeric key of this file).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    pub method: String,
    pub axes: BTreeMap<String, Vec<f64>>,
}

/// |new − old| ≤ atol + rtol·|old|.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    pub atol: f64,
    pub rtol: f64,
}

impl Default for Tolerance {
    /// Defaults: atol 1e-9, rtol 1e-6 (runs are bit-identical on one machine; this absorbs libm differences).
    fn default() -> Self {
        Self {
            atol: 1e-9,
            rtol: 1e-6,
        }
    }
}

/// One runnable case: id, method and the (possibly swept) experiment.
#[derive(Debug, Clone)]
pub struct Case {
    /// `<experiment>/<method>[/<param>=<value>…]`
    pub id: String,
    pub method: String,
    pub exp: ExperimentFile,
}

/// An auxiliary task-space level: minimise H = ½(x − target)², x one position coordinate of a frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelConfig {
    /// frame (URDF link) whose position is the level's task
    pub frame: String,
    /// position coordinate: 0 = x, 1 = y, 2 = z (world)
    pub axis: usize,
    /// target value of that coordinate [m]
    pub target: f64,
    /// gain on −(J̄^{M+})ᵀ∇H [N/m]
    pub k: f64,
    /// damping rate in the level's Λ̄ metric [1/s]
    pub d: f64,
    /// time-scaling gains of this level
    pub k_h: f64,
    pub k_hdot: f64,
    /// |H − H_d| below which the level counts as converged [m²]
    pub converge_eps: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HierarchyConfig {
    /// levels 2 … r−1, in priority order; level r is `criterion` with the `nullspace` and `scaling.ts_hd` gains
    pub levels: Vec<LevelConfig>,
    /// weights w_2 … w_r of eq. 24 for `ts_hd_weighted`: non-negative, decreasing, summing to 1
    pub weights: Vec<f64>,
    /// convergence threshold of the criterion level [units of H]
    pub criterion_converge_eps: f64,
}

fn default_ee() -> String {
    "ee".into()
}
fn default_criterion() -> String {
    "reflected_mass".into()
}
fn one() -> usize {
    1
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointConfig {
    pub name: String,
    /// [m], world frame
    pub position: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathConfig {
    /// named points; `sequence` refers to them
    pub points: Vec<PointConfig>,
    pub sequence: Vec<String>,
    /// peak speed of every segment [m/s]
    pub peak_speed: f64,
    /// rest before each segment [s]
    pub rest: f64,
    /// constant end-effector orientation, fixed-axis roll-pitch-yaw [rad]; absent: the orientation of the
    /// end-effector at `initial_q_deg`
    #[serde(default)]
    pub orientation_rpy: Option<[f64; 3]>,
    /// seed of the inverse kinematics for the start configuration [deg]
    pub initial_q_deg: Vec<f64>,
    /// move the start configuration along the self-motion manifold to the local minimum of H before the run
    #[serde(default)]
    pub start_at_minimum: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceConfig {
    /// [N/m]
    pub k_pos: f64,
    /// [N·m/rad]
    pub k_rot: f64,
    pub zeta: f64,
    #[serde(default = "yes")]
    pub feedforward: bool,
}
fn yes() -> bool {
    true
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullspaceConfig {
    /// gain on −∇Hᵀ [N·m per unit of ∇H]
    pub k_ns: f64,
    /// damping rate in the M metric, τ = −d_ns M q̇ [1/s]
    pub d_ns: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawGains {
    pub k_h: f64,
    pub k_hdot: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingConfig {
    pub alpha_min: f64,
    pub filter_time_constant: f64,
    #[serde(default = "default_hess_step")]
    pub hess_step: f64,
    pub ts_g: LawGains,
    pub ts_gh: LawGains,
    pub ts_hd: LawGains,
    /// gains of further registered laws (`crate::scaling::laws::REGISTRY`), by method name
    #[serde(default)]
    pub laws: BTreeMap<String, LawGains>,
}
fn default_hess_step() -> f64 {
    0.01
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HdConfig {
    #[serde(default = "hd_iter")]
    pub max_iter: usize,
    #[serde(default = "hd_tol")]
    pub tol: f64,
    #[serde(default = "hd_step")]
    pub initial_step: f64,
    /// largest joint displacement of one descent trial [rad]
    #[serde(default = "hd_max_step")]
    pub max_step: f64,
}
fn hd_max_step() -> f64 {
    0.02
}
fn hd_iter() -> usize {
    20
}
fn hd_tol() -> f64 {
    1e-4
}
fn hd_step() -> f64 {
    1e-3
}
impl Default for HdConfig {
    fn default() -> Self {
        Self {
            max_iter: hd_iter(),
            tol: hd_tol(),
            initial_step: hd_step(),
            max_step: hd_max_step(),
        }
    }
}

impl ExperimentFile {
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let exp: ExperimentFile = toml::from_str(&text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(&text, s.start)).unwrap_or((0, 0));
            ExperimentError::Parse {
                path: path.to_path_buf(),
                message: format!("line {line}, column {col}: {}", e.message()),
            }
        })?;
        exp.validate(path)?;
        Ok(exp)
    }

    /// Load and expand into cases: every listed method once, then every sweep point (in file order, axes
    /// sorted by key, values in the given order). Sweep points are validated like the file itself.
    pub fn load_cases(path: &Path) -> Result<(ExperimentFile, Vec<Case>), ExperimentError> {
        let base = Self::load(path)?;
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let raw: toml::Table = toml::from_str(&text).map_err(|e| ExperimentError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut cases: Vec<Case> = base
            .methods
            .iter()
            .map(|m| Case {
                id: format!("{}/{}", base.name, m),
                method: m.clone(),
                exp: base.clone(),
            })
            .collect();
        for (si, sweep) in base.sweeps.iter().enumerate() {
            let key = format!("sweeps[{si}]");
            let invalid = |message: String| ExperimentError::Invalid {
                path: path.to_path_buf(),
                key: key.clone(),
                message,
            };
            if !base.methods.contains(&sweep.method)
                && !allowed_methods(base.hierarchy.is_some()).contains(&sweep.method.as_str())
                && crate::scaling::laws::by_name(&sweep.method).is_none()
            {
                return Err(invalid(format!("unknown method `{}`", sweep.method)));
            }
            if sweep.axes.is_empty() || sweep.axes.values().any(|v| v.is_empty()) {
                return Err(invalid(
                    "needs at least one axis with at least one value".into(),
                ));
            }
            let axes: Vec<(&String, &Vec<f64>)> = sweep.axes.iter().collect();
            let total: usize = axes.iter().map(|a| a.1.len()).product();
            for mut k in 0..total {
                let mut table = raw.clone();
                let mut suffix = String::new();
                for (axis, values) in axes.iter().rev() {
                    let v = values[k % values.len()];
                    k /= values.len();
                    set_dotted(&mut table, axis, v)
                        .map_err(|m| invalid(format!("axis `{axis}`: {m}")))?;
                    let short = axis.rsplit('.').next().unwrap_or(axis);
                    suffix = format!("/{short}={v:?}{suffix}");
                }
                let mut exp: ExperimentFile = toml::Value::Table(table)
                    .try_into()
                    .map_err(|e: toml::de::Error| invalid(e.message().to_string()))?;
                exp.sweeps.clear();
                exp.validate(path)?;
                cases.push(Case {
                    id: format!("{}/{}{}", base.name, sweep.method, suffix),
                    method: sweep.method.clone(),
                    exp,
                });
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for c in &cases {
            if !seen.insert(c.id.clone()) {
                return Err(ExperimentError::Invalid {
                    path: path.to_path_buf(),
                    key: "sweeps".into(),
                    message: format!("duplicate case id `{}`", c.id),
                });
            }
        }
        Ok((base, cases))
    }

    /// Tolerance for a metric (its `@segK` suffix ignored), else `default`, else the built-in default.
    pub fn tolerance(&self, metric: &str) -> Tolerance {
        let base = metric.split('@').next().unwrap_or(metric);
        self.tolerances
            .get(base)
            .or_else(|| self.tolerances.get("default"))
            .copied()
            .unwrap_or_default()
    }

    fn validate(&self, path: &Path) -> Result<(), ExperimentError> {
        let bad = |key: &str, message: String| ExperimentError::Invalid {
            path: path.to_path_buf(),
            key: key.into(),
            message,
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad(
                "dt",
                format!("{} must be a finite number > 0 [s]", self.dt),
            ));
        }
        if self.substeps == 0 {
            return Err(bad("substeps", "must be ≥ 1".into()));
        }
        self.task_space().map_err(|m| bad("task", m))?;
        if crate::control::criteria::criterion_by_name(&self.criterion).is_none() {
            return Err(bad(
                "criterion",
                format!(
                    "unknown criterion `{}`; known: {}",
                    self.criterion,
                    crate::control::criteria::names().join(", ")
                ),
            ));
        }
        let allowed = allowed_methods(self.hierarchy.is_some());
        for m in &self.methods {
            if !allowed.contains(&m.as_str()) {
                return Err(bad(
                    "methods",
                    format!(
                        "unknown method `{m}` for this experiment; known: {}",
                        allowed.join(", ")
                    ),
                ));
            }
            if self.hierarchy.is_none()
                && crate::scaling::laws::by_name(m).is_some()
                && self.law_gains(m).is_none()
            {
                return Err(bad(
                    &format!("scaling.laws.{m}"),
                    "missing: the gains k_h and k_hdot of this law".into(),
                ));
            }
        }
        if let Some(h) = &self.hierarchy {
            if h.weights.len() != h.levels.len() + 1 {
                return Err(bad(
                    "hierarchy.weights",
                    format!(
                        "needs {} weights (levels 2…r), got {}",
                        h.levels.len() + 1,
                        h.weights.len()
                    ),
                ));
            }
            let sum: f64 = h.weights.iter().sum();
            if h.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
                || (sum - 1.0).abs() > 1e-9
                || h.weights.windows(2).any(|w| w[0] <= w[1])
            {
                return Err(bad(
                    "hierarchy.weights",
                    format!(
                        "{:?} must be ≥ 0, strictly decreasing and sum to 1 (eq. 24)",
                        h.weights
                    ),
                ));
            }
            for (i, l) in h.levels.iter().enumerate() {
                if l.axis > 2 {
                    return Err(bad(
                        &format!("hierarchy.levels[{i}].axis"),
                        format!("{} must be 0 (x), 1 (y) or 2 (z)", l.axis),
                    ));
                }
                if [l.target, l.k, l.d, l.k_h, l.k_hdot, l.converge_eps]
                    .iter()
                    .any(|v| !v.is_finite())
                {
                    return Err(bad(
                        &format!("hierarchy.levels[{i}]"),
                        "non-finite number".into(),
                    ));
                }
            }
        }
        // α_min first: the baseline bounds below depend on it
        self.scaling_params(&self.scaling.ts_g)
            .validate()
            .map_err(|m| bad("scaling", m))?;
        let b = &self.baselines;
        if !(b.constant.c >= self.scaling.alpha_min && b.constant.c <= 1.0) {
            return Err(bad(
                "baselines.constant.c",
                format!(
                    "{} must lie in [alpha_min, 1] = [{}, 1]",
                    b.constant.c, self.scaling.alpha_min
                ),
            ));
        }
        let refm = b.constant_matched.reference.as_str();
        if !["nominal", "ns", "ts_g", "ts_gh", "ts_hd", "qp_scaling"].contains(&refm) {
            return Err(bad(
                "baselines.constant_matched.reference",
                format!("`{refm}` must be one of nominal, ns, ts_g, ts_gh, ts_hd, qp_scaling"),
            ));
        }
        if !(b.constant_matched.tol.is_finite() && b.constant_matched.tol > 0.0) {
            return Err(bad(
                "baselines.constant_matched.tol",
                "must be a number > 0 [s]".into(),
            ));
        }
        self.qp_scaling_params()
            .validate()
            .map_err(|m| bad("baselines.qp_scaling", m))?;
        self.qp_relax_params()
            .validate()
            .map_err(|m| bad("baselines.qp_relax", m))?;
        let ps = &b.priority_switch;
        if !(ps.e_on.is_finite()
            && ps.e_off.is_finite()
            && ps.e_off < ps.e_on
            && ps.rate.is_finite()
            && ps.rate > 0.0)
        {
            return Err(bad(
                "baselines.priority_switch",
                format!(
                    "needs finite e_off < e_on and rate > 0 (got e_on {}, e_off {}, rate {})",
                    ps.e_on, ps.e_off, ps.rate
                ),
            ));
        }
        self.priority_relax_params()
            .validate()
            .map_err(|m| bad("baselines.priority_switch", m))?;
        for (k, t) in &self.tolerances {
            if !(t.atol.is_finite() && t.atol >= 0.0 && t.rtol.is_finite() && t.rtol >= 0.0) {
                return Err(bad(
                    &format!("tolerances.{k}"),
                    "atol and rtol must be finite numbers ≥ 0".into(),
                ));
            }
        }
        self.scaling_params(&self.scaling.ts_g)
            .validate()
            .map_err(|m| bad("scaling", m))?;
        self.impedance_gains()
            .validate()
            .map_err(|m| bad("impedance", m))?;
        if !(self.path.peak_speed.is_finite() && self.path.peak_speed > 0.0) {
            return Err(bad(
                "path.peak_speed",
                format!("{} must be > 0 [m/s]", self.path.peak_speed),
            ));
        }
        for s in &self.path.sequence {
            if !self.path.points.iter().any(|p| &p.name == s) {
                return Err(bad("path.sequence", format!("unknown point `{s}`")));
            }
        }
        if self.path.sequence.len() < 2 {
            return Err(bad("path.sequence", "needs at least two points".into()));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.path.initial_q_deg)
            || self.path.points.iter().any(|p| !finite(&p.position))
        {
            return Err(bad("path", "non-finite number".into()));
        }
        Ok(())
    }

    pub fn task_space(&self) -> Result<TaskSpace, String> {
        match self.task.as_str() {
            "pose" => Ok(TaskSpace::Pose),
            "position" => Ok(TaskSpace::Position),
            "planar_xy" => Ok(TaskSpace::PlanarXY),
            other => Err(format!(
                "unknown task `{other}`; known: pose, position, planar_xy"
            )),
        }
    }

    pub fn impedance_gains(&self) -> ImpedanceGains {
        let c = &self.impedance;
        ImpedanceGains {
            k_pos: c.k_pos,
            k_rot: c.k_rot,
            zeta: c.zeta,
            feedforward: c.feedforward,
        }
    }

    pub fn scaling_params(&self, g: &LawGains) -> ScalingParams {
        ScalingParams {
            alpha_min: self.scaling.alpha_min,
            k_h: g.k_h,
            k_hdot: g.k_hdot,
            filter_time_constant: self.scaling.filter_time_constant,
            hess_step: self.scaling.hess_step,
        }
    }

    pub fn qp_scaling_params(&self) -> tsbench_baselines::qp_scaling::QpScalingParams {
        let c = &self.baselines.qp_scaling;
        tsbench_baselines::qp_scaling::QpScalingParams {
            epsilon: c.epsilon,
            w_s: c.w_s,
            w_xi: c.w_xi,
            gamma: c.gamma,
            k_p: c.k_p,
            k_h: c.k_h,
            alpha_min: self.scaling.alpha_min,
            s_rate: c.s_rate,
            limit_gain: c.limit_gain,
        }
    }

    pub fn qp_relax_params(&self) -> tsbench_baselines::qp_relax::QpRelaxParams {
        let c = &self.baselines.qp_relax;
        tsbench_baselines::qp_relax::QpRelaxParams {
            epsilon: c.epsilon,
            w_delta: c.w_delta,
            w_xi: c.w_xi,
            gamma: c.gamma,
            k_p: c.k_p,
            k_h: c.k_h,
            limit_gain: c.limit_gain,
            ..Default::default()
        }
    }

    /// Relaxation parameters of the priority-switching cascades.
    pub fn priority_relax_params(&self) -> tsbench_baselines::qp_relax::QpRelaxParams {
        let c = &self.baselines.priority_switch;
        tsbench_baselines::qp_relax::QpRelaxParams {
            epsilon: c.epsilon,
            w_delta: c.w_delta,
            w_xi: 1.0,
            gamma: c.gamma,
            k_p: c.k_p,
            k_h: c.k_h,
            limit_gain: c.limit_gain,
            ..Default::default()
        }
    }

    /// The gains of a time-scaling law (the paper's three have their own tables).
    pub fn law_gains(&self, method: &str) -> Option<&LawGains> {
        match method {
            "ts_g" => Some(&self.scaling.ts_g),
            "ts_gh" => Some(&self.scaling.ts_gh),
            "ts_hd" => Some(&self.scaling.ts_hd),
            other => self.scaling.laws.get(other),
        }
    }

    pub fn hd_settings(&self) -> HdSettings {
        HdSettings {
            max_iter: self.hd_search.max_iter,
            tol: self.hd_search.tol,
            initial_step: self.hd_search.initial_step,
            max_step: self.hd_search.max_step,
        }
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// Set `a.b.c = value` in a TOML table; the key must already exist with a numeric value.
fn set_dotted(table: &mut toml::Table, dotted: &str, value: f64) -> Result<(), String> {
    let mut parts: Vec<&str> = dotted.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .get_mut(p)
            .and_then(|v| v.as_table_mut())
            .ok_or_else(|| format!("no table `{p}` in the file"))?;
    }
    match t.get(last) {
        Some(toml::Value::Float(_)) | Some(toml::Value::Integer(_)) => {
            t.insert(last.to_string(), toml::Value::Float(value));
            Ok(())
        }
        Some(_) => Err(format!("`{last}` is not a number")),
        None => Err(format!(
            "no key `{last}` in the file (a swept key must be set in the file)"
        )),
    }
}
