//! How each method changes the shared controller (the fairness rule, SPEC §8): every method sees the same
//! per-step state, and changes exactly one input — the clock α ([`Input::Clock`]), the impedance set-point
//! ([`Input::SetPoint`]) or the null-space activation ([`Input::NullSpaceBlend`]).
//!
//! The QP baselines are pure math in `tsbench-baselines`; this module builds their [`Snapshot`] in one place
//! ([`MethodState::fill_snapshot`]) and applies the one shared fallback policy: when a QP does not return
//! `Solved`, the method holds its previous decision (the last s, the last q̇*) for that step, and the step is
//! counted in `qp_fail_count` (each non-solved QP) and `qp_fallback_count` (each step that held).

use crate::control::{orientation_error, TaskTerms};
use crate::experiment::ExperimentFile;
use crate::model::Model;
use crate::path::Path;
use nalgebra::{DVector, Matrix3, Rotation3, Vector3, Vector6};
use tsbench_baselines::priority_switch::{Activation, PrioritySwitch};
use tsbench_baselines::qp_relax::{QpRelax, SlackBasis};
use tsbench_baselines::qp_scaling::QpScaling;
use tsbench_baselines::{QpSettings, Snapshot};

/// Which input a method drives, with its solver state.
pub enum Baseline {
    /// α ≡ c
    Constant(f64),
    /// the clock advances by the optimal s of the scaling QP
    QpScaling(Box<QpScaling>),
    /// wall clock; the set-point is the relaxed x_r with ẋ_r = J q̇*
    QpRelax(Box<QpRelax>),
    /// wall clock; set-point from the blended cascades
    PrioritySwitch(Box<PrioritySwitch>),
    /// wall clock; the criterion torque is blended from projected to unprojected: N_H = (1 − S) Nᵀ + S I
    PriorityProjector(Activation),
}

/// What a method decided for one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// time scaling α and α̇
    Clock { alpha: f64, alpha_dot: f64 },
    /// impedance set-point (position, rotation, twist, acceleration); clock at α = 1
    SetPoint {
        position: Vector3<f64>,
        rotation: Matrix3<f64>,
        velocity: Vector6<f64>,
        acceleration: Vector6<f64>,
    },
    /// weight S of the unprojected criterion torque; clock at α = 1
    NullSpaceBlend(f64),
}

/// Per-run state shared by the baselines.
pub struct MethodState {
    pub baseline: Baseline,
    pub snap: Snapshot,
    s_prev: f64,
    x_r: Vector3<f64>,
    r_r: Matrix3<f64>,
    twist_prev: Vector6<f64>,
    qdot_star: DVector<f64>,
    twist: Vector6<f64>,
    pub qp_fail: f64,
    pub qp_fallback: f64,
    pub qp_iterations: f64,
    pub qp_solves: f64,
}

/// Build the baseline of `method` (None for the paper's methods).
pub fn baseline_for(
    exp: &ExperimentFile,
    method: &str,
    n: usize,
    m: usize,
    c: Option<f64>,
) -> Option<Baseline> {
    let settings = QpSettings::default();
    let ps = &exp.baselines.priority_switch;
    Some(match method {
        "constant" | "constant_matched" => {
            Baseline::Constant(c.unwrap_or(exp.baselines.constant.c))
        }
        "qp_scaling" => Baseline::QpScaling(Box::new(QpScaling::new(
            n,
            m,
            exp.qp_scaling_params(),
            &settings,
        ))),
        "qp_relax" => Baseline::QpRelax(Box::new(QpRelax::new(
            n,
            m,
            SlackBasis::Full,
            exp.qp_relax_params(),
            &settings,
        ))),
        "priority_switch" => Baseline::PrioritySwitch(Box::new(PrioritySwitch::new(
            n,
            m,
            exp.priority_relax_params(),
            Activation::new(ps.e_on, ps.e_off, ps.rate),
            &settings,
        ))),
        "priority_switch_projector" => {
            Baseline::PriorityProjector(Activation::new(ps.e_on, ps.e_off, ps.rate))
        }
        _ => return None,
    })
}

/// Task-row selection of a full 6-vector.
fn rows_of(terms: &TaskTerms, full: &Vector6<f64>, out: &mut DVector<f64>) {
    for (a, &r) in terms.task.rows().iter().enumerate() {
        out[a] = full[r];
    }
}

