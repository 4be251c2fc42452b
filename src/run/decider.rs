//! What each control step commands: the law's α (through the α filter), an open-loop schedule's, or the
//! method's own input, and the task reference at the resulting clock.

use super::case::{self, Case};
use super::energy;
use super::stack::Stack;
use crate::control::impedance::TaskReference;
use crate::control::levels::MAX_LEVELS;
use crate::control::path::Path;
use crate::methods::table::Driver;
use crate::methods::{Input, MethodState};
use crate::robot::model::Model;
use crate::scaling::laws::{Combine, LawInputs, TimeScalingLaw};
use crate::scaling::{AlphaFilter, CurvatureProbe, HessProbe, ScalingParams};
use nalgebra::{DVector, Vector6};

/// The reference at clock τ with scaling (α, α̇).
fn path_reference(path: &Path, clock: f64, alpha: f64, alpha_dot: f64) -> TaskReference {
    let r = path.reference(clock, alpha, alpha_dot);
    TaskReference {
        position: r.position,
        rotation: path.rotation,
        velocity: Vector6::new(r.velocity.x, r.velocity.y, r.velocity.z, 0.0, 0.0, 0.0),
        acceleration: Vector6::new(
            r.acceleration.x,
            r.acceleration.y,
            r.acceleration.z,
            0.0,
            0.0,
            0.0,
        ),
    }
}

/// One step's decision: the clock scaling (α, α̇), the impedance reference and the null-space blend S.
pub(crate) struct Decision {
    pub(super) alpha: f64,
    pub(super) alpha_dot: f64,
    pub(super) reference: TaskReference,
    pub(super) blend: f64,
    /// the reference comes from the path clock (false for set-point methods)
    pub(super) on_clock: bool,
}

/// x′ = dx_p/dτ at clock τ as a twist (the path is translational).
pub(super) fn path_tangent(path: &Path, clock: f64) -> Vector6<f64> {
    let v = path.reference(clock, 1.0, 0.0).velocity;
    Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0)
}

/// The method side of the loop: a law with its α filter, or a baseline with its snapshot, or neither.
pub(super) struct Decider {
    pub(super) law: Option<std::sync::Arc<dyn TimeScalingLaw>>,
    pub(super) combine: Option<Combine>,
    pub(super) params: ScalingParams,
    pub(super) filter: AlphaFilter,
    pub(super) method_state: Option<MethodState>,
    /// an open-loop α command a(τ) (the oracle's evaluations)
    pub(super) schedule: Option<std::sync::Arc<crate::scaling::schedule::Schedule>>,
    /// the α command of the last step before the α filter (a baseline's α; 1 for set-point methods)
    pub(super) last_command: f64,
}

impl Decider {
    pub(super) fn new(model: &Model, case: &Case, driver: &Driver, path: &Path) -> Self {
        let st = &case.settings;
        let (law, gains, combine) = match driver {
            Driver::Law {
                law,
                gains,
                combine,
            } => (Some(law.clone()), (gains.k_h, gains.k_hdot), *combine),
            _ => (None, (0.0, 0.0), None),
        };
        let params = ScalingParams {
            alpha_min: st.scaling.alpha_min,
            k_h: gains.0,
            k_hdot: gains.1,
            filter_time_constant: st.scaling.filter_time_constant,
            hess_step: st.scaling.hess_step,
        };
        let m = st.task.dim();
        let method_state = match driver {
            Driver::Baseline(factory) => Some(MethodState::new(
                factory(model.nv, m),
                model,
                m,
                &path.segments[0].start,
                &path.rotation,
            )),
            _ => None,
        };
        let schedule = match driver {
            Driver::Schedule(s) => Some(s.clone()),
            _ => None,
        };
        Self {
            law,
            combine,
            filter: AlphaFilter::new(params.filter_time_constant),
            params,
            method_state,
            schedule,
            last_command: 1.0,
        }
    }

