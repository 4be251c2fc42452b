//! `floor`: how low the objective can go at all, whatever the time — the lower end of every clock method's
//! scale (family clock, offline).
//!
//! Two numbers, both independent of any schedule search:
//! - **the manifold floor** `floor_h_mean_sigma` [units of H]: J_floor = Σ_k l_k ∫₀¹ min_{q ∈ M_k(σ)} H(q, u_k) dσ
//!   / Σ_k l_k, with M_k(σ) the self-motion manifold of the primary task at segment k's pose x_k(σ) = p_k +
//!   σ(p_{k+1} − p_k) (the path's orientation), u_k its direction and l_k its length: the mean over σ
//!   (weighted as `h_mean_sigma`) of the best H any configuration on the path reaches, on any branch of the
//!   manifold, whether or not self-motion can get there from where a run is. It bounds from below every run
//!   that tracks the path, at any cycle time. By default the joint limits are ignored (`joint_limits =
//!   "ignored"`): no controller here keeps them (runs beyond them are flagged), so only then is the floor a
//!   bound on every run; `"kept"` minimises over the part inside the limits shrunk by the searches' margin,
//!   where a descent stops at the first point of a limit it meets (minima on a limit are then approached from
//!   inside only, and the value is not a bound).
//!   The global minimum at a pose is the best of a multistart of the H_d descent
//!   (`crate::control::hd_search`, run to convergence): from `starts` seeded configurations (the experiment's
//!   IK seed, then uniform in the joint limits, or in [−π, π] per joint when they are ignored), each brought
//!   onto the pose by inverse kinematics, and from each distinct minimiser found at the segment's previous
//!   pose (continuation along σ); ∫ dσ is the trapezoid over `samples_per_segment` + 1 poses per segment.
//!   `tests/floor.rs` checks the minimum at each pose against a brute-force grid over the planar 4R's manifold.
//! - **the slowest run**: the case's own metrics are those of the closed-loop run at α ≡ α_min (the most
//!   time the family of schedules may spend everywhere).
//!
//! Resolution is stated, not assumed: `floor_start_sensitivity` is how much lower the floor is with every
//! search than with the first half of the fresh starts alone (0 when half the starts already find every
//! minimum); `floor_unreached_starts` counts the starts inverse kinematics could not bring onto their pose,
//! `floor_unconverged_searches` the descents that spent their iterations (their end point is on the manifold
//! and is used) and `floor_failed_searches` the descents that failed numerically (not used).

use super::spec::{parse, to_json, Driver, ResolveInput, Resolved};
use serde::{Deserialize, Serialize};

/// `[baselines.floor]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct FloorParams {
    /// intervals of the trapezoid in σ on each segment (poses: one more) (default 10)
    pub samples_per_segment: usize,
    /// fresh seeded starts of the multistart at each pose (default 64; the first is the experiment's own IK seed)
    pub starts: usize,
    /// seed of the starts (default 1)
    pub seed: u64,
    /// "ignored" (default): the manifold without the joint limits, a bound on every run (no controller keeps
    /// the limits; runs beyond them are flagged); "kept": only the part inside the limits shrunk by the
    /// searches' margin (a descent stops where it meets a limit, so minima on a limit are approached from
    /// inside only)
    pub joint_limits: JointLimitRule,
}

/// Which part of the self-motion manifold the floor minimises over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointLimitRule {
    Ignored,
    Kept,
}

impl Default for FloorParams {
    fn default() -> Self {
        Self {
            samples_per_segment: 10,
            starts: 64,
            seed: 1,
            joint_limits: JointLimitRule::Ignored,
        }
    }
}

pub fn resolve(r: &ResolveInput) -> Result<Resolved, String> {
    let p: FloorParams = parse(r.table)?;
    if !(1..=1000).contains(&p.samples_per_segment) {
        return Err(format!(
            "samples_per_segment = {}: allowed: 1 … 1000",
            p.samples_per_segment
        ));
    }
    if !(2..=256).contains(&p.starts) {
        return Err(format!(
            "starts = {}: allowed: 2 … 256 (half of them give `floor_start_sensitivity`)",
            p.starts
        ));
    }
    Ok(Resolved {
        driver: Driver::Floor {
            alpha_min: r.alpha_min,
            params: p.clone(),
        },
        params: to_json(&p),
    })
}

pub fn defaults() -> String {
    to_json(&FloorParams::default()).to_string()
}
