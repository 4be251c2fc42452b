//! TS_G (eq. 12): e_H = |h_n|, the magnitude of the minimal gradient.

use super::{LawInputs, TimeScalingLaw};

pub struct Gradient;

impl TimeScalingLaw for Gradient {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        x.minimal_gradient_norm
    }
}
