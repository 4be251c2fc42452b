//! The paper's time-scaling laws (Mansfeld et al., Sec. III) and the α filter.
//!
//! α = 1 − (K_H e_H + K_Ḣ e_Ḣ) (eq. 5), clipped to [α_min, 1], then a critically damped second-order filter
//! (time constant `filter_time_constant`) so that α is continuous and α̇ exists.
//! e_Ḣ (eq. 7) = Ḣ_x − Ḣ_ns if sign(Ḣ_x) ≠ sign(Ḣ_ns) and |Ḣ_x| > |Ḣ_ns|, else 0.
//! The laws themselves (TS_G, TS_GH, TS_Hd, …) are in [`crate::scaling::laws`]; this module holds what they share.

pub mod clock;
pub mod laws;
pub mod schedule;
pub mod topp;

use crate::control::criteria::Criterion;
use crate::control::hd_search::{project_to_task, PoseTarget};
use crate::control::redundancy::NullSpace;
use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use nalgebra::{DVector, Vector3};

/// Parameters of the laws (experiment keys in brackets).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalingParams {
    /// lower bound α_min ∈ (0, 1] \[alpha_min\] (paper: 0.3)
    pub alpha_min: f64,
    /// gain on e_H \[k_h\], units 1/\[e_H\]
    pub k_h: f64,
    /// gain on e_Ḣ \[k_hdot\], units s/\[H\]
    pub k_hdot: f64,
    /// time constant of the critically damped α filter \[s\] \[filter_time_constant\]
    pub filter_time_constant: f64,
    /// probe distance δ of the second difference h′_n (eq. 13–15, normalised direction) \[rad\] \[hess_step\]
    pub hess_step: f64,
}

impl Default for ScalingParams {
    fn default() -> Self {
        Self {
            alpha_min: 0.3,
            k_h: 1.0,
            k_hdot: 1.0,
            filter_time_constant: 0.02,
            hess_step: 0.01,
        }
    }
}

impl ScalingParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.alpha_min > 0.0 && self.alpha_min <= 1.0) {
            return Err(format!("alpha_min = {} must lie in (0, 1]", self.alpha_min));
        }
        for (k, v) in [("k_h", self.k_h), ("k_hdot", self.k_hdot)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v} must be a finite number ≥ 0"));
            }
        }
        for (k, v) in [
            ("filter_time_constant", self.filter_time_constant),
            ("hess_step", self.hess_step),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{k} = {v} must be a finite number > 0"));
            }
        }
        Ok(())
    }
}

/// sign(x) ∈ {−1, 0, 1} with sign(0) = 0 (the paper's sign; `f64::signum` gives ±1 at ±0).
fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Synchronisation error e_Ḣ (eq. 7) [units of H per s]: Ḣ_x − Ḣ_ns if sign(Ḣ_x) ≠ sign(Ḣ_ns) and
/// |Ḣ_x| > |Ḣ_ns|, else 0.
pub fn sync_error(hdot_x: f64, hdot_ns: f64) -> f64 {
    if sign(hdot_x) != sign(hdot_ns) && hdot_x.abs() > hdot_ns.abs() {
        hdot_x - hdot_ns
    } else {
        0.0
    }
}

/// h′_n of eq. 13–15: the second difference of H along the self-motion manifold around q. Owns its probe
/// workspace.
#[derive(Clone)]
pub struct MinimalCurvature {
    probe: TaskTerms,
    q: [DVector<f64>; 2],
    dq: DVector<f64>,
    grad: DVector<f64>,
}

/// How h′_n probes the manifold (experiment key `scaling.hess_probe`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HessProbe {
    /// a fixed distance `hess_step` along Zᵀh_n/|Zᵀh_n| (default; see [`MinimalCurvature::evaluate`])
    #[default]
    Fixed,
    /// the paper's Δt·Zᵀh_n (eq. 14–15), whose length vanishes at an extremum
    Paper,
}

/// A probe with its length parameter: the fixed distance \[rad\] or the control period Δt \[s\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CurvatureProbe {
    Fixed(f64),
    Paper(f64),
}

/// Newton steps of the projection of a probe point back onto the task pose (it leaves the manifold at O(δ²)).
const PROBE_PROJECTION_STEPS: usize = 8;

impl MinimalCurvature {
    pub fn new(model: &Model, terms: &TaskTerms) -> Self {
        let n = model.nv;
        Self {
            probe: TaskTerms::new(model, terms.frame, terms.task),
            q: [DVector::zeros(n), DVector::zeros(n)],
            dq: DVector::zeros(n),
            grad: DVector::zeros(n),
        }
    }

