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

pub use super::floor_params::{FloorParams, JointLimitRule};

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
