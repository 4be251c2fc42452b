//! Checkpoints of a run in progress: the oracle evaluates a schedule that differs from its block's base only
//! from some clock τ_b on, so it resumes a copy of the base's run taken before its first step at τ ≥ τ_b
//! instead of simulating the prefix again (see `crate::run::oracle`).

use super::{Decider, Runner};
use crate::scaling::schedule::Schedule;
use std::sync::Arc;

impl Decider {
    /// A copy that commands `schedule` from here on (None unless this decider runs a schedule).
    fn resumed_with(&self, schedule: Arc<Schedule>) -> Option<Self> {
        self.schedule.as_ref()?;
        Some(Self {
            law: self.law.clone(),
            combine: self.combine,
            params: self.params,
            filter: self.filter,
            method_state: None,
            schedule: Some(schedule),
            last_command: self.last_command,
        })
    }
}

/// A copy of `v` with room for `v.capacity()` elements, so that the resumed run's steps do not reallocate.
fn with_room<T: Clone>(v: &[T], capacity: usize) -> Vec<T> {
    let mut copy = Vec::with_capacity(capacity.max(v.len()));
    copy.extend_from_slice(v);
    copy
}

impl<'a> Runner<'a> {
    /// Clock τ before the next step \[s\].
    pub fn clock(&self) -> f64 {
        self.clock
    }

    /// A copy of this run in progress that goes on with the open-loop `schedule` instead of its own (None
    /// unless this run is driven by a schedule). Every state the next steps read is copied (plant, α filter,
    /// stack with its warm starts, energy tank, the samples so far), so when `schedule` commands bit for bit
    /// what this run's schedule commanded at every step so far, the copy's remaining steps and result are
    /// those of a whole run of `schedule` (`tests/oracle_checkpoint.rs`).
    pub fn resumed_with(&self, schedule: Arc<Schedule>) -> Option<Self> {
        let decider = self.decider.resumed_with(schedule)?;
        Some(Self {
            model: self.model,
            case: self.case,
            crit: self.crit.clone(),
            path: self.path.clone(),
            stack: self.stack.clone(),
            decider,
            criterion_on: self.criterion_on,
            curvature_step: self.curvature_step,
            q_start: self.q_start.clone(),
            sim: self.sim.clone(),
            tau: self.tau.clone(),
            nominal: self.nominal,
            clock: self.clock,
            cycle_time: self.cycle_time,
            steps: self.steps,
            max_steps: self.max_steps,
            samples: with_room(&self.samples, self.samples.capacity()),
            joint_trace: with_room(&self.joint_trace, self.joint_trace.capacity()),
            level_log: self.level_log.clone(),
            durations: with_room(&self.durations, self.durations.capacity()),
            last_segment: self.last_segment,
            counts: self.counts,
            concave_steps: self.concave_steps,
            inputs: self.inputs,
            energy: self.energy.clone(),
            energy_on: self.energy_on,
            last_step_cost: self.last_step_cost,
            commands: self.commands.clone(),
        })
    }
}
