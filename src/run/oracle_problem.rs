//! The oracle's search problem at one level and start ([`OracleProblem`]): what a candidate commands, how it
//! meets the budget, and its run, whole or partial, from a checkpoint (see `crate::methods::oracle`).

use super::block_search::{BlockObjective, INFEASIBLE};
use super::case::Case;
use super::metrics::segment_metric;
use super::result::Sample;
use super::{Runner, StepStatus};
use crate::methods::oracle::{OracleEqualTime, OracleObjective};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::schedule::{ClockModel, Schedule};
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// A prefix run kept for the candidates that share it: (its key, the run before its first step at a
/// segment's start).
pub(super) type Checkpoint<'a> = Mutex<Option<(Vec<u64>, Runner<'a>)>>;

/// The oracle's search problem at one level and start. A point is x = (δ at every knot, one offset per
/// segment); the shift c of `base` is fixed. A visit of segment b's knots meets the budget by moving segment
/// b's offset and those of the segments its run covers (`horizon`) or the offsets of segments ≥ b together
/// (`later_segments`; `Schedule::equal_time_within`), so its candidates command what the visit's base commands
/// before segment b starts, and each is simulated from a checkpoint of that prefix (with `horizon`, only over
/// the segments it covers, [`OracleProblem::run_to`]).
pub(super) struct OracleProblem<'a> {
    pub(super) model: &'a Model,
    pub(super) case: &'a Case,
    pub(super) clock: &'a ClockModel,
    /// knots, offsets ignored (taken from the point), shift fixed
    pub(super) base: Schedule,
    /// the budget on the continuous clock \[s\]
    pub(super) target: f64,
    pub(super) objective: OracleObjective,
    pub(super) equal_time: OracleEqualTime,
    /// largest torque and velocity ratios a feasible run may reach
    pub(super) caps: (f64, f64),
    /// `segment_horizon`: the segments a partial run covers (0: candidates run whole)
    pub(super) horizon: usize,
    /// the last segment in which the start's run reaches a cap above 1 (its own ratio), if any
    pub(super) limit_segment: Option<usize>,
    /// per segment, its length (the weight of its mean in the objective) \[m\]
    pub(super) lengths: Vec<f64>,
    /// per segment b, the last prefix run: (its key, the run before its first step at segment b's start); one
    /// slot per segment, so that visits of different segments side by side keep theirs
    pub(super) checkpoints: Vec<Checkpoint<'a>>,
}

impl<'a> OracleProblem<'a> {
    fn knots(&self) -> usize {
        self.base.len()
    }

    /// The first segment whose offsets a candidate of `block` moves: the block's own under
    /// `equal_time = "later_segments"` or `"horizon"`, else (and for the block of the offsets) 0.
    fn segment_of(&self, block: &Range<usize>) -> usize {
        match self.equal_time {
            OracleEqualTime::LaterSegments | OracleEqualTime::Horizon
                if block.start < self.knots() =>
            {
                block.start / self.base.knots_per_segment()
            }
            _ => 0,
        }
    }

    /// The last segment whose motion a partial run from segment b covers: the horizon's last (b +
    /// `segment_horizon` − 1), or the segment where the start's run peaks at a cap it set itself (a cap above
    /// 1 is the start's own ratio, so a candidate that moves that peak at all may break it; the run must see
    /// it).
    fn run_to(&self, b: usize) -> usize {
        run_to(b, self.horizon, self.limit_segment, self.lengths.len())
    }

    /// Whether `block` is knots of one segment under `equal_time = "horizon"`: its candidates then change the
    /// command only within the segments its run covers.
    fn within_horizon(&self, block: &Range<usize>) -> bool {
        let k = self.base.knots_per_segment();
        self.equal_time == OracleEqualTime::Horizon
            && block.end <= self.knots()
            && block.end <= (block.start / k + 1) * k
    }