impl MethodState {
    pub fn new(
        baseline: Baseline,
        model: &Model,
        m: usize,
        start: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> Self {
        let n = model.nv;
        let mut snap = Snapshot::zeros(n, m);
        snap.q_min = DVector::from_column_slice(&model.lower_limits);
        snap.q_max = DVector::from_column_slice(&model.upper_limits);
        snap.qd_max = DVector::from_column_slice(&model.velocity_limits);
        Self {
            baseline,
            snap,
            s_prev: 1.0,
            x_r: *start,
            r_r: *rotation,
            twist_prev: Vector6::zeros(),
            qdot_star: DVector::zeros(n),
            twist: Vector6::zeros(),
            qp_fail: 0.0,
            qp_fallback: 0.0,
            qp_iterations: 0.0,
            qp_solves: 0.0,
        }
    }

    /// The one place where a snapshot is built from the shared per-step state.
    #[allow(clippy::too_many_arguments)]
    pub fn fill_snapshot(
        &mut self,
        terms: &TaskTerms,
        grad: &DVector<f64>,
        h: f64,
        h_d: f64,
        q: &DVector<f64>,
        qd: &DVector<f64>,
        dt: f64,
    ) {
        let s = &mut self.snap;
        s.mass.copy_from(&terms.data.mass_matrix);
        s.jac.copy_from(&terms.jac);
        s.grad_h.copy_from(grad);
        s.h = h;
        s.h_d = if h_d.is_finite() { h_d } else { h };
        s.q.copy_from(q);
        s.qd.copy_from(qd);
        s.dt = dt;
        s.previous_scale = self.s_prev;
    }

    fn count(&mut self, outcome: &tsbench_baselines::QpOutcome) -> bool {
        self.qp_solves += 1.0;
        self.qp_iterations += outcome.iterations as f64;
        if !outcome.status.is_solved() {
            self.qp_fail += 1.0;
        }
        outcome.status.is_solved()
    }

    /// Decide this step's input. `clock` is τ; `terms` at the measured state; the snapshot must be filled.
    pub fn decide(&mut self, path: &Path, clock: f64, terms: &TaskTerms) -> Input {
        let dt = self.snap.dt;
        let mut e_full = Vector6::zeros();
        match &mut self.baseline {
            Baseline::Constant(c) => Input::Clock {
                alpha: *c,
                alpha_dot: 0.0,
            },
            Baseline::QpScaling(qp) => {
                let r = path.reference(clock, 1.0, 0.0);
                let ep = r.position - terms.pose.translation;
                let eo = orientation_error(&path.rotation, &terms.pose.rotation);
                e_full.copy_from_slice(&[ep.x, ep.y, ep.z, eo.x, eo.y, eo.z]);
                rows_of(terms, &e_full, &mut self.snap.task_error);
                let tangent = Vector6::new(r.velocity.x, r.velocity.y, r.velocity.z, 0.0, 0.0, 0.0);
                rows_of(terms, &tangent, &mut self.snap.path_tangent);
                let v = tangent * self.s_prev;
                rows_of(terms, &v, &mut self.snap.task_velocity);
                let sol = qp.solve(&self.snap);
                let s = if self.count(&sol.outcome) {
                    sol.s
                } else {
                    self.qp_fallback += 1.0;
                    self.s_prev
                };
                let alpha_dot = (s - self.s_prev) / dt;
                self.s_prev = s;
                Input::Clock {
                    alpha: s,
                    alpha_dot,
                }
            }
            Baseline::QpRelax(_) | Baseline::PrioritySwitch(_) => {
                let r = path.reference(clock, 1.0, 0.0);
                let ep = r.position - self.x_r;
                let eo = orientation_error(&path.rotation, &self.r_r);
                e_full.copy_from_slice(&[ep.x, ep.y, ep.z, eo.x, eo.y, eo.z]);
                rows_of(terms, &e_full, &mut self.snap.task_error);
                let v = Vector6::new(r.velocity.x, r.velocity.y, r.velocity.z, 0.0, 0.0, 0.0);
                rows_of(terms, &v, &mut self.snap.task_velocity);
                rows_of(terms, &v, &mut self.snap.path_tangent);
                let solved = match &mut self.baseline {
                    Baseline::QpRelax(qp) => {
                        let out = qp.solve(&self.snap);
                        let ok = out.status.is_solved();
                        if ok {
                            self.qdot_star.copy_from_slice(qp.qdot());
                        }
                        self.qp_solves += 1.0;
                        self.qp_iterations += out.iterations as f64;
                        if !ok {
                            self.qp_fail += 1.0;
                        }
                        ok
                    }
                    Baseline::PrioritySwitch(sw) => {
                        let out = sw.solve(&self.snap);
                        for o in &out.outcomes {
                            self.qp_solves += 1.0;
                            self.qp_iterations += o.iterations as f64;
                            if !o.status.is_solved() {
                                self.qp_fail += 1.0;
                            }
                        }
                        if out.solved {
                            self.qdot_star.copy_from(sw.qdot());
                        }
                        out.solved
                    }
                    _ => unreachable!(),
                };
                if !solved {
                    self.qp_fallback += 1.0;
                }
                // ẋ_r = J_full q̇*: integrate the relaxed set-point
                for i in 0..6 {
                    self.twist[i] = (0..self.qdot_star.len())
                        .map(|j| terms.jac_full[(i, j)] * self.qdot_star[j])
                        .sum();
                }
                self.x_r += Vector3::new(self.twist[0], self.twist[1], self.twist[2]) * dt;
                let w = Vector3::new(self.twist[3], self.twist[4], self.twist[5]);
                if terms.task.dim() == 6 {
                    self.r_r = Rotation3::from_scaled_axis(w * dt).matrix() * self.r_r;
                }
                let acceleration = (self.twist - self.twist_prev) / dt;
                self.twist_prev = self.twist;
                Input::SetPoint {
                    position: self.x_r,
                    rotation: self.r_r,
                    velocity: self.twist,
                    acceleration,
                }
            }
            Baseline::PriorityProjector(act) => {
                let blend = act.update(self.snap.h - self.snap.h_d, dt);
                Input::NullSpaceBlend(blend)
            }
        }
    }

    /// The activation h of the switching methods (NaN otherwise), for logging.
    pub fn activation(&self) -> f64 {
        match &self.baseline {
            Baseline::PrioritySwitch(sw) => sw.activation.h,
            Baseline::PriorityProjector(a) => a.h,
            _ => f64::NAN,
        }
    }
}
