//! The `oracle` method's run (see `crate::methods::oracle` for the problem): the reference run, the start
//! schedule, the search over whole closed-loop runs, and the best schedule rerun with every metric.

use super::case::Case;
use super::result::CaseResult;
use super::{run_driver, RunError, Runner, StepStatus};
use crate::methods::oracle::{OracleObjective, OracleParams};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::schedule::{Schedule, Timeline};
use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The objective of one schedule: one whole run (H_d searches off unless the objective needs them).
fn evaluate(model: &Model, case: &Case, schedule: Schedule, objective: OracleObjective) -> f64 {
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
            if j.is_finite() {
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

/// The search's view of the objective: every evaluation is counted and remembered (by the bits of its point),
/// and the best one is kept (the first on ties, in evaluation order).
struct Problem<'f> {
    objective: &'f (dyn Fn(&[f64]) -> f64 + Sync),
    max_evaluations: usize,
    log: Mutex<Log>,
}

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

/// The problem as the optimiser owns it (the log stays with the caller).
struct Shared<'p, 'f>(&'p Problem<'f>);

impl CostFunction for Shared<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, Error> {
        let problem = self.0;
        {
            let log = problem.log.lock().expect("log");
            if let Some(j) = log.seen.get(&bits(x)) {
                return Ok(*j);
            }
            if log.history.len() >= problem.max_evaluations {
                return Err(BudgetSpent.into());
            }
        }
        let j = (problem.objective)(x);
        problem.log.lock().expect("log").record(x, j);
        Ok(j)
    }
}

/// Minimise `objective` from `start` with at most `max_evaluations` evaluations: Nelder–Mead (`argmin`) from the
/// axis simplex {start, start + step·e_i} (a step goes down instead where start_i + step > `upper`), whose n + 1
/// points are evaluated first, in parallel over rayon and recorded in vertex order; the best point seen is
/// returned, so never one worse than the start. Deterministic for any thread count.
pub fn minimise(
    objective: &(dyn Fn(&[f64]) -> f64 + Sync),
    start: &[f64],
    step: f64,
    upper: f64,
    max_evaluations: usize,
) -> SearchOutcome {
    let problem = Problem {
        objective,
        max_evaluations,
        log: Mutex::new(Log::default()),
    };
    let mut simplex = vec![start.to_vec()];
    for i in 0..start.len() {
        let mut p = start.to_vec();
        p[i] += if p[i] + step <= upper { step } else { -step };
        simplex.push(p);
    }
    let first = simplex.len().min(max_evaluations.max(1));
    let values: Vec<f64> = simplex[..first].par_iter().map(|p| objective(p)).collect();
    {
        let mut log = problem.log.lock().expect("log");
        for (p, j) in simplex.iter().zip(values) {
            log.record(p, j);
        }
    }
    if first == simplex.len() && first < max_evaluations {
        // the budget error and a collapsed simplex both end the search; the log has its outcome
        if let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-12) {
            let _ = Executor::new(Shared(&problem), solver)
                .configure(|s| s.max_iters(max_evaluations as u64))
                .run();
        }
    }
    let log = problem.log.into_inner().expect("log");
    let start_value = log.seen.get(&bits(start)).copied().unwrap_or(f64::NAN);
    let (best_value, best) = log.best.unwrap_or((start_value, start.to_vec()));
    SearchOutcome {
        best,
        best_value,
        start_value,
        history: log.history,
    }
}

/// Run the oracle of `case`: `reference` gives the budget (unless `params.budget`) and the start.
pub fn run_oracle(
    model: &Model,
    case: &Case,
    reference: &Driver,
    params: &OracleParams,
) -> Result<CaseResult, RunError> {
    let st = &case.settings;
    let path = super::setup::build_path(st, model);
    let base = Schedule::constant(
        &Timeline::of(&path),
        params.knots_per_segment,
        1.0,
        st.scaling.alpha_min,
    );
    let reference_run = run_driver(model, case, reference, None)?;
    let budget = params
        .budget
        .unwrap_or(reference_run.metrics["cycle_time"] * (1.0 + params.budget_pct / 100.0));
    let (shortest, longest) = base.cycle_time_range();
    if !(budget >= shortest && budget <= longest) {
        return Err(RunError::Setup {
            key: "baselines.oracle.budget",
            message: format!(
                "{budget} s: allowed: a cycle time a schedule can reach, [{shortest}, {longest}] s \
                 (nominal … all at α_min)"
            ),
        });
    }
    let realized: Vec<(f64, f64)> = reference_run
        .samples
        .iter()
        .map(|s| (s.clock, s.alpha))
        .collect();
    let start = base.project(&realized).u;
    let objective = |raw: &[f64]| match base.equal_time(raw, budget) {
        Some(u) => evaluate(model, case, base.with_values(&u), params.objective),
        None => f64::MAX,
    };
    let top = 1.0 / st.scaling.alpha_min;
    let found = minimise(
        &objective,
        &start,
        params.initial_step,
        top,
        params.max_evaluations,
    );
    let schedule = base
        .equal_time(&found.best, budget)
        .map(|u| base.with_values(&u))
        .ok_or_else(|| RunError::Setup {
            key: "baselines.oracle",
            message: "no schedule meets the budget".into(),
        })?;
    let knots = schedule.u.clone();
    let mut result = run_driver(model, case, &Driver::Schedule(Arc::new(schedule)), None)?;
    let m = &mut result.metrics;
    m.insert("oracle_evaluations".into(), found.history.len() as f64);
    m.insert("oracle_objective_start".into(), found.start_value);
    m.insert("oracle_objective_best".into(), found.best_value);
    m.insert("oracle_budget".into(), budget);
    m.insert(
        "oracle_reference_objective".into(),
        reference_run.metric(params.objective.metric()),
    );
    result.oracle = Some(OracleRecord {
        knots_u: knots,
        knot_times: base.knot_times(),
        history: found.history,
    });
    Ok(result)
}

/// What an oracle case found besides its metrics: the best knots and the search's convergence.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OracleRecord {
    /// u = 1/α at the knots of the best schedule
    pub knots_u: Vec<f64>,
    /// their clock times \[s\]
    pub knot_times: Vec<f64>,
    /// best objective after each evaluation
    pub history: Vec<f64>,
}
