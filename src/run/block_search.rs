//! Block-coordinate Nelder–Mead (`argmin`) with an evaluation log: the oracle's optimiser, generic over the
//! objective ([`BlockObjective`]) so that it is tested on closed forms.

use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Mutex;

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
    /// whole rounds over the blocks: rounds in which every visit had its full budget
    pub rounds: usize,
}

/// The evaluations of a search: every one is counted and remembered (by the bits of its whole point), and the
/// best one is kept (the first on ties, in evaluation order).
#[derive(Default)]
struct Log {
    seen: HashMap<Vec<u64>, f64>,
    /// every evaluated point and its objective (None: a partial run's, not comparable), in evaluation order
    evaluated: Vec<(Vec<f64>, Option<f64>)>,
    history: Vec<f64>,
    best: Option<(f64, Vec<f64>)>,
}

impl Log {
    fn record(&mut self, x: &[f64], j: f64) {
        self.seen.insert(bits(x), j);
        self.evaluated.push((x.to_vec(), Some(j)));
        if self.best.as_ref().is_none_or(|(b, _)| j < *b) {
            self.best = Some((j, x.to_vec()));
        }
        let best = self.best.as_ref().map(|b| b.0).unwrap_or(j);
        self.history.push(best);
    }

    /// Count a partial run of `x`: an evaluation that leaves the best and the points seen as they are.
    fn record_partial(&mut self, x: &[f64]) {
        self.evaluated.push((x.to_vec(), None));
        let best = self.best.as_ref().map_or(f64::NAN, |b| b.0);
        self.history.push(best);
    }

    /// Append the evaluations of `other` (a visit's own log), in its order.
    fn absorb(&mut self, other: Log) {
        for (x, j) in other.evaluated {
            match j {
                Some(j) => self.record(&x, j),
                None => self.record_partial(&x),
            }
        }
    }
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The search ran out of its evaluation budget (ends the optimiser; the best point seen is kept).
#[derive(Debug, thiserror::Error)]
#[error("evaluation budget spent")]
struct BudgetSpent;

/// The objective of a candidate that has no feasible point or whose evaluation failed.
pub const INFEASIBLE: f64 = f64::MAX;

/// Whether objective `j` is a value, not [`INFEASIBLE`] (or NaN).
pub fn feasible(j: f64) -> bool {
    j.is_finite() && j < INFEASIBLE
}

/// What a block search minimises: the objective of a whole point and the map that completes a candidate to a
/// feasible whole point, both told the block the candidate's visit changes.
pub trait BlockObjective: Sync {
    /// The feasible whole point of `x`, whose coordinates in `block` the search has just set (None: there is
    /// none; the candidate costs [`INFEASIBLE`]). The default keeps `x`.
    fn complete(&self, x: &[f64], block: &Range<usize>) -> Option<Vec<f64>> {
        let _ = block;
        Some(x.to_vec())
    }
    /// J(x) of a completed point of a visit of `block`.
    fn cost(&self, x: &[f64], block: &Range<usize>) -> f64;
    /// Whether a visit of `block` judges its candidates by [`BlockObjective::partial_cost`] instead (and runs
    /// only its best one by `cost`). The default: no.
    fn partial(&self, block: &Range<usize>) -> bool {
        let _ = block;
        false
    }
    /// A surrogate of J for the candidates of one visit of `block` (comparable among them only, since it
    /// leaves out what they share). The default is `cost`.
    fn partial_cost(&self, x: &[f64], block: &Range<usize>) -> f64 {
        self.cost(x, block)
    }
}

/// A plain function of the whole point as a [`BlockObjective`].
struct Plain<'a>(&'a (dyn Fn(&[f64]) -> f64 + Sync));

impl BlockObjective for Plain<'_> {
    fn cost(&self, x: &[f64], _: &Range<usize>) -> f64 {
        (self.0)(x)
    }
}