    /// h′_n = (H(q₋) − 2H(q) + H(q₊)) / |q₊ − q₋|² with q∓ = Π(q ∓ Δq) and Π the projection back onto the task
    /// pose `target` (the pose at q): the curvature of H along the self-motion manifold, not along the straight
    /// joint-space line, which leaves the manifold at O(δ²) — the order a second difference measures.
    ///
    /// `probe` chooses Δq. [`CurvatureProbe::Fixed`]`(δ)`: Δq = δ·Zᵀh_n/|Zᵀh_n| (at h_n = 0 the first null-space
    /// direction; a second difference does not depend on its sign) — a deviation from eq. 14–15, whose probe
    /// length is proportional to |h_n| and vanishes at an extremum, exactly where the test matters.
    /// [`CurvatureProbe::Paper`]`(Δt)`: the paper's Δq = Zᵀh_n Δt, kept for the fidelity comparison.
    /// `h` = H(q), `ns` evaluated at q.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        ns: &NullSpace,
        h_n: &DVector<f64>,
        q: &DVector<f64>,
        target: &Se3,
        h: f64,
        probe: CurvatureProbe,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        ns.lift(h_n, &mut self.dq);
        match probe {
            CurvatureProbe::Fixed(step) => {
                let norm = self.dq.norm();
                if norm > 1e-12 {
                    self.dq /= norm;
                } else {
                    for i in 0..self.dq.len() {
                        self.dq[i] = ns.z[(0, i)];
                    }
                }
                self.dq *= step;
            }
            CurvatureProbe::Paper(dt) => self.dq *= dt,
        }
        self.second_difference(model, crit, q, target, h, u)
    }

    /// (H(q₋) − 2H(q) + H(q₊)) / |q₊ − q₋|² with q∓ = Π(q ∓ self.dq).
    fn second_difference(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        target: &Se3,
        h: f64,
        u: &Vector3<f64>,
    ) -> Result<f64, NumericError> {
        let mut hv = [0.0; 2];
        for (k, sgn) in [-1.0, 1.0].iter().enumerate() {
            self.q[k].copy_from(q);
            self.q[k].axpy(*sgn, &self.dq, 1.0);
            let mut pose = PoseTarget::new(&mut self.probe, target);
            if !project_to_task(
                model,
                &mut pose,
                &mut self.q[k],
                PROBE_PROJECTION_STEPS,
                f64::INFINITY,
            )? {
                return Err(NumericError::Singular {
                    what: "projection of the h'_n probe onto the task pose",
                    value: 0.0,
                });
            }
            // the converged projection left only the pose at q[k]: M and J for the criterion
            self.probe.ensure_mass_and_jacobian(model, &self.q[k])?;
            hv[k] = crit.evaluate(model, &mut self.probe, u, &mut self.grad)?;
        }
        let chord: f64 = (0..q.len())
            .map(|i| (self.q[1][i] - self.q[0][i]).powi(2))
            .sum();
        Ok((hv[0] - 2.0 * h + hv[1]) / chord)
    }
}

/// Critically damped second-order filter α̈ = ω²(α_cmd − α) − 2ω α̇ (ω = 1/T), exact discretisation per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaFilter {
    pub alpha: f64,
    pub alpha_dot: f64,
    omega: f64,
    /// e^(−ω·dt) of the last step's dt (computed once per dt: the clock passes of the equal-time map step
    /// millions of times)
    decay: (f64, f64),
}

impl AlphaFilter {
    pub fn new(time_constant: f64) -> Self {
        Self {
            alpha: 1.0,
            alpha_dot: 0.0,
            omega: 1.0 / time_constant,
            decay: (0.0, 1.0),
        }
    }

    /// Advance by `dt` \[s\] towards `command`; the output is clipped to [lo, hi] (a critically damped filter
    /// overshoots only from a non-zero initial rate).
    pub fn step(&mut self, command: f64, dt: f64, lo: f64, hi: f64) -> (f64, f64) {
        // exact solution of the critically damped system with constant input over dt
        let w = self.omega;
        let x0 = self.alpha - command;
        let v0 = self.alpha_dot;
        if self.decay.0 != dt {
            self.decay = (dt, (-w * dt).exp());
        }
        let e = self.decay.1;
        let x = (x0 + (v0 + w * x0) * dt) * e;
        let v = (v0 - (v0 + w * x0) * w * dt) * e;
        let unclipped = command + x;
        self.alpha = unclipped.clamp(lo, hi);
        self.alpha_dot = if unclipped == self.alpha { v } else { 0.0 };
        (self.alpha, self.alpha_dot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sync_error_only_when_the_task_outruns_the_null_space_against_it() {
        assert_eq!(sync_error(2.0, -1.0), 3.0);
        assert_eq!(sync_error(0.5, -1.0), 0.0, "null space wins");
        assert_eq!(sync_error(2.0, 1.0), 0.0, "same sign");
        assert_eq!(sync_error(-2.0, -1.0), 0.0, "both decrease H");
        assert_eq!(sync_error(0.0, -1.0), 0.0);
        // sign(0) = 0: a null space at rest does not share the task's sign
        assert_eq!(sync_error(2.0, 0.0), 2.0);
        assert_eq!(sync_error(-2.0, -0.0), -2.0);
        assert_eq!(sync_error(0.0, 0.0), 0.0);
    }

    #[test]
    fn filter_is_continuous_critically_damped_and_bounded() {
        let mut f = AlphaFilter::new(0.02);
        let dt = 1e-3;
        let mut prev = f.alpha;
        let mut max_jump: f64 = 0.0;
        for k in 0..400 {
            let cmd = if (k / 100) % 2 == 0 { 0.3 } else { 1.0 };
            let (a, _) = f.step(cmd, dt, 0.3, 1.0);
            assert!((0.3..=1.0).contains(&a));
            max_jump = max_jump.max((a - prev).abs());
            prev = a;
        }
        // a step of 0.7 spreads over many samples: the largest per-step change is far below the step
        assert!(max_jump < 0.02, "max per-step change {max_jump}");
        // after 10 time constants it has settled with no overshoot
        let mut f = AlphaFilter::new(0.02);
        let mut min_seen: f64 = 1.0;
        for _ in 0..200 {
            min_seen = min_seen.min(f.step(0.5, dt, 0.3, 1.0).0);
        }
        assert!(min_seen >= 0.5 - 1e-12 && (f.alpha - 0.5).abs() < 1e-3);
    }
}
