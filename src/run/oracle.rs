//! The `oracle` method's run (see `crate::methods::oracle` for the problem): the reference run, the start
//! schedule, the search over whole closed-loop runs, and the best schedule rerun with every metric.

use super::case::Case;
use super::result::{CaseResult, OracleLevel, OracleRecord};
use super::{run_driver, RunError, Runner, StepStatus};
use crate::methods::oracle::{OracleObjective, OracleParams, OracleSearch};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::schedule::{RecordedCommand, Schedule};
use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// The objective of one schedule: one whole run (H_d searches off unless the objective needs them); a run
/// whose largest torque ratio max_i |τ_i| / τ_max,i or velocity ratio max_i |q̇_i| / q̇_max,i exceeds its cap
/// in `caps` is infeasible (`f64::MAX`), as is a run that fails.
fn evaluate(
    model: &Model,
    case: &Case,
    schedule: Schedule,
    objective: OracleObjective,
    caps: (f64, f64),
) -> f64 {
    let driver = Driver::Schedule(Arc::new(schedule));
    let Ok(runner) = Runner::new(model, case, &driver) else {
        return f64::MAX;
    };
    let mut runner = match objective {
        OracleObjective::HMeanSigma => runner.without_hd_search(),
        OracleObjective::HdGapMeanSigma => runner,
    };
    loop {
        match runner.step() {
            Ok(StepStatus::Running) => {}
            Ok(StepStatus::Finished) => break,
            Err(_) => return f64::MAX,
        }
    }
    match runner.finish(None) {
        Ok(r) => {
            let j = r.metric(objective.metric());
            if j.is_finite()
                && r.metric("tau_limit_ratio_max") <= caps.0
                && r.metric("qd_limit_ratio_max") <= caps.1
            {
                j
            } else {
                f64::MAX
            }
        }
        Err(_) => f64::MAX,
    }
}

/// What [`minimise`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOutcome {
    /// the best point seen and its objective
    pub best: Vec<f64>,
    pub best_value: f64,
    /// the objective at the start point
    pub start_value: f64,
    /// best objective after each evaluation, in evaluation order
    pub history: Vec<f64>,
}

/// The evaluations of a search: every one is counted and remembered (by the bits of its whole point), and the
/// best one is kept (the first on ties, in evaluation order).
#[derive(Default)]
struct Log {
    seen: HashMap<Vec<u64>, f64>,
    history: Vec<f64>,
    best: Option<(f64, Vec<f64>)>,
}

impl Log {
    fn record(&mut self, x: &[f64], j: f64) {
        self.seen.insert(bits(x), j);
        if self.best.as_ref().is_none_or(|(b, _)| j < *b) {
            self.best = Some((j, x.to_vec()));
        }
        let best = self.best.as_ref().map(|b| b.0).unwrap_or(j);
        self.history.push(best);
    }
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The search ran out of its evaluation budget (ends the optimiser; the best point seen is kept).
#[derive(Debug, thiserror::Error)]
#[error("evaluation budget spent")]
struct BudgetSpent;

/// One block's view of the objective as the optimiser owns it: the block's coordinates are the optimiser's
/// point, the others stay at `base`; evaluations go into the shared log, up to `end` evaluations in all.
struct BlockProblem<'a> {
    objective: &'a (dyn Fn(&[f64]) -> f64 + Sync),
    base: &'a [f64],
    block: Range<usize>,
    end: usize,
    log: &'a Mutex<Log>,
}

impl BlockProblem<'_> {
    fn whole(&self, y: &[f64]) -> Vec<f64> {
        let mut x = self.base.to_vec();
        x[self.block.clone()].copy_from_slice(y);
        x
    }
}

impl CostFunction for BlockProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, y: &Self::Param) -> Result<f64, Error> {
        let x = self.whole(y);
        {
            let log = self.log.lock().expect("log");
            if let Some(j) = log.seen.get(&bits(&x)) {
                return Ok(*j);
            }
            if log.history.len() >= self.end {
                return Err(BudgetSpent.into());
            }
        }
        let j = (self.objective)(&x);
        self.log.lock().expect("log").record(&x, j);
        Ok(j)
    }
}

/// How the search is split (see [`minimise_in_blocks`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Blocks {
    /// coordinate ranges, visited in order, round after round
    pub ranges: Vec<Range<usize>>,
    /// evaluations one visit of a block may spend
    pub evaluations_per_visit: usize,
    /// (window, fraction): end the search after a visit when the best moved by at most `fraction` of its gain
    /// since the start over the last `window` evaluations (a plateau); None: only the budget ends it
    pub plateau: Option<(usize, f64)>,
}

