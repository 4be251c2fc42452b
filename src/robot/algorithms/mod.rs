//! Rigid-body algorithms, one per file, each a free function over a constant [`Model`](crate::robot::model::Model)
//! writing into a [`Data`](crate::robot::data::Data) workspace. None allocates.
//!
//! Conventions: joint angles q \[rad\], velocities q̇ [rad/s]; frame Jacobians are 6×n with the linear rows
//! first, expressed in world-aligned axes at the frame origin (Pinocchio's LOCAL_WORLD_ALIGNED).

pub mod cholesky;
pub mod crba;
pub mod energy;
pub mod faer_cholesky;
pub mod forward_dynamics;
pub mod gravity;
pub mod jacobian;
pub mod jdot_qdot;
pub mod kinematics;
pub mod reflected_mass;
pub mod rnea;

pub use cholesky::{factor_mass_matrix, solve_mass};
pub use crba::crba;
pub use forward_dynamics::forward_dynamics;
pub use gravity::gravity;
pub use jacobian::frame_jacobian;
pub use jdot_qdot::frame_jdot_qdot;
pub use kinematics::{forward_kinematics, frame_placement};
pub use reflected_mass::{reflected_mass, reflected_mass_gradient};
pub use rnea::{nonlinear_effects, rnea};

/// Check that a slice has the model's dimension (debug aid for the public entry points).
#[inline]
pub(crate) fn check_len(what: &'static str, len: usize, n: usize) {
    assert_eq!(len, n, "{what} has length {len}, the model has {n} joints");
}
