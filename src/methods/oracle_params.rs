//! The `oracle` method's parameter table `[baselines.oracle]` (see `crate::methods::oracle` for the problem):
//! apart from its resolver so that the driver enum can hold it without an import circle.

use serde::{Deserialize, Serialize};

/// What the oracle minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OracleObjective {
    /// mean of H over σ (`h_mean_sigma`; the criterion level of a hierarchy)
    HMeanSigma,
    /// mean of H − H_d over σ (`hd_gap_mean_sigma`; needs the H_d searches in every evaluation)
    HdGapMeanSigma,
}

impl OracleObjective {
    /// The metric key of the objective.
    pub fn metric(self) -> &'static str {
        match self {
            OracleObjective::HMeanSigma => "h_mean_sigma",
            OracleObjective::HdGapMeanSigma => "hd_gap_mean_sigma",
        }
    }
}

/// How the oracle's search splits the knots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OracleSearch {
    /// block-coordinate: one block per segment's knots (`segments`, the default)
    Segments,
    /// one Nelder–Mead over every knot (`whole`)
    Whole,
}

/// How a block's candidates meet the budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OracleEqualTime {
    /// one amount added to the offsets of the block's segment and the ones after it (`later_segments`, the
    /// default): every candidate runs from a checkpoint at its segment's start, and each round ends with a visit
    /// of the offsets (the time each segment gets), whose candidates run from t = 0
    LaterSegments,
    /// one amount added to every segment's offset (`all_segments`): time moves between the block and the whole
    /// path; every candidate runs from t = 0
    AllSegments,
    /// one amount added to the offsets of the block's segment and of the next ones its run covers
    /// (`horizon`): a candidate changes the command only within those segments' rests and
    /// motions, so it runs from a checkpoint at its segment's start to the end of the motion `segment_horizon`
    /// segments on (further, to the segment where the start peaks at a torque or speed cap of its own) and is
    /// judged by those segments' part of the objective (a surrogate: the segments after them see the candidate
    /// only through the state it leaves); up to three of a visit's best candidates are then run whole, and only
    /// whole runs are compared across visits. A run that would reach the last segment anyway runs whole, as
    /// under `later_segments`. Each round has a visit of the offsets, as with `later_segments`
    Horizon,
}

/// What a refinement's gain is measured against when `refine_tol` decides whether to refine again.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RefineRelativeTo {
    /// the search's gain so far, J(start) − J(best) (`gain`, the default)
    Gain,
    /// the headroom, J(constant slowdown at the budget) − J(best) (`headroom`: one more run, of the constant
    /// start's schedule; `refine_tol = 0.01` then stops when a level moved the best by < 1 % of the headroom)
    Headroom,
}

/// `[baselines.oracle]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct OracleParams {
    /// knots of u = 1/α over each segment's nominal moving time, both ends included (default 8)
    pub knots_per_segment: usize,
    /// cycle-time budget \[s\]; absent: the cycle time of `reference` times 1 + `budget_pct`/100
    pub budget: Option<f64>,
    /// budget relative to the reference's cycle time [%] when `budget` is absent (default 0: equal time)
    pub budget_pct: f64,
    /// method whose cycle time is the budget (when `budget` is absent) and whose realized α(τ) starts the
    /// search (default `ts_hd`)
    pub reference: String,
    /// "h_mean_sigma" (default) or "hd_gap_mean_sigma"
    pub objective: OracleObjective,
    /// whole closed-loop runs the search may spend (default 200)
    pub max_evaluations: usize,
    /// size of the start simplex's steps in δ, units of α (default 0.1)
    pub initial_step: f64,
    /// "segments" (default: block-coordinate over each segment's knots; one search, as "whole", on a path of one
    /// segment) or "whole"
    pub search: OracleSearch,
    /// "later_segments" (default), "horizon" or "all_segments": what a block's candidates move to meet the
    /// budget
    pub equal_time: OracleEqualTime,
    /// with `equal_time = "horizon"`: the segments a candidate of a segment's block moves time between, is run
    /// over and is judged by, its own and the next ones (default 2; 0: every candidate runs to the end of the
    /// path and is judged whole, and its budget is met as under `later_segments`)
    pub segment_horizon: usize,
    /// new evaluations one visit of a segment's block may spend with `search = "segments"` (default 25)
    pub block_evaluations: usize,
    /// largest block with `search = "segments"`: a segment's knots are split into consecutive pieces of at most
    /// this many, each a block (default 0: a segment's knots are one block; refined levels keep Nelder–Mead in
    /// a low dimension with it)
    pub block_knots: usize,
    /// consecutive blocks of `search = "segments"` visited side by side from the same point, their improvements
    /// then merged and evaluated once (default 1: one after the other; 2 uses two cores within one search)
    pub side_by_side: usize,
    /// most knot refinements m → 2m − 1 after the first search, each with `max_evaluations` (default 0; at most
    /// 6: 5 knots a segment become 257)
    pub refinements: usize,
    /// a refinement that gains less than this fraction of `refine_relative_to` ends them (default 0.01)
    pub refine_tol: f64,
    /// "gain" (default: the gain so far) or "headroom" (the constant slowdown's objective minus the best; the
    /// gain so far where the constant is already below the best)
    pub refine_relative_to: RefineRelativeTo,
    /// whole rounds over a level's blocks that its budget covers at least: a level gets
    /// max(`max_evaluations`, `level_rounds` × (blocks × `block_evaluations` + one merge a group)), so the
    /// refinement rule never judges a level that left blocks unvisited (default 0: `max_evaluations` alone)
    pub level_rounds: usize,
    /// a search (a level, a start) also ends when its best moved by at most `refine_tol` of its gain over the
    /// last `plateau_evaluations` evaluations, checked after each block visit (default 0: off)
    pub plateau_evaluations: usize,
    /// searches of the coarse level from seeded random corrections besides the one from the reference, each
    /// with `max_evaluations` (default 0); the spread of their best values is `oracle_start_spread`
    pub random_starts: usize,
    /// also search the coarse level from a constant slowdown: knots that cancel the reference's α at every
    /// knot, the budget met by the shift (default false); its best value counts in `oracle_start_spread`
    pub constant_start: bool,
    /// the random corrections are uniform in [−start_spread, start_spread], units of α (default 0.2)
    pub start_spread: f64,
    /// seed of the random corrections (default 1)
    pub start_seed: u64,
}

impl Default for OracleParams {
    fn default() -> Self {
        Self {
            knots_per_segment: 8,
            budget: None,
            budget_pct: 0.0,
            reference: "ts_hd".into(),
            objective: OracleObjective::HMeanSigma,
            max_evaluations: 200,
            initial_step: 0.1,
            search: OracleSearch::Segments,
            equal_time: OracleEqualTime::LaterSegments,
            segment_horizon: 2,
            block_evaluations: 25,
            block_knots: 0,
            side_by_side: 1,
            refinements: 0,
            refine_tol: 0.01,
            refine_relative_to: RefineRelativeTo::Gain,
            level_rounds: 0,
            plateau_evaluations: 0,
            random_starts: 0,
            constant_start: false,
            start_spread: 0.2,
            start_seed: 1,
        }
    }
}
