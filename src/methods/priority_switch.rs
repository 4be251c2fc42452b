//! `priority_switch` (set-point): blended P/C cascades of [`tsbench_baselines::priority_switch`] move the
//! set-point like `qp_relax`; if any stage does not solve, the previous q̇* is held.

use super::{BaselineMethod, Context, Input};
use crate::study::experiment::ExperimentFile;
use tsbench_baselines::priority_switch::{Activation, PrioritySwitch};
use tsbench_baselines::QpSettings;

pub struct PrioritySwitchMethod(PrioritySwitch);

pub fn build(exp: &ExperimentFile, n: usize, m: usize, _c: Option<f64>) -> Box<dyn BaselineMethod> {
    let ps = &exp.baselines.priority_switch;
    Box::new(PrioritySwitchMethod(PrioritySwitch::new(
        n,
        m,
        exp.priority_relax_params(),
        Activation::new(ps.e_on, ps.e_off, ps.rate),
        &QpSettings::default(),
    )))
}

impl BaselineMethod for PrioritySwitchMethod {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        ctx.setpoint
            .prepare(ctx.snap, ctx.path, ctx.clock, ctx.terms);
        let out = self.0.solve(ctx.snap);
        let mut all = true;
        for o in &out.outcomes {
            all &= ctx.stats.record(o);
        }
        if out.solved && all {
            ctx.setpoint.qdot_star.copy_from(self.0.qdot());
        } else {
            ctx.stats.fallback += 1.0;
        }
        ctx.setpoint.advance(ctx.terms, ctx.snap.dt)
    }
}
