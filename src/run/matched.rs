//! `constant_matched`: the constant c ∈ [α_min, 1] whose cycle time equals T*, the reference method's, found by
//! the Illinois variant of regula falsi on whole runs (deterministic; |T(c) − T*| ≤ tol or 30 runs).
//!
//! With α ≡ c the trajectory clock runs at c, so the cycle time is T(c) ≈ T(1)/c up to the control period.
//! The root is therefore sought on the residual F(c) = 1/T(c) − 1/T*, which is linear in c under that model
//! (the same root as T(c) − T*, a hyperbola on which regula falsi from [α_min, 1] took about six runs). The
//! initial bracket is [0, 1] with F(0) = −1/T* known without a run (T → ∞), so the first trial is the model's
//! root T(1)/T*, and the next Illinois step corrects the quantised cycle time's offset: typically three runs
//! (c = 1 and two trials). Trials below α_min are clamped to it.

use super::case::Case;
use super::result::CaseResult;
use super::{run_driver, RunError};
use crate::methods::constant;
use crate::methods::table::Driver;
use crate::robot::model::Model;

/// Most constant runs one match may spend.
const MAX_RUNS: usize = 30;

/// Match the cycle time of `reference`; `reference_cycle_time` is T* when the reference case already ran with
/// exactly these settings (the study passes it), else the reference is run here first.
pub fn run_matched(
    model: &Model,
    case: &Case,
    reference: &Driver,
    tol: f64,
    in_rests: Option<crate::control::path::RestClock>,
    reference_cycle_time: Option<f64>,
) -> Result<CaseResult, RunError> {
    let target = match reference_cycle_time {
        Some(t) => t,
        None => run_driver(model, case, reference, None)?.metrics["cycle_time"],
    };
    // the constant's own runs may keep another clock rule in rests than the reference
    let own;
    let case = match in_rests {
        Some(rule) if rule != case.settings.scaling.in_rests => {
            let mut c = case.clone();
            c.settings.scaling.in_rests = rule;
            own = c;
            &own
        }
        _ => case,
    };
    let mut runs = 0;
    let eval = |c: f64, runs: &mut usize| -> Result<Trial, RunError> {
        *runs += 1;
        let r = run_driver(model, case, &constant::driver(c), Some(c))?;
        let t = r.metrics["cycle_time"];
        Ok(Trial {
            c,
            residual: 1.0 / t - 1.0 / target,
            error: t - target,
            result: r,
        })
    };
    let alpha_min = case.settings.scaling.alpha_min;
    let one = eval(1.0, &mut runs)?;
    // bracket [0, 1]: F(0) = −1/T* (an infinitely slow clock) needs no run, F(1) ≥ 0 unless the reference is
    // faster than c = 1; the first Illinois point is then the model's root T(1)/T*
    let (mut a, mut fa) = (0.0, -1.0 / target);
    let (mut b, mut fb) = (one.c, one.residual);
    let mut best = Best::from(one);
    let mut side = 0i8;
    while fa * fb < 0.0 && best.error.abs() > tol && runs < MAX_RUNS {
        let c = ((a * fb - b * fa) / (fb - fa)).max(alpha_min);
        let t = eval(c, &mut runs)?;
        let fc = t.residual;
        best.offer(t);
        if c == alpha_min && fc > 0.0 {
            // even α_min is faster than the reference: no root in [α_min, 1], α_min is the closest
            break;
        }
        if fc * fb < 0.0 {
            (a, fa) = (b, fb);
            side = 0;
        } else {
            fa *= if side == 1 { 0.5 } else { 1.0 };
            side = 1;
        }
        (b, fb) = (c, fc);
    }
    let Best {
        c,
        error,
        mut result,
    } = best;
    result.metrics.insert("matched_c".into(), c);
    result.metrics.insert("matched_cycle_error".into(), error);
    result.metrics.insert("matched_runs".into(), runs as f64);
    Ok(result)
}

struct Trial {
    c: f64,
    /// F(c) = 1/T(c) − 1/T*
    residual: f64,
    /// T(c) − T* [s]
    error: f64,
    result: CaseResult,
}

/// The trial with the smallest |T(c) − T*| so far (the first one on ties).
struct Best {
    c: f64,
    error: f64,
    result: CaseResult,
}

impl From<Trial> for Best {
    fn from(t: Trial) -> Self {
        Self {
            c: t.c,
            error: t.error,
            result: t.result,
        }
    }
}

impl Best {
    fn offer(&mut self, t: Trial) {
        if t.error.abs() < self.error.abs() {
            *self = t.into();
        }
    }
}
