//! `qp_scaling` (clock): the clock advances by the optimal s of [`tsbench_baselines::qp_scaling`]; on a
//! non-solved QP the previous s is held.

use super::{rows_of, BaselineMethod, Context, Input};
use crate::control::orientation_error;
use crate::study::experiment::ExperimentFile;
use nalgebra::Vector6;
use tsbench_baselines::qp_scaling::QpScaling;
use tsbench_baselines::QpSettings;

pub struct QpScalingMethod(QpScaling);

pub fn build(exp: &ExperimentFile, n: usize, m: usize, _c: Option<f64>) -> Box<dyn BaselineMethod> {
    Box::new(QpScalingMethod(QpScaling::new(
        n,
        m,
        exp.qp_scaling_params(),
        &QpSettings::default(),
    )))
}

impl BaselineMethod for QpScalingMethod {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        let (terms, snap) = (ctx.terms, &mut *ctx.snap);
        let r = ctx.path.reference(ctx.clock, 1.0, 0.0);
        let ep = r.position - terms.pose.translation;
        let eo = orientation_error(&ctx.path.rotation, &terms.pose.rotation);
        rows_of(
            terms,
            &Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z),
            &mut snap.task_error,
        );
        let tangent = Vector6::new(r.velocity.x, r.velocity.y, r.velocity.z, 0.0, 0.0, 0.0);
        rows_of(terms, &tangent, &mut snap.path_tangent);
        rows_of(
            terms,
            &(tangent * snap.previous_scale),
            &mut snap.task_velocity,
        );
        let s_prev = snap.previous_scale;
        let sol = self.0.solve(snap);
        let s = if ctx.stats.record(&sol.outcome) {
            sol.s
        } else {
            ctx.stats.fallback += 1.0;
            s_prev
        };
        Input::Clock {
            alpha: s,
            alpha_dot: (s - s_prev) / snap.dt,
        }
    }
}
