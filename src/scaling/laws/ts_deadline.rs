//! TS_deadline (beyond the paper, which names it as an open item): TS_Hd whose lower bound on α rises so that
//! the cycle time meets a budget. The paper: "supervise the evolution of α during task execution and the time
//! which is lost due to time scaling in order to decide when the trajectory should resume to nominal speed for
//! meeting the cycle time requirement".
//!
//! At time t with R_τ = T_nominal − τ of nominal path time left and R_t = B − t of the budget B left, the least
//! average speed that still finishes in time is R_τ / R_t. The law commands
//! α = max(α_TS_Hd, (R_τ + m) / R_t) (then clipped to [α_min, 1] and filtered as every law), where the margin m
//! covers the clock time the α filter can lose: for the critically damped filter α̈ = ω²(α_cmd − α) − 2ωα̇
//! (ω = 1/T, from rest at α = 1), integrating gives ∫(α_cmd − α) dt = 2T(α(t) − 1) + T²α̇(t), whatever the
//! command did before. The first term is ≤ 0; the second is largest at the peak rate of a step of the whole range
//! 1 − α_min, α̇ ≤ (1 − α_min)/(eT). Hence m = (1 − α_min)·T/e + 2Δt, the Δt terms covering the zero-order hold
//! of the clock and of the floor itself. A budget below T_nominal + m is refused at load.

use super::{LawInputs, TimeScalingLaw};

pub struct Deadline {
    /// cycle-time budget B \[s\]
    pub budget: f64,
    /// clock margin m for the filter lag \[s\]
    pub margin: f64,
}

impl Deadline {
    /// The margin m = (1 − α_min)·T/e + 2Δt \[s\] (module doc).
    pub fn margin(filter_time_constant: f64, alpha_min: f64, dt: f64) -> f64 {
        (1.0 - alpha_min) * filter_time_constant / std::f64::consts::E + 2.0 * dt
    }

    /// The least α that still meets the budget (> 1: the budget can no longer be met).
    pub fn floor(&self, x: &LawInputs) -> f64 {
        let left = self.budget - x.time;
        if left <= 0.0 {
            return f64::INFINITY;
        }
        (x.clock_remaining + self.margin) / left
    }
}

impl TimeScalingLaw for Deadline {
    fn criterion_error(&self, x: &LawInputs) -> f64 {
        super::ts_hd::DesiredValue.criterion_error(x)
    }

    fn command(&self, p: &crate::scaling::ScalingParams, x: &LawInputs) -> f64 {
        let hd =
            (1.0 - (p.k_h * self.criterion_error(x) + p.k_hdot * x.e_hdot)).clamp(p.alpha_min, 1.0);
        hd.max(self.floor(x).min(1.0))
    }

    fn metrics(&self) -> Vec<(&'static str, f64)> {
        vec![("cycle_time_budget", self.budget)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_is_the_least_average_speed_plus_the_filter_margin() {
        let law = Deadline {
            budget: 10.0,
            margin: 0.1,
        };
        let x = LawInputs {
            time: 4.0,
            clock_remaining: 2.9,
            h: 5.0,
            h_d: 1.0,
            ..Default::default()
        };
        assert!((law.floor(&x) - 0.5).abs() < 1e-15);
        let p = crate::scaling::ScalingParams {
            k_h: 10.0,
            ..Default::default()
        };
        // TS_Hd alone would command α_min; the budget keeps α at 0.5
        assert_eq!(law.command(&p, &x), 0.5);
        // budget spent: full speed
        assert_eq!(law.command(&p, &LawInputs { time: 10.0, ..x }), 1.0);
        let m = Deadline::margin(0.02, 0.3, 1e-3);
        assert!((m - (0.7 * 0.02 / std::f64::consts::E + 2e-3)).abs() < 1e-15);
    }
}
