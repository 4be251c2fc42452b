//! Set-up of a run: the path, the start configuration (inverse kinematics onto the first point, then optionally
//! the local minimum of the criterion on that pose's self-motion manifold).

use super::case::CaseSettings;
use super::stack::Stack;
use crate::control::criteria::Criterion;
use crate::control::hd_search::{
    project_to_task, within_limits, HdStatus, PoseTarget, LIMIT_MARGIN,
};
use crate::control::path::Path;
use crate::control::TaskTerms;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::DVector;

/// The path of a case. Without an orientation the constant orientation is that of the end-effector at the IK
/// seed.
pub fn build_path(settings: &CaseSettings, model: &Model) -> Path {
    let p = &settings.path;
    let rotation = match p.orientation {
        Some(r) => r,
        None => {
            let mut data = crate::robot::data::Data::new(model);
            crate::robot::algorithms::forward_kinematics(model, &mut data, &p.initial_q);
            crate::robot::algorithms::frame_placement(model, &data, settings.frame).rotation
        }
    };
    Path::through(&p.points, p.peak_speed, p.rest, rotation)
}

/// Inverse kinematics from `seed` onto the task pose (Newton steps with J^{M+}, each moving the task by at
/// most 0.2); `None` if it does not converge in 200 steps or ends outside the joint limits.
pub fn solve_initial_q(
    model: &Model,
    terms: &mut TaskTerms,
    seed: &DVector<f64>,
    target: &Se3,
) -> Option<DVector<f64>> {
    let mut q = seed.clone();
    let mut pose = PoseTarget::new(terms, target);
    let converged = project_to_task(model, &mut pose, &mut q, 200, 0.2).ok()?;
    (converged && within_limits(model, &q)).then_some(q)
}

/// Why the inverse kinematics of [`solve_initial_q`] failed, in numbers: where it ended (position residual, the
/// target), and the joint nearest its limit there.
pub fn ik_failure(
    model: &Model,
    frame: usize,
    terms: &mut TaskTerms,
    seed: &DVector<f64>,
    target: &Se3,
) -> String {
    let mut q = seed.clone();
    let converged = {
        let mut pose = PoseTarget::new(terms, target);
        project_to_task(model, &mut pose, &mut q, 200, 0.2)
    };
    let mut data = crate::robot::data::Data::new(model);
    crate::robot::algorithms::forward_kinematics(model, &mut data, &q);
    let reached = crate::robot::algorithms::frame_placement(model, &data, frame).translation;
    let t = target.translation;
    let residual = (reached - t).norm();
    let fmt3 = |v: &nalgebra::Vector3<f64>| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
    let nearest = (0..model.nv)
        .map(|i| {
            let margin = (q[i] - model.lower_limits[i]).min(model.upper_limits[i] - q[i]);
            (margin, i)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let limit = match nearest {
        Some((margin, i)) => format!(
            "; the joint nearest its limit there: `{}` at {:.3} in [{:.3}, {:.3}] (margin {:.3}, the searches keep {LIMIT_MARGIN})",
            model.joint_names[i], q[i], model.lower_limits[i], model.upper_limits[i], margin
        ),
        None => String::new(),
    };
    let how = match converged {
        Ok(true) => "converged onto the first point outside the joint limits".to_string(),
        Ok(false) => "did not converge in 200 steps".to_string(),
        Err(e) => format!("failed numerically ({e})"),
    };
    format!(
        "inverse kinematics from the seed to the first point {how}: target {} m, reached {} m, position residual \
         {residual:.4} m{limit}; allowed: a seed near the first point (check it with `tsbench model --q`)",
        fmt3(&t),
        fmt3(&reached)
    )
}

/// Why a run could not start, with the experiment key to look at.
#[derive(Debug, Clone, PartialEq)]
pub struct SetupError {
    pub key: &'static str,
    pub message: String,
}

/// The start configuration of every method of a case.
pub fn start_configuration(
    model: &Model,
    settings: &CaseSettings,
    crit: &dyn Criterion,
    path: &Path,
    stack: &Stack,
) -> Result<DVector<f64>, SetupError> {
    let mut terms = TaskTerms::new(model, settings.frame, settings.task);
    let start = Se3::new(path.rotation, path.segments[0].start);
    let q0 =
        solve_initial_q(model, &mut terms, &settings.path.initial_q, &start).ok_or_else(|| {
            SetupError {
                key: "path.initial_q_deg",
                message: ik_failure(
                    model,
                    settings.frame,
                    &mut terms,
                    &settings.path.initial_q,
                    &start,
                ),
            }
        })?;
    if !settings.path.start_at_minimum {
        return Ok(q0);
    }
    // every method starts from the same local minimum of H on the start pose's self-motion manifold, as after
    // a long rest under null-space control
    let (r, q) = stack.start_minimum(
        model,
        crit,
        settings.search,
        &q0,
        &start,
        &path.segments[0].direction(),
    );
    if r.status != HdStatus::Converged {
        return Err(SetupError {
            key: "path.start_at_minimum",
            message: format!("the start minimum search ended with {:?}", r.status),
        });
    }
    Ok(q)
}

/// Step of the probes along the null space in [`null_space_mobility`] \[rad\].
pub const NULL_SPACE_PROBE: f64 = 0.05;

/// Below this [`null_space_mobility`] the criterion cannot move in the null space near the start (flagged).
pub const IMMOBILE_CRITERION: f64 = 1e-6;

/// How far self-motion can change the criterion near `q0`: the largest |Z ∇H| / |∇H| over q0 and the 2r probes
/// q0 ± δ z_k (z_k the rows of the primary task's null-space basis at q0, δ = [`NULL_SPACE_PROBE`]), Z taken at
/// each point and ∇H in the direction `u` of the first segment. Near 0 the criterion depends on the task
/// coordinates alone there and the null-space controller has nothing to do; a start at a null-space minimum
/// still scores high, since the probes leave the minimum. NaN where an evaluation fails.
pub fn null_space_mobility(
    model: &Model,
    st: &CaseSettings,
    crit: &dyn Criterion,
    q0: &DVector<f64>,
    u: &nalgebra::Vector3<f64>,
) -> f64 {
    let n = model.nv;
    let mut terms = TaskTerms::new(model, st.frame, st.task);
    let mut ns = crate::control::redundancy::NullSpace::new(n, st.task.dim());
    let mut grad = DVector::zeros(n);
    let qd = DVector::zeros(n);
    let mut ratio_at =
        |q: &DVector<f64>, basis: Option<&mut nalgebra::DMatrix<f64>>| -> Option<f64> {
            terms.update(model, q, &qd).ok()?;
            crit.evaluate(model, &mut terms, u, &mut grad).ok()?;
            ns.update(&terms).ok()?;
            if let Some(b) = basis {
                b.clone_from(&ns.z);
            }
            let full = grad.norm();
            let projected = (&ns.z * &grad).norm();
            Some(if full > 0.0 { projected / full } else { 0.0 })
        };
    let mut basis = nalgebra::DMatrix::zeros(0, 0);
    let Some(mut best) = ratio_at(q0, Some(&mut basis)) else {
        return f64::NAN;
    };
    for k in 0..basis.nrows() {
        for sign in [1.0, -1.0] {
            let q = q0 + basis.row(k).transpose() * (sign * NULL_SPACE_PROBE);
            match ratio_at(&q, None) {
                Some(r) => best = best.max(r),
                None => return f64::NAN,
            }
        }
    }
    best
}
