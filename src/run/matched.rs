//! `constant_matched`: the constant c ∈ [α_min, 1] whose cycle time equals that of the reference method, found by
//! the Illinois variant of regula falsi on whole runs (deterministic; |ΔT| ≤ tol or 30 runs).

use super::case::Case;
use super::result::CaseResult;
use super::{run_driver, RunError};
use crate::methods::constant;
use crate::methods::table::Driver;
use crate::robot::model::Model;

pub fn run_matched(
    model: &Model,
    case: &Case,
    reference: &Driver,
    tol: f64,
) -> Result<CaseResult, RunError> {
    let target = run_driver(model, case, reference, None)?.metrics["cycle_time"];
    let eval = |c: f64| -> Result<(f64, CaseResult), RunError> {
        let r = run_driver(model, case, &constant::driver(c), Some(c))?;
        Ok((r.metrics["cycle_time"] - target, r))
    };
    let (mut a, mut b) = (case.settings.scaling.alpha_min, 1.0);
    let (mut fa, ra) = eval(a)?;
    let (mut fb, rb) = eval(b)?;
    let mut best = if fa.abs() < fb.abs() {
        (a, fa, ra)
    } else {
        (b, fb, rb)
    };
    let mut runs = 2;
    if fa * fb < 0.0 {
        let mut side = 0i8;
        while best.1.abs() > tol && runs < 30 {
            let c = (a * fb - b * fa) / (fb - fa);
            let (fc, rc) = eval(c)?;
            runs += 1;
            if fc.abs() < best.1.abs() {
                best = (c, fc, rc);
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
    }
    let (c, _, mut r) = best;
    r.metrics.insert("matched_c".into(), c);
    r.metrics.insert("matched_cycle_error".into(), best.1);
    r.metrics.insert("matched_runs".into(), runs as f64);
    Ok(r)
}
