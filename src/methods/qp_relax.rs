//! `qp_relax` (set-point): the relaxed set-point x_r moves with J q̇* of [`tsbench_baselines::qp_relax`]; on a
//! non-solved QP the previous q̇* is held.

use super::{BaselineMethod, Context, Input};
use crate::study::experiment::ExperimentFile;
use tsbench_baselines::qp_relax::{QpRelax, SlackBasis};
use tsbench_baselines::QpSettings;

pub struct QpRelaxMethod(QpRelax);

pub fn build(exp: &ExperimentFile, n: usize, m: usize, _c: Option<f64>) -> Box<dyn BaselineMethod> {
    Box::new(QpRelaxMethod(QpRelax::new(
        n,
        m,
        SlackBasis::Full,
        exp.qp_relax_params(),
        &QpSettings::default(),
    )))
}

impl BaselineMethod for QpRelaxMethod {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        ctx.setpoint
            .prepare(ctx.snap, ctx.path, ctx.clock, ctx.terms);
        let out = self.0.solve(ctx.snap);
        if ctx.stats.record(&out) {
            ctx.setpoint.qdot_star.copy_from_slice(self.0.qdot());
        } else {
            ctx.stats.fallback += 1.0;
        }
        ctx.setpoint.advance(ctx.terms, ctx.snap.dt)
    }
}