/// Minimise `objective` from `start` with at most `max_evaluations` evaluations: Nelder–Mead (`argmin`) over
/// the whole point, from the axis simplex {start, start + step·e_i} (a step goes down instead where
/// start_i + step > `upper`), whose n + 1 points are evaluated first, in parallel over rayon and recorded in
/// vertex order. The best point seen is returned, so never one worse than the start. Deterministic for any
/// thread count.
pub fn minimise(
    objective: &(dyn Fn(&[f64]) -> f64 + Sync),
    start: &[f64],
    step: f64,
    upper: f64,
    max_evaluations: usize,
) -> SearchOutcome {
    let blocks = Blocks {
        ranges: std::iter::once(0..start.len()).collect(),
        evaluations_per_visit: max_evaluations,
        plateau: None,
    };
    minimise_in_blocks(objective, start, &blocks, step, upper, max_evaluations)
}

/// Block-coordinate Nelder–Mead: visit the blocks in order, round after round; a visit runs [`minimise`]'s
/// search over that block's coordinates only (the others held at the best point so far) with at most
/// `evaluations_per_visit` new evaluations, and the next visit starts from the best point seen. Points already
/// evaluated are looked up, not rerun or counted; the search ends when `max_evaluations` are spent or a whole
/// round finds nothing new to evaluate. Never worse than the start; deterministic for any thread count.
pub fn minimise_in_blocks(
    objective: &(dyn Fn(&[f64]) -> f64 + Sync),
    start: &[f64],
    blocks: &Blocks,
    step: f64,
    upper: f64,
    max_evaluations: usize,
) -> SearchOutcome {
    let log = Mutex::new(Log::default());
    let mut x = start.to_vec();
    'rounds: loop {
        let round_start = log.lock().expect("log").history.len();
        for block in &blocks.ranges {
            let spent = log.lock().expect("log").history.len();
            if spent >= max_evaluations {
                break 'rounds;
            }
            let end = (spent + blocks.evaluations_per_visit).min(max_evaluations);
            visit(objective, &x, block.clone(), step, upper, end, &log);
            let l = log.lock().expect("log");
            if let Some((_, best)) = &l.best {
                x.clone_from(best);
            }
            if let Some((window, fraction)) = blocks.plateau {
                let h = &l.history;
                if window > 0 && h.len() > window {
                    let (first, then, now) = (h[0], h[h.len() - 1 - window], h[h.len() - 1]);
                    if then - now <= fraction * (first - now) {
                        break 'rounds;
                    }
                }
            }
        }
        if log.lock().expect("log").history.len() == round_start {
            break;
        }
    }
    let log = log.into_inner().expect("log");
    let start_value = log.seen.get(&bits(start)).copied().unwrap_or(f64::NAN);
    let (best_value, best) = log.best.unwrap_or((start_value, start.to_vec()));
    SearchOutcome {
        best,
        best_value,
        start_value,
        history: log.history,
    }
}

