//! The `oracle` method's run (see `crate::methods::oracle` for the problem): the reference run, the start
//! schedule, the search over whole closed-loop runs, and the best schedule rerun with every metric.

use super::block_search::{
    feasible, search_blocks, BlockObjective, Blocks, SearchOutcome, INFEASIBLE,
};
use super::case::Case;
use super::metrics::segment_metric;
use super::result::{CaseResult, OracleLevel, OracleRecord, Sample};
use super::{run_driver, RunError, Runner, StepStatus};
use crate::methods::oracle::{
    OracleEqualTime, OracleObjective, OracleParams, OracleSearch, RefineRelativeTo,
};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::schedule::{ClockModel, RecordedCommand, Schedule};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// A prefix run kept for the candidates that share it: (its key, the run before its first step at a
/// segment's start).
type Checkpoint<'a> = Mutex<Option<(Vec<u64>, Runner<'a>)>>;

/// The oracle's search problem at one level and start. A point is x = (δ at every knot, one offset per
/// segment); the shift c of `base` is fixed. A visit of segment b's knots meets the budget by moving segment
/// b's offset (`own_segment`) or the offsets of segments ≥ b together (`later_segments`;
/// `Schedule::equal_time_within`), so its candidates command what the visit's base commands before segment b
/// starts, and each is simulated from a checkpoint of that prefix (with `own_segment`, only over the
/// segments of `segment_horizon`).
struct OracleProblem<'a> {
    model: &'a Model,
    case: &'a Case,
    clock: &'a ClockModel,
    /// knots, offsets ignored (taken from the point), shift fixed
    base: Schedule,
    /// the budget on the continuous clock \[s\]
    target: f64,
    objective: OracleObjective,
    equal_time: OracleEqualTime,
    /// largest torque and velocity ratios a feasible run may reach
    caps: (f64, f64),
    /// `segment_horizon`: the segments a partial run covers (0: candidates run whole)
    horizon: usize,
    /// the last segment in which the start's run reaches a cap above 1 (its own ratio), if any
    limit_segment: Option<usize>,
    /// per segment, its length (the weight of its mean in the objective) \[m\]
    lengths: Vec<f64>,
    /// per segment b, the last prefix run: (its key, the run before its first step at segment b's start); one
    /// slot per segment, so that visits of different segments side by side keep theirs
    checkpoints: Vec<Checkpoint<'a>>,
}

impl<'a> OracleProblem<'a> {
    fn knots(&self) -> usize {
        self.base.len()
    }

    /// The first segment whose offsets a candidate of `block` moves: the block's own under
    /// `equal_time = "later_segments"` or `"own_segment"`, else (and for the block of the offsets) 0.
    fn segment_of(&self, block: &Range<usize>) -> usize {
        match self.equal_time {
            OracleEqualTime::LaterSegments | OracleEqualTime::OwnSegment
                if block.start < self.knots() =>
            {
                block.start / self.base.knots_per_segment()
            }
            _ => 0,
        }
    }

    /// The last segment whose motion a partial run from segment b covers: the horizon's last, or the segment
    /// where the start's run peaks at a cap it set itself (a cap above 1 is the start's own ratio, so a
    /// candidate that moves that peak at all may break it; the run must see it).
    fn run_to(&self, b: usize) -> usize {
        run_to(b, self.horizon, self.limit_segment, self.lengths.len())
    }

    /// Whether `block` is knots of one segment under `equal_time = "own_segment"`: its candidates then change
    /// the command only within that segment.
    fn within_own_segment(&self, block: &Range<usize>) -> bool {
        let k = self.base.knots_per_segment();
        self.equal_time == OracleEqualTime::OwnSegment
            && block.end <= self.knots()
            && block.end <= (block.start / k + 1) * k
    }

    /// The segments whose offsets a candidate of `block` moves by one amount to meet the budget.
    fn moved_segments(&self, block: &Range<usize>) -> Range<usize> {
        let b = self.segment_of(block);
        if self.within_own_segment(block) {
            b..b + 1
        } else {
            b..self.base.segments()
        }
    }

    fn schedule(&self, x: &[f64]) -> Schedule {
        let n = self.knots();
        self.base
            .with(&x[..n], self.base.shift)
            .with_offsets(&x[n..])
    }

    /// What the run before segment b's start depends on: the knots and offsets of the segments before b.
    fn prefix_key(&self, x: &[f64], b: usize) -> Vec<u64> {
        let (n, k) = (self.knots(), self.base.knots_per_segment());
        x[..b * k]
            .iter()
            .chain(&x[n..n + b])
            .map(|v| v.to_bits())
            .collect()
    }

