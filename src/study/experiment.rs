//! The experiment file schema (TOML). Every key is listed here and unknown keys are errors naming the file and
//! the key. Method parameter tables (`[scaling.laws.<name>]`, `[baselines.<name>]`) are open here and validated
//! by the method that owns them (`crate::methods::table`); [`crate::study::resolve`] turns a file into typed,
//! validated cases in one place.

use crate::control::hd_search::HdSettings;
use crate::scaling::laws::Combine;
use serde::Deserialize;
use std::collections::BTreeMap;

pub use crate::error::ExperimentError;

/// Which of the paper's claims an experiment tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimSet {
    /// Sec. IV, the LWR pick and place: claims 1–6
    SingleTask,
    /// Sec. V-B, the planar hierarchy: claims 5 and 7
    Hierarchy,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// experiment name (the first part of every case id): letters, digits, `_`, `-`, `.`
    pub name: String,
    /// robot name or URDF path
    pub robot: String,
    /// end-effector frame (default `ee`)
    #[serde(default = "default_ee")]
    pub ee: String,
    /// control period \[s\]
    pub dt: f64,
    /// physics substeps per control period
    #[serde(default = "one")]
    pub substeps: usize,
    /// reflected rotor inertia per simulated joint [kg·m²]: a list in joint order or a table by joint name
    /// (joints it leaves out get 0)
    #[serde(default)]
    pub armature: Option<PerJoint>,
    /// joints held at a value \[rad\] or \[m\], e.g. `{ panda_finger_joint1 = 0.02 }` (they become fixed)
    #[serde(default)]
    pub locked_joints: BTreeMap<String, f64>,
    /// the joints to simulate, a subset of the movable joints between the root and `ee` (default: all of them);
    /// every other movable joint of the URDF is held at 0 (or its range's middle when 0 is outside)
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// primary task: "pose", "position" or "planar_xy"
    pub task: String,
    /// criterion name
    #[serde(default = "default_criterion")]
    pub criterion: String,
    /// simulated time after the clock reaches the end of the path \[s\]
    #[serde(default)]
    pub settle_time: f64,
    /// method names to run (the method table lists them)
    pub methods: Vec<String>,
    pub path: PathConfig,
    pub impedance: ImpedanceConfig,
    pub nullspace: NullspaceConfig,
    pub scaling: ScalingConfig,
    #[serde(default)]
    pub hd_search: HdSettings,
    /// priority levels between the primary task and the criterion (paper Sec. V); absent: one auxiliary task
    #[serde(default)]
    pub hierarchy: Option<HierarchyConfig>,
    /// parameter sweeps: each expands into one case per point of the Cartesian product of its axes
    #[serde(default)]
    pub sweeps: Vec<SweepConfig>,
    /// parameter tables of the baselines, `[baselines.<table>]` (owned and validated by the methods)
    #[serde(default)]
    pub baselines: BTreeMap<String, toml::Value>,
    /// random tasks: `count` paths drawn in a workspace box, one case per method and scenario
    #[serde(default)]
    pub scenarios: Option<super::scenarios::ScenarioConfig>,
    /// which of the paper's claims this experiment tests: "single_task" (1–6) or "hierarchy" (5, 7)
    #[serde(default)]
    pub claims: Option<ClaimSet>,
    /// regression tolerances of `tsbench check`: `default` and per metric name (suffix `@segK` ignored)
    #[serde(default)]
    pub tolerances: BTreeMap<String, Tolerance>,
    /// declared alternatives to this file's own choices, each run as `<experiment>/<method>/variant=<name>…`
    #[serde(default)]
    pub variants: Vec<VariantConfig>,
    /// front refinement of the sweeps with `refine = true`
    #[serde(default)]
    pub refine: RefineConfig,
    /// the choices the paper leaves open, as axes of a design over which every claim is judged
    #[serde(default)]
    pub multiverse: Option<MultiverseConfig>,
    /// the paper's description of its figures as predicates; the design's setting that meets the most is the
    /// calibrated one
    #[serde(default)]
    pub calibration: Option<CalibrationConfig>,
}

