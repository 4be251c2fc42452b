//! What a numerical failure most likely came from, stated in numbers at the state where it happened: the
//! smallest singular value of the task Jacobian (a singularity), the joint nearest its position limit, and how far
//! the end-effector is from the robot's base (reach).

use crate::control::TaskSpace;
use crate::robot::model::Model;
use nalgebra::{DMatrix, DVector};

/// Smallest singular value of the task Jacobian below which a failure is put down to a singularity [m/rad].
pub const SINGULAR_BELOW: f64 = 1e-3;

/// Joint-limit margin below which a failure is put down to a joint at its limit \[rad\] or \[m\].
pub const AT_LIMIT_BELOW: f64 = 1e-2;

/// Joint speed above which the state is taken to have diverged [rad/s or m/s].
pub const DIVERGED_ABOVE: f64 = 1e3;

/// One sentence on the likely cause of a failure at the state (`q`, `qd`) of the end-effector `frame`.
pub fn likely_cause(
    model: &Model,
    frame: usize,
    task: TaskSpace,
    q: &DVector<f64>,
    qd: &DVector<f64>,
) -> String {
    let speed = qd.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if q.iter().chain(qd.iter()).any(|x| !x.is_finite()) || speed.is_nan() || speed > DIVERGED_ABOVE
    {
        return format!(
            "likely cause: the closed loop diverged (largest joint speed {speed:.3e}, above {DIVERGED_ABOVE:e}): the \
             gains are too stiff for dt (raise `substeps`, lower the gains or dt)"
        );
    }
    let mut data = crate::robot::data::Data::new(model);
    crate::robot::algorithms::forward_kinematics(model, &mut data, q);
    let mut j = DMatrix::zeros(6, model.nv);
    crate::robot::algorithms::frame_jacobian(model, &data, frame, &mut j);
    let rows = task.rows();
    let jt = DMatrix::from_fn(rows.len(), model.nv, |r, c| j[(rows[r], c)]);
    let sigma_min = jt
        .singular_values()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let (margin, joint) = (0..model.nv)
        .map(|i| {
            (
                (q[i] - model.lower_limits[i]).min(model.upper_limits[i] - q[i]),
                i,
            )
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::INFINITY, 0));
    let ee = crate::robot::algorithms::frame_placement(model, &data, frame).translation;
    let facts = format!(
        "smallest singular value of the task Jacobian {sigma_min:.3e}; joint nearest its limit `{}` at {:.4} \
         (margin {margin:.4}); end-effector {:.3} m from the base",
        model.joint_names.get(joint).map(String::as_str).unwrap_or("-"),
        q.get(joint).copied().unwrap_or(f64::NAN),
        ee.norm()
    );
    let cause = if sigma_min < SINGULAR_BELOW {
        "likely cause: a singular Jacobian (the path passes a singularity or leaves the reach)"
    } else if margin < AT_LIMIT_BELOW {
        "likely cause: a joint at its position limit"
    } else {
        "likely cause: none found (no singularity or joint limit at this state): check the gains against dt"
    };
    format!("{cause}; {facts}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r4() -> (Model, usize) {
        let m = crate::robot::urdf::load_robot("planar4r").unwrap();
        let ee = m.frame_id("ee").unwrap();
        (m, ee)
    }

    #[test]
    fn a_stretched_arm_is_a_singular_jacobian() {
        let (m, ee) = r4();
        let q = DVector::zeros(4);
        let s = likely_cause(&m, ee, TaskSpace::PlanarXY, &q, &DVector::zeros(4));
        assert!(s.starts_with("likely cause: a singular Jacobian"), "{s}");
    }

    #[test]
    fn a_joint_on_its_limit_and_a_diverged_state_are_named() {
        let (m, ee) = r4();
        let mut q = DVector::from_vec(vec![0.3, 0.8, -0.6, 0.5]);
        let s = likely_cause(&m, ee, TaskSpace::PlanarXY, &q, &DVector::zeros(4));
        assert!(s.starts_with("likely cause: none found"), "{s}");
        q[2] = m.upper_limits[2];
        let s = likely_cause(&m, ee, TaskSpace::PlanarXY, &q, &DVector::zeros(4));
        assert!(
            s.starts_with("likely cause: a joint at its position limit") && s.contains("`joint3`"),
            "{s}"
        );
        let qd = DVector::from_vec(vec![0.0, 1e6, 0.0, 0.0]);
        let s = likely_cause(&m, ee, TaskSpace::PlanarXY, &q, &qd);
        assert!(
            s.starts_with("likely cause: the closed loop diverged"),
            "{s}"
        );
    }
}
