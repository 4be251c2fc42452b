//! One simulated case: robot + path + shared controllers + one method, logged at every control step, and the
//! metrics computed from that log (README "Metrics").

pub mod multitask;

use crate::control::criteria::{criterion_by_name, Criterion};
use crate::control::impedance::TaskReference;
use crate::control::path::Path;
use crate::control::redundancy::NullSpace;
use crate::control::{orientation_error, ImpedanceGains, TaskTerms};
use crate::methods::{Input, MethodState};
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use crate::scaling::laws::LawInputs;
use crate::scaling::search::{HdSearch, HdSettings, HdStatus};
use crate::scaling::{sync_error, AlphaFilter, MinimalCurvature, ScalingParams};
use crate::sim::{SimSettings, Simulator};
use crate::study::experiment::{ExperimentError, ExperimentFile};
use nalgebra::{DVector, Rotation3, Vector3, Vector6};
use std::collections::BTreeMap;

/// One logged control step.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Sample {
    /// time [s]
    pub t: f64,
    /// trajectory clock τ [s]
    pub clock: f64,
    pub segment: usize,
    /// true while the reference moves (not resting, σ < 1)
    pub moving: bool,
    pub sigma: f64,
    pub alpha: f64,
    /// H [kg]
    pub h: f64,
    /// H_d [kg]
    pub hd: f64,
    /// Ḣ = ∇H q̇ [kg/s]
    pub hdot: f64,
    /// distance of the EE from the geometric path segment [m]
    pub path_dev: f64,
    /// orientation deviation |log(R_d Rᵀ)| [rad]
    pub orient_dev: f64,
    /// |x_d − x| to the method's own reference [m]
    pub track_err: f64,
    /// along-path lag (σ_ref − σ_ee)·L of the end-effector's projection onto the segment [m]
    pub lag: f64,
    /// max_i |τ_i| / τ_max,i [-]
    pub tau_frac: f64,
    /// smallest distance of a joint to its position limit [rad]
    pub qmargin: f64,
    /// H_2 and H_{2,d} of a second priority level (NaN without a hierarchy)
    pub h2: f64,
    pub hd2: f64,
    /// task value x_2 of that level (NaN without a hierarchy)
    pub x2: f64,
}

#[derive(Clone, Debug)]
pub struct CaseResult {
    pub id: String,
    pub samples: Vec<Sample>,
    pub metrics: BTreeMap<String, f64>,
    pub segment_labels: Vec<String>,
    /// configuration at the start and at the end of the run [rad]
    pub q_start: Vec<f64>,
    pub q_end: Vec<f64>,
    /// per-step controller cost (everything but the plant integration), p50 and p99 [µs]; machine dependent,
    /// never part of `metrics`
    pub step_cost_us: [f64; 2],
}

/// p50 and p99 of per-step durations [µs].
pub(crate) fn percentiles(mut durations: Vec<f32>) -> [f64; 2] {
    if durations.is_empty() {
        return [f64::NAN; 2];
    }
    durations.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| durations[((durations.len() - 1) as f64 * p).round() as usize] as f64;
    [at(0.5), at(0.99)]
}

/// Build the path of an experiment.
/// Without `orientation_rpy` the constant orientation is that of the end-effector at the IK seed.
pub fn build_path(exp: &ExperimentFile, model: &Model) -> Path {
    let pts: Vec<(String, Vector3<f64>)> = exp
        .path
        .sequence
        .iter()
        .map(|s| {
            let p = exp
                .path
                .points
                .iter()
                .find(|p| &p.name == s)
                .expect("validated");
            (s.clone(), Vector3::from(p.position))
        })
        .collect();
    let rotation = match exp.path.orientation_rpy {
        Some([r, p, y]) => *Rotation3::from_euler_angles(r, p, y).matrix(),
        None => {
            let seed = DVector::from_iterator(
                model.nv,
                exp.path.initial_q_deg.iter().map(|d| d.to_radians()),
            );
            let mut data = crate::robot::data::Data::new(model);
            crate::robot::algorithms::forward_kinematics(model, &mut data, &seed);
            let frame = model.frame_id(&exp.ee).unwrap_or(0);
            crate::robot::algorithms::frame_placement(model, &data, frame).rotation
        }
    };
    Path::through(&pts, exp.path.peak_speed, exp.path.rest, rotation)
}