/// `[calibration]`: the paper's statements about its figures as checks on the runs. Each setting of the
/// `[multiverse]` design (the file's and every changed one) is scored on the first `geometries` scenarios: a
/// predicate is met when it holds on at least half of them. The setting that meets the most (ties: the file's
/// own, then design order) is the calibrated setting, and the claims are judged at it on the other scenarios.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationConfig {
    /// scenarios 0 … geometries − 1 calibrate; the rest judge the claims out of sample (a family only; a
    /// file of one geometry evaluates its predicates for the caption of its Fig. 3 or Fig. 4)
    #[serde(default)]
    pub geometries: usize,
    pub predicates: Vec<Predicate>,
}

/// One statement of the paper as a check on one geometry's runs at the file's parameters.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Predicate {
    /// letters, digits and `_`
    pub id: String,
    /// the sentence of the paper it encodes
    pub cites: String,
    pub test: PredicateTest,
}

/// The checks a predicate can make ("a law": every `ts_*` method of the file; segments by label, e.g. "1→2").
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PredicateTest {
    /// NS's mean gap to H_d over σ on `segment` is below its gap on each of `among`
    NsGapSmallest { segment: String, among: Vec<String> },
    /// every law's moving time on `segment` is at most `max` × NS's
    DurationRatioAtMost { segment: String, max: f64 },
    /// every law closes at least `min` of NS's mean gap to H_d over σ on each of `segments` (as claim 2)
    GapClosedAtLeast { segments: Vec<String>, min: f64 },
    /// every law's extra moving time over NS's is longer on each of `segments` than on `reference`
    ExtraTimeExceeds {
        segments: Vec<String>,
        reference: String,
    },
    /// `method` first sees h′_n < 0 on `segment` at σ ≤ `sigma`
    ConcaveFrom {
        segment: String,
        method: String,
        sigma: f64,
    },
    /// hierarchy: each of `methods` ends within ε of H_{l,d} on levels 2 and 3 (each level's `converge_eps`)
    LevelsConverge { methods: Vec<String> },
    /// hierarchy: `method`'s mean gap to H_{l,d} over σ is below `than`'s on levels 2 and 3
    GapBelow { method: String, than: String },
    /// hierarchy: `method` settles within ε of H_{l,d} for good earlier in time than `than` on levels 2 and 3
    SettlesSooner { method: String, than: String },
}

impl PredicateTest {
    /// The segment labels the predicate names.
    pub fn segments(&self) -> Vec<&String> {
        match self {
            PredicateTest::NsGapSmallest { segment, among } => {
                std::iter::once(segment).chain(among).collect()
            }
            PredicateTest::DurationRatioAtMost { segment, .. }
            | PredicateTest::ConcaveFrom { segment, .. } => vec![segment],
            PredicateTest::GapClosedAtLeast { segments, .. } => segments.iter().collect(),
            PredicateTest::ExtraTimeExceeds {
                segments,
                reference,
            } => segments.iter().chain(std::iter::once(reference)).collect(),
            PredicateTest::LevelsConverge { .. }
            | PredicateTest::GapBelow { .. }
            | PredicateTest::SettlesSooner { .. } => Vec::new(),
        }
    }
}