/// One visit of `block` from `x`: the axis simplex's points not seen yet evaluated in parallel (as many as the
/// budget `end` leaves, recorded in vertex order), then Nelder–Mead until the budget or its tolerance.
fn visit(
    objective: &(dyn Fn(&[f64]) -> f64 + Sync),
    x: &[f64],
    block: Range<usize>,
    step: f64,
    upper: f64,
    end: usize,
    log: &Mutex<Log>,
) {
    let problem = BlockProblem {
        objective,
        base: x,
        block: block.clone(),
        end,
        log,
    };
    let y0 = x[block].to_vec();
    let mut simplex = vec![y0.clone()];
    for i in 0..y0.len() {
        let mut p = y0.clone();
        p[i] += if p[i] + step <= upper { step } else { -step };
        simplex.push(p);
    }
    let fresh: Vec<Vec<f64>> = {
        let l = log.lock().expect("log");
        let mut fresh: Vec<Vec<f64>> = Vec::new();
        for p in &simplex {
            let w = problem.whole(p);
            if !l.seen.contains_key(&bits(&w)) && !fresh.contains(&w) {
                fresh.push(w);
            }
        }
        fresh.truncate(end.saturating_sub(l.history.len()));
        fresh
    };
    // the case's cancellation flag goes with the evaluations to the threads that run them
    let flag = super::cancel::current();
    let values: Vec<f64> = fresh
        .par_iter()
        .map(|w| super::cancel::with_flag(flag.clone(), || objective(w)))
        .collect();
    let complete = {
        let mut l = log.lock().expect("log");
        for (w, j) in fresh.iter().zip(values) {
            l.record(w, j);
        }
        simplex
            .iter()
            .all(|p| l.seen.contains_key(&bits(&problem.whole(p))))
            && l.history.len() < end
    };
    if complete {
        // the budget error and a collapsed simplex both end the search; the log has its outcome
        if let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-12) {
            let _ = Executor::new(problem, solver)
                .configure(|s| s.max_iters(end as u64))
                .run();
        }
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
    // the URDF's effort limits bind the oracle as they flag every method; a reference already beyond them
    // sets the cap at its own ratio, so that its schedule stays a member of the family
    let caps = (
        reference_run.metric("tau_limit_ratio_max").max(1.0),
        reference_run.metric("qd_limit_ratio_max").max(1.0),
    );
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
    let search_start = std::time::Instant::now();
    let mut history = Vec::new();
    let mut levels: Vec<OracleLevel> = Vec::new();
    let mut best = base.delta.clone();
    let mut start_value = f64::NAN;
    let mut best_value = f64::NAN;
    let mut start_bests = Vec::new();
    for level in 0..=params.refinements {
        if level > 0 {
            base = base.with(&best, 0.0).refined();
            best = base.delta.clone();
        }
        let objective = |raw: &[f64]| match base.equal_time(&clock, raw, target) {
            Some(c) => evaluate(model, case, base.with(raw, c), params.objective, caps),
            None => f64::MAX,
        };
        let k = base.knots_per_segment();
        let plateau = (params.plateau_evaluations > 0)
            .then_some((params.plateau_evaluations, params.refine_tol));
        let blocks = match params.search {
            // one segment is one block: a restart would only throw its simplex away
            OracleSearch::Segments if best.len() > k => Blocks {
                ranges: (0..best.len() / k).map(|b| b * k..(b + 1) * k).collect(),
                evaluations_per_visit: params.block_evaluations,
                plateau,
            },
            OracleSearch::Segments | OracleSearch::Whole => Blocks {
                ranges: std::iter::once(0..best.len()).collect(),
                evaluations_per_visit: params.max_evaluations,
                plateau,
            },
        };
        // the coarse level also searches from seeded random corrections: a check that the search from the
        // reference is not stuck in a local minimum (their spread is reported)
        let mut points = vec![best.clone()];
        if level == 0 {
            points.extend(
                (0..params.random_starts).map(|s| {
                    random_correction(best.len(), params.start_spread, params.start_seed, s)
                }),
            );
        }
        let mut found: Option<SearchOutcome> = None;
        for from in &points {
            let this = minimise_in_blocks(
                &objective,
                from,
                &blocks,
                params.initial_step,
                f64::INFINITY,
                params.max_evaluations,
            );
            history.extend(&this.history);
            if level == 0 {
                if start_bests.is_empty() {
                    start_value = this.start_value;
                }
                start_bests.push(this.best_value);
            }
            if found
                .as_ref()
                .is_none_or(|f| this.best_value < f.best_value)
            {
                found = Some(this);
            }
        }
        let found = found.expect("at least the reference's start");
        let gained = best_value - found.best_value;
        best_value = found.best_value;
        best = found.best;
        levels.push(OracleLevel {
            knots_per_segment: k,
            evaluations: history.len() - levels.iter().map(|l| l.evaluations).sum::<usize>(),
            best_value,
        });
        // a finer level that moved the best by less than `refine_tol` of the gain so far ends the refinement
        let progressed = gained > params.refine_tol * (start_value - best_value);
        if level > 0 && !progressed {
            break;
        }
    }
    let shift = base
        .equal_time(&clock, &best, target)
        .ok_or_else(|| RunError::Setup {
            key: "baselines.oracle",
            message: "no schedule meets the budget".into(),
        })?;
    let schedule = base.with(&best, shift);
    let search_seconds = search_start.elapsed().as_secs_f64();
    let mut result = run_driver(model, case, &Driver::Schedule(Arc::new(schedule)), None)?;
    let m = &mut result.metrics;
    m.insert("oracle_evaluations".into(), history.len() as f64);
    m.insert("oracle_objective_start".into(), start_value);
    m.insert("oracle_objective_best".into(), best_value);
    let (lo, hi) = start_bests
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    m.insert("oracle_start_spread".into(), hi - lo);
    m.insert("oracle_budget".into(), budget);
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
        knots_delta: best,
        shift,
        knot_times: base.knot_times(),
        history,
        levels,
        search_seconds,
    });
    Ok(result)
}