/// Inverse kinematics from `seed` onto the task pose (Newton steps with J^{M+}); `None` if it does not converge
/// or ends outside the joint limits.
pub fn solve_initial_q(
    model: &Model,
    terms: &mut TaskTerms,
    seed: &DVector<f64>,
    target: &Se3,
) -> Option<DVector<f64>> {
    let mut q = seed.clone();
    for _ in 0..200 {
        terms.update_configuration(model, &q).ok()?;
        let ep = target.translation - terms.pose.translation;
        let eo = orientation_error(&target.rotation, &terms.pose.rotation);
        let full = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        let rows = terms.task.rows();
        let mut e = Vector6::zeros();
        for (a, &r) in rows.iter().enumerate() {
            e[a] = full[r];
        }
        if e.norm() < 1e-12 {
            return crate::scaling::search::within_limits(model, &q).then_some(q);
        }
        let f = terms.lambda * e;
        let scale = (0.2 / e.norm()).min(1.0);
        for i in 0..model.nv {
            q[i] += scale
                * (0..rows.len())
                    .map(|a| terms.minv_jt[(i, a)] * f[a])
                    .sum::<f64>();
        }
    }
    None
}

/// Run one method of any experiment (single auxiliary task or hierarchy).
pub fn run(
    exp: &ExperimentFile,
    model: &Model,
    method: &str,
    file: &std::path::Path,
) -> Result<CaseResult, ExperimentError> {
    if method == "constant_matched" {
        return match_constant(exp, model, file);
    }
    run_with(exp, model, method, file, None)
}

/// Dispatch to the single-task or the hierarchy runner; `constant` overrides `baselines.constant.c`.
fn run_with(
    exp: &ExperimentFile,
    model: &Model,
    method: &str,
    file: &std::path::Path,
    constant: Option<f64>,
) -> Result<CaseResult, ExperimentError> {
    if exp.hierarchy.is_some() {
        crate::run::multitask::run_hierarchy_case(exp, model, method, file, constant)
    } else {
        run_case_with(exp, model, method, file, constant)
    }
}

/// Run one method of a single-auxiliary-task experiment on `model` (armature already applied).
/// `constant_matched` searches its constant over whole runs (see [`match_constant`]).
pub fn run_case(
    exp: &ExperimentFile,
    model: &Model,
    method: &str,
    file: &std::path::Path,
) -> Result<CaseResult, ExperimentError> {
    if method == "constant_matched" {
        return match_constant(exp, model, file);
    }
    run_case_with(exp, model, method, file, None)
}

/// `constant_matched`: the constant c ∈ [α_min, 1] whose cycle time equals that of the reference method,
/// found by the Illinois variant of regula falsi on whole runs (deterministic; |ΔT| ≤ tol or 30 runs).
pub fn match_constant(
    exp: &ExperimentFile,
    model: &Model,
    file: &std::path::Path,
) -> Result<CaseResult, ExperimentError> {
    let cfg = &exp.baselines.constant_matched;
    let target = run_with(exp, model, &cfg.reference, file, None)?.metrics["cycle_time"];
    let eval = |c: f64| -> Result<(f64, CaseResult), ExperimentError> {
        let r = run_with(exp, model, "constant_matched", file, Some(c))?;
        Ok((r.metrics["cycle_time"] - target, r))
    };
    let (mut a, mut b) = (exp.scaling.alpha_min, 1.0);
    let (mut fa, ra) = eval(a)?;
    let (mut fb, rb) = eval(b)?;
    let mut best = if fa.abs() < fb.abs() {
        (a, fa, ra)
    } else {
        (b, fb, rb)
    };
    let mut runs = 2;
    if fa * fb < 0.0 {
        let mut side = 0i8;
        while best.1.abs() > cfg.tol && runs < 30 {
            let c = (a * fb - b * fa) / (fb - fa);
            let (fc, rc) = eval(c)?;
            runs += 1;
            if fc.abs() < best.1.abs() {
                best = (c, fc, rc);
            }
            if fc * fb < 0.0 {
                (a, fa) = (b, fb);
                side = 0;
            } else {
                fa *= if side == 1 { 0.5 } else { 1.0 };
                side = 1;
            }
            (b, fb) = (c, fc);
        }
    }
    let (c, _, mut r) = best;
    r.metrics.insert("matched_c".into(), c);
    r.metrics.insert("matched_cycle_error".into(), best.1);
    r.metrics.insert("matched_runs".into(), runs as f64);
    Ok(r)
}