/// `[multiverse]`: a one-at-a-time design around the file's own setting. Each value of a simulation axis other
/// than the file's own runs as a generated variant (`mv_<key>_<value>`, claims evaluated, a fidelity row); the
/// segment sets are judged on the runs as they are; the start rule (`scenarios.start = "either"`) and claim 3's
/// tolerance are read from the family's own runs. `claims.json` reports, per claim, the share of geometries
/// where it holds at the file's setting, its robustness over the design and its sensitivity per axis value.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiverseConfig {
    /// `"dotted.key" = [values]`: each list holds the file's own value (the file must set the key) and the
    /// alternatives, numbers or strings
    pub axes: BTreeMap<String, Vec<toml::Value>>,
    /// the axes whose generated variants also run the file's sweeps (claim 3 needs them; a pair's axis is
    /// named `<a> × <b>`; default none)
    #[serde(default)]
    pub sweeps: Vec<String>,
    /// pairs of axes also changed together: every pair of their values other than the file's own runs as one
    /// generated variant (axis `<a> × <b>`, with the sweeps only when `sweeps` names it), so that
    /// interactions show (default none)
    #[serde(default)]
    pub pairs: Vec<[String; 2]>,
    /// named sets of segment labels that claims 1 and 4 judge (e.g. `fig3 = ["1→2", "1→3", "3→4"]`); empty:
    /// every segment
    #[serde(default)]
    pub segments: BTreeMap<String, Vec<String>>,
    /// the set of `segments` judged at the file's setting (required when `segments` is given)
    #[serde(default)]
    pub judged: Option<String>,
    /// the file's own value label per axis (filled when the design is expanded)
    #[serde(skip)]
    pub own: BTreeMap<String, String>,
}

/// A declared alternative to one of the file's choices: the same experiment with `set` applied, for `methods`.
/// Each variant is a row of the fidelity table (the file's choice, why, and the metrics with and without it,
/// recomputed by every run) and, in an experiment that tests claims, a set of verdicts of its own.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantConfig {
    /// letters, digits and `_`: the `variant=<name>` part of its case ids
    pub name: String,
    /// `"dotted.key" = value` overrides, as `--set` takes them (not `name`, `robot`, `armature`, `ee`,
    /// `methods`, `sweeps`, `variants`)
    pub set: BTreeMap<String, toml::Value>,
    /// methods run under the variant (default: every method of the file)
    #[serde(default)]
    pub methods: Option<Vec<String>>,
    /// also run the file's sweeps of those methods under the variant (default false)
    #[serde(default)]
    pub sweeps: bool,
    /// the file's choice that the variant replaces, in a sentence (the fidelity table's first column)
    pub deviation: String,
    /// why the file makes that choice
    pub why: String,
    /// metrics the fidelity table shows with and without the variant (default: cycle_time, hd_gap_mean_sigma)
    #[serde(default)]
    pub show: Vec<String>,
    /// the variant follows the paper's text more closely than the file does (the report draws its figure)
    #[serde(default)]
    pub paper: bool,
    /// evaluate the experiment's claims under the variant too (methods it does not run are taken from the
    /// file's own runs, so `methods` must list every method the variant changes)
    #[serde(default)]
    pub claims: bool,
    /// the `[multiverse]` axis and value label this variant stands for (a generated one, or a declared one whose
    /// `set` is exactly that axis value)
    #[serde(skip)]
    pub axis: Option<(String, String)>,
    /// generated by `[multiverse]` (not declared in the file)
    #[serde(skip)]
    pub generated: bool,
}

/// Keys a variant may not set: they change the model, the case ids or the variant machinery itself.
pub const VARIANT_FORBIDDEN_KEYS: [&str; 11] = [
    "name",
    "robot",
    "armature",
    "locked_joints",
    "joints",
    "ee",
    "methods",
    "sweeps",
    "variants",
    "multiverse",
    "calibration",
];

/// A value per simulated joint: a list in the model's joint order, or a table by joint name.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(
    untagged,
    expecting = "a list of numbers or a table of joint name = number"
)]
pub enum PerJoint {
    List(Vec<f64>),
    ByName(BTreeMap<String, f64>),
}

