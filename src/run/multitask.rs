//! Time scaling for multiple prioritised tasks (paper Sec. V, eq. 18–24).
//!
//! Levels: 1 = primary (Cartesian impedance), 2 … r−1 = task-space criteria H_i = ½(x_i − x_i*)² of one
//! position coordinate of a frame, r = a configuration-space criterion (e.g. reflected mass). Every auxiliary
//! level i gets α_i = 1 − (K_{H,i} e_{H,i} + K_{Ḣ,i} e_{Ḣ,i}) with e_{H,i} = H_i − H_{i,d} and e_{Ḣ,i} from
//! eq. 20–21; α = min α_i (eq. 23, method `ts_hd`) or Σ w_i α_i (eq. 24, `ts_hd_weighted`).
//! H_{i,d}: descent along −q̇_{n,i} = −J̄_i^{M+} h_{n,i} on each level independently, keeping the task values
//! of the higher levels fixed (Newton steps with the stacked Jacobian of levels < i).

use crate::control::criteria::{criterion_by_name, Criterion};
use crate::control::hierarchy::Hierarchy;
use crate::control::impedance::TaskReference;
use crate::control::{orientation_error, TaskTerms};
use crate::robot::algorithms::{frame_jacobian, frame_placement};
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use crate::run::{
    along_path_lag, build_path, compute_metrics, limit_margin, solve_initial_q, task_diff,
    task_distance, torque_fraction, CaseResult, Sample,
};
use crate::scaling::search::{HdResult, HdSettings, HdStatus};
use crate::scaling::{sync_error, AlphaFilter};
use crate::sim::{SimSettings, Simulator};
use crate::study::experiment::{ExperimentError, ExperimentFile};
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};
use std::collections::BTreeMap;

/// An auxiliary task-space level.
#[derive(Clone, Debug)]
pub struct AuxLevel {
    pub frame: usize,
    /// position coordinate 0, 1, 2
    pub axis: usize,
    /// target of that coordinate [m]
    pub target: f64,
}

/// All levels evaluated at one configuration. Level index l: 0 primary, 1..=A auxiliary task levels,
/// A+1 the criterion level.
pub struct Levels {
    pub terms: TaskTerms,
    pub hier: Hierarchy,
    pub aux: Vec<AuxLevel>,
    /// H_l (index 0 unused)
    pub values: Vec<f64>,
    /// configuration-space gradients g_l (index 0 unused)
    pub grads: Vec<DVector<f64>>,
    /// task values x_l of the auxiliary levels (index 0 unused)
    pub x: Vec<f64>,
    jac6: DMatrix<f64>,
}

impl Levels {
    pub fn new(model: &Model, terms: TaskTerms, aux: Vec<AuxLevel>) -> Self {
        let n = model.nv;
        let mut dims = vec![terms.task.dim()];
        dims.extend(aux.iter().map(|_| 1));
        let levels = dims.len() + 1;
        Self {
            hier: Hierarchy::new(n, &dims),
            terms,
            aux,
            values: vec![0.0; levels],
            grads: (0..levels).map(|_| DVector::zeros(n)).collect(),
            x: vec![0.0; levels],
            jac6: DMatrix::zeros(6, n),
        }
    }

    pub fn criterion_level(&self) -> usize {
        self.aux.len() + 1
    }