    /// A run of `schedule` positioned before its first step at segment b's start: a copy of the checkpoint when
    /// its prefix is this one's, else a new prefix run (which becomes the checkpoint). None if it fails.
    fn resumed(&self, x: &[f64], b: usize, schedule: Arc<Schedule>) -> Option<Runner<'a>> {
        let key = self.prefix_key(x, b);
        let mut slot = self.checkpoints[b].lock().expect("checkpoint");
        if let Some((k, runner)) = slot.as_ref() {
            if *k == key {
                return runner.resumed_with(schedule);
            }
        }
        let driver = Driver::Schedule(schedule.clone());
        let runner = Runner::new(self.model, self.case, &driver)
            .ok()?
            .without_energy_monitor();
        let mut runner = match self.objective {
            OracleObjective::HMeanSigma => runner.without_hd_search(),
            OracleObjective::HdGapMeanSigma => runner,
        };
        let from = self.base.segment_start(b);
        while runner.clock() < from {
            match runner.step() {
                Ok(StepStatus::Running) => {}
                _ => return None,
            }
        }
        let copy = runner.resumed_with(schedule);
        *slot = Some((key, runner));
        copy
    }

    /// J of a finished run: its objective metric, or [`INFEASIBLE`] when it failed or broke a cap.
    fn value(&self, mut runner: Runner) -> f64 {
        loop {
            match runner.step() {
                Ok(StepStatus::Running) => {}
                Ok(StepStatus::Finished) => break,
                Err(_) => return INFEASIBLE,
            }
        }
        match runner.finish(None) {
            Ok(r) => {
                let j = r.metric(self.objective.metric());
                if j.is_finite()
                    && r.metric("tau_limit_ratio_max") <= self.caps.0
                    && r.metric("qd_limit_ratio_max") <= self.caps.1
                {
                    j
                } else {
                    INFEASIBLE
                }
            }
            Err(_) => INFEASIBLE,
        }
    }
}

impl BlockObjective for OracleProblem<'_> {
    fn complete(&self, x: &[f64], block: &Range<usize>) -> Option<Vec<f64>> {
        let n = self.knots();
        let offsets = self.base.with_offsets(&x[n..]).equal_time_within(
            self.clock,
            &x[..n],
            self.moved_segments(block),
            self.target,
        )?;
        let mut whole = x[..n].to_vec();
        whole.extend(offsets);
        Some(whole)
    }

    /// The objective of one schedule: its closed-loop run (H_d searches off unless the objective needs them)
    /// from the checkpoint before segment b; a run whose largest torque ratio max_i |τ_i| / τ_max,i or
    /// velocity ratio max_i |q̇_i| / q̇_max,i exceeds its cap in `caps` is infeasible ([`INFEASIBLE`]), as is a run
    /// that fails.
    fn cost(&self, x: &[f64], block: &Range<usize>) -> f64 {
        let schedule = Arc::new(self.schedule(x));
        match self.resumed(x, self.segment_of(block), schedule) {
            Some(runner) => self.value(runner),
            None => INFEASIBLE,
        }
    }

    /// Under `equal_time = "own_segment"` a visit of a segment's knots changes the command only within that
    /// segment, so its candidates are judged by the segments of the horizon alone, where their runs end before
    /// the path's last segment (else a partial run would only leave out the settle tail).
    fn partial(&self, block: &Range<usize>) -> bool {
        self.within_own_segment(block)
            && partial_from(
                self.segment_of(block),
                self.horizon,
                self.limit_segment,
                self.lengths.len(),
            )
    }

    /// The objective over segments b … b + `segment_horizon` − 1 alone (b the block's segment; their means
    /// weighted by length, as `h_mean_sigma` weighs them): the run from the checkpoint at b's start to the end
    /// of [`OracleProblem::run_to`]'s motion, infeasible as in `cost` when it fails or has broken a cap by then.
    fn partial_cost(&self, x: &[f64], block: &Range<usize>) -> f64 {
        let b = self.segment_of(block);
        let last = b.saturating_add(self.horizon).min(self.lengths.len()) - 1;
        let schedule = Arc::new(self.schedule(x));
        let Some(mut runner) = self.resumed(x, b, schedule) else {
            return INFEASIBLE;
        };
        let end = self.base.motion_end(self.run_to(b));
        while runner.clock() < end {
            match runner.step() {
                Ok(StepStatus::Running) => {}
                Ok(StepStatus::Finished) => break,
                Err(_) => return INFEASIBLE,
            }
        }
        let samples = runner.samples();
        let within = |f: fn(&super::result::Sample) -> f64, cap: f64| {
            samples.iter().map(f).fold(0.0, f64::max) <= cap
        };
        let alpha_min = self.case.settings.scaling.alpha_min;
        let j = (b..=last)
            .map(|k| {
                self.lengths[k] * segment_metric(samples, k, alpha_min, self.objective.metric())
            })
            .sum::<f64>();
        if j.is_finite()
            && within(|s| s.tau_frac, self.caps.0)
            && within(|s| s.qd_frac, self.caps.1)
        {
            j
        } else {
            INFEASIBLE
        }
    }
}

/// [`OracleProblem::run_to`] of segment b with horizon `horizon` of `segments` segments.
fn run_to(b: usize, horizon: usize, limit_segment: Option<usize>, segments: usize) -> usize {
    let last = b.saturating_add(horizon).min(segments) - 1;
    match limit_segment {
        Some(p) if p >= b => last.max(p),
        _ => last,
    }
}

/// The last segment in which a run's samples reach a cap above 1 (torque ratio against `caps.0`, speed ratio
/// against `caps.1`), if any: where the start that set such a cap peaks.
fn limit_segment(samples: &[Sample], caps: (f64, f64)) -> Option<usize> {
    let at = |cap: f64, ratio: fn(&Sample) -> f64| {
        samples
            .iter()
            .filter(|x| cap > 1.0 && ratio(x) >= cap)
            .map(|x| x.segment)
            .max()
    };
    at(caps.0, |x| x.tau_frac).max(at(caps.1, |x| x.qd_frac))
}

/// Whether candidates of segment b's knots run partially: a horizon is set and their runs end before the last
/// segment (from b = 0 on, if for any b, since the run's end never moves back as b grows).
fn partial_from(b: usize, horizon: usize, limit_segment: Option<usize>, segments: usize) -> bool {
    horizon > 0 && run_to(b, horizon, limit_segment, segments) + 1 < segments
}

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
        let partial = params.equal_time == OracleEqualTime::OwnSegment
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
