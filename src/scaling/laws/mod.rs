//! Time-scaling laws (paper Sec. III-D): each turns the per-step quantities of one priority level into an
//! unfiltered α command, α = 1 − (K_H e_H + K_Ḣ e_Ḣ) (eq. 5) clipped to [α_min, 1].
//!
//! A law is one file of this directory implementing [`TimeScalingLaw`] plus one line of the method table
//! (`crate::methods::table`), which names its parameter table `[scaling.laws.<name>]`. On a hierarchy the law is
//! applied to every auxiliary level (each with its own gains) and the α_i are combined by [`Combine`].

pub mod ts_deadline;
pub mod ts_g;
pub mod ts_gh;
pub mod ts_hd;
pub mod ts_hd_tank;
pub mod ts_sync;

use crate::scaling::ScalingParams;
use serde::{Deserialize, Serialize};

/// What a law may use at one step of one level (all computed identically for every method).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LawInputs {
    /// H(q)
    pub h: f64,
    /// H_d (NaN if its search failed this step)
    pub h_d: f64,
    /// |h_n| (eq. 11)
    pub minimal_gradient_norm: f64,
    /// e_Ḣ (eq. 7)
    pub e_hdot: f64,
    /// h′_n (eq. 13), only computed for laws that ask for it (else 0)
    pub curvature: f64,
    /// elapsed time t \[s\]
    pub time: f64,
    /// nominal path time still ahead of the clock, T_nominal − τ ≥ 0 \[s\]
    pub clock_remaining: f64,
}

/// A time-scaling law.
pub trait TimeScalingLaw: Send + Sync {
    /// e_H of eq. 5.
    fn criterion_error(&self, x: &LawInputs) -> f64;

    /// Whether the law needs h′_n (costs two criterion evaluations per step; single auxiliary task only).
    fn needs_curvature(&self) -> bool {
        false
    }

    /// Unfiltered α: eq. 5 clipped to [α_min, 1].
    fn command(&self, p: &ScalingParams, x: &LawInputs) -> f64 {
        (1.0 - (p.k_h * self.criterion_error(x) + p.k_hdot * x.e_hdot)).clamp(p.alpha_min, 1.0)
    }

    /// Whether α̇ is limited so that the scaling's energy tank never empties (`run::energy`).
    fn tank_limited(&self) -> bool {
        false
    }

    /// Why the law could not compute its last command (a law written in another language raised, say): the
    /// run ends with this message. None for the built-in laws.
    fn failure(&self) -> Option<String> {
        None
    }

    /// Metrics the law reports about itself (e.g. its budget), added to every run that uses it.
    fn metrics(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// The gains of a law (its table `[scaling.laws.<name>]`; both required, the paper gives none).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LawGains {
    /// K_H, gain on e_H [1 / units of e_H]
    pub k_h: f64,
    /// K_Ḣ, gain on e_Ḣ [s / units of H]
    pub k_hdot: f64,
}

impl LawGains {
    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [("k_h", self.k_h), ("k_hdot", self.k_hdot)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v}: allowed: a finite number ≥ 0"));
            }
        }
        Ok(())
    }
}

/// How the α_i of the auxiliary levels of a hierarchy combine into one α.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    /// α = min α_i (eq. 23)
    Min,
    /// α = Σ w_i α_i with Σ w_i = 1, w_i > w_j for i < j (eq. 24)
    Weighted,
}

impl Combine {
    /// Combine the level commands; a single level passes through unchanged.
    pub fn apply(self, alphas: &[f64], weights: &[f64]) -> f64 {
        match self {
            Combine::Min => alphas.iter().copied().fold(1.0, f64::min),
            Combine::Weighted => alphas.iter().zip(weights).map(|(a, w)| w * a).sum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(h: f64, h_d: f64, g: f64, e: f64, c: f64) -> LawInputs {
        LawInputs {
            h,
            h_d,
            minimal_gradient_norm: g,
            e_hdot: e,
            curvature: c,
            ..Default::default()
        }
    }

    #[test]
    fn laws_clip_and_the_gradient_hessian_law_stops_at_a_maximum() {
        let p = ScalingParams {
            alpha_min: 0.3,
            k_h: 1.0,
            k_hdot: 1.0,
            ..Default::default()
        };
        let g = ts_g::Gradient;
        assert_eq!(g.command(&p, &inputs(0.0, 0.0, 5.0, 0.0, 0.0)), 0.3);
        assert_eq!(g.command(&p, &inputs(0.0, 0.0, 0.25, 0.25, 0.0)), 0.5);
        let gh = ts_gh::GradientHessian;
        assert!(gh.needs_curvature() && !g.needs_curvature());
        assert_eq!(
            gh.command(&p, &inputs(0.0, 0.0, 0.0, 0.0, -1.0)),
            0.3,
            "constrained maximum"
        );
        assert_eq!(gh.command(&p, &inputs(0.0, 0.0, 0.0, 0.0, 1.0)), 1.0);
        let hd = ts_hd::DesiredValue;
        assert_eq!(hd.command(&p, &inputs(2.5, 2.0, 9.0, 0.0, 0.0)), 0.5);
        assert_eq!(
            hd.command(&p, &inputs(2.0, f64::NAN, 9.0, 0.0, 0.0)),
            1.0,
            "no H_d: no e_H"
        );
        assert_eq!(
            hd.command(&p, &inputs(1.9, 2.0, 9.0, 0.0, 0.0)),
            1.0,
            "below H_d: no slow-down"
        );
        let sync = ts_sync::SynchronisationOnly;
        assert_eq!(sync.command(&p, &inputs(5.0, 0.0, 9.0, 0.4, 0.0)), 0.6);
    }

    #[test]
    fn combination_rules() {
        assert_eq!(Combine::Min.apply(&[0.5, 0.8], &[]), 0.5);
        assert_eq!(Combine::Weighted.apply(&[0.5, 1.0], &[0.6, 0.4]), 0.7);
        assert!(LawGains {
            k_h: -1.0,
            k_hdot: 0.0
        }
        .validate()
        .is_err());
        assert!(LawGains {
            k_h: f64::INFINITY,
            k_hdot: 0.0
        }
        .validate()
        .is_err());
    }
}