/// One block's view of the objective as the optimiser owns it: the block's coordinates are the optimiser's
/// point, the others stay at `base` (up to what the completion moves); points in `known` (the search's before
/// the visit) are looked up, new evaluations go into the visit's own log, up to `end` of them.
struct BlockProblem<'a> {
    objective: &'a dyn BlockObjective,
    base: &'a [f64],
    block: Range<usize>,
    end: usize,
    known: &'a HashMap<Vec<u64>, f64>,
    log: &'a Mutex<Log>,
    /// candidates are judged by `partial_cost` (then `known` is empty: the search's values are whole runs')
    partial: bool,
}

impl BlockProblem<'_> {
    /// The candidate of block coordinates `y`: the key it is logged under (its completed point, or the raw
    /// point when it has none) and whether it has one.
    fn candidate(&self, y: &[f64]) -> (Vec<f64>, bool) {
        let mut x = self.base.to_vec();
        x[self.block.clone()].copy_from_slice(y);
        match self.objective.complete(&x, &self.block) {
            Some(c) => (c, true),
            None => (x, false),
        }
    }

    fn evaluate(&self, x: &[f64], feasible: bool) -> f64 {
        match (feasible, self.partial) {
            (false, _) => INFEASIBLE,
            (true, false) => self.objective.cost(x, &self.block),
            (true, true) => self.objective.partial_cost(x, &self.block),
        }
    }
}

impl CostFunction for BlockProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, y: &Self::Param) -> Result<f64, Error> {
        let (x, feasible) = self.candidate(y);
        {
            let log = self.log.lock().expect("log");
            let key = bits(&x);
            if let Some(j) = self.known.get(&key).or_else(|| log.seen.get(&key)) {
                return Ok(*j);
            }
            if log.history.len() >= self.end {
                return Err(BudgetSpent.into());
            }
        }
        let j = self.evaluate(&x, feasible);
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
    /// consecutive blocks visited side by side from the same point (1: one after the other); their best block
    /// coordinates are then merged into one point, which is evaluated once (a Jacobi step over the group)
    pub side_by_side: usize,
}

impl Blocks {
    /// Most evaluations one whole round over the blocks can spend: every visit's budget plus one merge for
    /// each group of more than one block.
    pub fn round_evaluations(&self) -> usize {
        let group = self.side_by_side.max(1);
        let merges = self.ranges.chunks(group).filter(|g| g.len() > 1).count();
        self.ranges.len() * self.evaluations_per_visit + merges
    }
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
        side_by_side: 1,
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
    search_blocks(
        &Plain(objective),
        start,
        blocks,
        step,
        upper,
        max_evaluations,
    )
}