fn run_case_with(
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
    if exp.path.initial_q_deg.len() != n {
        return Err(invalid(
            "path.initial_q_deg",
            format!(
                "has {} entries, the robot has {n} joints",
                exp.path.initial_q_deg.len()
            ),
        ));
    }
    let crit: Box<dyn Criterion> = criterion_by_name(&exp.criterion).expect("validated");
    let path = build_path(exp, model);
    let mut terms = TaskTerms::new(model, frame, task);
    let seed = DVector::from_iterator(n, exp.path.initial_q_deg.iter().map(|d| d.to_radians()));
    let start = Se3::new(path.rotation, path.segments[0].start);
    let q0 = solve_initial_q(model, &mut terms, &seed, &start).ok_or_else(|| {
        invalid(
            "path.initial_q_deg",
            "inverse kinematics to the first point did not converge inside the joint limits".into(),
        )
    })?;
    let q0 = if exp.path.start_at_minimum {
        // every method starts from the same local minimum of H on the start pose's self-motion manifold,
        // as after a long rest under null-space control
        let mut search = HdSearch::new(
            model,
            &terms,
            HdSettings {
                max_iter: 500,
                ..exp.hd_settings()
            },
        );
        let r = search.find(
            model,
            crit.as_ref(),
            &q0,
            &start,
            &path.segments[0].direction(),
        );
        if r.status != HdStatus::Converged {
            return Err(invalid(
                "path.start_at_minimum",
                format!("the start minimum search ended with {:?}", r.status),
            ));
        }
        search.minimiser().clone()
    } else {
        q0
    };
    // `nominal` is the only method without the criterion's null-space gradient; the laws come from the registry
    let ns_on = method != "nominal";
    let law = crate::scaling::laws::by_name(method);
    let needs_curvature = law.as_ref().is_some_and(|l| l.needs_curvature());
    let gains: ImpedanceGains = exp.impedance_gains();
    let params: ScalingParams =
        exp.scaling_params(exp.law_gains(method).unwrap_or(&exp.scaling.ts_g));
    let settings = SimSettings {
        control_dt: exp.dt,
        substeps: exp.substeps,
    };
    let q_start: Vec<f64> = q0.iter().copied().collect();
    let mut sim = Simulator::new(model, settings, q0, DVector::zeros(n));
    let mut ns = NullSpace::new(n, task.dim());
    let mut hd_search = HdSearch::new(model, &terms, exp.hd_settings());
    let mut curvature = MinimalCurvature::new(model, &terms);
    let mut filter = AlphaFilter::new(params.filter_time_constant);
    let mut grad = DVector::zeros(n);
    let mut method_state =
        crate::methods::baseline_for(exp, method, n, task.dim(), constant).map(|b| {
            MethodState::new(
                b,
                model,
                task.dim(),
                &path.segments[0].start,
                &path.rotation,
            )
        });
    let mut tau_crit = DVector::zeros(n);
    let mut h_n = DVector::zeros(ns.dim());
    let (mut tau, mut tau_ns) = (DVector::zeros(n), DVector::zeros(n));
    let nominal = path.nominal_duration();
    let mut clock = 0.0;
    let mut cycle_time = f64::NAN;
    let mut samples =
        Vec::with_capacity(((nominal / params.alpha_min + exp.settle_time) / exp.dt) as usize + 16);
    let mut last_segment = usize::MAX;
    let (mut hd_failures, mut hd_not_converged) = (0.0, 0.0);
    // steps at which TS_GH saw a constrained maximum (h′_n < 0)
    let mut concave_steps = 0.0;
    let max_steps = ((nominal / params.alpha_min + exp.settle_time) / exp.dt).ceil() as usize + 10;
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
        terms
            .update(model, &sim.state.q, &sim.state.qd)
            .map_err(|e| numeric(format!("t = {t:.3} s: {e}")))?;
        let here = path.locate(clock);
        let u = path.segments[here.segment].direction();
        if here.segment != last_segment {
            hd_search.reset();
            last_segment = here.segment;
        }
        let h = crit
            .evaluate(model, &mut terms, &u, &mut grad)
            .map_err(|e| numeric(format!("t = {t:.3} s: criterion: {e}")))?;
        ns.update(&terms)
            .map_err(|e| numeric(format!("t = {t:.3} s: {e}")))?;
        ns.minimal_gradient(&grad, &mut h_n);
        let (hdot_x, hdot_ns) = ns.hdot_split(&terms, &grad, &sim.state.qd);
        let pose = terms.pose;
        let hd = hd_search.find(model, crit.as_ref(), &sim.state.q, &pose, &u);
        match hd.status {
            HdStatus::Converged => {}
            HdStatus::MaxIterations => hd_not_converged += 1.0,
            HdStatus::Failed => hd_failures += 1.0,
        }
        let e_hdot = sync_error(hdot_x, hdot_ns);
        let hess = if needs_curvature {
            curvature
                .evaluate(
                    model,
                    crit.as_ref(),
                    &ns,
                    &h_n,
                    &sim.state.q,
                    h,
                    params.hess_step,
                    &u,
                )
                .map_err(|e| numeric(format!("t = {t:.3} s: h'_n: {e}")))?
        } else {
            0.0
        };
        if hess < 0.0 {
            concave_steps += 1.0;
        }
        let law_inputs = LawInputs {
            h,
            h_d: hd.value,
            minimal_gradient_norm: h_n.norm(),
            e_hdot,
            curvature: hess,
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
                    &terms,
                    &grad,
                    h,
                    hd.value,
                    &sim.state.q,
                    &sim.state.qd,
                    exp.dt,
                );
                match ms.decide(&path, clock, &terms) {
                    Input::Clock { alpha, alpha_dot } => {
                        (alpha, alpha_dot, path_reference(alpha, alpha_dot), 0.0)
                    }
                    Input::SetPoint {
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
                    Input::NullSpaceBlend(b) => (1.0, 0.0, path_reference(1.0, 0.0), b),
                }
            }
            None => {
                let (alpha, alpha_dot) = match &law {
                    None => (1.0, 0.0),
                    Some(l) => filter.step(
                        l.command(&params, &law_inputs),
                        exp.dt,
                        params.alpha_min,
                        1.0,
                    ),
                };
                (alpha, alpha_dot, path_reference(alpha, alpha_dot), 0.0)
            }
        };
        let r = path.reference(clock, alpha, alpha_dot);
        let mm = &terms.data.mass_matrix;
        for j in 0..n {
            let damping: f64 = (0..n).map(|k| mm[(j, k)] * sim.state.qd[k]).sum();
            tau_ns[j] = -exp.nullspace.d_ns * damping
                - if ns_on {
                    exp.nullspace.k_ns * grad[j]
                } else {
                    0.0
                };
        }
        tau_crit.copy_from(&tau_ns);
        gains.torque(&terms, &reference, &mut tau_ns, &mut tau);
        if blend > 0.0 {
            // projector blend N_H = (1 − S) Nᵀ + S I: add back S times the part the projector removed
            for j in 0..n {
                tau[j] += blend * (tau_crit[j] - tau_ns[j]);
            }
        }
        let hdot = grad.dot(&sim.state.qd);
        let seg = &path.segments[r.point.segment];
        samples.push(Sample {
            t,
            clock,
            segment: r.point.segment,
            moving: !r.point.resting && r.point.sigma < 1.0,
            sigma: r.point.sigma,
            alpha,
            h,
            hd: hd.value,
            hdot,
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
            h2: f64::NAN,
            hd2: f64::NAN,
            x2: f64::NAN,
        });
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
    let mut metrics = compute_metrics(&samples, &path, cycle_time, params.alpha_min);
    metrics.insert("hd_fail_count".into(), hd_failures);
    if needs_curvature {
        metrics.insert("concave_time".into(), concave_steps * exp.dt);
    }
    crate::methods::insert_metrics(&mut metrics, method_state.as_ref(), constant);
    metrics.insert("hd_not_converged_count".into(), hd_not_converged);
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

