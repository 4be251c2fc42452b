//! `priority_switch` (set-point): blended P/C cascades of [`tsbench_baselines::priority_switch`] move the
//! set-point like `qp_relax`; if any stage does not solve, the previous q̇* is held. Its parameters
//! ([`PrioritySwitchParams`], `[baselines.priority_switch]`) also give the activation of
//! `priority_switch_projector` and `switch_slowdown`, so the three share one trigger.

use super::spec::{parse, to_json, Driver, ResolveInput, Resolved};
use super::{BaselineMethod, Context, Input};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use tsbench_baselines::priority_switch::{Activation, PrioritySwitch};
use tsbench_baselines::qp_relax::QpRelaxParams;
use tsbench_baselines::QpSettings;

/// `[baselines.priority_switch]`: activation from e_H = H − H_d with hysteresis, rate limit and smoothstep, and
/// the relaxation of the cascades.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct PrioritySwitchParams {
    /// switch on when e_H exceeds this [units of H] (default 0.1)
    pub e_on: f64,
    /// switch off when e_H falls below this (< e_on) [units of H] (default 0.03)
    pub e_off: f64,
    /// activation rate limit [1/s] (default 4)
    pub rate: f64,
    /// weight of the slacks of the cascades [-] (default 1e3)
    pub w_delta: f64,
    /// joint-velocity regulariser ε [-] (default 1e-3)
    pub epsilon: f64,
    /// barrier rate γ [1/s] (default 2)
    pub gamma: f64,
    /// task error gain K_p [1/s] (default 10)
    pub k_p: f64,
    /// criterion velocity gain k_H [-] (default 1)
    pub k_h: f64,
    /// position-limit approach gain of the velocity box [1/s] (default 10)
    pub limit_gain: f64,
}

impl Default for PrioritySwitchParams {
    fn default() -> Self {
        let d = QpRelaxParams::default();
        Self {
            e_on: 0.1,
            e_off: 0.03,
            rate: 4.0,
            w_delta: d.w_delta,
            epsilon: d.epsilon,
            gamma: d.gamma,
            k_p: d.k_p,
            k_h: d.k_h,
            limit_gain: d.limit_gain,
        }
    }
}

impl PrioritySwitchParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.e_on.is_finite()
            && self.e_off.is_finite()
            && self.e_off < self.e_on
            && self.rate.is_finite()
            && self.rate > 0.0)
        {
            return Err(format!(
                "e_on = {}, e_off = {}, rate = {}: allowed: finite e_off < e_on and rate > 0",
                self.e_on, self.e_off, self.rate
            ));
        }
        self.relax().validate()
    }

    /// Relaxation parameters of the cascades (criterion-slack weight 1).
    pub fn relax(&self) -> QpRelaxParams {
        QpRelaxParams {
            epsilon: self.epsilon,
            w_delta: self.w_delta,
            w_xi: 1.0,
            gamma: self.gamma,
            k_p: self.k_p,
            k_h: self.k_h,
            limit_gain: self.limit_gain,
            ..Default::default()
        }
    }

    pub fn activation(&self) -> Activation {
        Activation::new(self.e_on, self.e_off, self.rate)
    }
}

/// The parameters of the shared trigger, validated.
pub fn parse_params(r: &ResolveInput) -> Result<PrioritySwitchParams, String> {
    let p: PrioritySwitchParams = parse(r.table)?;
    p.validate()?;
    Ok(p)
}

pub struct PrioritySwitchMethod(PrioritySwitch);

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p = parse_params(r)?;
    Ok(Resolved {
        driver: Driver::Baseline(Arc::new(move |n, m| {
            Box::new(PrioritySwitchMethod(PrioritySwitch::new(
                n,
                m,
                p.relax(),
                p.activation(),
                &QpSettings::default(),
            )))
        })),
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&PrioritySwitchParams::default()).to_string()
}

impl BaselineMethod for PrioritySwitchMethod {
    fn decide(&mut self, ctx: &mut Context) -> Input {
        ctx.setpoint
            .prepare(ctx.snap, ctx.path, ctx.clock, ctx.terms);
        let out = self.0.solve(ctx.snap);
        let mut all = true;
        for o in out.outcomes.as_slice() {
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
