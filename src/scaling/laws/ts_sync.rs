//! TS_sync (an ablation, not in the paper): e_H = 0, so α = 1 − K_Ḣ e_Ḣ reacts only to the synchronisation
//! error of eq. 7 — the robot slows down only while the task pushes H up faster than the null space pulls it down.

use super::{LawInputs, TimeScalingLaw};

pub struct SynchronisationOnly;

impl TimeScalingLaw for SynchronisationOnly {
    fn criterion_error(&self, _x: &LawInputs) -> f64 {
        0.0
    }
}