/// Along-path lag [m]: (σ_ref − σ_ee)·L with σ_ee the projection of the end-effector onto the segment.
pub(crate) fn along_path_lag(
    task: crate::control::TaskSpace,
    seg: &crate::control::path::Segment,
    sigma_ref: f64,
    p: &Vector3<f64>,
) -> f64 {
    let p = if task == crate::control::TaskSpace::PlanarXY {
        Vector3::new(p.x, p.y, seg.start.z)
    } else {
        *p
    };
    let d = seg.end - seg.start;
    let l2 = d.norm_squared();
    if l2 == 0.0 {
        return 0.0;
    }
    let sigma_ee = ((p - seg.start).dot(&d) / l2).clamp(0.0, 1.0);
    (sigma_ref - sigma_ee) * l2.sqrt()
}

/// max_i |τ_i| / τ_max,i.
pub(crate) fn torque_fraction(model: &Model, tau: &DVector<f64>) -> f64 {
    (0..model.nv)
        .map(|i| tau[i].abs() / model.effort_limits[i])
        .fold(0.0, f64::max)
}

/// Smallest distance of any joint to its position limits [rad] (infinite for continuous joints).
pub(crate) fn limit_margin(model: &Model, q: &DVector<f64>) -> f64 {
    (0..model.nv)
        .map(|i| (q[i] - model.lower_limits[i]).min(model.upper_limits[i] - q[i]))
        .fold(f64::INFINITY, f64::min)
}