    /// Evaluate at q (with q̇: full task terms for control; without: configuration terms only).
    pub fn evaluate(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q: &DVector<f64>,
        qd: Option<&DVector<f64>>,
        u: &Vector3<f64>,
    ) -> Result<(), crate::error::NumericError> {
        match qd {
            Some(qd) => self.terms.update(model, q, qd)?,
            None => self.terms.update_configuration(model, q)?,
        }
        self.hier.jac[0].copy_from(&self.terms.jac);
        for (k, lvl) in self.aux.iter().enumerate() {
            let l = k + 1;
            frame_jacobian(model, &self.terms.data, lvl.frame, &mut self.jac6);
            let x = frame_placement(model, &self.terms.data, lvl.frame).translation[lvl.axis];
            let e = x - lvl.target;
            self.x[l] = x;
            self.values[l] = 0.5 * e * e;
            for c in 0..model.nv {
                self.hier.jac[l][(0, c)] = self.jac6[(lvl.axis, c)];
                self.grads[l][c] = e * self.jac6[(lvl.axis, c)];
            }
        }
        let d = &self.terms.data;
        self.hier.update(&d.mass_matrix, &d.mass_factor)?;
        let last = self.criterion_level();
        self.values[last] = crit.evaluate(model, &mut self.terms, u, &mut self.grads[last])?;
        Ok(())
    }
}

/// H_{l,d} search of one level (warm-started, bounded; same step control as [`crate::scaling::search`]).
pub struct LevelSearch {
    level: usize,
    settings: HdSettings,
    probe: Levels,
    q: DVector<f64>,
    q_trial: DVector<f64>,
    q_min: DVector<f64>,
    have_min: bool,
    dq: DVector<f64>,
    h: DVector<f64>,
    step: f64,
    stationarity: f64,
    primary_target: Se3,
    aux_targets: Vec<f64>,
}

impl LevelSearch {
    pub fn new(model: &Model, levels: &Levels, level: usize, settings: HdSettings) -> Self {
        let n = model.nv;
        let terms = TaskTerms::new(model, levels.terms.frame, levels.terms.task);
        let probe = Levels::new(model, terms, levels.aux.clone());
        let m = probe.hier.dims[level];
        Self {
            level,
            settings,
            probe,
            q: DVector::zeros(n),
            q_trial: DVector::zeros(n),
            q_min: DVector::zeros(n),
            have_min: false,
            dq: DVector::zeros(n),
            h: DVector::zeros(m),
            step: settings.initial_step,
            stationarity: f64::INFINITY,
            primary_target: Se3::identity(),
            aux_targets: vec![0.0; levels.aux.len() + 1],
        }
    }

    pub fn reset(&mut self) {
        self.have_min = false;
    }

    fn eval(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        trial: bool,
        u: &Vector3<f64>,
    ) -> Result<f64, crate::error::NumericError> {
        let q = std::mem::take(if trial {
            &mut self.q_trial
        } else {
            &mut self.q
        });
        let r = self.probe.evaluate(model, crit, &q, None, u);
        *(if trial {
            &mut self.q_trial
        } else {
            &mut self.q
        }) = q;
        r?;
        let l = self.level;
        self.probe
            .hier
            .minimal_gradient(l, &self.probe.grads[l], &mut self.h);
        self.probe.hier.lift(l, &self.h, &mut self.dq);
        self.dq *= -1.0;
        self.stationarity = self.dq.norm();
        let v = self.probe.values[l];
        if !v.is_finite() {
            return Err(crate::error::NumericError::NonFinite {
                what: "level criterion",
            });
        }
        Ok(v)
    }