    /// The segments whose offsets a candidate of `block` moves by one amount to meet the budget: under
    /// `horizon` those its run covers, b … [`OracleProblem::run_to`]`(b)` (so time moves between them and
    /// every later command, a function of the clock, is the same), else b and every later one.
    fn moved_segments(&self, block: &Range<usize>) -> Range<usize> {
        let b = self.segment_of(block);
        if self.within_horizon(block) {
            b..self.run_to(b) + 1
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
                self.within_caps(
                    j,
                    r.metric("tau_limit_ratio_max"),
                    r.metric("qd_limit_ratio_max"),
                )
            }
            Err(_) => INFEASIBLE,
        }
    }

    /// `j`, or [`INFEASIBLE`] when it is not finite or the run's largest torque or velocity ratio broke its cap.
    fn within_caps(&self, j: f64, tau_ratio: f64, qd_ratio: f64) -> f64 {
        if j.is_finite() && tau_ratio <= self.caps.0 && qd_ratio <= self.caps.1 {
            j
        } else {
            INFEASIBLE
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

    /// Under `equal_time = "horizon"` a visit of a segment's knots changes the command only within the
    /// segments its run covers, so its candidates are judged by those alone, where their runs end before the
    /// path's last segment (else a partial run would only leave out the settle tail).
    fn partial(&self, block: &Range<usize>) -> bool {
        self.within_horizon(block)
            && partial_from(
                self.segment_of(block),
                self.horizon,
                self.limit_segment,
                self.lengths.len(),
            )
    }

    /// The objective over segments b … [`OracleProblem::run_to`]`(b)` alone (b the block's segment; their
    /// means weighted by length, as `h_mean_sigma` weighs them): the run from the checkpoint at b's start to
    /// the end of the last one's motion, infeasible as in `cost` when it fails or has broken a cap by then.
    fn partial_cost(&self, x: &[f64], block: &Range<usize>) -> f64 {
        let b = self.segment_of(block);
        let last = self.run_to(b);
        let schedule = Arc::new(self.schedule(x));
        let Some(mut runner) = self.resumed(x, b, schedule) else {
            return INFEASIBLE;
        };
        let end = self.base.motion_end(last);
        while runner.clock() < end {
            match runner.step() {
                Ok(StepStatus::Running) => {}
                Ok(StepStatus::Finished) => break,
                Err(_) => return INFEASIBLE,
            }
        }
        let samples = runner.samples();
        let largest = |f: fn(&Sample) -> f64| samples.iter().map(f).fold(0.0, f64::max);
        let alpha_min = self.case.settings.scaling.alpha_min;
        let j = (b..=last)
            .map(|k| {
                self.lengths[k] * segment_metric(samples, k, alpha_min, self.objective.metric())
            })
            .sum::<f64>();
        self.within_caps(j, largest(|s| s.tau_frac), largest(|s| s.qd_frac))
    }
}

/// [`OracleProblem::run_to`] of segment b with horizon `horizon` of `segments` segments (the last with
/// horizon 0: candidates run whole).
pub(super) fn run_to(
    b: usize,
    horizon: usize,
    limit_segment: Option<usize>,
    segments: usize,
) -> usize {
    if horizon == 0 {
        return segments - 1;
    }
    let last = b.saturating_add(horizon).min(segments) - 1;
    match limit_segment {
        Some(p) if p >= b => last.max(p),
        _ => last,
    }
}

/// The last segment in which a run's samples reach a cap above 1 (torque ratio against `caps.0`, speed ratio
/// against `caps.1`), if any: where the start that set such a cap peaks.
pub(super) fn limit_segment(samples: &[Sample], caps: (f64, f64)) -> Option<usize> {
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
pub(super) fn partial_from(
    b: usize,
    horizon: usize,
    limit_segment: Option<usize>,
    segments: usize,
) -> bool {
    horizon > 0 && run_to(b, horizon, limit_segment, segments) + 1 < segments
}
