//! `constant` / `constant_matched` / `constant_matched_moving`: α ≡ c (clock). The matched ones find their c over
//! whole runs (`crate::run::matched`) so that the cycle time equals that of a reference method;
//! `constant_matched_moving` applies c only while the path moves (rests at their nominal time, whatever
//! `scaling.in_rests` says), so none of its extra time is spent standing still.

use super::spec::{parse, to_json, Driver, Family, ResolveInput, Resolved};
use super::{BaselineMethod, Context, Input};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// `[baselines.constant]`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstantParams {
    /// constant scaling c ∈ [α_min, 1] [-] (default 0.7)
    pub c: f64,
}

impl Default for ConstantParams {
    fn default() -> Self {
        Self { c: 0.7 }
    }
}

/// `[baselines.constant_matched]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct MatchedParams {
    /// method whose cycle time is matched: a clock or reference method of the same experiment (default `ts_hd`)
    pub reference: String,
    /// cycle-time tolerance of the search \[s\] (default 1e-3)
    pub tol: f64,
}

impl Default for MatchedParams {
    fn default() -> Self {
        Self {
            reference: "ts_hd".into(),
            tol: 1e-3,
        }
    }
}

pub struct Constant(pub f64);

impl BaselineMethod for Constant {
    fn decide(&mut self, _ctx: &mut Context) -> Input {
        Input::Clock {
            alpha: self.0,
            alpha_dot: 0.0,
        }
    }
}

/// The baseline of a constant c (also what `constant_matched` runs at each trial c).
pub fn driver(c: f64) -> Driver {
    Driver::Baseline(Arc::new(move |_, _| Box::new(Constant(c))))
}

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p: ConstantParams = parse(r.table)?;
    if !(p.c >= r.alpha_min && p.c <= 1.0) {
        return Err(format!(
            "c = {}: allowed: [alpha_min, 1] = [{}, 1]",
            p.c, r.alpha_min
        ));
    }
    Ok(Resolved {
        driver: driver(p.c),
        params: to_json(&p),
    })
}

pub fn resolve_matched(r: &ResolveInput) -> Result<Resolved, String> {
    matched(r, None)
}

/// `constant_matched_moving`: the matched constant applied only while the path moves (rests nominal).
pub fn resolve_matched_moving(r: &ResolveInput) -> Result<Resolved, String> {
    matched(r, Some(crate::control::path::RestClock::Nominal))
}

fn matched(
    r: &ResolveInput,
    in_rests: Option<crate::control::path::RestClock>,
) -> Result<Resolved, String> {
    let p: MatchedParams = parse(r.table)?;
    if !(p.tol.is_finite() && p.tol > 0.0) {
        return Err(format!("tol = {}: allowed: a finite number > 0 [s]", p.tol));
    }
    if p.reference.starts_with("constant_matched") {
        return Err(format!(
            "reference = `{}`: a matched constant cannot match a matched constant",
            p.reference
        ));
    }
    let (info, reference) = (r.other)(&p.reference).map_err(|e| format!("reference: {e}"))?;
    if !matches!(info.family, Family::Clock | Family::Reference) {
        return Err(format!(
            "reference = `{}` changes the {}, not the clock: its cycle time is the nominal one",
            p.reference,
            info.family.describe()
        ));
    }
    Ok(Resolved {
        driver: Driver::Matched {
            reference: Box::new(reference),
            reference_name: p.reference.clone(),
            tol: p.tol,
            in_rests,
        },
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&ConstantParams::default()).to_string()
}

pub fn matched_defaults() -> String {
    to_json(&MatchedParams::default()).to_string()
}