    /// Newton steps on q_trial back onto the task values of the levels above `self.level`.
    fn project(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        u: &Vector3<f64>,
    ) -> Result<(), crate::error::NumericError> {
        let n = model.nv;
        for _ in 0..4 {
            let q = std::mem::take(&mut self.q_trial);
            let r = self.probe.evaluate(model, crit, &q, None, u);
            self.q_trial = q;
            r?;
            let t = &self.probe.terms;
            let ep = self.primary_target.translation - t.pose.translation;
            let eo = orientation_error(&self.primary_target.rotation, &t.pose.rotation);
            let full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
            // stacked error and Jacobian rows of levels 0..level−1 (at most 6 rows)
            let mut e = Vector6::zeros();
            let mut rows = 0;
            for &r in t.task.rows() {
                e[rows] = full[r];
                rows += 1;
            }
            for l in 1..self.level {
                e[rows] = self.aux_targets[l] - self.probe.x[l];
                rows += 1;
            }
            if e.norm() < 1e-12 {
                break;
            }
            let row_of = |a: usize, c: usize| -> f64 {
                let m0 = t.task.dim();
                if a < m0 {
                    t.jac[(a, c)]
                } else {
                    self.probe.hier.jac[a - m0 + 1][(0, c)]
                }
            };
            let minv = &self.probe.hier.minv;
            let mut a_mat = Matrix6::<f64>::identity();
            for a in 0..rows {
                for b in 0..rows {
                    a_mat[(a, b)] = (0..n)
                        .map(|i| {
                            row_of(a, i) * (0..n).map(|k| minv[(i, k)] * row_of(b, k)).sum::<f64>()
                        })
                        .sum();
                }
            }
            let f = a_mat
                .cholesky()
                .ok_or(crate::error::NumericError::Singular {
                    what: "stacked J M⁻¹ Jᵀ",
                    value: 0.0,
                })?
                .solve(&e);
            for i in 0..n {
                self.q_trial[i] += (0..n)
                    .map(|k| minv[(i, k)] * (0..rows).map(|a| row_of(a, k) * f[a]).sum::<f64>())
                    .sum::<f64>();
            }
        }
        Ok(())
    }

    /// Search from q_now (fixing the higher levels' task values there).
    pub fn find(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> HdResult {
        match self.find_inner(model, crit, q_now, u) {
            Ok(r) => r,
            Err(_) => {
                self.have_min = false;
                HdResult {
                    value: f64::NAN,
                    status: HdStatus::Failed,
                    iterations: 0,
                }
            }
        }
    }

    fn find_inner(
        &mut self,
        model: &Model,
        crit: &dyn Criterion,
        q_now: &DVector<f64>,
        u: &Vector3<f64>,
    ) -> Result<HdResult, crate::error::NumericError> {
        self.q.copy_from(q_now);
        let mut h_cur = self.eval(model, crit, false, u)?;
        self.primary_target = self.probe.terms.pose;
        let k = self.aux_targets.len();
        self.aux_targets.copy_from_slice(&self.probe.x[..k]);
        if self.have_min {
            self.q_trial.copy_from(&self.q_min);
            self.project(model, crit, u)?;
            let inside = crate::scaling::search::within_limits(model, &self.q_trial);
            match self.eval(model, crit, true, u) {
                Ok(hw) if hw <= h_cur && inside => {
                    self.q.copy_from(&self.q_trial);
                    h_cur = hw;
                }
                _ => h_cur = self.eval(model, crit, false, u)?,
            }
        }
        let mut iterations = 0;
        let status = loop {
            if self.stationarity < self.settings.tol {
                break HdStatus::Converged;
            }
            if iterations == self.settings.max_iter {
                break HdStatus::MaxIterations;
            }
            iterations += 1;
            self.step = self
                .step
                .min(self.settings.max_step / self.dq.norm().max(f64::MIN_POSITIVE));
            self.q_trial.copy_from(&self.q);
            self.q_trial.axpy(self.step, &self.dq, 1.0);
            self.project(model, crit, u)?;
            let inside = crate::scaling::search::within_limits(model, &self.q_trial);
            match self.eval(model, crit, true, u) {
                Ok(hn) if hn < h_cur && inside => {
                    self.q.copy_from(&self.q_trial);
                    h_cur = hn;
                    self.step *= 2.0;
                }
                _ => {
                    self.eval(model, crit, false, u)?;
                    self.step *= 0.5;
                    if self.step * self.dq.norm() < 1e-12 {
                        break HdStatus::Converged;
                    }
                }
            }
        };
        self.q_min.copy_from(&self.q);
        self.have_min = true;
        Ok(HdResult {
            value: h_cur,
            status,
            iterations,
        })
    }
}

/// Largest number of levels (primary + auxiliary + criterion) of one run.
pub const MAX_LEVELS: usize = 8;

/// One logged step of every level: (t, H_l, H_{l,d}).
type LevelRecord = (f64, [f64; MAX_LEVELS], [f64; MAX_LEVELS]);

/// How the level factors combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// α = 1 (no scaling)
    None,
    /// eq. 23
    Min,
    /// eq. 24
    Weighted,
}

