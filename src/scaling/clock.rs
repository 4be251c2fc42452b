//! The clock alone: what drives τ apart from the command (control period, α filter, α_min, the rests), stepped
//! without the robot, and a reference command recorded per control step. The schedules of the oracle
//! (`crate::scaling::schedule`) find their cycle times here.

use crate::control::path::RestClock;
use std::cell::Cell;

/// What drives the clock apart from the command: the control period, the α filter, α_min and the rests.
#[derive(Clone, Debug, PartialEq)]
pub struct ClockModel {
    /// control period Δt \[s\]
    pub dt: f64,
    /// time constant of the α filter \[s\]
    pub filter_time_constant: f64,
    /// α_min [-]
    pub alpha_min: f64,
    /// the clock rule in rests
    pub in_rests: RestClock,
    /// per segment: (rest before it \[s\], moving duration \[s\]), nominal clock time
    pub segments: Vec<(f64, f64)>,
}

impl ClockModel {
    /// The clock model of `path` with the control period `dt` \[s\], the α filter's time constant \[s\], α_min and
    /// the rest rule.
    pub fn of(
        path: &crate::control::path::Path,
        dt: f64,
        filter_time_constant: f64,
        alpha_min: f64,
        in_rests: RestClock,
    ) -> Self {
        Self {
            dt,
            filter_time_constant,
            alpha_min,
            in_rests,
            segments: path.segments.iter().map(|s| (s.rest, s.duration)).collect(),
        }
    }

    /// Nominal duration of the timeline \[s\].
    pub fn nominal(&self) -> f64 {
        self.segments.iter().map(|(r, d)| r + d).sum()
    }

    /// Whether clock τ lies in a rest (as `Path::locate` decides it).
    fn resting(&self, tau: f64) -> bool {
        let mut t0 = 0.0;
        for &(rest, duration) in &self.segments {
            if tau < t0 + rest {
                return true;
            }
            t0 += rest + duration;
            if tau < t0 {
                return false;
            }
        }
        false
    }

    /// Cycle time \[s\] of the clock driven by `command(τ)` through the α filter: the time at which τ reaches the
    /// nominal end, interpolated linearly within the control step that crosses it (the simulated cycle time is
    /// the end of that step). `f64::INFINITY` if the clock does not get there within 1/α_min of nominal.
    pub fn cycle_time(&self, command: impl Fn(f64) -> f64) -> f64 {
        self.cycle_time_from(self.start(), command)
    }

    /// The clock at t = 0.
    pub fn start(&self) -> ClockState {
        ClockState {
            filter: super::AlphaFilter::new(self.filter_time_constant),
            clock: 0.0,
            t: 0.0,
            steps: 0,
        }
    }

    /// The clock of `state` stepped by `command(τ)` up to its first step at τ ≥ `until` (not taken): what
    /// every command that agrees with this one before `until` shares.
    pub fn advance(
        &self,
        mut state: ClockState,
        command: impl Fn(f64) -> f64,
        until: f64,
    ) -> ClockState {
        let max_steps = self.max_steps();
        while state.clock < until && state.clock < self.nominal() && state.steps < max_steps {
            let alpha = self.alpha(&mut state, &command);
            state.clock += alpha * self.dt;
            state.t += self.dt;
            state.steps += 1;
        }
        state
    }

    /// [`ClockModel::cycle_time`] from `state` on.
    pub fn cycle_time_from(&self, mut state: ClockState, command: impl Fn(f64) -> f64) -> f64 {
        let end = self.nominal();
        let max_steps = self.max_steps();
        while state.steps < max_steps {
            if state.clock >= end {
                return state.t;
            }
            let alpha = self.alpha(&mut state, &command);
            let next = state.clock + alpha * self.dt;
            if next >= end {
                return state.t + self.dt * (end - state.clock) / (next - state.clock);
            }
            state.clock = next;
            state.t += self.dt;
            state.steps += 1;
        }
        f64::INFINITY
    }

    fn max_steps(&self) -> usize {
        (self.nominal() / (self.alpha_min * self.dt)).ceil() as usize + 2
    }

    /// The α of one step: the command through the filter, 1 in a rest under the nominal rule.
    fn alpha(&self, state: &mut ClockState, command: &impl Fn(f64) -> f64) -> f64 {
        let (filtered, _) = state
            .filter
            .step(command(state.clock), self.dt, self.alpha_min, 1.0);
        if self.in_rests == RestClock::Nominal && self.resting(state.clock) {
            1.0
        } else {
            filtered
        }
    }
}