pub(crate) fn task_distance(
    task: crate::control::TaskSpace,
    seg: &crate::control::path::Segment,
    p: &Vector3<f64>,
) -> f64 {
    if task == crate::control::TaskSpace::PlanarXY {
        let q = Vector3::new(p.x, p.y, seg.start.z);
        seg.distance(&q)
    } else {
        seg.distance(p)
    }
}

pub(crate) fn task_diff(task: crate::control::TaskSpace, d: &Vector3<f64>) -> f64 {
    if task == crate::control::TaskSpace::PlanarXY {
        (d.x * d.x + d.y * d.y).sqrt()
    } else {
        d.norm()
    }
}

/// Metrics of README "Metrics" over the samples of one run.
pub fn compute_metrics(
    samples: &[Sample],
    path: &Path,
    cycle_time: f64,
    alpha_min: f64,
) -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    let nominal = path.nominal_duration();
    out.insert("cycle_time".into(), cycle_time);
    out.insert(
        "extra_time_pct".into(),
        100.0 * (cycle_time / nominal - 1.0),
    );
    let dt = if samples.len() > 1 {
        samples[1].t - samples[0].t
    } else {
        0.0
    };
    let mut weighted = (0.0, 0.0, 0.0);
    for (k, seg) in path.segments.iter().enumerate() {
        let s: Vec<&Sample> = samples
            .iter()
            .filter(|x| x.segment == k && x.moving)
            .collect();
        let m = window_metrics(&s, dt, alpha_min);
        let l = seg.length();
        weighted.0 += l * m["h_mean_sigma"];
        weighted.1 += l * m["hd_gap_mean_sigma"];
        weighted.2 += l;
        for (key, v) in m {
            out.insert(format!("{key}@seg{}", k + 1), v);
        }
    }
    let all: Vec<&Sample> = samples.iter().filter(|x| x.moving).collect();
    let mut whole = window_metrics(&all, dt, alpha_min);
    whole.insert("h_mean_sigma".into(), weighted.0 / weighted.2);
    whole.insert("hd_gap_mean_sigma".into(), weighted.1 / weighted.2);
    whole.insert(
        "h_final".into(),
        samples.last().map(|s| s.h).unwrap_or(f64::NAN),
    );
    let alpha_all = samples
        .iter()
        .map(|s| s.alpha)
        .fold(f64::INFINITY, f64::min);
    whole.insert("alpha_min".into(), alpha_all);
    // limits over the whole run, rests included
    whole.insert(
        "tau_limit_frac".into(),
        samples.iter().map(|x| x.tau_frac).fold(0.0, f64::max),
    );
    whole.insert(
        "qlimit_margin_min".into(),
        samples
            .iter()
            .map(|x| x.qmargin)
            .fold(f64::INFINITY, f64::min),
    );
    whole.insert(
        "time_at_alpha_min".into(),
        samples
            .iter()
            .filter(|s| s.alpha <= alpha_min + 1e-3)
            .count() as f64
            * dt,
    );
    out.extend(whole);
    out
}