/// [`minimise_in_blocks`] of a [`BlockObjective`]: each candidate is completed before it is evaluated and
/// logged (`start` must be feasible as it is). With `side_by_side` > 1 the blocks go in groups of that many
/// consecutive ones: the group's visits start from the same point and run in parallel, each with its own log
/// (appended in block order), and the block coordinates of every visit that improved are merged (set in block
/// order, each completed by its block) into one point, evaluated once. A visit of a block for which
/// [`BlockObjective::partial`] holds runs its Nelder–Mead on `partial_cost` (its own evaluations, none looked up)
/// with up to three evaluations of its budget kept for the whole `cost` of its best candidates, the only values
/// of the visit the search compares and keeps (the start's whole value is then evaluated first).
pub fn search_blocks(
    objective: &dyn BlockObjective,
    start: &[f64],
    blocks: &Blocks,
    step: f64,
    upper: f64,
    max_evaluations: usize,
) -> SearchOutcome {
    let mut log = Log::default();
    let mut x = start.to_vec();
    let mut rounds = 0;
    if max_evaluations > 0 && blocks.ranges.iter().any(|b| objective.partial(b)) {
        // a partial visit's best is judged against the whole run of the point it started from
        log.record(start, objective.cost(start, &blocks.ranges[0]));
    }
    'rounds: loop {
        let round_start = log.history.len();
        let mut whole = true;
        for group in blocks.ranges.chunks(blocks.side_by_side.max(1)) {
            let spent = log.history.len();
            if spent >= max_evaluations {
                break 'rounds;
            }
            // each visit's budget in block order (a group's merge is evaluated if any is left)
            let mut left = max_evaluations - spent;
            let budgets: Vec<usize> = group
                .iter()
                .map(|_| {
                    let b = blocks.evaluations_per_visit.min(left);
                    left -= b;
                    b
                })
                .collect();
            whole &= budgets.iter().all(|&b| b == blocks.evaluations_per_visit);
            let before = log.best.as_ref().map_or(f64::INFINITY, |b| b.0);
            // the case's cancellation flag goes with each visit to the thread that runs it
            let flag = super::cancel::current();
            let visits: Vec<Log> = group
                .par_iter()
                .zip(&budgets)
                .map(|(block, &end)| {
                    super::cancel::with_flag(flag.clone(), || {
                        visit(objective, &x, block.clone(), step, upper, end, &log.seen)
                    })
                })
                .collect();
            let improved: Vec<(&Range<usize>, Vec<f64>)> = group
                .iter()
                .zip(&visits)
                .filter_map(|(block, v)| {
                    v.best
                        .as_ref()
                        .filter(|b| b.0 < before)
                        .map(|b| (block, b.1.clone()))
                })
                .collect();
            for v in visits {
                log.absorb(v);
            }
            if group.len() > 1 && improved.len() > 1 && log.history.len() < max_evaluations {
                let mut merged = Some(x.clone());
                for (block, best) in &improved {
                    merged = merged.and_then(|mut m| {
                        m[(*block).clone()].copy_from_slice(&best[(*block).clone()]);
                        objective.complete(&m, block)
                    });
                }
                if let Some(m) = merged.filter(|m| !log.seen.contains_key(&bits(m))) {
                    let j = objective.cost(&m, improved[0].0);
                    log.record(&m, j);
                }
            }
            if let Some((_, best)) = &log.best {
                x.clone_from(best);
            }
            if let Some((window, fraction)) = blocks.plateau {
                let h = &log.history;
                if window > 0 && h.len() > window {
                    let (first, then, now) = (h[0], h[h.len() - 1 - window], h[h.len() - 1]);
                    if then - now <= fraction * (first - now) {
                        break 'rounds;
                    }
                }
            }
        }
        rounds += usize::from(whole);
        if log.history.len() == round_start {
            break;
        }
    }
    let start_value = log.seen.get(&bits(start)).copied().unwrap_or(f64::NAN);
    let (best_value, best) = log.best.unwrap_or((start_value, start.to_vec()));
    SearchOutcome {
        best,
        best_value,
        start_value,
        history: log.history,
        rounds,
    }
}

