//! The shortest cycle time along the track of H_d: per segment, the joint path the robot takes when it keeps
//! H at its local minimum H_d all along (the H_d search followed from the case's start configuration, gap 0
//! everywhere), parameterised time-optimally at the URDF's effort and velocity limits (`crate::scaling::topp`,
//! rest to rest), the rests at their nominal time. It is the left end of the fronts of gap against cycle time:
//! no method reaches a zero gap faster along this track, and the laws' α ≤ 1 never go below the nominal time.

use super::{Case, RunError};
use crate::control::criteria::criterion_by_name;
use crate::control::hd_search::{project_to_task, HdSearch, HdSettings, HdStatus, PoseTarget};
use crate::control::TaskTerms;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use crate::scaling::topp::{time_optimal, JointPath, ToppStatus};
use nalgebra::DVector;

/// Grid intervals of the track per segment (even: the time is also computed on every other point, and the
/// difference is the grid's resolution; TOPP-RA's collocation converges to first order).
pub const TRACK_INTERVALS: usize = 400;

/// Stationarity the track's searches converge to [units of H per rad]: tight, since q″ comes from second
/// differences of the track.
const TRACK_TOL: f64 = 1e-10;

/// The shortest cycle time along the H_d track, and each segment's moving time.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackTime {
    /// Σ (rest + T_k) \[s\]; NaN if a segment has no admissible profile
    pub cycle_time: f64,
    /// T_k per segment \[s\] (NaN where infeasible)
    pub segments: Vec<f64>,
    /// the cycle time on every other grid point minus `cycle_time` \[s\]: the resolution of the grid (a
    /// first-order scheme: about the error left in `cycle_time`)
    pub grid_effect: f64,
    /// the track's H_d searches that did not converge (their points still lie on the manifold)
    pub unconverged: usize,
}

/// [`TrackTime`] of `case`'s path with `intervals` grid intervals a segment.
pub fn hd_track_time(model: &Model, case: &Case, intervals: usize) -> Result<TrackTime, RunError> {
    let st = &case.settings;
    let crit = criterion_by_name(&st.criterion).expect("validated at load");
    let path = super::setup::build_path(st, model);
    let stack = super::stack::Stack::new(model, st);
    let mut q = super::setup::start_configuration(model, st, crit.as_ref(), &path, &stack)
        .map_err(|e| RunError::Setup {
            key: e.key,
            message: e.message,
        })?;
    let terms = TaskTerms::new(model, st.frame, st.task);
    let mut projection = TaskTerms::new(model, st.frame, st.task);
    let settings = HdSettings {
        max_iter: 2000,
        tol: TRACK_TOL,
        ..st.search
    };
    let mut search = HdSearch::new(model, &terms, settings);
    let (mut segments, mut coarse_segments, mut unconverged) = (Vec::new(), Vec::new(), 0);
    let h = 1.0 / intervals as f64;
    for seg in &path.segments {
        let u = seg.direction();
        search.reset();
        let mut track = Vec::with_capacity(intervals + 1);
        for j in 0..=intervals {
            let pose = Se3::new(
                path.rotation,
                seg.start + (seg.end - seg.start) * (j as f64 * h),
            );
            // the search starts from a point of this pose's manifold: the last one, projected onto it
            let onto = {
                let mut target = PoseTarget::new(&mut projection, &pose);
                project_to_task(model, &mut target, &mut q, 50, f64::INFINITY)
            };
            if !matches!(onto, Ok(true)) {
                return Err(RunError::Setup {
                    key: "baselines.floor",
                    message: format!(
                        "the H_d track could not follow segment {} at σ = {:.2}",
                        seg.label,
                        j as f64 * h
                    ),
                });
            }
            let r = search.find(model, crit.as_ref(), &q, &pose, &u);
            match r.status {
                HdStatus::Failed => {
                    return Err(RunError::Setup {
                        key: "baselines.floor",
                        message: format!(
                            "the H_d track failed numerically on segment {} at σ = {:.2}",
                            seg.label,
                            j as f64 * h
                        ),
                    })
                }
                HdStatus::MaxIterations => unconverged += 1,
                HdStatus::Converged => {}
            }
            q.copy_from(search.minimiser());
            track.push(q.clone());
        }
        let coarse: Vec<DVector<f64>> = track.iter().step_by(2).cloned().collect();
        coarse_segments.push(topp_time(model, &differentiate(&coarse, 2.0 * h)));
        let joint_path = differentiate(&track, h);
        segments.push(topp_time(model, &joint_path));
    }
    let total = |times: &[f64]| -> f64 {
        path.segments
            .iter()
            .zip(times)
            .map(|(s, t)| s.rest + t)
            .sum()
    };
    let cycle_time = total(&segments);
    Ok(TrackTime {
        cycle_time,
        grid_effect: total(&coarse_segments) - cycle_time,
        segments,
        unconverged,
    })
}

/// The traversal time of a joint path, NaN if no profile is admissible.
fn topp_time(model: &Model, path: &JointPath) -> f64 {
    match time_optimal(model, path) {
        ToppStatus::Solved { duration, .. } => duration,
        ToppStatus::Infeasible { .. } => f64::NAN,
    }
}

/// q′ and q″ of a track sampled every `h` in s: central differences inside, second-order one-sided ones at
/// the ends.
fn differentiate(track: &[DVector<f64>], h: f64) -> JointPath {
    let n = track.len() - 1;
    let dq = (0..=n)
        .map(|j| match j {
            0 => (-&track[2] + &track[1] * 4.0 - &track[0] * 3.0) / (2.0 * h),
            _ if j == n => (&track[n] * 3.0 - &track[n - 1] * 4.0 + &track[n - 2]) / (2.0 * h),
            _ => (&track[j + 1] - &track[j - 1]) / (2.0 * h),
        })
        .collect();
    let ddq = (0..=n)
        .map(|j| {
            let c = j.clamp(1, n - 1);
            (&track[c + 1] - &track[c] * 2.0 + &track[c - 1]) / (h * h)
        })
        .collect();
    JointPath {
        s: (0..=n).map(|j| j as f64 * h).collect(),
        q: track.to_vec(),
        dq,
        ddq,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_second_order_on_a_smooth_track() {
        // q(s) = (sin 3s, s² − s) on [0, 1]: q′ = (3 cos 3s, 2s − 1), q″ = (−9 sin 3s, 2)
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let track: Vec<DVector<f64>> = (0..=n)
                .map(|j| {
                    let s = j as f64 * h;
                    DVector::from_vec(vec![(3.0 * s).sin(), s * s - s])
                })
                .collect();
            let p = differentiate(&track, h);
            let mut worst: (f64, f64) = (0.0, 0.0);
            for (j, s) in p.s.iter().enumerate() {
                let d = DVector::from_vec(vec![3.0 * (3.0 * s).cos(), 2.0 * s - 1.0]);
                let dd = DVector::from_vec(vec![-9.0 * (3.0 * s).sin(), 2.0]);
                worst.0 = worst.0.max((&p.dq[j] - d).amax());
                // the end points take the neighbour's second difference: first order there
                if j > 0 && j < n {
                    worst.1 = worst.1.max((&p.ddq[j] - dd).amax());
                }
            }
            worst
        };
        let (coarse, fine) = (err(50), err(100));
        assert!(
            coarse.0 < 1e-2 && coarse.0 / fine.0 > 3.5,
            "q′: {coarse:?} → {fine:?}"
        );
        assert!(
            coarse.1 < 1e-2 && coarse.1 / fine.1 > 3.5,
            "q″: {coarse:?} → {fine:?}"
        );
    }
}
