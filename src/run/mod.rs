//! One case, one step loop: set-up (path, start configuration) → per step: terms → levels and criterion →
//! the method decides one [`Input`](crate::methods::Input) → shared controllers → plant → sample; then the metrics of the samples.
//!
//! A single auxiliary task is the hierarchy with no auxiliary task levels ([`stack::Stack`]); every law and
//! every baseline goes through this loop on every experiment the method table allows.

pub mod block_search;
pub mod cancel;
pub mod case;
mod checkpoint;
mod decider;
pub mod diagnose;
pub mod energy;
pub mod floor;
mod level_stack;
pub mod matched;
pub mod metrics;
pub mod min_time;
pub mod oracle;
mod oracle_problem;
pub mod result;
pub mod setup;
pub mod stack;
pub mod trace;

pub use case::{Case, CaseKey};
pub use result::{CaseResult, Sample};

use crate::control::criteria::{criterion_by_name, Criterion};
use crate::control::levels::MAX_LEVELS;
use crate::control::orientation_error;
use crate::control::path::{Path, RestClock};
use crate::methods::table::Driver;
use crate::robot::model::Model;
use crate::scaling::laws::LawInputs;
use crate::scaling::CurvatureProbe;
use crate::sim::{SimSettings, Simulator};
use metrics::{
    along_path_lag, compute_metrics, level_metrics, limit_margin, task_diff, task_distance,
    torque_fraction, velocity_fraction, LevelRecord,
};
use nalgebra::DVector;
use stack::{SearchCounts, Stack};

/// Why a case did not produce a result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// the set-up failed; `key` names the experiment key to change
    #[error("`{key}`: {message}")]
    Setup { key: &'static str, message: String },
    /// a numerical failure at time t
    #[error("`simulation`: t = {t:.3} s: {message}")]
    Numeric {
        t: f64,
        message: String,
        /// the trace up to the failure, as the CSV a finished case writes (with a `failed` note)
        partial_trace: Option<String>,
    },
    /// the trajectory clock did not reach the end of the path
    #[error("`simulation`: the clock did not reach the end of the path within {steps} steps")]
    ClockStalled { steps: usize },
    /// the time-scaling law could not compute its command at time t
    #[error("the time-scaling law failed at t = {t:.3} s: {message}")]
    Law { t: f64, message: String },
    /// the study was asked to stop (see [`cancel`])
    #[error("cancelled at t = {t:.3} s")]
    Cancelled { t: f64 },
}

/// Largest number of samples reserved up front (a longer run grows its buffers).
const RESERVE_LIMIT: usize = 1 << 20;

/// Run one case.
pub fn run(model: &Model, case: &Case) -> Result<CaseResult, RunError> {
    run_given_reference(model, case, None)
}

/// Run one case; a matched constant takes its reference's cycle time from `reference_cycle_time` when given
/// (the reference case of exactly these settings already ran, see [`Case::matched_reference_of`]).
pub fn run_given_reference(
    model: &Model,
    case: &Case,
    reference_cycle_time: Option<f64>,
) -> Result<CaseResult, RunError> {
    match &case.driver {
        Driver::Matched {
            reference,
            tol,
            in_rests,
            ..
        } => matched::run_matched(
            model,
            case,
            reference,
            *tol,
            *in_rests,
            reference_cycle_time,
        ),
        Driver::Oracle {
            reference, params, ..
        } => oracle::run_oracle(model, case, reference, params),
        Driver::Floor { alpha_min, params } => floor::run_floor(model, case, *alpha_min, params),
        driver => run_driver(model, case, driver, None),
    }
}

pub(crate) use decider::Decision;
use decider::{path_tangent, Decider};

/// What one control step decided and commanded, at its state.
#[derive(Clone, Copy)]
struct StepOutcome<'s> {
    d: &'s Decision,
    /// time [s] and trajectory clock τ [s]
    t: f64,
    clock: f64,
    q: &'s DVector<f64>,
    qd: &'s DVector<f64>,
    /// commanded torque [N·m]
    tau: &'s DVector<f64>,
    /// h′_n of the step (None for laws that do not compute it)
    curvature: Option<f64>,
    /// energy tank after the step [J]
    tank: f64,
}

