//! `oracle`: the offline optimum over open-loop time-scaling schedules at a cycle-time budget — the yardstick
//! of every clock method (family clock, offline).
//!
//! Problem: minimise J (the mean of H over σ, or of H − H_d) over the α commands
//! a(τ) = a_ref(τ) + δ(τ) + c + o_k(τ) (`crate::scaling::schedule`): a_ref is the reference method's own
//! command, recorded at each of its control steps; δ is piecewise linear between `knots_per_segment` knots over
//! each segment's nominal moving time; c is one shift and o_k one offset per segment (from its rest's
//! start). The command reaches the clock exactly as a law's does, through the same α filter, bounds [α_min, 1] and rest rule (`scaling.in_rests`), so every schedule of the family is
//! one a law could produce, and the reference's own (δ = 0, c = 0) is a member: the search starts there, keeps
//! the best point seen, and never returns worse than the reference. The constraint T(a) = T_budget is met by
//! the equal-time map, by bisection on the cycle time of the clock alone (which does not depend on the robot):
//! a search's start by c; a candidate of segment b's block by one amount added to the offsets of the segments
//! its run covers (`equal_time = "horizon"`: b … b + `segment_horizon` − 1, or on to the segment where the
//! start peaks at a cap of its own; `"later_segments"`, the default: segments ≥ b), so the optimiser sees an
//! unconstrained problem in δ and every candidate of a visit commands what the visit's base commands before
//! segment b starts (and, under `horizon`, after the covered segments as a function of the clock). Each is
//! therefore simulated from a checkpoint of that prefix (`Runner::resumed_with`, bit for bit the whole run)
//! instead of from t = 0, and under `horizon` only to the end of the last covered segment's motion: the
//! visit's Nelder–Mead minimises those segments' part of J (their means weighted by length), and its best
//! candidates are then run whole; only whole runs are compared across visits, kept as the best, or reported. A
//! visit whose runs would cover the last segment runs whole, as under `later_segments`. Each round also visits
//! the segments' offsets (the time each gets), with whole runs.
//! The URDF's effort and velocity limits are constraints: a schedule whose run's largest max_i |τ_i| / τ_max,i or max_i |q̇_i| / q̇_max,i exceeds max(1, its
//! start's own: the reference's schedule moved to the budget) is infeasible (`oracle_tau_cap`, `oracle_qd_cap`). Each evaluation of J is one closed-loop run
//! (from its checkpoint) through the shared `Runner` with the schedule as the method's one input (the clock); with `h_mean_sigma`
//! the H_d searches are skipped inside the loop, and the best schedule is rerun once with every metric.
//! Optimiser (`search`): block-coordinate Nelder–Mead of the `argmin` crate, one block per segment's knots,
//! visited in path order round after round with `block_evaluations` new evaluations a visit (default), or one
//! Nelder–Mead over every knot (`whole`); each simplex starts as an axis simplex around the best point so far,
//! its new vertices evaluated in parallel over rayon. With `side_by_side` = g > 1, g consecutive blocks are
//! visited in parallel from the same point and the improvements of each are merged into one point (a Jacobi
//! step over the group, one more evaluation), which uses g cores within one search. With `refinements` > 0 the knots are then refined
//! m → 2m − 1 (nested, the same command), each level warm-started from the coarser optimum with
//! `max_evaluations` of its own, until a level gains less than `refine_tol` of the gain so far (or, with
//! `refine_relative_to = "headroom"`, of the headroom J(constant slowdown at the budget) − J(best)); with
//! `level_rounds` = r a level's budget covers at least r whole rounds over its blocks, so a level is judged
//! only after every block was visited. With
//! `random_starts` > 0 the coarse level is also searched from seeded random corrections (a global check: the
//! best of all is kept, and the spread of the searches' best values is `oracle_start_spread`); with
//! `constant_start` also from a constant slowdown (the reference cancelled at every knot), a start in another
//! basin where the reference does worse than slowing down uniformly.

use super::spec::{parse, to_json, Driver, Family, ResolveInput, Resolved};

pub use super::oracle_params::{
    OracleEqualTime, OracleObjective, OracleParams, OracleSearch, RefineRelativeTo,
};

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p: OracleParams = parse(r.table)?;
    if !(2..=64).contains(&p.knots_per_segment) {
        return Err(format!(
            "knots_per_segment = {}: allowed: 2 … 64",
            p.knots_per_segment
        ));
    }
    // what no schedule can reach is refused here; the exact range (the α filter's lag included) is checked
    // as soon as the reference has run
    let (shortest, longest) = (r.nominal_duration, r.nominal_duration / r.alpha_min);
    if let Some(b) = p.budget {
        if !(b.is_finite() && b >= shortest && b <= longest) {
            return Err(format!(
                "budget = {b}: allowed: a cycle time a schedule can reach, within [{shortest:.4}, {longest:.4}] s \
                 (nominal … nominal/α_min)"
            ));
        }
    }
    let (low, high) = (
        100.0 * (r.alpha_min - 1.0),
        100.0 * (1.0 / r.alpha_min - 1.0),
    );
    if !(p.budget_pct.is_finite() && p.budget_pct >= low && p.budget_pct <= high) {
        return Err(format!(
            "budget_pct = {}: allowed: [{low:.1}, {high:.1}] % (the reference's cycle time lies between nominal \
             and nominal/α_min, so no schedule reaches a budget outside α_min … 1/α_min times it)",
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
    if p.block_knots == 1 {
        return Err(
            "block_knots = 1: allowed: 0 (a segment's knots are one block) or 2 … 64".into(),
        );
    }
    if !(1..=16).contains(&p.side_by_side) {
        return Err(format!(
            "side_by_side = {}: allowed: 1 … 16 (blocks visited in parallel)",
            p.side_by_side
        ));
    }
    if p.refinements > 6 {
        return Err(format!(
            "refinements = {}: allowed: 0 … 6 (each level doubles the knots)",
            p.refinements
        ));
    }
    if p.level_rounds > 8 {
        return Err(format!(
            "level_rounds = {}: allowed: 0 … 8 (whole rounds over a level's blocks)",
            p.level_rounds
        ));
    }
    if !(p.refine_tol.is_finite() && p.refine_tol >= 0.0 && p.refine_tol < 1.0) {
        return Err(format!(
            "refine_tol = {}: allowed: a fraction in [0, 1)",
            p.refine_tol
        ));
    }
    if p.random_starts > 16 {
        return Err(format!(
            "random_starts = {}: allowed: 0 … 16 (each is a whole search)",
            p.random_starts
        ));
    }
    if !(p.start_spread.is_finite() && p.start_spread > 0.0 && p.start_spread <= 1.0) {
        return Err(format!(
            "start_spread = {}: allowed: a number in (0, 1], units of α",
            p.start_spread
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
