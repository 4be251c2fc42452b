//! TS_Hd (eq. 17): e_H = H − H_d with H_d the next constrained local minimum (0 below H_d or without H_d).

use super::{LawInputs, TimeScalingLaw};

pub struct DesiredValue;

impl TimeScalingLaw for DesiredValue {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        if x.h_d.is_finite() {
            (x.h - x.h_d).max(0.0)
        } else {
            0.0
        }
    }
}