/// The sample of one step (after the torque of that step).
fn sample(
    model: &Model,
    task: crate::control::TaskSpace,
    stack: &Stack,
    path: &Path,
    step: &StepOutcome,
) -> Sample {
    let StepOutcome {
        d,
        t,
        clock,
        q,
        qd,
        tau,
        curvature,
        tank,
    } = *step;
    let (h, hd, grad) = stack.criterion();
    let r = path.reference(clock, d.alpha, d.alpha_dot);
    let pose = stack.terms().pose;
    let seg = &path.segments[r.point.segment];
    let (h2, hd2, x2) = match stack {
        Stack::Levels(s) if s.levels.criterion_level() > 1 => {
            (Some(s.levels.values[1]), Some(s.hd[1]), Some(s.levels.x[1]))
        }
        _ => (None, None, None),
    };
    Sample {
        t,
        clock,
        segment: r.point.segment,
        moving: !r.point.resting && r.point.sigma < 1.0,
        sigma: r.point.sigma,
        alpha: d.alpha,
        h,
        hd,
        hdot: grad.dot(qd),
        path_dev: task_distance(task, seg, &pose.translation),
        orient_dev: if task.dim() == 6 {
            orientation_error(&path.rotation, &pose.rotation).norm()
        } else {
            0.0
        },
        track_err: task_diff(task, &(d.reference.position - pose.translation)),
        lag: along_path_lag(task, seg, r.point.sigma, &pose.translation),
        tau_frac: torque_fraction(model, tau),
        qd_frac: velocity_fraction(model, qd),
        qmargin: limit_margin(model, q),
        h2,
        hd2,
        x2,
        curvature,
        ref_speed: r.velocity.norm(),
        tank: d.on_clock.then_some(tank),
        ee: [pose.translation.x, pose.translation.y, pose.translation.z],
    }
}

/// Run `driver` on the settings of `case`; `constant` is recorded as `constant_c` (the matching search).
pub fn run_driver(
    model: &Model,
    case: &Case,
    driver: &Driver,
    constant: Option<f64>,
) -> Result<CaseResult, RunError> {
    let mut runner = Runner::new(model, case, driver)?;
    loop {
        match runner.step() {
            Ok(StepStatus::Running) => {}
            Ok(StepStatus::Finished) => break,
            Err(e) => return Err(runner.failed(e)),
        }
    }
    runner.finish(constant)
}

/// Whether a case goes on after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    Running,
    /// the settle time after the clock reached the end of the path has passed
    Finished,
}

/// One case in progress: the state of the step loop between steps. [`run_driver`] steps it to the end; the
/// benches step it to time exactly what a run's control step computes.
pub struct Runner<'a> {
    model: &'a Model,
    case: &'a Case,
    crit: std::sync::Arc<dyn Criterion>,
    path: Path,
    stack: Stack,
    decider: Decider,
    criterion_on: bool,
    curvature_step: Option<CurvatureProbe>,
    q_start: Vec<f64>,
    sim: Simulator<'a>,
    tau: DVector<f64>,
    nominal: f64,
    clock: f64,
    /// the instant the clock reached the end of the path [s] (None until it does)
    cycle_time: Option<f64>,
    steps: usize,
    max_steps: usize,
    samples: Vec<Sample>,
    /// q, q̇, τ of every step, 3 n values each (see [`CaseResult::joint_trace`])
    joint_trace: Vec<f32>,
    level_log: Vec<LevelRecord>,
    durations: Vec<f32>,
    last_segment: usize,
    counts: SearchCounts,
    /// steps at which a law saw a constrained maximum (h′_n < 0)
    concave_steps: f64,
    inputs: [LawInputs; MAX_LEVELS],
    energy: energy::EnergyMonitor,
    /// whether `energy` follows the run (see [`Runner::without_energy_monitor`])
    energy_on: bool,
    last_step_cost: std::time::Duration,
    /// the α command of every step, when asked for ([`Runner::recording_commands`])
    commands: Option<Vec<f64>>,
}

