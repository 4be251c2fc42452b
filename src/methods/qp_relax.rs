//! `qp_relax` (set-point): the relaxed set-point x_r moves with J q̇* of [`tsbench_baselines::qp_relax`] (full
//! slack); on a non-solved QP the previous q̇* is held. Parameters: [`QpRelaxParams`] (`[baselines.qp_relax]`).

use super::spec::{parse, to_json, Driver, ResolveInput, Resolved};
use super::{BaselineMethod, Context, Input};
use std::sync::Arc;
use tsbench_baselines::qp_relax::{QpRelax, QpRelaxParams, SlackBasis};
use tsbench_baselines::QpSettings;

pub struct QpRelaxMethod(QpRelax);

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p: QpRelaxParams = parse(r.table)?;
    p.validate()?;
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |n, m| {
            Box::new(QpRelaxMethod(QpRelax::new(
                n,
                m,
                SlackBasis::Full,
                p,
                &QpSettings::default(),
            )))
        })),
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&QpRelaxParams::default()).to_string()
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
