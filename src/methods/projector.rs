//! `priority_switch_projector` (null-space activation, no QP): the criterion torque goes through
//! N_H = (1 − S(h)) Nᵀ + S(h) I, h from the same activation as `priority_switch`.

use super::{BaselineMethod, Context, Input};
use crate::study::experiment::ExperimentFile;
use tsbench_baselines::priority_switch::Activation;

pub struct Projector(Activation);

pub fn build(
    exp: &ExperimentFile,
    _n: usize,
    _m: usize,
    _c: Option<f64>,
) -> Box<dyn BaselineMethod> {
    let ps = &exp.baselines.priority_switch;
    Box::new(Projector(Activation::new(ps.e_on, ps.e_off, ps.rate)))
}

impl BaselineMethod for Projector {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        Input::NullSpaceBlend(self.0.update(ctx.snap.h - ctx.snap.h_d, ctx.snap.dt))
    }
}
