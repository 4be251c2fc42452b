//! Criteria H(q) for the auxiliary task, with gradients.
//!
//! Registry: [`criterion_by_name`]. To add a criterion, implement [`Criterion`] in one file of this directory and
//! add one line to [`REGISTRY`] (`tests/extending.rs` checks the joint-limit criterion added this way).

mod joint_limits;
mod reflected_mass;

pub use joint_limits::JointLimits;
pub use reflected_mass::ReflectedMass;

use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::robot::model::Model;
use nalgebra::{DVector, Vector3};

/// A differentiable criterion to be minimised in the null space.
pub trait Criterion: Send + Sync {
    /// registry name
    fn name(&self) -> &'static str;
    /// H(q) and ∇H(q) into `grad`, at the state in `terms` (after [`TaskTerms::update`]). `direction` is the
    /// unit direction of the current path segment (criteria may ignore it).
    fn evaluate(
        &self,
        model: &Model,
        terms: &mut TaskTerms,
        direction: &Vector3<f64>,
        grad: &mut DVector<f64>,
    ) -> Result<f64, NumericError>;
}

/// Builds a criterion.
pub type Constructor = fn() -> Box<dyn Criterion>;

/// Every criterion: (name, constructor). One line per criterion.
pub const REGISTRY: &[(&str, Constructor)] = &[
    ("reflected_mass", || Box::new(ReflectedMass)),
    ("joint_limits", || Box::new(JointLimits)),
];

/// Names of the registered criteria.
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|(n, _)| *n).collect()
}

/// Look a criterion up by name.
pub fn criterion_by_name(name: &str) -> Option<Box<dyn Criterion>> {
    REGISTRY
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, make)| make())
}
