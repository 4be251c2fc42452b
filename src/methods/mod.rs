//! The methods and how each changes the shared controller (the fairness rule): every method sees the
//! same per-step state, and changes exactly one input — the clock α ([`Input::Clock`]), the impedance set-point
//! ([`Input::SetPoint`]) or the null-space activation ([`Input::NullSpaceBlend`]).
//!
//! [`table`] describes every method once (name, family, label, colour, doc, parameter table, where it runs, how
//! its parameters resolve). The QP baselines are pure math in `tsbench-baselines`; this module builds their
//! [`Snapshot`] in one place ([`MethodState::fill_snapshot`]) and applies the one shared fallback policy: when a
//! QP does not return `Solved`, the method holds its previous decision (the last s, the last q̇*) for that step,
//! and the step is counted in `qp_fail_count` (each non-solved QP) and `qp_fallback_count` (each step that held).
//!
//! To add a baseline, implement [`BaselineMethod`] in one file of this directory with its parameter struct and
//! add one line to [`table::builtin`] (or to a [`table::MethodTable`] of your own).

pub mod constant;
pub mod floor;
pub mod floor_params;
pub mod oracle;
pub mod oracle_params;
pub mod priority_switch;
pub mod projector;
pub mod qp_relax;
pub mod qp_scaling;
pub mod spec;
pub mod switch_slowdown;
pub mod table;

use crate::control::path::Path;
use crate::control::{orientation_error, TaskTerms};
use crate::robot::model::Model;
use nalgebra::{DVector, Matrix3, Rotation3, Vector3, Vector6};
use tsbench_baselines::{QpOutcome, Snapshot};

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

/// QP bookkeeping shared by every method.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QpStats {
    pub fail: f64,
    pub fallback: f64,
    pub iterations: f64,
    pub solves: f64,
}

impl QpStats {
    /// Record one QP; true if it solved.
    pub fn record(&mut self, outcome: &QpOutcome) -> bool {
        self.solves += 1.0;
        self.iterations += outcome.iterations as f64;
        let ok = outcome.status.is_solved();
        if !ok {
            self.fail += 1.0;
        }
        ok
    }
}

/// The relaxed set-point x_r (with ẋ_r = J q̇*) of the set-point methods.
pub struct SetPoint {
    pub position: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    twist_prev: Vector6<f64>,
    /// last accepted q̇* (held on fallback)
    pub qdot_star: DVector<f64>,
}

impl SetPoint {
    /// Task error x_d(t) − x_r, ẋ_d(t) and x′_d into the snapshot (clock at α = 1).
    pub fn prepare(&self, snap: &mut Snapshot, path: &Path, clock: f64, terms: &TaskTerms) {
        let r = path.reference(clock, 1.0, 0.0);
        let ep = r.position - self.position;
        let eo = orientation_error(&path.rotation, &self.rotation);
        rows_of(
            terms,
            &Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z),
            &mut snap.task_error,
        );
        let v = Vector6::new(r.velocity.x, r.velocity.y, r.velocity.z, 0.0, 0.0, 0.0);
        rows_of(terms, &v, &mut snap.task_velocity);
        rows_of(terms, &v, &mut snap.path_tangent);
    }

    /// Integrate x_r with ẋ_r = J_full q̇* over dt and return the impedance set-point.
    pub fn advance(&mut self, terms: &TaskTerms, dt: f64) -> Input {
        let mut twist = Vector6::zeros();
        for i in 0..6 {
            twist[i] = (0..self.qdot_star.len())
                .map(|j| terms.jac_full[(i, j)] * self.qdot_star[j])
                .sum();
        }
        self.position += Vector3::new(twist[0], twist[1], twist[2]) * dt;
        if terms.task.dim() == 6 {
            let w = Vector3::new(twist[3], twist[4], twist[5]);
            self.rotation = Rotation3::from_scaled_axis(w * dt).matrix() * self.rotation;
        }
        let acceleration = (twist - self.twist_prev) / dt;
        self.twist_prev = twist;
        Input::SetPoint {
            position: self.position,
            rotation: self.rotation,
            velocity: twist,
            acceleration,
        }
    }
}

/// Everything a baseline may read or update at one step.
pub struct Context<'a> {
    /// the shared snapshot (filled by [`MethodState::fill_snapshot`]; task rows are the method's to set)
    pub snap: &'a mut Snapshot,
    pub path: &'a Path,
    /// trajectory clock τ \[s\]
    pub clock: f64,
    pub terms: &'a TaskTerms,
    pub setpoint: &'a mut SetPoint,
    pub stats: &'a mut QpStats,
}

/// A baseline: one decision per step.
pub trait BaselineMethod: Send {
    fn decide(&mut self, ctx: &mut Context) -> Input;
}

/// Task-row selection of a full 6-vector.
pub(crate) fn rows_of(terms: &TaskTerms, full: &Vector6<f64>, out: &mut DVector<f64>) {
    for (a, &r) in terms.task.rows().iter().enumerate() {
        out[a] = full[r];
    }
}

/// Per-run state around a baseline: snapshot, set-point, statistics.
pub struct MethodState {
    pub baseline: Box<dyn BaselineMethod>,
    pub snap: Snapshot,
    pub setpoint: SetPoint,
    pub stats: QpStats,
    previous_scale: f64,
}

impl MethodState {
    pub fn new(
        baseline: Box<dyn BaselineMethod>,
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
            setpoint: SetPoint {
                position: *start,
                rotation: *rotation,
                twist_prev: Vector6::zeros(),
                qdot_star: DVector::zeros(n),
            },
            stats: QpStats::default(),
            previous_scale: 1.0,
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
        s.previous_scale = self.previous_scale;
    }

    /// Decide this step's input (the snapshot must be filled).
    pub fn decide(&mut self, path: &Path, clock: f64, terms: &TaskTerms) -> Input {
        let mut ctx = Context {
            snap: &mut self.snap,
            path,
            clock,
            terms,
            setpoint: &mut self.setpoint,
            stats: &mut self.stats,
        };
        let input = self.baseline.decide(&mut ctx);
        if let Input::Clock { alpha, .. } = input {
            self.previous_scale = alpha;
        }
        input
    }
}

/// The QP bookkeeping metrics of a run (zeros for methods without a baseline), and the constant of
/// `constant_matched` runs.
pub fn insert_metrics(
    metrics: &mut std::collections::BTreeMap<String, f64>,
    state: Option<&MethodState>,
    constant: Option<f64>,
) {
    let stats = state.map(|m| m.stats).unwrap_or_default();
    metrics.insert("qp_fail_count".into(), stats.fail);
    metrics.insert("qp_fallback_count".into(), stats.fallback);
    metrics.insert(
        "qp_iters_mean".into(),
        if stats.solves > 0.0 {
            stats.iterations / stats.solves
        } else {
            0.0
        },
    );
    if let Some(c) = constant {
        metrics.insert("constant_c".into(), c);
    }
}
