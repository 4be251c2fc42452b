//! Set-up of a run: the path, the start configuration (inverse kinematics onto the first point, then optionally
//! the local minimum of the criterion on that pose's self-motion manifold).

use super::case::CaseSettings;
use super::stack::Stack;
use crate::control::criteria::Criterion;
use crate::control::hd_search::{project_to_task, within_limits, HdStatus, PoseTarget};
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
        solve_initial_q(model, &mut terms, &settings.path.initial_q, &start).ok_or(SetupError {
            key: "path.initial_q_deg",
            message:
                "inverse kinematics to the first point did not converge inside the joint limits"
                    .into(),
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
