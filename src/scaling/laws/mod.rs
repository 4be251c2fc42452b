//! Time-scaling laws (paper Sec. III-D): each turns the per-step quantities into an unfiltered α command.
//!
//! Registry: [`REGISTRY`]. To add a law, implement [`TimeScalingLaw`] in one file of this directory, add one line
//! to [`REGISTRY`], and give its gains in the experiment file as `[scaling.laws.<name>]` (`k_h`, `k_hdot`).
//! `ts_sync` (synchronisation error only, an ablation) was added that way; `tests/extending.rs` runs it.

mod ts_g;
mod ts_gh;
mod ts_hd;
mod ts_sync;

use crate::scaling::ScalingParams;

/// What a law may use at one step (all computed identically for every method).
#[derive(Clone, Copy, Debug, PartialEq)]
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
}

/// A time-scaling law.
pub trait TimeScalingLaw: Send + Sync {
    /// e_H of eq. 5.
    fn criterion_error(&self, x: &LawInputs) -> f64;

    /// Whether the law needs h′_n (costs two criterion evaluations per step).
    fn needs_curvature(&self) -> bool {
        false
    }

    /// Unfiltered α: eq. 5 clipped to [α_min, 1].
    fn command(&self, p: &ScalingParams, x: &LawInputs) -> f64 {
        (1.0 - (p.k_h * self.criterion_error(x) + p.k_hdot * x.e_hdot)).clamp(p.alpha_min, 1.0)
    }
}

/// Builds a law.
pub type Constructor = fn() -> Box<dyn TimeScalingLaw>;

/// Every law: (method name, constructor). One line per law.
pub const REGISTRY: &[(&str, Constructor)] = &[
    ("ts_g", || Box::new(ts_g::Gradient)),
    ("ts_gh", || Box::new(ts_gh::GradientHessian)),
    ("ts_hd", || Box::new(ts_hd::DesiredValue)),
    ("ts_sync", || Box::new(ts_sync::SynchronisationOnly)),
];

/// The law of a method name.
pub fn by_name(name: &str) -> Option<Box<dyn TimeScalingLaw>> {
    REGISTRY
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, make)| make())
}

/// Names of the registered laws.
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|(n, _)| *n).collect()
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
        let g = by_name("ts_g").unwrap();
        assert_eq!(g.command(&p, &inputs(0.0, 0.0, 5.0, 0.0, 0.0)), 0.3);
        assert_eq!(g.command(&p, &inputs(0.0, 0.0, 0.25, 0.25, 0.0)), 0.5);
        let gh = by_name("ts_gh").unwrap();
        assert!(gh.needs_curvature() && !g.needs_curvature());
        assert_eq!(
            gh.command(&p, &inputs(0.0, 0.0, 0.0, 0.0, -1.0)),
            0.3,
            "constrained maximum"
        );
        assert_eq!(gh.command(&p, &inputs(0.0, 0.0, 0.0, 0.0, 1.0)), 1.0);
        let hd = by_name("ts_hd").unwrap();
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
        let sync = by_name("ts_sync").unwrap();
        assert_eq!(sync.command(&p, &inputs(5.0, 0.0, 9.0, 0.4, 0.0)), 0.6);
        assert_eq!(names(), vec!["ts_g", "ts_gh", "ts_hd", "ts_sync"]);
    }
}