impl<'a> Runner<'a> {
    /// Set up `case` run by `driver`: path, start configuration, stack, method state.
    pub fn new(model: &'a Model, case: &'a Case, driver: &Driver) -> Result<Self, RunError> {
        let st = &case.settings;
        let n = model.nv;
        let crit: std::sync::Arc<dyn Criterion> = criterion_by_name(&st.criterion)
            .expect("validated at load")
            .into();
        let path = setup::build_path(st, model);
        let stack = Stack::new(model, st);
        let q0 =
            setup::start_configuration(model, st, crit.as_ref(), &path, &stack).map_err(|e| {
                RunError::Setup {
                    key: e.key,
                    message: e.message,
                }
            })?;
        let decider = Decider::new(model, case, driver, &path);
        let mut stack = stack;
        stack.set_law_inputs(decider.schedule.is_none());
        let curvature_step = decider.curvature_probe(st);
        let settings = SimSettings {
            control_dt: st.dt,
            substeps: st.substeps,
        };
        let max_steps = case.max_steps();
        let reserve = max_steps.min(RESERVE_LIMIT);
        Ok(Self {
            model,
            case,
            criterion_on: !matches!(driver, Driver::Reference { criterion: false }),
            curvature_step,
            q_start: q0.iter().copied().collect(),
            sim: Simulator::new(model, settings, q0, DVector::zeros(n)),
            tau: DVector::zeros(n),
            nominal: path.nominal_duration(),
            clock: 0.0,
            cycle_time: None,
            steps: 0,
            max_steps,
            samples: Vec::with_capacity(reserve),
            joint_trace: Vec::with_capacity(reserve * 3 * n),
            level_log: Vec::new(),
            durations: Vec::with_capacity(reserve),
            last_segment: usize::MAX,
            counts: SearchCounts::default(),
            concave_steps: 0.0,
            inputs: [LawInputs {
                h_d: f64::NAN,
                ..Default::default()
            }; MAX_LEVELS],
            energy: energy::EnergyMonitor::new(n, st.scaling.tank_initial),
            energy_on: true,
            last_step_cost: std::time::Duration::ZERO,
            commands: None,
            crit,
            path,
            stack,
            decider,
        })
    }

    /// Switch the H_d searches off (H_d is NaN in every sample): for runs whose user reads no H_d metric.
    pub fn without_hd_search(mut self) -> Self {
        self.stack.set_hd_search(false);
        self
    }

    /// Switch the energy ledger off (no port powers, no tank, no energy metrics, `energy` None in the result)
    /// for a run driven by an open-loop schedule, which never reads the tank, whose user reads no energy
    /// metric: the oracle's evaluations. A run driven by a law keeps it (the tank law reads the tank).
    pub fn without_energy_monitor(mut self) -> Self {
        self.energy_on = self.decider.schedule.is_none();
        self
    }

    /// Keep the α command of every step (before the α filter; see [`Runner::take_commands`]).
    pub fn recording_commands(mut self) -> Self {
        self.commands = Some(Vec::with_capacity(self.samples.capacity()));
        self
    }

    /// The α commands recorded so far, one per step, taken out of the runner (empty unless
    /// [`Runner::recording_commands`]).
    pub fn take_commands(&mut self) -> Vec<f64> {
        self.commands.take().unwrap_or_default()
    }

    /// The plant's state (q, q̇, t) before the next step.
    pub fn state(&self) -> &crate::sim::State {
        &self.sim.state
    }

    /// The samples logged so far, one per step.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The controller cost of the last step (everything but the plant integration).
    pub fn last_step_cost(&self) -> std::time::Duration {
        self.last_step_cost
    }

