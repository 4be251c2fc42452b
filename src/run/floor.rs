//! The `floor` case (`crate::methods::floor`): the run at α ≡ α_min, and the manifold floor of the path.

use super::{run_driver, Case, CaseResult, RunError};
use crate::control::criteria::{criterion_by_name, Criterion};
use crate::control::hd_search::{
    within_limits, HdSearch, HdSettings, HdStatus, PoseTarget, TaskProjection,
    CONVERGED_TASK_ERROR, LIMIT_MARGIN,
};
use crate::control::path::Path;
use crate::control::TaskTerms;
use crate::methods::floor::{FloorParams, JointLimitRule};
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::DVector;
use rayon::prelude::*;

/// Descent iterations one search of the floor may spend (a converged minimum, not a control step's budget).
const FLOOR_ITERATIONS: usize = 2000;

/// Minimisers closer than this in every joint are one for the continuation [rad or m].
const DISTINCT: f64 = 1e-3;

/// Run the floor case: the closed loop at α ≡ `alpha_min`, with the manifold floor added to its metrics.
pub fn run_floor(
    model: &Model,
    case: &Case,
    alpha_min: f64,
    params: &FloorParams,
) -> Result<CaseResult, RunError> {
    let mut result = run_driver(
        model,
        case,
        &crate::methods::constant::driver(alpha_min),
        None,
    )?;
    let floor = manifold_floor(model, case, params);
    let track = super::min_time::hd_track_time(model, case, super::min_time::TRACK_INTERVALS)?;
    let m = &mut result.metrics;
    m.insert("floor_h_mean_sigma".into(), floor.value);
    m.insert(
        "floor_start_sensitivity".into(),
        floor.half_starts - floor.value,
    );
    m.insert("floor_failed_searches".into(), floor.failed as f64);
    m.insert("floor_searches".into(), floor.searches as f64);
    m.insert("floor_unreached_starts".into(), floor.unreached as f64);
    m.insert(
        "floor_unconverged_searches".into(),
        floor.unconverged as f64,
    );
    for (k, v) in floor.per_segment.iter().enumerate() {
        m.insert(format!("floor_h_mean_sigma@seg{}", k + 1), *v);
    }
    m.insert("min_cycle_time_hd_track".into(), track.cycle_time);
    m.insert("min_cycle_time_grid_effect".into(), track.grid_effect);
    m.insert("hd_track_unconverged".into(), track.unconverged as f64);
    Ok(result)
}

/// The manifold floor of a path (see `crate::methods::floor`).
#[derive(Clone, Debug, PartialEq)]
pub struct ManifoldFloor {
    /// J_floor over the whole path, weighted by segment length [units of H]
    pub value: f64,
    /// the same from the first half of the fresh starts alone (≥ `value`)
    pub half_starts: f64,
    /// per segment, ∫₀¹ min H dσ
    pub per_segment: Vec<f64>,
    /// per segment, min H at each of its poses σ_j = j / `samples_per_segment` (∞ where no search converged)
    pub per_pose: Vec<Vec<f64>>,
    /// starts tried, starts inverse kinematics could not bring onto their pose (not used), descents that spent
    /// their iterations (their end point is used: it lies on the manifold), descents that failed numerically
    /// (not used)
    pub searches: usize,
    pub unreached: usize,
    pub unconverged: usize,
    pub failed: usize,
}

/// One segment's floor and its bookkeeping.
struct Tally {
    /// min H at each pose, and the same from the first half of the fresh starts alone
    at_poses: Vec<f64>,
    at_poses_half: Vec<f64>,
    /// as in [`ManifoldFloor`]
    searches: usize,
    unreached: usize,
    unconverged: usize,
    failed: usize,
}

/// One segment's floor.
fn segment_floor(
    model: &Model,
    case: &Case,
    crit: &dyn Criterion,
    path: &Path,
    k: usize,
    seeds: &[DVector<f64>],
    params: &FloorParams,
) -> Tally {
    let st = &case.settings;
    let seg = &path.segments[k];
    let u = seg.direction();
    let mut terms = TaskTerms::new(model, st.frame, st.task);
    let settings = HdSettings {
        max_iter: FLOOR_ITERATIONS,
        ..st.search
    };
    let mut search = HdSearch::new(model, &terms, settings);
    let half = seeds.len() / 2;
    let n = params.samples_per_segment;
    let (mut searches, mut unreached, mut unconverged, mut failed) = (0, 0, 0, 0);
    let mut previous: Vec<DVector<f64>> = Vec::new();
    let mut best = Vec::with_capacity(n + 1);
    let mut best_half = Vec::with_capacity(n + 1);
    for j in 0..=n {
        let sigma = j as f64 / n as f64;
        let pose = Se3::new(path.rotation, seg.start + (seg.end - seg.start) * sigma);
        let (mut low, mut low_half) = (f64::INFINITY, f64::INFINITY);
        let mut found = Vec::new();
        let starts = seeds.iter().enumerate().map(|(i, q)| (Some(i), q));
        let carried = previous.iter().map(|q| (None, q));
        for (fresh, seed) in starts.chain(carried) {
            searches += 1;
            let Some(q0) = onto_pose(model, &mut terms, seed, &pose) else {
                unreached += 1;
                continue;
            };
            search.reset();
            let r = search.find(model, crit, &q0, &pose, &u);
            let h = r.value;
            match r.status {
                HdStatus::Failed => {
                    failed += 1;
                    continue;
                }
                HdStatus::MaxIterations => unconverged += 1,
                HdStatus::Converged => {}
            }
            // carry each distinct minimiser once: most starts fall into the same few valleys
            let q = search.minimiser();
            let near = |p: &DVector<f64>| {
                p.iter()
                    .zip(q.iter())
                    .all(|(a, b)| (a - b).abs() < DISTINCT)
            };
            if !found.iter().any(near) {
                found.push(q.clone());
            }
            low = low.min(h);
            if fresh.is_some_and(|i| i < half) {
                low_half = low_half.min(h);
            }
        }
        best.push(low);
        best_half.push(low_half);
        previous = found;
    }
    Tally {
        at_poses: best,
        at_poses_half: best_half,
        searches,
        unreached,
        unconverged,
        failed,
    }
}

