//! `constant` / `constant_matched`: α ≡ c (clock). `constant_matched` gets its c from the search in
//! [`crate::run::match_constant`].

use super::{BaselineMethod, Context, Input};
use crate::study::experiment::ExperimentFile;

pub struct Constant(pub f64);

pub fn build(
    exp: &ExperimentFile,
    _n: usize,
    _m: usize,
    c: Option<f64>,
) -> Box<dyn BaselineMethod> {
    Box::new(Constant(c.unwrap_or(exp.baselines.constant.c)))
}

impl BaselineMethod for Constant {
    fn decide(&mut self, _ctx: &mut Context) -> Input {
        Input::Clock {
            alpha: self.0,
            alpha_dot: 0.0,
        }
    }
}