/// The clock alone between control steps: α filter, τ \[s\], t \[s\] and the steps taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockState {
    filter: super::AlphaFilter,
    clock: f64,
    t: f64,
    steps: usize,
}

/// A reference command recorded per control step: clocks (non-decreasing) and commands.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedCommand {
    pub clock: Vec<f64>,
    pub command: Vec<f64>,
}

impl RecordedCommand {
    /// A command constant in τ.
    pub fn constant(a: f64) -> Self {
        Self {
            clock: vec![0.0],
            command: vec![a],
        }
    }

    /// a_ref(τ): linear between the recorded steps, held before the first and after the last. At a recorded
    /// clock it is that step's command exactly.
    pub fn at(&self, tau: f64) -> f64 {
        self.interpolate(self.clock.partition_point(|c| *c <= tau), tau)
    }

    /// [`RecordedCommand::at`] for clocks that mostly increase from call to call: `cursor` keeps the count of
    /// recorded clocks ≤ the last τ, so a pass over a run costs O(1) a call (same value, bit for bit).
    pub fn at_from(&self, tau: f64, cursor: &Cell<usize>) -> f64 {
        let mut k = cursor.get().min(self.clock.len());
        if k > 0 && self.clock[k - 1] > tau {
            k = self.clock.partition_point(|c| *c <= tau);
        }
        while k < self.clock.len() && self.clock[k] <= tau {
            k += 1;
        }
        cursor.set(k);
        self.interpolate(k, tau)
    }

    /// The command at τ given k, the count of recorded clocks ≤ τ.
    fn interpolate(&self, k: usize, tau: f64) -> f64 {
        if k == 0 {
            return self.command[0];
        }
        let j = k - 1;
        if j + 1 >= self.clock.len() {
            return self.command[j];
        }
        let span = self.clock[j + 1] - self.clock[j];
        if span > 0.0 {
            self.command[j]
                + (self.command[j + 1] - self.command[j]) * ((tau - self.clock[j]) / span)
        } else {
            self.command[j]
        }
    }
}

#[cfg(test)]
pub(in crate::scaling) mod tests {
    use super::*;

    /// A clock of three segments ((rest, moving) [s]: (0.3, 0.8), (0.3, 1.7), (0, 0.9)) at 1 kHz.
    pub(in crate::scaling) fn example(in_rests: RestClock) -> ClockModel {
        ClockModel {
            dt: 1e-3,
            filter_time_constant: 0.02,
            alpha_min: 0.3,
            in_rests,
            segments: vec![(0.3, 0.8), (0.3, 1.7), (0.0, 0.9)],
        }
    }
    use example as clock;

    #[test]
    fn nominal_rests_take_their_nominal_time_whatever_the_command() {
        let scaled = clock(RestClock::Scale);
        let nominal = clock(RestClock::Nominal);
        let slow = |_: f64| 0.5;
        // every moving second at 0.5 costs two; the rests (0.6 s) cost 1.2 s scaled, 0.6 s nominal
        let (ts, tn) = (scaled.cycle_time(slow), nominal.cycle_time(slow));
        assert!((ts - tn - 0.6).abs() < 0.05, "{ts} vs {tn}");
    }

    #[test]
    fn a_recorded_command_is_exact_at_its_steps_and_linear_between() {
        let r = RecordedCommand {
            clock: vec![0.0, 0.001, 0.0019, 0.0031],
            command: vec![1.0, 0.9, 0.7, 0.4],
        };
        for (c, a) in r.clock.iter().zip(&r.command) {
            assert_eq!(r.at(*c).to_bits(), a.to_bits());
        }
        assert!((r.at(0.0005) - 0.95).abs() < 1e-12);
        // the cursor's pass gives the same bits, forwards, backwards and off both ends
        let cursor = Cell::new(0);
        for tau in [
            -1.0, 0.0, 0.0004, 0.001, 0.0019, 0.0025, 0.0005, 0.0031, 0.004, 0.0001,
        ] {
            assert_eq!(
                r.at_from(tau, &cursor).to_bits(),
                r.at(tau).to_bits(),
                "{tau}"
            );
        }
        assert_eq!(r.at(1.0), 0.4);
        assert_eq!(r.at(-1.0), 1.0);
    }
}
