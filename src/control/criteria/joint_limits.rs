//! Distance from the joint-range centres (Liégeois 1977):
//! H(q) = 1/(2n) Σ_i ((q_i − q̄_i) / (q_max,i − q_min,i))², ∂H/∂q_i = (q_i − q̄_i) / (n (q_max,i − q_min,i)²),
//! q̄ the range centre; joints without finite limits contribute nothing. Dimensionless.

use super::Criterion;
use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::robot::model::Model;
use nalgebra::{DVector, Vector3};

#[derive(Clone, Copy, Debug, Default)]
pub struct JointLimits;

impl Criterion for JointLimits {
    fn name(&self) -> &'static str {
        "joint_limits"
    }
    fn evaluate(
        &self,
        model: &Model,
        terms: &mut TaskTerms,
        _direction: &Vector3<f64>,
        grad: &mut DVector<f64>,
    ) -> Result<f64, NumericError> {
        let n = model.nv as f64;
        let q = &terms.configuration;
        let mut h = 0.0;
        for i in 0..model.nv {
            let (lo, hi) = (model.lower_limits[i], model.upper_limits[i]);
            if lo.is_finite() && hi.is_finite() && hi > lo {
                let range = hi - lo;
                let d = q[i] - 0.5 * (lo + hi);
                h += d * d / (range * range) / (2.0 * n);
                grad[i] = d / (n * range * range);
            } else {
                grad[i] = 0.0;
            }
        }
        Ok(h)
    }
}