impl PerJoint {
    /// The values in `joint_names` order; a table's missing joints take `missing` (an error naming them when
    /// `None`); `Err` is the message of the key.
    pub fn resolve(
        &self,
        joint_names: &[String],
        missing: Option<f64>,
    ) -> Result<Vec<f64>, String> {
        let n = joint_names.len();
        match self {
            PerJoint::List(v) if v.len() == n => Ok(v.clone()),
            PerJoint::List(v) => Err(format!(
                "has {} entries: allowed: {n}, one per simulated joint ({}), or a table by joint name",
                v.len(),
                joint_names.join(", ")
            )),
            PerJoint::ByName(t) => {
                if let Some(k) = t.keys().find(|k| !joint_names.contains(k)) {
                    return Err(format!(
                        "`{k}` is not a simulated joint; allowed: {}",
                        joint_names.join(", ")
                    ));
                }
                let absent: Vec<&str> = joint_names
                    .iter()
                    .filter(|j| !t.contains_key(*j))
                    .map(|j| j.as_str())
                    .collect();
                match missing {
                    None if !absent.is_empty() => Err(format!(
                        "no value for {}: allowed: a table naming every simulated joint",
                        absent.join(", ")
                    )),
                    _ => Ok(joint_names
                        .iter()
                        .map(|j| t.get(j).copied().or(missing).unwrap_or(0.0))
                        .collect()),
                }
            }
        }
    }

    /// Every value, in no particular order (for finiteness checks).
    pub fn values(&self) -> Vec<f64> {
        match self {
            PerJoint::List(v) => v.clone(),
            PerJoint::ByName(t) => t.values().copied().collect(),
        }
    }
}

/// One sweep: a method and axes `"dotted.key" = [values]` (any numeric key of this file).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    pub method: String,
    pub axes: BTreeMap<String, Vec<f64>>,
    /// add points where the front is coarse, as the file's `[refine]` says (one-axis sweeps only)
    #[serde(default)]
    pub refine: bool,
}

/// `[refine]`: front refinement of the one-axis sweeps with `refine = true`. After the declared points ran,
/// wherever two points neighbouring in the axis value (the file's own value included) lie more than `max_gap`
/// apart in cycle time, a point is added between them (the geometric mean of the two values when both are
/// positive, else their mean, rounded to three significant digits), per variant and scenario, for up to `rounds`
/// rounds. Added points are ordinary sweep cases (`…/<param>=<value>`); only a whole run adds them (`--only` and
/// `--shard` run the declared points).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RefineConfig {
    /// largest cycle-time gap between neighbouring points \[s\] (default 0.5)
    #[serde(default = "half_second")]
    pub max_gap: f64,
    /// rounds of refinement at most (default 4: a gap shrinks by up to 16×; 0 turns refinement off)
    #[serde(default = "four_rounds")]
    pub rounds: usize,
}

impl Default for RefineConfig {
    fn default() -> Self {
        Self {
            max_gap: half_second(),
            rounds: four_rounds(),
        }
    }
}

fn half_second() -> f64 {
    0.5
}

fn four_rounds() -> usize {
    4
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

/// An auxiliary task-space level: minimise H(x − target), x one position coordinate of a frame, H of the form
/// `criterion`. Units below are for `half_squared` (H in m²); for `distance` (H in m) read N for N/m, 1/m for
/// 1/m², s/m for s/m² and m for m².
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelConfig {
    /// frame (URDF link) whose position is the level's task
    pub frame: String,
    /// position coordinate: 0 = x, 1 = y, 2 = z (world)
    pub axis: usize,
    /// target value of that coordinate \[m\]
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
    /// "half_squared" (H = ½e², default) or "distance" (H = √(e² + δ²) − δ, the paper's "vertical distance")
    #[serde(default)]
    pub criterion: LevelCriterionName,
    /// δ of the distance form \[m\] (default 0.001)
    #[serde(default = "default_smoothing")]
    pub smoothing: f64,
}

/// `hierarchy.levels[i].criterion`.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LevelCriterionName {
    #[default]
    HalfSquared,
    Distance,
}

