//! `switch_slowdown` (clock; added through the registry as an extension example): the priority-switching
//! activation of `priority_switch` (e_H hysteresis, rate limit, smoothstep) drives the clock instead of the
//! set-point, α = 1 − S(h)(1 − α_min). Same trigger, other input: it isolates "what is changed" from "when".

use super::{BaselineMethod, Context, Input};
use crate::study::experiment::ExperimentFile;
use tsbench_baselines::priority_switch::Activation;

pub struct SwitchSlowdown {
    activation: Activation,
    alpha_min: f64,
    previous: f64,
}

pub fn build(
    exp: &ExperimentFile,
    _n: usize,
    _m: usize,
    _c: Option<f64>,
) -> Box<dyn BaselineMethod> {
    let ps = &exp.baselines.priority_switch;
    Box::new(SwitchSlowdown {
        activation: Activation::new(ps.e_on, ps.e_off, ps.rate),
        alpha_min: exp.scaling.alpha_min,
        previous: 1.0,
    })
}

impl BaselineMethod for SwitchSlowdown {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        let s = self
            .activation
            .update(ctx.snap.h - ctx.snap.h_d, ctx.snap.dt);
        let alpha = 1.0 - s * (1.0 - self.alpha_min);
        let alpha_dot = (alpha - self.previous) / ctx.snap.dt;
        self.previous = alpha;
        Input::Clock { alpha, alpha_dot }
    }
}
