//! TS_Hd_tank (beyond the paper): TS_Hd whose filtered α̇ is limited so that the energy tank of the scaling's
//! port never empties. The port, P_α = α̇ · ẋᵀΛx′, is the power of the feed-forward force Λα̇x′ that time
//! scaling adds to the controller; the tank starts at `scaling.tank_initial` and is filled by slowing down while
//! moving (P_α < 0). The limit itself is applied after the α filter by the run loop (`run::energy`), since it
//! needs the step's Λ and ẋ.

use super::{LawInputs, TimeScalingLaw};

pub struct TankLimited;

impl TimeScalingLaw for TankLimited {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        super::ts_hd::DesiredValue.criterion_error(x)
    }

    fn tank_limited(&self) -> bool {
        true
    }
}
