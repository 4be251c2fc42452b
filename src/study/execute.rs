//! Running a study's cases: in parallel over rayon (sequential inside a case; results in case order, so any
//! thread count gives the same output), through a cache of finished cases, with the refinement rounds of the
//! sweeps that ask for them.

use super::{expand, progress, records, Error, LoadedExperiment};
use crate::methods::table::{Driver, MethodTable};
use crate::run::case::Case;
use crate::run::CaseResult;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// Run every case of every experiment (parallel over cases, deterministic order).
pub fn run_cases(loaded: &[LoadedExperiment], progress: bool) -> Result<Vec<CaseResult>, Error> {
    run_cases_cached(loaded, progress, None, true)
}

/// [`run_cases`] with a cache directory: a case whose record (keyed by [`records::cache_key`]) is there is
/// read instead of simulated, and every simulated case is stored as soon as it finishes. With `refine`, the
/// sweeps that ask for it get their refinement points after the declared cases ran (a whole run only: a
/// selection of cases cannot see whole fronts).
pub fn run_cases_cached(
    loaded: &[LoadedExperiment],
    progress: bool,
    cache: Option<&Path>,
    refine: bool,
) -> Result<Vec<CaseResult>, Error> {
    run_cases_cancellable(loaded, progress, cache, refine, None, false)
}

/// [`run_cases_cached`] that another thread can stop by setting `cancel`: cases not started by then are not run,
/// cases running stop at their next control step, and the study ends with [`Error::Cancelled`]. With
/// `drop_joint_traces` each result keeps no joint trace, and a sweep point no samples either (its metrics are
/// kept; the report of a study written without traces reads samples only of the runs at the file's parameters,
/// so claim 5 is checked on those): a sweep-heavy study then holds about a third of the memory.
pub fn run_cases_cancellable(
    loaded: &[LoadedExperiment],
    progress: bool,
    cache: Option<&Path>,
    refine: bool,
    cancel: Option<&std::sync::Arc<std::sync::atomic::AtomicBool>>,
    drop_joint_traces: bool,
) -> Result<Vec<CaseResult>, Error> {
    // the first file's methods: a study's files are loaded with one table
    let table = loaded.first().map(|l| l.table.clone()).unwrap_or_default();
    let jobs: Vec<(&LoadedExperiment, &Case)> = loaded
        .iter()
        .flat_map(|l| l.cases.iter().map(move |c| (l, c)))
        .collect();
    let bar = progress::Progress::new(jobs.len(), progress);
    // Two rounds: every other case first, then the matched constants, which reuse the cycle time of their
    // reference case when it ran in the first round (the same number a rerun would give: runs are
    // deterministic). Longest jobs first within a round, one job per task; results are put back in case order,
    // so the output does not depend on the schedule.
    let matched = |i: &usize| matches!(jobs[*i].1.driver, Driver::Matched { .. });
    let mut first: Vec<usize> = (0..jobs.len()).filter(|i| !matched(i)).collect();
    first.sort_by(|&a, &b| {
        let cost = |i: usize| jobs[i].1.expected_cost();
        cost(b).total_cmp(&cost(a)).then(a.cmp(&b))
    });
    let shared = Shared {
        cache,
        table: &table,
        bar: &bar,
        cancel,
        drop_joint_traces,
    };
    let run_one_round =
        |jobs: &[Job], order: &[usize], done: &[(usize, Result<CaseResult, Error>)]| {
            run_round(jobs, order, done, &shared)
        };
    let mut indexed = run_one_round(&jobs, &first, &[]);
    let second: Vec<usize> = (0..jobs.len()).filter(matched).collect();
    indexed.extend(run_one_round(&jobs, &second, &indexed));
    indexed.sort_by_key(|(i, _)| *i);
    let results: Vec<Result<CaseResult, Error>> = indexed.into_iter().map(|(_, r)| r).collect();
    let mut results: Vec<CaseResult> = results.into_iter().collect::<Result<_, _>>()?;
    if refine {
        let mut cases: Vec<(usize, &Case)> = loaded
            .iter()
            .enumerate()
            .flat_map(|(li, l)| l.cases.iter().map(move |c| (li, c)))
            .collect();
        let rounds = loaded
            .iter()
            .filter(|l| l.base.sweeps.iter().any(|s| s.refine))
            .map(|l| l.base.refine.rounds)
            .max()
            .unwrap_or(0);
        let mut added: Vec<Vec<(usize, Case)>> = Vec::new();
        for round in 0..rounds {
            let new = refinement_points(loaded, &cases, &results, round, &table)?;
            if new.is_empty() {
                break;
            }
            bar.inc_length(new.len() as u64);
            let round_jobs: Vec<Job> = new.iter().map(|(li, c)| (&loaded[*li], c)).collect();
            let mut order: Vec<usize> = (0..round_jobs.len()).collect();
            order.sort_by(|&a, &b| {
                let cost = |i: usize| round_jobs[i].1.expected_cost();
                cost(b).total_cmp(&cost(a)).then(a.cmp(&b))
            });
            let mut out = run_one_round(&round_jobs, &order, &[]);
            out.sort_by_key(|(i, _)| *i);
            for (_, r) in out {
                results.push(r?);
            }
            added.push(new);
            // the cases of this round are templates of the next one
            cases = loaded
                .iter()
                .enumerate()
                .flat_map(|(li, l)| l.cases.iter().map(move |c| (li, c)))
                .chain(added.iter().flatten().map(|(li, c)| (*li, c)))
                .collect();
        }
    }
    bar.finish();
    Ok(results)
}

/// Rounds a refinement value to three significant digits (readable, deterministic case ids).
fn three_digits(v: f64) -> f64 {
    format!("{v:.2e}").parse().unwrap_or(v)
}

