//! TS_GH (eq. 13–16): as TS_G, but α = α_min where h′_n < 0 (a constrained local maximum).

use super::{LawInputs, TimeScalingLaw};
use crate::scaling::ScalingParams;

pub struct GradientHessian;

impl TimeScalingLaw for GradientHessian {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        x.minimal_gradient_norm
    }
    fn needs_curvature(&self) -> bool {
        true
    }
    fn command(&self, p: &ScalingParams, x: &LawInputs) -> f64 {
        if x.curvature < 0.0 {
            p.alpha_min
        } else {
            (1.0 - (p.k_h * self.criterion_error(x) + p.k_hdot * x.e_hdot)).clamp(p.alpha_min, 1.0)
        }
    }
}
