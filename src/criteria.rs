//! Criteria H(q) for the auxiliary task, with gradients (SPEC §4).
//!
//! Registry: [`criterion_by_name`]; add a criterion by implementing [`Criterion`] in one file and adding one
//! line there.

use crate::algorithms;
use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::model::Model;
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

/// Reflected mass m_u [kg] at the task frame along the path direction (Khatib 1995).
#[derive(Clone, Copy, Debug, Default)]
pub struct ReflectedMass;

impl Criterion for ReflectedMass {
    fn name(&self) -> &'static str {
        "reflected_mass"
    }
    fn evaluate(
        &self,
        model: &Model,
        terms: &mut TaskTerms,
        direction: &Vector3<f64>,
        grad: &mut DVector<f64>,
    ) -> Result<f64, NumericError> {
        algorithms::reflected_mass_gradient(
            model,
            &mut terms.data,
            terms.frame,
            &terms.jac_full,
            direction,
            grad,
        )
    }
}

/// Names of the registered criteria.
pub const CRITERIA: &[&str] = &["reflected_mass"];

/// Look a criterion up by name.
pub fn criterion_by_name(name: &str) -> Option<Box<dyn Criterion>> {
    match name {
        "reflected_mass" => Some(Box::new(ReflectedMass)),
        _ => None,
    }
}