/// One visit of `block` from `x` with at most `end` new evaluations (points in `known` are looked up): the
/// axis simplex's points not seen yet evaluated in parallel (as many as the budget leaves, recorded in vertex
/// order), then Nelder–Mead until the budget or its tolerance. Returns the visit's own log.
fn visit(
    objective: &dyn BlockObjective,
    x: &[f64],
    block: Range<usize>,
    step: f64,
    upper: f64,
    end: usize,
    known: &HashMap<Vec<u64>, f64>,
) -> Log {
    let log = Mutex::new(Log::default());
    let partial = objective.partial(&block);
    // a partial visit keeps up to `WHOLE_TRIES` evaluations (half its budget at most) for whole runs of its
    // best candidates
    let (known_whole, none) = (known, HashMap::new());
    let tries = if partial { WHOLE_TRIES.min(end / 2) } else { 0 };
    let (known, end) = if partial {
        (&none, end - tries)
    } else {
        (known_whole, end)
    };
    let problem = BlockProblem {
        objective,
        base: x,
        block: block.clone(),
        end,
        known,
        log: &log,
        partial,
    };
    let y0 = x[block.clone()].to_vec();
    let mut simplex = vec![y0.clone()];
    for i in 0..y0.len() {
        let mut p = y0.clone();
        p[i] += if p[i] + step <= upper { step } else { -step };
        simplex.push(p);
    }
    let candidates: Vec<(Vec<f64>, bool)> = simplex.iter().map(|p| problem.candidate(p)).collect();
    let seen = |l: &Log, c: &[f64]| {
        let key = bits(c);
        known.contains_key(&key) || l.seen.contains_key(&key)
    };
    let fresh: Vec<&(Vec<f64>, bool)> = {
        let l = log.lock().expect("log");
        let mut fresh: Vec<&(Vec<f64>, bool)> = Vec::new();
        for c in &candidates {
            if !seen(&l, &c.0) && !fresh.iter().any(|f| f.0 == c.0) {
                fresh.push(c);
            }
        }
        fresh.truncate(end.saturating_sub(l.history.len()));
        fresh
    };
    // the case's cancellation flag goes with the evaluations to the threads that run them
    let flag = super::cancel::current();
    let values: Vec<f64> = fresh
        .par_iter()
        .map(|(w, feasible)| {
            super::cancel::with_flag(flag.clone(), || problem.evaluate(w, *feasible))
        })
        .collect();
    let complete = {
        let mut l = log.lock().expect("log");
        for ((w, _), j) in fresh.iter().zip(values) {
            l.record(w, j);
        }
        candidates.iter().all(|c| seen(&l, &c.0)) && l.history.len() < end
    };
    if complete {
        // the budget error and a collapsed simplex both end the search; the log has its outcome. Points seen
        // before are looked up without spending the budget, so the iterations are capped too: a few per new
        // evaluation the visit may spend
        let spent = log.lock().expect("log").history.len();
        let iterations = 4 * (end.saturating_sub(spent) + candidates.len());
        if let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-12) {
            let _ = Executor::new(problem, solver)
                .configure(|s| s.max_iters(iterations as u64))
                .run();
        }
    }
    let log = log.into_inner().expect("log");
    if partial {
        whole_of_best(objective, &block, log, &candidates[0].0, known_whole, tries)
    } else {
        log
    }
}

/// Most whole runs a partial visit spends on its best candidates.
const WHOLE_TRIES: usize = 3;

/// The log a partial visit returns: each of its evaluations counted as a partial run, then whole runs of its
/// best candidates (partial value below the visit's start `base`, in the order of that value, points the
/// search has seen skipped), at most `tries` of them, until one beats the start's whole value. A candidate can
/// be better over the horizon and still infeasible in whole, when the run's largest torque or velocity ratio
/// lies after the horizon and its cap is the start's own ratio: the next candidate is then tried.
fn whole_of_best(
    objective: &dyn BlockObjective,
    block: &Range<usize>,
    partial: Log,
    base: &[f64],
    known: &HashMap<Vec<u64>, f64>,
    tries: usize,
) -> Log {
    let mut out = Log::default();
    for (x, _) in &partial.evaluated {
        out.record_partial(x);
    }
    let base_key = bits(base);
    let Some(&base_partial) = partial.seen.get(&base_key) else {
        return out;
    };
    let base_whole = known.get(&base_key).copied().unwrap_or(f64::INFINITY);
    // a visit evaluates each point once, so its log has no repeats
    let mut better: Vec<(f64, &Vec<f64>)> = partial
        .evaluated
        .iter()
        .filter_map(|(x, j)| j.map(|j| (j, x)))
        .filter(|(j, x)| feasible(*j) && *j < base_partial && !known.contains_key(&bits(x)))
        .collect();
    // stable: equal partial values keep their evaluation order
    better.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, x) in better.into_iter().take(tries) {
        let whole = objective.cost(x, block);
        out.record(x, whole);
        if whole < base_whole {
            break;
        }
    }
    out
}
