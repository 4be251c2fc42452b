//! `qp_scaling` (clock): the clock advances by the optimal s of [`tsbench_baselines::qp_scaling`]; on a
//! non-solved QP the previous s is held. Parameters: [`QpScalingParams`] (`[baselines.qp_scaling]`; α_min is
//! `scaling.alpha_min`).

use super::spec::{parse, to_json, Driver, ResolveInput, Resolved};
use super::{rows_of, BaselineMethod, Context, Input};
use crate::control::orientation_error;
use nalgebra::Vector6;
use std::sync::Arc;
use tsbench_baselines::qp_scaling::{QpScaling, QpScalingParams};
use tsbench_baselines::QpSettings;

pub struct QpScalingMethod(QpScaling);

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let mut p: QpScalingParams = parse(r.table)?;
    p.alpha_min = r.alpha_min;
    p.validate()?;
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |n, m| {
            Box::new(QpScalingMethod(QpScaling::new(
                n,
                m,
                p,
                &QpSettings::default(),
            )))
        })),
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&QpScalingParams::default()).to_string()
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
