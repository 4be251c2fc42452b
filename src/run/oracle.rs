//! The `oracle` method's run (see `crate::methods::oracle` for the problem): the reference run, the start
//! schedule, the levels and starts of the search (each search's problem in `oracle_problem`), and the best
//! schedule rerun with every metric.

use super::block_search::{feasible, search_blocks, Blocks, SearchOutcome};
use super::case::Case;
use super::oracle_problem::{limit_segment, partial_from, OracleProblem};
use super::result::{CaseResult, OracleLevel, OracleRecord};
use super::{run_driver, RunError, Runner, StepStatus};
use crate::methods::oracle::{
    OracleEqualTime, OracleObjective, OracleParams, OracleSearch, RefineRelativeTo,
};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::schedule::{RecordedCommand, Schedule};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// The blocks of `search = "segments"` over n knots, k a segment: each segment's knots, split into
/// ⌈k / block_knots⌉ consecutive pieces of sizes as equal as possible when `block_knots` > 0, and unless
/// `equal_time = "all_segments"` the block of the offsets (the time each segment gets): a visit of a
/// segment's knots cannot move time to earlier segments, so each round has a visit of the offsets themselves,
/// met by all of them together (the first segment's is left out, since moving all alike is what the budget
/// undoes). It ends each round, or starts it when blocks go side by side: its visit runs whole runs, so it is
/// paired with the first segment's instead of running alone.
fn segment_blocks(n: usize, k: usize, params: &OracleParams) -> Vec<Range<usize>> {
    let pieces = match params.block_knots {
        0 => 1,
        b => k.div_ceil(b),
    };
    let mut ranges: Vec<Range<usize>> = (0..n / k)
        .flat_map(|s| {
            (0..pieces).map(move |p| s * k + p * k / pieces..s * k + (p + 1) * k / pieces)
        })
        .collect();
    if params.equal_time != OracleEqualTime::AllSegments {
        let offsets = n + 1..n + n / k;
        if params.side_by_side > 1 {
            ranges.insert(0, offsets);
        } else {
            ranges.push(offsets);
        }
    }
    ranges
}

/// What a level's gain is measured against: the gain so far, or the headroom J_const − J_best when it is there
/// (where the constant slowdown is already below the best, no level could gain a fraction of a negative
/// headroom, so the gain so far is the measure).
fn refine_scale(relative_to: RefineRelativeTo, start: f64, best: f64, constant: f64) -> f64 {
    match relative_to {
        RefineRelativeTo::Headroom if constant > best => constant - best,
        _ => start - best,
    }
}

/// Seeded random knots δ, uniform in [−spread, spread] (SplitMix64 of (seed, start)): deterministic for any
/// thread count.
fn random_correction(n: usize, spread: f64, seed: u64, start: usize) -> Vec<f64> {
    uniform_stream(seed, start)
        .take(n)
        .map(|u| spread * (2.0 * u - 1.0))
        .collect()
}

/// Seeded uniform numbers in [0, 1) (SplitMix64), one independent stream per (`seed`, `stream`): the random
/// starts of the oracle and of the floor.
pub(crate) fn uniform_stream(seed: u64, stream: usize) -> impl Iterator<Item = f64> {
    let mut state = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(stream as u64 + 1);
    std::iter::repeat_with(move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    })
}

/// The reference's run with its α command at every step (what the oracle's family is built around).
fn run_recording(
    model: &Model,
    case: &Case,
    reference: &Driver,
) -> Result<(CaseResult, RecordedCommand), RunError> {
    let mut runner = Runner::new(model, case, reference)?.recording_commands();
    while runner.step()? == StepStatus::Running {}
    let command = runner.take_commands();
    let result = runner.finish(None)?;
    let clock = result.samples.iter().map(|s| s.clock).collect();
    Ok((result, RecordedCommand { clock, command }))
}

/// One whole run of `schedule`, with the H_d searches only when `with_hd` (the gap metrics need them).
fn run_schedule(
    model: &Model,
    case: &Case,
    schedule: Schedule,
    with_hd: bool,
) -> Result<CaseResult, RunError> {
    let runner = Runner::new(model, case, &Driver::Schedule(Arc::new(schedule)))?;
    let mut runner = if with_hd {
        runner
    } else {
        runner.without_hd_search()
    };
    while runner.step()? == StepStatus::Running {}
    runner.finish(None)
}