    /// The h′_n probe if the law needs one.
    pub(super) fn curvature_probe(&self, settings: &case::CaseSettings) -> Option<CurvatureProbe> {
        self.law.as_ref().filter(|l| l.needs_curvature()).map(|_| {
            match settings.scaling.hess_probe {
                HessProbe::Fixed => CurvatureProbe::Fixed(self.params.hess_step),
                HessProbe::Paper => CurvatureProbe::Paper(settings.dt),
            }
        })
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn decide(
        &mut self,
        case: &Case,
        stack: &Stack,
        inputs: &[LawInputs; MAX_LEVELS],
        path: &Path,
        clock: f64,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        tank: f64,
    ) -> Decision {
        let dt = case.settings.dt;
        let on_path = |alpha: f64, alpha_dot: f64, blend: f64| Decision {
            alpha,
            alpha_dot,
            reference: path_reference(path, clock, alpha, alpha_dot),
            blend,
            on_clock: true,
        };
        if let Some(schedule) = &self.schedule {
            // an open-loop command reaches the clock as a law's does: through the α filter and its bounds
            let command = schedule.command(clock);
            self.last_command = command;
            let (alpha, alpha_dot) = self.filter.step(command, dt, self.params.alpha_min, 1.0);
            return on_path(alpha, alpha_dot, 0.0);
        }
        if let Some(ms) = self.method_state.as_mut() {
            let (h, hd, grad) = stack.criterion();
            ms.fill_snapshot(stack.terms(), grad, h, hd, q, qd, dt);
            return match ms.decide(path, clock, stack.terms()) {
                Input::Clock { alpha, alpha_dot } => {
                    self.last_command = alpha;
                    on_path(alpha, alpha_dot, 0.0)
                }
                Input::SetPoint {
                    position,
                    rotation,
                    velocity,
                    acceleration,
                } => Decision {
                    alpha: 1.0,
                    alpha_dot: 0.0,
                    reference: TaskReference {
                        position,
                        rotation,
                        velocity,
                        acceleration,
                    },
                    blend: 0.0,
                    on_clock: false,
                },
                Input::NullSpaceBlend(b) => on_path(1.0, 0.0, b),
            };
        }
        let (alpha, alpha_dot) = match &self.law {
            None => {
                self.last_command = 1.0;
                (1.0, 0.0)
            }
            Some(l) => {
                let command =
                    law_command(case, stack, l.as_ref(), &self.params, self.combine, inputs);
                self.last_command = command;
                let previous = self.filter.alpha;
                let filtered = self.filter.step(command, dt, self.params.alpha_min, 1.0);
                if l.tank_limited() {
                    let c =
                        energy::scaling_port_coefficient(stack.terms(), &path_tangent(path, clock));
                    let (a, ad) = energy::limit_to_tank(tank, c, dt, previous, filtered);
                    self.filter.alpha = a;
                    self.filter.alpha_dot = ad;
                    (a, ad)
                } else {
                    filtered
                }
            }
        };
        on_path(alpha, alpha_dot, 0.0)
    }
}

/// The laws' α command of one step: one α_i per auxiliary level, combined (a single level passes through).
fn law_command(
    case: &Case,
    stack: &Stack,
    law: &dyn TimeScalingLaw,
    params: &ScalingParams,
    combine: Option<Combine>,
    inputs: &[LawInputs; MAX_LEVELS],
) -> f64 {
    match stack {
        Stack::Single(_) => law.command(params, &inputs[0]),
        Stack::Levels(s) => {
            let last = s.levels.criterion_level();
            let mut alphas = [1.0; MAX_LEVELS];
            for l in 1..=last {
                let p = if l == last {
                    *params
                } else {
                    ScalingParams {
                        k_h: s.gains[l].k_h,
                        k_hdot: s.gains[l].k_hdot,
                        ..*params
                    }
                };
                alphas[l - 1] = law.command(&p, &inputs[l - 1]);
            }
            let h = case.settings.hierarchy.as_ref().expect("level stack");
            combine
                .unwrap_or(h.combine)
                .apply(&alphas[..last], &h.weights)
        }
    }
}