/// ∫₀¹ v dσ by the trapezoid over equally spaced samples σ_j = j / (len − 1).
fn trapezoid(v: &[f64]) -> f64 {
    v.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() / (v.len() - 1) as f64
}

/// Newton steps of [`onto_pose`] at most.
const IK_STEPS: usize = 400;

/// Inverse kinematics from any seed onto `pose` inside the joint limits: the shared projection step
/// (`project_to_task`, ≤ 0.2 of error a step), each step followed by clamping q into the limits shrunk by the
/// searches' margin, so a seed far from the pose is pulled along the limits instead of leaving them. None when
/// it does not converge.
fn onto_pose(
    model: &Model,
    terms: &mut TaskTerms,
    seed: &DVector<f64>,
    pose: &Se3,
) -> Option<DVector<f64>> {
    let mut q = seed.clone();
    let mut target = PoseTarget::new(terms, pose);
    for _ in 0..IK_STEPS {
        let e = target.error(model, &q).ok()?;
        if e < CONVERGED_TASK_ERROR {
            return within_limits(model, &q).then_some(q);
        }
        target.correct(&mut q, (0.2 / e).min(1.0)).ok()?;
        for i in 0..model.nv {
            let (lo, hi) = (model.lower_limits[i], model.upper_limits[i]);
            if lo.is_finite() && hi.is_finite() {
                q[i] = q[i].clamp(lo + LIMIT_MARGIN, hi - LIMIT_MARGIN);
            }
        }
    }
    None
}

/// `starts` configurations uniform in the joint limits (shrunk by the searches' margin; ±π where a joint has
/// none), seeded by `seed`.
fn seed_configurations(model: &Model, starts: usize, seed: u64) -> Vec<DVector<f64>> {
    (0..starts)
        .map(|s| {
            let mut u = super::oracle::uniform_stream(seed, s);
            DVector::from_fn(model.nv, |i, _| {
                let (lo, hi) = (model.lower_limits[i], model.upper_limits[i]);
                let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                    (lo + LIMIT_MARGIN, hi - LIMIT_MARGIN)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                lo + (hi - lo) * u.next().expect("an endless stream")
            })
        })
        .collect()
}

/// The manifold floor of `case`'s path (segments in parallel, each independent: the same value for any
/// thread count).
pub fn manifold_floor(model: &Model, case: &Case, params: &FloorParams) -> ManifoldFloor {
    let st = &case.settings;
    let crit = criterion_by_name(&st.criterion).expect("validated at load");
    let path = super::setup::build_path(st, model);
    let free;
    let model = if params.joint_limits == JointLimitRule::Ignored {
        let mut m = model.clone();
        m.lower_limits
            .iter_mut()
            .for_each(|v| *v = f64::NEG_INFINITY);
        m.upper_limits.iter_mut().for_each(|v| *v = f64::INFINITY);
        free = m;
        &free
    } else {
        model
    };
    let mut seeds = vec![st.path.initial_q.clone()];
    seeds.extend(seed_configurations(model, params.starts - 1, params.seed));
    let per: Vec<Tally> = (0..path.segments.len())
        .into_par_iter()
        .map(|k| segment_floor(model, case, crit.as_ref(), &path, k, &seeds, params))
        .collect();
    let lengths: Vec<f64> = path.segments.iter().map(|s| s.length()).collect();
    let total: f64 = lengths.iter().sum();
    let weighted = |f: &dyn Fn(&Tally) -> f64| {
        per.iter().zip(&lengths).map(|(p, l)| l * f(p)).sum::<f64>() / total
    };
    ManifoldFloor {
        value: weighted(&|p| trapezoid(&p.at_poses)),
        half_starts: weighted(&|p| trapezoid(&p.at_poses_half)),
        per_segment: per.iter().map(|p| trapezoid(&p.at_poses)).collect(),
        per_pose: per.iter().map(|p| p.at_poses.clone()).collect(),
        searches: per.iter().map(|p| p.searches).sum(),
        unreached: per.iter().map(|p| p.unreached).sum(),
        unconverged: per.iter().map(|p| p.unconverged).sum(),
        failed: per.iter().map(|p| p.failed).sum(),
    }
}