    /// One control step: terms → levels → decision → torque → energy → sample, then the plant over Δt.
    pub fn step(&mut self) -> Result<StepStatus, RunError> {
        let t = self.sim.state.t;
        if let Some(end) = self.finished_before(t) {
            return end;
        }
        if cancel::requested() {
            return Err(RunError::Cancelled { t });
        }
        let st = &self.case.settings;
        let step_start = std::time::Instant::now();
        let numeric = |message: String| RunError::Numeric {
            t,
            message,
            partial_trace: None,
        };
        self.steps += 1;
        let (model, path, clock) = (self.model, &self.path, self.clock);
        let located = path.locate(clock);
        let u_segment = path.direction_segment(&located, st.path.u_switch);
        let u = path.segments[u_segment].direction();
        if u_segment != self.last_segment {
            self.stack.reset_searches();
            self.last_segment = u_segment;
        }
        let (q, qd) = (&self.sim.state.q, &self.sim.state.qd);
        self.stack
            .evaluate(
                model,
                self.crit.as_ref(),
                q,
                qd,
                &u,
                self.curvature_step,
                &mut self.counts,
                &mut self.inputs,
            )
            .map_err(|e| numeric(e.to_string()))?;
        if self.inputs[0].curvature < 0.0 {
            self.concave_steps += 1.0;
        }
        for x in self.inputs.iter_mut().take(self.stack.aux_levels()) {
            x.time = t;
            x.clock_remaining = (self.nominal - clock).max(0.0);
        }
        let mut d = self.decider.decide(
            self.case,
            &self.stack,
            &self.inputs,
            path,
            clock,
            q,
            qd,
            self.energy.tank,
        );
        if located.resting && d.on_clock && st.scaling.in_rests == RestClock::Nominal {
            // the reference stands still in a rest whatever α is: only the rest's duration changes
            d.alpha = 1.0;
            d.alpha_dot = 0.0;
        }
        if let Some(c) = self.commands.as_mut() {
            c.push(self.decider.last_command);
        }
        if let Some(message) = self.decider.law.as_ref().and_then(|l| l.failure()) {
            return Err(RunError::Law { t, message });
        }
        let wrench = self.stack.torque(
            &st.impedance,
            &d.reference,
            d.blend,
            qd,
            self.criterion_on,
            &mut self.tau,
        );
        if self.energy_on {
            self.energy.record(
                self.stack.terms(),
                &wrench,
                &d,
                &path_tangent(path, clock),
                qd,
                &self.tau,
                st.impedance.feedforward,
                st.dt,
            );
        }
        let curvature = self.curvature_step.map(|_| self.inputs[0].curvature);
        let outcome = StepOutcome {
            d: &d,
            t,
            clock,
            q,
            qd,
            tau: &self.tau,
            curvature,
            tank: self.energy.tank,
        };
        self.samples
            .push(sample(model, st.task, &self.stack, path, &outcome));
        for v in [q.as_slice(), qd.as_slice(), self.tau.as_slice()] {
            self.joint_trace.extend(v.iter().map(|&x| x as f32));
        }
        self.log_levels(t);
        self.last_step_cost = step_start.elapsed();
        self.durations.push(self.last_step_cost.as_secs_f32() * 1e6);
        self.sim
            .step_with(&self.tau, self.stack.terms().state_terms())
            .map_err(|e| numeric(e.to_string()))?;
        self.clock += d.alpha * st.dt;
        Ok(StepStatus::Running)
    }

    /// Whether the run ends before the step at `t`: the step budget is spent, or the settle time has passed since
    /// the clock reached the end of the path (which fixes the cycle time).
    fn finished_before(&mut self, t: f64) -> Option<Result<StepStatus, RunError>> {
        if self.steps >= self.max_steps {
            return Some(match self.cycle_time {
                None => Err(RunError::ClockStalled {
                    steps: self.max_steps,
                }),
                Some(_) => Ok(StepStatus::Finished),
            });
        }
        if self.clock >= self.nominal && self.cycle_time.is_none() {
            self.cycle_time = Some(t);
        }
        let settle = self.case.settings.settle_time;
        self.cycle_time
            .is_some_and(|end| t >= end + settle)
            .then_some(Ok(StepStatus::Finished))
    }

