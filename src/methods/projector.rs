//! `priority_switch_projector` (null-space activation, no QP): the criterion torque goes through
//! N_H = (1 − S(h)) Nᵀ + S(h) I, h from the activation of `[baselines.priority_switch]`.

use super::priority_switch::parse_params;
use super::spec::{to_json, Driver, ResolveInput, Resolved};
use super::{BaselineMethod, Context, Input};
use std::sync::Arc;
use tsbench_baselines::priority_switch::Activation;

pub struct Projector(Activation);

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p = parse_params(r)?;
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |_, _| Box::new(Projector(p.activation())))),
        params: to_json(&p),
    })
}

impl BaselineMethod for Projector {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        Input::NullSpaceBlend(self.0.update(ctx.snap.h - ctx.snap.h_d, ctx.snap.dt))
    }
}