/// The refinement points of one round: for every sweep with `refine = true` (and rounds of its file's `[refine]`
/// left), per variant and scenario, a point between each two neighbouring values whose cycle times differ by
/// more than `max_gap`.
/// `cases[i]` is the case of `results[i]` with the index of its experiment.
fn refinement_points(
    loaded: &[LoadedExperiment],
    cases: &[(usize, &Case)],
    results: &[CaseResult],
    round: usize,
    table: &MethodTable,
) -> Result<Vec<(usize, Case)>, Error> {
    type Group<'a> = BTreeMap<(Option<String>, Option<usize>), Vec<(f64, f64, &'a Case)>>;
    let mut new = Vec::new();
    for (li, l) in loaded.iter().enumerate() {
        let r = l.base.refine;
        for sweep in l.base.sweeps.iter().filter(|s| s.refine) {
            let Some(axis) = sweep.axes.keys().next() else {
                continue;
            };
            if round >= r.rounds {
                continue;
            }
            let mut groups: Group = BTreeMap::new();
            for ((i, case), result) in cases.iter().zip(results) {
                if *i != li || case.key.method != sweep.method {
                    continue;
                }
                let value = match case.key.sweep.as_slice() {
                    [] => super::dotted::get_dotted(&case.source, axis),
                    [(a, v)] if a == axis => Some(*v),
                    _ => None,
                };
                let t = result.metric("cycle_time");
                if let Some(v) = value.filter(|_| t.is_finite()) {
                    groups
                        .entry((case.key.variant.clone(), case.key.scenario))
                        .or_default()
                        .push((v, t, case));
                }
            }
            for points in groups.values_mut() {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                points.dedup_by(|a, b| a.0 == b.0);
                for w in points.windows(2) {
                    let ((a, ta, template), (b, tb, _)) = (w[0], w[1]);
                    if (tb - ta).abs() <= r.max_gap {
                        continue;
                    }
                    let mid = if a > 0.0 && b > 0.0 {
                        (a * b).sqrt()
                    } else {
                        0.5 * (a + b)
                    };
                    let v = three_digits(mid);
                    if v <= a || v >= b {
                        continue;
                    }
                    let c = expand::refined_point(&l.path, &l.model, table, template, axis, v)?;
                    new.push((li, c));
                }
            }
        }
    }
    Ok(new)
}

type Job<'a> = (&'a LoadedExperiment, &'a Case);

/// What every job of a run shares.
struct Shared<'a> {
    cache: Option<&'a Path>,
    table: &'a MethodTable,
    bar: &'a progress::Progress,
    cancel: Option<&'a std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// drop each result's joint trace, and a sweep point's samples, as soon as it is stored (bounds the memory
    /// of a large study)
    drop_joint_traces: bool,
}

/// Run the jobs `order` (indices into `jobs`) in parallel; a matched constant looks for its reference among
/// `done`.
fn run_round(
    jobs: &[Job],
    order: &[usize],
    done: &[(usize, Result<CaseResult, Error>)],
    shared: &Shared,
) -> Vec<(usize, Result<CaseResult, Error>)> {
    let Shared {
        cache,
        table,
        bar,
        cancel,
        drop_joint_traces,
    } = *shared;
    order
        .par_iter()
        .with_max_len(1)
        .map(|&i| {
            if cancel.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
                return (i, Err(Error::Cancelled));
            }
            let (l, case) = jobs[i];
            let reference_cycle_time = done.iter().find_map(|(j, r)| match r {
                Ok(r) if case.matched_reference_of(jobs[*j].1) => {
                    r.metrics.get("cycle_time").copied()
                }
                _ => None,
            });
            let key = cache.map(|_| records::cache_key(case));
            let cached = match (cache, &key) {
                (Some(dir), Some(k)) => records::read(dir, k, table, !drop_joint_traces)
                    .ok()
                    .flatten(),
                _ => None,
            };
            let flag = cancel.cloned();
            let run = || {
                let started = std::time::Instant::now();
                crate::run::cancel::with_flag(flag, || {
                    crate::run::run_given_reference(&l.model, case, reference_cycle_time)
                })
                .map(|mut r| {
                    r.wall_seconds = started.elapsed().as_secs_f64();
                    r
                })
            };
            let r = match cached {
                // a whole record serving a run without traces: dropped as a fresh result is
                Some(mut r) => {
                    if drop_joint_traces {
                        trim(&mut r);
                    }
                    Ok(r)
                }
                None => match run() {
                    Err(crate::run::RunError::Cancelled { .. }) => {
                        bar.inc();
                        return (i, Err(Error::Cancelled));
                    }
                    other => other,
                }
                .map_err(|e| {
                    let partial = match &e {
                        crate::run::RunError::Numeric { partial_trace, .. } => {
                            partial_trace.clone()
                        }
                        _ => None,
                    };
                    (e.to_string(), partial)
                })
                .and_then(|mut r| {
                    // a run without traces drops them before storing: the cache holds what it keeps
                    if drop_joint_traces {
                        trim(&mut r);
                    }
                    if let (Some(dir), Some(k)) = (cache, &key) {
                        records::write(dir, k, &r, drop_joint_traces).map_err(|e| (e, None))?;
                    }
                    Ok(r)
                })
                .map_err(|(message, partial_trace)| Error::Case {
                    case: case.id(),
                    file: l.path.clone(),
                    message,
                    partial_trace,
                }),
            };
            bar.inc();
            (i, r)
        })
        .collect()
}

/// What a run without traces keeps of a result: no joint trace, and a sweep point no samples (its metrics are
/// computed already).
fn trim(r: &mut CaseResult) {
    r.joint_trace = Vec::new();
    if !r.key.sweep.is_empty() {
        r.samples = Vec::new();
    }
}