    /// Every level's H_l and H_{l,d} at `t`, for the hierarchy's metrics.
    fn log_levels(&mut self, t: f64) {
        if let Stack::Levels(s) = &self.stack {
            let last = s.levels.criterion_level();
            let mut values = [f64::NAN; MAX_LEVELS];
            values[..=last].copy_from_slice(&s.levels.values);
            self.level_log.push((t, values, s.hd));
        }
    }

    /// `e` with what a reader needs to diagnose it: a numerical failure gets the likely cause at the state where
    /// it happened ([`diagnose::likely_cause`]) and the trace up to it.
    pub fn failed(&self, e: RunError) -> RunError {
        match e {
            RunError::Numeric { t, message, .. } => {
                let st = &self.case.settings;
                let state = &self.sim.state;
                let cause =
                    diagnose::likely_cause(self.model, st.frame, st.task, &state.q, &state.qd);
                let trace = trace::csv(
                    &self.samples,
                    &self.joint_trace,
                    &self.model.joint_names,
                    Some(&format!("failed at t = {t:.4} s: {message}")),
                );
                RunError::Numeric {
                    t,
                    message: format!("{message} (step {}; {cause})", self.steps),
                    partial_trace: Some(trace),
                }
            }
            other => other,
        }
    }

    /// The result of a finished case; `constant` is recorded as `constant_c` (the matching search).
    pub fn finish(self, constant: Option<f64>) -> Result<CaseResult, RunError> {
        let case = self.case;
        let st = &case.settings;
        let Some(cycle_time) = self.cycle_time else {
            return Err(RunError::ClockStalled {
                steps: self.max_steps,
            });
        };
        let samples = self.samples;
        let path = &self.path;
        let mut metrics = compute_metrics(&samples, path, cycle_time, st.scaling.alpha_min);
        let q_start = DVector::from_column_slice(&self.q_start);
        metrics.insert(
            "null_space_mobility".into(),
            setup::null_space_mobility(
                self.model,
                st,
                self.crit.as_ref(),
                &q_start,
                &path.segments[0].direction(),
            ),
        );
        metrics.insert("hd_fail_count".into(), self.counts.failed);
        metrics.insert("hd_not_converged_count".into(), self.counts.not_converged);
        if self.curvature_step.is_some() {
            metrics.insert("concave_time".into(), self.concave_steps * st.dt);
        }
        crate::methods::insert_metrics(&mut metrics, self.decider.method_state.as_ref(), constant);
        if self.energy_on && self.energy.off_clock_steps == 0 {
            metrics.insert("energy_injected_scaling".into(), self.energy.injected);
            metrics.insert("tank_energy_min".into(), self.energy.tank_min);
        }
        if let Some(r) = case.scenario_redraws {
            metrics.insert("scenario_redraws".into(), r as f64);
        }
        if let Some(s) = &case.scenario {
            let random = !s.start_at_minimum;
            metrics.insert("scenario_start_random".into(), f64::from(u8::from(random)));
        }
        if let Some(law) = &self.decider.law {
            for (k, v) in law.metrics() {
                metrics.insert(k.into(), v);
            }
        }
        if let (Stack::Levels(s), Some(h)) = (&self.stack, &st.hierarchy) {
            let mut eps = vec![0.0];
            eps.extend(h.levels.iter().map(|l| l.converge_eps));
            eps.push(h.criterion_converge_eps);
            debug_assert_eq!(eps.len(), s.levels.criterion_level() + 1);
            level_metrics(&samples, &self.level_log, &eps, self.nominal, &mut metrics);
        }
        Ok(CaseResult {
            id: case.key.id(),
            key: case.key.clone(),
            method: case.method,
            params: case.params.clone(),
            samples,
            joint_trace: self.joint_trace,
            metrics,
            segment_labels: path.segments.iter().map(|s| s.label.clone()).collect(),
            q_start: self.q_start,
            q_end: self.sim.state.q.iter().copied().collect(),
            step_cost_us: result::percentiles(self.durations),
            wall_seconds: 0.0,
            energy: self.energy_on.then_some(self.energy),
            oracle: None,
        })
    }
}