/// Run one method of an experiment with a `[hierarchy]` table.
pub fn run_hierarchy_case(
    exp: &ExperimentFile,
    model: &Model,
    method: &str,
    file: &std::path::Path,
    constant: Option<f64>,
) -> Result<CaseResult, ExperimentError> {
    let invalid = |key: &str, message: String| ExperimentError::Invalid {
        path: file.to_path_buf(),
        key: key.into(),
        message,
    };
    let cfg = exp.hierarchy.as_ref().expect("hierarchy experiment");
    let n = model.nv;
    let frame = model.frame_id(&exp.ee).ok_or_else(|| {
        invalid(
            "ee",
            format!(
                "robot has no frame `{}`; frames: {}",
                exp.ee,
                model.frame_names()
            ),
        )
    })?;
    let task = exp.task_space().map_err(|m| invalid("task", m))?;
    let mut aux = Vec::new();
    for (i, l) in cfg.levels.iter().enumerate() {
        let f = model.frame_id(&l.frame).ok_or_else(|| {
            invalid(
                &format!("hierarchy.levels[{i}].frame"),
                format!(
                    "robot has no frame `{}`; frames: {}",
                    l.frame,
                    model.frame_names()
                ),
            )
        })?;
        aux.push(AuxLevel {
            frame: f,
            axis: l.axis,
            target: l.target,
        });
    }
    if exp.path.initial_q_deg.len() != n {
        return Err(invalid(
            "path.initial_q_deg",
            format!(
                "has {} entries, the robot has {n} joints",
                exp.path.initial_q_deg.len()
            ),
        ));
    }
    if aux.len() + 2 > MAX_LEVELS {
        return Err(invalid(
            "hierarchy.levels",
            format!("at most {} auxiliary task levels", MAX_LEVELS - 2),
        ));
    }
    if task.dim() + aux.len() >= n {
        return Err(invalid(
            "hierarchy.levels",
            format!(
                "{} task rows leave no redundancy on a {n}-joint robot",
                task.dim() + aux.len()
            ),
        ));
    }
    let crit: Box<dyn Criterion> = criterion_by_name(&exp.criterion).expect("validated");
    let path = build_path(exp, model);
    let mut ik_terms = TaskTerms::new(model, frame, task);
    let seed = DVector::from_iterator(n, exp.path.initial_q_deg.iter().map(|d| d.to_radians()));
    let start = Se3::new(path.rotation, path.segments[0].start);
    let q0 = solve_initial_q(model, &mut ik_terms, &seed, &start).ok_or_else(|| {
        invalid(
            "path.initial_q_deg",
            "inverse kinematics to the first point did not converge inside the joint limits".into(),
        )
    })?;
    let (aux_on, combine) = match method {
        "nominal" => (false, Combine::None),
        "ns" => (true, Combine::None),
        "ts_hd" => (true, Combine::Min),
        "ts_hd_weighted" => (true, Combine::Weighted),
        // baselines: the hierarchy's auxiliary control stays on, the method drives its own input
        other if crate::methods::names().contains(&other) => (true, Combine::None),
        other => {
            return Err(invalid(
                "methods",
                format!("`{other}` is not a hierarchy method"),
            ))
        }
    };
    let mut levels = Levels::new(model, TaskTerms::new(model, frame, task), aux);
    let last = levels.criterion_level();
    // baselines act on the criterion level (the last one); the task levels keep their hierarchical control
    let mut method_state =
        crate::methods::baseline_for(exp, method, n, task.dim(), constant).map(|b| {
            crate::methods::MethodState::new(
                b,
                model,
                task.dim(),
                &path.segments[0].start,
                &path.rotation,
            )
        });
    let mut tau_last = DVector::zeros(n);
    let mut tau_free = DVector::zeros(n);
    let gains = exp.impedance_gains();
    let alpha_min = exp.scaling.alpha_min;
    // per auxiliary level l = 1..=last: (k, d, k_h, k_hdot, converge_eps)
    let mut level_params: Vec<(f64, f64, f64, f64, f64)> = vec![(0.0, 0.0, 0.0, 0.0, 0.0)];
    for l in &cfg.levels {
        level_params.push((l.k, l.d, l.k_h, l.k_hdot, l.converge_eps));
    }
    level_params.push((
        exp.nullspace.k_ns,
        exp.nullspace.d_ns,
        exp.scaling.ts_hd.k_h,
        exp.scaling.ts_hd.k_hdot,
        cfg.criterion_converge_eps,
    ));
    let mut searches: Vec<LevelSearch> = (1..=last)
        .map(|l| LevelSearch::new(model, &levels, l, exp.hd_settings()))
        .collect();
    let q_start: Vec<f64> = q0.iter().copied().collect();
    let mut sim = Simulator::new(
        model,
        SimSettings {
            control_dt: exp.dt,
            substeps: exp.substeps,
        },
        q0,
        DVector::zeros(n),
    );
    let mut filter = AlphaFilter::new(exp.scaling.filter_time_constant);
    let (mut tau, mut tau_aux) = (DVector::zeros(n), DVector::zeros(n));
    let mut v: Vec<DVector<f64>> = levels
        .hier
        .dims
        .iter()
        .map(|&m| DVector::zeros(m))
        .collect();
    let mut scratch: Vec<DVector<f64>> = levels
        .hier
        .dims
        .iter()
        .map(|&m| DVector::zeros(m))
        .collect();
    let mut hd = [f64::NAN; MAX_LEVELS];
    let nominal = path.nominal_duration();
    let max_steps = ((nominal / alpha_min + exp.settle_time) / exp.dt).ceil() as usize + 10;
    let mut samples: Vec<Sample> = Vec::with_capacity(max_steps);
    let mut level_log: Vec<LevelRecord> = Vec::with_capacity(max_steps);
    let (mut clock, mut cycle_time) = (0.0, f64::NAN);
    let (mut hd_failures, mut hd_not_converged) = (0.0, 0.0);
    let numeric = |what: String| invalid("simulation", what);
    let mut durations: Vec<f32> = Vec::with_capacity(max_steps);
    for _ in 0..max_steps {
        let step_start = std::time::Instant::now();
        let t = sim.state.t;
        if clock >= nominal && cycle_time.is_nan() {
            cycle_time = t;
        }
        if !cycle_time.is_nan() && t >= cycle_time + exp.settle_time {
            break;
        }
        let here = path.locate(clock);
        let u = path.segments[here.segment].direction();
        levels
            .evaluate(model, crit.as_ref(), &sim.state.q, Some(&sim.state.qd), &u)
            .map_err(|e| numeric(format!("t = {t:.3} s: {e}")))?;
        for l in 0..=last {
            levels.hier.level_velocity(l, &sim.state.qd, &mut v[l]);
        }
        tau_aux.fill(0.0);
        let mut alphas = [1.0f64; MAX_LEVELS];
        for l in 1..=last {
            let (k, d, k_h, k_hdot, _) = level_params[l];
            if l == last {
                tau_last.fill(0.0);
                levels.hier.add_level_torque(
                    l,
                    if aux_on { k } else { 0.0 },
                    d,
                    &levels.grads[l],
                    &v[l],
                    &mut scratch[l],
                    &mut tau_last,
                );
                tau_aux += &tau_last;
            } else {
                levels.hier.add_level_torque(
                    l,
                    if aux_on { k } else { 0.0 },
                    d,
                    &levels.grads[l],
                    &v[l],
                    &mut scratch[l],
                    &mut tau_aux,
                );
            }
            let r = searches[l - 1].find(model, crit.as_ref(), &sim.state.q, &u);
            match r.status {
                HdStatus::Converged => {}
                HdStatus::MaxIterations => hd_not_converged += 1.0,
                HdStatus::Failed => hd_failures += 1.0,
            }
            hd[l] = r.value;
            let hdot_1 = levels.hier.rate(0, &levels.grads[l], &v[0]);
            let hdot_l = levels.hier.rate(l, &levels.grads[l], &v[l]);
            let e_h = if r.value.is_finite() {
                (levels.values[l] - r.value).max(0.0)
            } else {
                0.0
            };
            alphas[l] =
                (1.0 - (k_h * e_h + k_hdot * sync_error(hdot_1, hdot_l))).clamp(alpha_min, 1.0);
        }
        let command = match combine {
            Combine::None => 1.0,
            Combine::Min => (1..=last).map(|l| alphas[l]).fold(1.0, f64::min),
            Combine::Weighted => (1..=last).map(|l| cfg.weights[l - 1] * alphas[l]).sum(),
        };
        let path_reference = |alpha: f64, alpha_dot: f64| {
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
        };
        let (alpha, alpha_dot, reference, blend) = match method_state.as_mut() {
            Some(ms) => {
                ms.fill_snapshot(
                    &levels.terms,
                    &levels.grads[last],
                    levels.values[last],
                    hd[last],
                    &sim.state.q,
                    &sim.state.qd,
                    exp.dt,
                );
                match ms.decide(&path, clock, &levels.terms) {
                    crate::methods::Input::Clock { alpha, alpha_dot } => {
                        (alpha, alpha_dot, path_reference(alpha, alpha_dot), 0.0)
                    }
                    crate::methods::Input::SetPoint {
                        position,
                        rotation,
                        velocity,
                        acceleration,
                    } => (
                        1.0,
                        0.0,
                        TaskReference {
                            position,
                            rotation,
                            velocity,
                            acceleration,
                        },
                        0.0,
                    ),
                    crate::methods::Input::NullSpaceBlend(b) => {
                        (1.0, 0.0, path_reference(1.0, 0.0), b)
                    }
                }
            }
            None => {
                let (alpha, alpha_dot) = if combine == Combine::None {
                    (1.0, 0.0)
                } else {
                    filter.step(command, exp.dt, alpha_min, 1.0)
                };
                (alpha, alpha_dot, path_reference(alpha, alpha_dot), 0.0)
            }
        };
        let r = path.reference(clock, alpha, alpha_dot);
        if blend > 0.0 {
            // projector blend on the criterion level: (1 − S) J̄_rᵀF_r + S (−k ∇Hᵀ − d M q̇), the latter unprojected
            let (k, d, ..) = level_params[last];
            let mm = &levels.terms.data.mass_matrix;
            for j in 0..n {
                tau_free[j] = -k * levels.grads[last][j]
                    - d * (0..n).map(|c| mm[(j, c)] * sim.state.qd[c]).sum::<f64>();
                tau_aux[j] -= blend * tau_last[j];
            }
        }
        // tau_aux lies in the range of the primary's Nᵀ already, so the projection inside is a no-op for it
        gains.torque(&levels.terms, &reference, &mut tau_aux, &mut tau);
        if blend > 0.0 {
            tau.axpy(blend, &tau_free, 1.0);
        }
        let pose = levels.terms.pose;
        let seg = &path.segments[r.point.segment];
        samples.push(Sample {
            t,
            clock,
            segment: r.point.segment,
            moving: !r.point.resting && r.point.sigma < 1.0,
            sigma: r.point.sigma,
            alpha,
            h: levels.values[last],
            hd: hd[last],
            hdot: levels.grads[last].dot(&sim.state.qd),
            path_dev: task_distance(task, seg, &pose.translation),
            orient_dev: if task.dim() == 6 {
                orientation_error(&path.rotation, &pose.rotation).norm()
            } else {
                0.0
            },
            track_err: task_diff(task, &(reference.position - pose.translation)),
            lag: along_path_lag(task, seg, r.point.sigma, &pose.translation),
            tau_frac: torque_fraction(model, &tau),
            qmargin: limit_margin(model, &sim.state.q),
            h2: if last > 1 { levels.values[1] } else { f64::NAN },
            hd2: if last > 1 { hd[1] } else { f64::NAN },
            x2: if last > 1 { levels.x[1] } else { f64::NAN },
        });
        let mut values = [f64::NAN; MAX_LEVELS];
        values[..=last].copy_from_slice(&levels.values);
        level_log.push((t, values, hd));
        durations.push(step_start.elapsed().as_secs_f32() * 1e6);
        sim.step(&tau)
            .map_err(|e| numeric(format!("t = {t:.3} s: {e}")))?;
        clock += alpha * exp.dt;
    }
    if cycle_time.is_nan() {
        return Err(numeric(format!(
            "the clock did not reach the end of the path within {max_steps} steps"
        )));
    }
    let mut metrics: BTreeMap<String, f64> =
        compute_metrics(&samples, &path, cycle_time, alpha_min);
    metrics.insert("hd_fail_count".into(), hd_failures);
    metrics.insert("hd_not_converged_count".into(), hd_not_converged);
    crate::methods::insert_metrics(&mut metrics, method_state.as_ref(), constant);
    for l in 1..=last {
        let name = l + 1; // paper numbering: the primary task is level 1
        let (_, values, _) = level_log.last().expect("at least one step");
        metrics.insert(format!("h{name}_final"), values[l]);
        let eps = level_params[l].4;
        // first time after which H_l − H_{l,d} stays within eps for the rest of the run
        let mut converge = f64::NAN;
        for (t, values, hd) in level_log.iter().rev() {
            if (values[l] - hd[l]).abs() <= eps {
                converge = *t;
            } else {
                break;
            }
        }
        metrics.insert(format!("h{name}_converge_time"), converge);
        // the same instant as a path parameter (1 = only after the motion ended)
        let converge_sigma = samples
            .iter()
            .find(|s| s.t >= converge)
            .map(|s| {
                if s.moving {
                    s.sigma
                } else if s.clock >= nominal {
                    1.0
                } else {
                    0.0
                }
            })
            .unwrap_or(f64::NAN);
        metrics.insert(format!("h{name}_converge_sigma"), converge_sigma);
        // mean over σ of H_l and of H_l − H_{l,d} (trapezoid over the moving samples)
        let (mut int_h, mut int_gap, mut span) = (0.0, 0.0, 0.0);
        let moving: Vec<(&Sample, &LevelRecord)> = samples
            .iter()
            .zip(level_log.iter())
            .filter(|(s, _)| s.moving)
            .collect();
        for w in moving.windows(2) {
            let ds = w[1].0.sigma - w[0].0.sigma;
            int_h += 0.5 * (w[0].1 .1[l] + w[1].1 .1[l]) * ds;
            int_gap += 0.5 * ((w[0].1 .1[l] - w[0].1 .2[l]) + (w[1].1 .1[l] - w[1].1 .2[l])) * ds;
            span += ds;
        }
        metrics.insert(format!("h{name}_mean_sigma"), int_h / span);
        metrics.insert(format!("h{name}_gap_mean_sigma"), int_gap / span);
    }
    Ok(CaseResult {
        id: format!("{}/{}", exp.name, method),
        samples,
        metrics,
        segment_labels: path.segments.iter().map(|s| s.label.clone()).collect(),
        q_start,
        q_end: sim.state.q.iter().copied().collect(),
        step_cost_us: crate::run::percentiles(durations),
    })
}
