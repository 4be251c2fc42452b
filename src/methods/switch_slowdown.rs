//! `switch_slowdown` (clock; an extension example): the priority-switching activation of
//! `[baselines.priority_switch]` (e_H hysteresis, rate limit, smoothstep) drives the clock instead of the
//! set-point, α = 1 − S(h)(1 − α_min). Same trigger, other input: it isolates "what is changed" from "when".

use super::priority_switch::parse_params;
use super::spec::{to_json, Driver, ResolveInput, Resolved};
use super::{BaselineMethod, Context, Input};
use std::sync::Arc;
use tsbench_baselines::priority_switch::Activation;

pub struct SwitchSlowdown {
    activation: Activation,
    alpha_min: f64,
    previous: f64,
}

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p = parse_params(r)?;
    let alpha_min = r.alpha_min;
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |_, _| {
            Box::new(SwitchSlowdown {
                activation: p.activation(),
                alpha_min,
                previous: 1.0,
            })
        })),
        params: to_json(&p),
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