fn default_smoothing() -> f64 {
    0.001
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HierarchyConfig {
    /// levels 2 … r−1, in priority order; level r is `criterion` with the `nullspace` gains and the law's
    pub levels: Vec<LevelConfig>,
    /// weights w_2 … w_r of eq. 24: non-negative, strictly decreasing, summing to 1
    pub weights: Vec<f64>,
    /// convergence threshold of the criterion level [units of H]
    pub criterion_converge_eps: f64,
    /// how a law's α_i combine: "min" (eq. 23, default) or "weighted" (eq. 24)
    #[serde(default = "default_combine")]
    pub combine: Combine,
    /// feed forward −Λ̄_l J̄̇_l q̇ on the task levels so the levels below cannot disturb them (default true)
    #[serde(default = "yes")]
    pub compensate_coupling: bool,
    /// "local" (default) or "task": see [`crate::control::levels::LevelDamping`]
    #[serde(default)]
    pub level_damping: crate::control::levels::LevelDamping,
}

fn default_combine() -> Combine {
    Combine::Min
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
    /// [x, y, z] \[m\], world frame
    pub position: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathConfig {
    /// named points; `sequence` refers to them
    pub points: Vec<PointConfig>,
    pub sequence: Vec<String>,
    /// peak speed of every segment [m/s]
    pub peak_speed: f64,
    /// rest before each segment \[s\]
    pub rest: f64,
    /// constant end-effector orientation, fixed-axis roll-pitch-yaw \[rad\]; absent: the orientation of the
    /// end-effector at `initial_q_deg`
    #[serde(default)]
    pub orientation_rpy: Option<Vec<f64>>,
    /// seed of the inverse kinematics for the start configuration, \[deg\] per revolute joint and \[m\] per
    /// prismatic joint: a list in joint order or a table by joint name (every simulated joint named)
    pub initial_q_deg: PerJoint,
    /// move the start configuration along the self-motion manifold to the local minimum of H before the run
    #[serde(default)]
    pub start_at_minimum: bool,
    /// when the criterion direction u switches to the next segment: "motion_start" (default: u follows the
    /// current motion and keeps the last motion's direction through a rest) or "rest_start"
    #[serde(default)]
    pub u_switch: crate::control::path::DirectionSwitch,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceConfig {
    /// [N/m]
    pub k_pos: f64,
    /// [N·m/rad]
    pub k_rot: f64,
    /// damping ratio [-]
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
pub struct ScalingConfig {
    /// α_min ∈ (0, 1] (paper: 0.3)
    pub alpha_min: f64,
    /// time constant of the critically damped α filter \[s\]
    pub filter_time_constant: f64,
    /// probe distance of h′_n \[rad\] (default 0.01)
    #[serde(default = "default_hess_step")]
    pub hess_step: f64,
    /// how h′_n probes the manifold: "fixed" (default, a distance `hess_step`) or "paper" (Δt·Zᵀh_n)
    #[serde(default)]
    pub hess_probe: crate::scaling::HessProbe,
    /// initial energy of the scaling's energy tank \[J\] (default 0: the scaling may only re-inject what slowing
    /// down returned; see `run::energy`)
    #[serde(default)]
    pub tank_initial: f64,
    /// the clock during the rests before the segments: "scale" (default: the method's α runs the clock there
    /// too) or "nominal" (α = 1, every rest lasts exactly its nominal time)
    #[serde(default)]
    pub in_rests: crate::control::path::RestClock,
    /// gains of the laws, `[scaling.laws.<name>]` (owned and validated by the laws)
    #[serde(default)]
    pub laws: BTreeMap<String, toml::Value>,
}
fn default_hess_step() -> f64 {
    0.01
}

impl ExperimentFile {
    /// Tolerance for a metric (its `@segK` suffix ignored), else `default`, else the built-in default.
    pub fn tolerance(&self, metric: &str) -> Tolerance {
        let base = metric.split('@').next().unwrap_or(metric);
        self.tolerances
            .get(base)
            .or_else(|| self.tolerances.get("default"))
            .copied()
            .unwrap_or_default()
    }
}