/// Run the oracle of `case`: `reference` gives the budget (unless `params.budget`) and the schedule the family
/// is built around (see `crate::methods::oracle`).
pub fn run_oracle(
    model: &Model,
    case: &Case,
    reference: &Driver,
    params: &OracleParams,
) -> Result<CaseResult, RunError> {
    let st = &case.settings;
    let path = super::setup::build_path(st, model);
    let clock = st.clock_model(&path);
    let (reference_run, recorded) = run_recording(model, case, reference)?;
    let reference_time = reference_run.metrics["cycle_time"];
    let budget = params
        .budget
        .unwrap_or(reference_time * (1.0 + params.budget_pct / 100.0));
    let mut base = Schedule::around(&clock, params.knots_per_segment, Arc::new(recorded));
    // the budget on the continuous clock: the reference's own, moved by what is asked beyond its cycle time
    let offset = reference_time - base.cycle_time_of(&clock, &base.delta, 0.0);
    let target = budget - offset;
    let (shortest, longest) = Schedule::cycle_time_range(&clock);
    if !(target >= shortest && target <= longest) {
        return Err(RunError::Setup {
            key: "baselines.oracle.budget",
            message: format!(
                "{budget} s: allowed: a cycle time a schedule can reach, [{:.4}, {:.4}] s (nominal … all at α_min)",
                shortest + offset,
                longest + offset,
            ),
        });
    }
    // the URDF's effort and velocity limits bind the oracle as they flag every method; a start (the
    // reference's own schedule moved to the budget) already beyond them sets the cap at its own ratio, so that
    // it stays a member of the family (at the reference's cycle time the start is the reference's run)
    let start_shift = base
        .equal_time(&clock, &base.delta, target)
        .ok_or_else(|| RunError::Setup {
            key: "baselines.oracle",
            message: "no schedule meets the budget".into(),
        })?;
    let start_run = if start_shift == 0.0 {
        reference_run.clone()
    } else {
        run_schedule(model, case, base.with(&base.delta, start_shift), false)?
    };
    let caps = (
        start_run.metric("tau_limit_ratio_max").max(1.0),
        start_run.metric("qd_limit_ratio_max").max(1.0),
    );
    let limit_segment = limit_segment(&start_run.samples, caps);
    // the constant slowdown at the budget (the constant start's schedule), when refinements are measured
    // against the headroom
    let constant_value = match params.refine_relative_to {
        RefineRelativeTo::Gain => f64::NAN,
        RefineRelativeTo::Headroom => {
            let delta = base.constant_correction();
            let shift = base.equal_time(&clock, &delta, target);
            match shift {
                Some(c) => run_schedule(
                    model,
                    case,
                    base.with(&delta, c),
                    params.objective == OracleObjective::HdGapMeanSigma,
                )?
                .metric(params.objective.metric()),
                None => f64::NAN,
            }
        }
    };
    let search_start = std::time::Instant::now();
    let mut history = Vec::new();
    let mut searches = Vec::new();
    let mut levels: Vec<OracleLevel> = Vec::new();
    // the best point so far: knots δ, offsets and the shift of the search it came from
    let (mut best_delta, mut best_offsets, mut best_shift) =
        (base.delta.clone(), base.offsets.clone(), 0.0);
    let mut start_value = f64::NAN;
    let mut best_value = f64::NAN;
    let mut start_bests = Vec::new();
    // the last level's gain as a fraction of what the refinement rule measures it against, and whether the
    // rule (not the cap on refinements) ended the refinement after a level of whole rounds
    let (mut last_gain, mut converged) = (f64::NAN, f64::NAN);
    for level in 0..=params.refinements {
        if level > 0 {
            base = base
                .with(&best_delta, best_shift)
                .with_offsets(&best_offsets)
                .refined();
            best_delta = base.delta.clone();
        }
        let (n, k) = (base.len(), base.knots_per_segment());
        let plateau = (params.plateau_evaluations > 0)
            .then_some((params.plateau_evaluations, params.refine_tol));
        let blocks = match params.search {
            // one segment is one block: a restart would only throw its simplex away
            OracleSearch::Segments if n > k => Blocks {
                ranges: segment_blocks(n, k, params),
                evaluations_per_visit: params.block_evaluations,
                plateau,
                side_by_side: params.side_by_side,
            },
            OracleSearch::Segments | OracleSearch::Whole => Blocks {
                ranges: std::iter::once(0..n).collect(),
                evaluations_per_visit: params.max_evaluations,
                plateau,
                side_by_side: 1,
            },
        };
        // partial visits add the whole run of the search's start to its rounds
        let partial = params.equal_time == OracleEqualTime::Horizon
            && blocks.ranges.len() > 1
            && partial_from(0, params.segment_horizon, limit_segment, base.segments());
        let level_budget = params
            .max_evaluations
            .max(params.level_rounds * blocks.round_evaluations() + usize::from(partial));
        // (δ, offsets, shift) of each start: the best so far (the reference's own schedule at level 0, its
        // shift set by the equal-time map), then at the coarse level seeded random corrections, a check that
        // the search from the reference is not stuck in a local minimum (their spread is reported)
        let mut starts = vec![(
            best_delta.clone(),
            best_offsets.clone(),
            Some(if level > 0 { best_shift } else { start_shift }),
        )];
        if level == 0 && params.constant_start {
            starts.push((base.constant_correction(), vec![0.0; base.segments()], None));
        }
        if level == 0 {
            starts.extend((0..params.random_starts).map(|s| {
                (
                    random_correction(n, params.start_spread, params.start_seed, s),
                    vec![0.0; base.segments()],
                    None,
                )
            }));
        }
        // the starts' searches are independent: they run side by side, and are read back in start order
        let searched: Vec<Option<(SearchOutcome, f64)>> = starts
            .into_par_iter()
            .map(|(delta, offsets, shift)| {
                let at = base.with_offsets(&offsets);
                let shift = shift.or_else(|| at.equal_time(&clock, &delta, target))?;
                let problem = OracleProblem {
                    model,
                    case,
                    clock: &clock,
                    // each search holds its start's cycle time exactly (within a fraction of a step of the budget)
                    target: at.cycle_time_of(&clock, &delta, shift),
                    base: at.with(&delta, shift),
                    objective: params.objective,
                    equal_time: params.equal_time,
                    horizon: params.segment_horizon,
                    limit_segment,
                    lengths: path.segments.iter().map(|s| s.length()).collect(),
                    caps,
                    checkpoints: (0..=at.segments()).map(|_| Mutex::new(None)).collect(),
                };
                let mut x0 = delta;
                x0.extend(offsets);
                let this = search_blocks(
                    &problem,
                    &x0,
                    &blocks,
                    params.initial_step,
                    f64::INFINITY,
                    level_budget,
                );
                Some((this, shift))
            })
            .collect();
        let mut found: Option<(SearchOutcome, f64)> = None;
        for (this, shift) in searched.into_iter().flatten() {
            history.extend(&this.history);
            searches.push(this.history.len());
            if level == 0 {
                if start_bests.is_empty() {
                    start_value = this.start_value;
                }
                start_bests.push(this.best_value);
            }
            if found
                .as_ref()
                .is_none_or(|f| this.best_value < f.0.best_value)
            {
                found = Some((this, shift));
            }
        }
        let (found, shift) = found.ok_or_else(|| RunError::Setup {
            key: "baselines.oracle",
            message: "no schedule meets the budget".into(),
        })?;
        let gained = best_value - found.best_value;
        best_value = found.best_value;
        best_delta = found.best[..n].to_vec();
        best_offsets = found.best[n..].to_vec();
        best_shift = shift;
        levels.push(OracleLevel {
            knots_per_segment: k,
            evaluations: history.len() - levels.iter().map(|l| l.evaluations).sum::<usize>(),
            budget: level_budget,
            rounds: found.rounds,
            best_value,
        });
        // a finer level that moved the best by less than `refine_tol` of the gain so far (or the headroom) ends
        // the refinement
        let scale = refine_scale(
            params.refine_relative_to,
            start_value,
            best_value,
            constant_value,
        );
        let progressed = gained > params.refine_tol * scale;
        if level > 0 {
            last_gain = gained / scale;
            converged = f64::from(u8::from(!progressed && found.rounds >= params.level_rounds));
        }
        if level > 0 && !progressed {
            break;
        }
    }
    let schedule = base
        .with(&best_delta, best_shift)
        .with_offsets(&best_offsets);
    let search_seconds = search_start.elapsed().as_secs_f64();
    let mut result = run_driver(model, case, &Driver::Schedule(Arc::new(schedule)), None)?;
    let m = &mut result.metrics;
    m.insert("oracle_evaluations".into(), history.len() as f64);
    m.insert("oracle_objective_start".into(), start_value);
    m.insert("oracle_objective_best".into(), best_value);
    // a search that found no feasible schedule (a random start beyond the caps) is counted, not spread
    let feasible: Vec<f64> = start_bests
        .iter()
        .copied()
        .filter(|v| feasible(*v))
        .collect();
    let (lo, hi) = feasible
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    m.insert("oracle_start_spread".into(), hi - lo);
    m.insert(
        "oracle_starts_infeasible".into(),
        (start_bests.len() - feasible.len()) as f64,
    );
    m.insert("oracle_budget".into(), budget);
    m.insert("oracle_last_level_gain".into(), last_gain);
    m.insert("oracle_converged".into(), converged);
    if params.refine_relative_to == RefineRelativeTo::Headroom {
        m.insert("oracle_constant_objective".into(), constant_value);
    }
    m.insert("oracle_tau_cap".into(), caps.0);
    m.insert("oracle_qd_cap".into(), caps.1);
    m.insert(
        "oracle_knots_per_segment".into(),
        base.knots_per_segment() as f64,
    );
    m.insert(
        "oracle_reference_objective".into(),
        reference_run.metric(params.objective.metric()),
    );
    result.oracle = Some(OracleRecord {
        start_bests,
        knots_delta: best_delta,
        shift: best_shift,
        segment_offsets: best_offsets,
        knot_times: base.knot_times(),
        history,
        searches,
        levels,
        search_seconds,
    });
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_level_is_measured_against_the_headroom_only_where_there_is_one() {
        let h = RefineRelativeTo::Headroom;
        assert_eq!(refine_scale(h, 2.0, 1.5, 1.7), 1.7 - 1.5);
        // the constant below the best (a reference beyond the limits the oracle keeps): the gain so far
        assert_eq!(refine_scale(h, 2.0, 1.5, 1.4), 0.5);
        assert_eq!(refine_scale(h, 2.0, 1.5, f64::NAN), 0.5);
        assert_eq!(refine_scale(RefineRelativeTo::Gain, 2.0, 1.5, 1.7), 0.5);
    }
}
