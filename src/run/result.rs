//! What a run produces: one [`Sample`] per control step and the [`CaseResult`].

use super::case::CaseKey;
use crate::methods::table::MethodInfo;
use std::collections::BTreeMap;

/// One logged control step.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Sample {
    /// time \[s\]
    pub t: f64,
    /// trajectory clock τ \[s\]
    pub clock: f64,
    pub segment: usize,
    /// true while the reference moves (not resting, σ < 1)
    pub moving: bool,
    pub sigma: f64,
    pub alpha: f64,
    /// H \[kg\]
    pub h: f64,
    /// H_d \[kg\]
    pub hd: f64,
    /// Ḣ = ∇H q̇ [kg/s]
    pub hdot: f64,
    /// distance of the EE from the geometric path segment \[m\]
    pub path_dev: f64,
    /// orientation deviation |log(R_d Rᵀ)| \[rad\]
    pub orient_dev: f64,
    /// |x_d − x| to the method's own reference \[m\]
    pub track_err: f64,
    /// along-path lag (σ_ref − σ_ee)·L of the end-effector's projection onto the segment \[m\]
    pub lag: f64,
    /// max_i |τ_i| / τ_max,i [-]
    pub tau_frac: f64,
    /// max_i |q̇_i| / q̇_max,i [-]
    pub qd_frac: f64,
    /// smallest distance of a joint to its position limit \[rad\]
    pub qmargin: f64,
    /// H_2 and H_{2,d} of a second priority level (None without one)
    pub h2: Option<f64>,
    pub hd2: Option<f64>,
    /// task value x_2 of that level (None without one)
    pub x2: Option<f64>,
    /// h′_n of eq. 13 along the self-motion manifold (None for laws that do not compute it)
    pub curvature: Option<f64>,
    /// reference speed |ẋ_d| = α |dx_p/dτ| [m/s]
    pub ref_speed: f64,
    /// energy tank E of the scaling's port after this step \[J\] (None off the path clock; see `run::energy`)
    pub tank: Option<f64>,
    /// end-effector position in the base frame \[m\]
    pub ee: [f64; 3],
}

/// Everything one case produced, with what identifies it (never parsed back out of the id string).
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub key: CaseKey,
    /// `key.id()`, the key of metrics.json
    pub id: String,
    /// the method's table entry (family, label, colour)
    pub method: MethodInfo,
    /// the method's resolved parameters
    pub params: serde_json::Value,
    pub samples: Vec<Sample>,
    /// per sample, the joint positions q \[rad or m\], velocities q̇ \[rad/s or m/s\] and commanded torques τ
    /// \[N·m or N\] at that step, 3 n values (f32: a trace for plots and replay, not for metrics)
    pub joint_trace: Vec<f32>,
    pub metrics: BTreeMap<String, f64>,
    pub segment_labels: Vec<String>,
    /// configuration at the start and at the end of the run \[rad\]
    pub q_start: Vec<f64>,
    pub q_end: Vec<f64>,
    /// per-step controller cost (everything but the plant integration), p50 and p99 \[µs\]; machine dependent,
    /// never part of `metrics`
    pub step_cost_us: [f64; 2],
    /// wall-clock time of the whole case on this machine \[s\] (every run a matched constant or an oracle
    /// spent included; 0 until the study has timed it; machine dependent, `timings.json` only)
    pub wall_seconds: f64,
    /// the energy bookkeeping of the run (`run::energy`); None for a result read back from a record
    pub energy: Option<super::energy::EnergyMonitor>,
    /// an oracle case's best knots and convergence (None otherwise and for a result read back from a record)
    pub oracle: Option<OracleRecord>,
}

impl CaseResult {
    /// A run at the experiment file's own parameters (not a sweep point, not a scenario).
    pub fn is_base(&self) -> bool {
        self.key.sweep.is_empty() && self.key.scenario.is_none() && self.key.variant.is_none()
    }
    /// A run of a declared variant (`[[variants]]`): only the claims and the fidelity table read it.
    pub fn is_variant(&self) -> bool {
        self.key.variant.is_some()
    }
    /// The value of `metric`, NaN if the run has none.
    pub fn metric(&self, metric: &str) -> f64 {
        self.metrics.get(metric).copied().unwrap_or(f64::NAN)
    }
}

/// p50 and p99 of per-step durations \[µs\].
pub fn percentiles(mut durations: Vec<f32>) -> [f64; 2] {
    if durations.is_empty() {
        return [f64::NAN; 2];
    }
    durations.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| durations[((durations.len() - 1) as f64 * p).round() as usize] as f64;
    [at(0.5), at(0.99)]
}

/// One refinement level of an oracle search.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OracleLevel {
    /// knots a segment at this level
    pub knots_per_segment: usize,
    /// evaluations this level spent
    pub evaluations: usize,
    /// evaluations each of the level's searches could spend (`max_evaluations`, raised by `level_rounds`)
    pub budget: usize,
    /// whole rounds over the level's blocks that its best search completed
    pub rounds: usize,
    /// best objective at the end of this level
    pub best_value: f64,
}

/// What an oracle case found besides its metrics: the best correction and the search's convergence.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OracleRecord {
    /// δ at the knots of the best schedule (finest level) [-]
    pub knots_delta: Vec<f64>,
    /// its shift c [-]
    pub shift: f64,
    /// its offset o_k of each segment [-]
    pub segment_offsets: Vec<f64>,
    /// the knots' clock times \[s\]
    pub knot_times: Vec<f64>,
    /// best objective after each evaluation, every level in order
    pub history: Vec<f64>,
    /// evaluations of each search (start and level) in the order of `history`
    #[serde(default)]
    pub searches: Vec<usize>,
    /// per refinement level: knots, evaluations, best objective
    pub levels: Vec<OracleLevel>,
    /// the best objective of the coarse level's search from each start: the reference's first, then the
    /// seeded random corrections
    pub start_bests: Vec<f64>,
    /// wall-clock time of the search on this machine \[s\] (machine dependent: `timings.json` only)
    pub search_seconds: f64,
}
