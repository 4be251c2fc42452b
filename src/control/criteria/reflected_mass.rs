//! Reflected mass m_u [kg] at the task frame along the path direction (Khatib 1995): the criterion of the paper.

use super::Criterion;
use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::robot::algorithms;
use crate::robot::model::Model;
use nalgebra::{DVector, Vector3};

/// Reflected mass m_u \[kg\] at the task frame along the path direction (Khatib 1995).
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