fn window_metrics(s: &[&Sample], dt: f64, alpha_min: f64) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let mut integral = (0.0, 0.0, 0.0);
    for w in s.windows(2) {
        let ds = w[1].sigma - w[0].sigma;
        integral.0 += 0.5 * (w[0].h + w[1].h) * ds;
        integral.1 += 0.5 * ((w[0].h - w[0].hd) + (w[1].h - w[1].hd)) * ds;
        integral.2 += ds;
    }
    let span = if integral.2 > 0.0 {
        integral.2
    } else {
        f64::NAN
    };
    m.insert("h_mean_sigma".into(), integral.0 / span);
    m.insert("hd_gap_mean_sigma".into(), integral.1 / span);
    let fold_max =
        |f: &dyn Fn(&Sample) -> f64| s.iter().map(|x| f(x)).fold(f64::NEG_INFINITY, f64::max);
    m.insert("h_max".into(), fold_max(&|x| x.h));
    m.insert("h_final".into(), s.last().map(|x| x.h).unwrap_or(f64::NAN));
    m.insert(
        "hdot_pos_frac".into(),
        s.iter().filter(|x| x.hdot > 0.0).count() as f64 / s.len().max(1) as f64,
    );
    m.insert("path_dev_max".into(), fold_max(&|x| x.path_dev));
    m.insert("orient_dev_max".into(), fold_max(&|x| x.orient_dev));
    m.insert("track_err_max".into(), fold_max(&|x| x.track_err));
    m.insert(
        "alpha_min".into(),
        s.iter().map(|x| x.alpha).fold(f64::INFINITY, f64::min),
    );
    m.insert(
        "time_at_alpha_min".into(),
        s.iter().filter(|x| x.alpha <= alpha_min + 1e-3).count() as f64 * dt,
    );
    m.insert("duration".into(), s.len() as f64 * dt);
    m.insert("lag_max".into(), fold_max(&|x| x.lag.abs()));
    m.insert("tau_limit_frac".into(), fold_max(&|x| x.tau_frac));
    m.insert(
        "qlimit_margin_min".into(),
        s.iter().map(|x| x.qmargin).fold(f64::INFINITY, f64::min),
    );
    m
}
