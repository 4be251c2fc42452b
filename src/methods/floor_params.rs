//! The `floor` method's parameter table `[baselines.floor]` (see `crate::methods::floor`): apart from its
//! resolver so that the driver enum can hold it without an import circle.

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
