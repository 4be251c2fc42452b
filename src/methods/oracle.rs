//! `oracle`: the offline optimum over open-loop time-scaling schedules at a cycle-time budget — the yardstick
//! of every clock method (family clock, offline).
//!
//! Problem: minimise J(α) (the mean of H over σ, or of H − H_d) over schedules α(τ) on the nominal timeline
//! (`crate::scaling::schedule`: u = 1/α piecewise linear between `knots_per_segment` knots of each segment's
//! motion, α = 1 during rests), subject to the cycle time T(α) = T_budget. The constraint is met in closed form
//! by the equal-time map (a shift of every knot of u, clipped to [1, 1/α_min]), so the optimiser sees an
//! unconstrained problem in the raw knots. Each evaluation of J is one whole closed-loop run through the shared
//! `Runner` with the schedule as the method's one input (the clock); with `h_mean_sigma` the H_d searches are
//! skipped inside the loop, and the best schedule is rerun once with every metric. The search starts from the
//! reference method's realized α(τ) projected onto the knots and keeps the best point seen, so it never returns
//! worse than its start. Optimiser (`search`): block-coordinate Nelder–Mead of the `argmin` crate, one block per
//! segment's knots, visited in path order round after round with `block_evaluations` new evaluations a visit
//! (default), or one Nelder–Mead over every knot (`whole`); each simplex starts as an axis simplex around the
//! best point so far, its new vertices evaluated in parallel over rayon.

use super::spec::{parse, to_json, Driver, Family, ResolveInput, Resolved};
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
    /// size of the start simplex's steps in u = 1/α (default 0.3)
    pub initial_step: f64,
    /// "segments" (default: block-coordinate over each segment's knots; one search, as "whole", on a path of one
    /// segment) or "whole"
    pub search: OracleSearch,
    /// new evaluations one visit of a segment's block may spend with `search = "segments"` (default 25)
    pub block_evaluations: usize,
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
            initial_step: 0.3,
            search: OracleSearch::Segments,
            block_evaluations: 25,
        }
    }
}

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p: OracleParams = parse(r.table)?;
    if !(2..=64).contains(&p.knots_per_segment) {
        return Err(format!(
            "knots_per_segment = {}: allowed: 2 … 64",
            p.knots_per_segment
        ));
    }
    if let Some(b) = p.budget {
        if !(b.is_finite() && b > 0.0) {
            return Err(format!("budget = {b}: allowed: a cycle time > 0 [s]"));
        }
    }
    if !(p.budget_pct.is_finite() && p.budget_pct > -100.0) {
        return Err(format!(
            "budget_pct = {}: allowed: a finite number > −100 [%]",
            p.budget_pct
        ));
    }
    if !(1..=100_000).contains(&p.max_evaluations) {
        return Err(format!(
            "max_evaluations = {}: allowed: 1 … 100000",
            p.max_evaluations
        ));
    }
    if !(p.initial_step.is_finite() && p.initial_step > 0.0) {
        return Err(format!(
            "initial_step = {}: allowed: a finite number > 0",
            p.initial_step
        ));
    }
    if !(2..=100_000).contains(&p.block_evaluations) {
        return Err(format!(
            "block_evaluations = {}: allowed: 2 … 100000",
            p.block_evaluations
        ));
    }
    if p.reference == "oracle" {
        return Err("reference = `oracle`: the oracle cannot start from itself".into());
    }
    let (info, reference) = (r.other)(&p.reference).map_err(|e| format!("reference: {e}"))?;
    if !matches!(info.family, Family::Clock | Family::Reference)
        || matches!(reference, Driver::Matched { .. } | Driver::Oracle { .. })
    {
        return Err(format!(
            "reference = `{}`: allowed: a clock or reference method that runs once (not a matched constant)",
            p.reference
        ));
    }
    Ok(Resolved {
        driver: Driver::Oracle {
            reference: Box::new(reference),
            reference_name: p.reference.clone(),
            params: p.clone(),
        },
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&OracleParams::default()).to_string()
}
