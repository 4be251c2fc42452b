//! An open-loop time-scaling schedule: what the offline oracle optimises.
//!
//! A schedule is an α *command* over the clock τ, and it reaches the clock exactly as a law's command does:
//! through the same critically damped α filter, clipped to [α_min, 1], with the same rule in rests
//! (`scaling.in_rests`). The command is
//!
//!   a(τ) = clip(a_ref(τ) + δ(τ) + c, α_min, 1),
//!
//! where a_ref is the reference method's own command, recorded at each of its control steps (τ_k, a_k) and
//! linear between them; δ is piecewise linear between `knots_per_segment` knots over each segment's nominal
//! moving time (both ends included, δ = 0 in rests); c is one shift, set by the equal-time map so that the
//! cycle time meets a budget. At δ = 0, c = 0 every control step of a replay sees the clock the reference saw and
//! commands the reference's a_k bit for bit (a law's command already lies in [α_min, 1]), so the reference's own schedule is a member of the family (the
//! oracle that starts there reproduces the reference exactly and can only improve on it).
//!
//! The clock and the filter do not depend on the robot, so the cycle time of a command is found by stepping the
//! clock alone ([`ClockModel::cycle_time`] in `crate::scaling::clock`, interpolated between control steps so
//! that it is continuous in c).

pub use super::clock::{ClockModel, ClockState, RecordedCommand};
use std::cell::Cell;

/// The cursors of one pass of the clock over mostly increasing τ: the recorded step, the motion and the
/// offset segment of the last τ.
#[derive(Default)]
struct Pass {
    reference: Cell<usize>,
    motion: Cell<usize>,
    offset: Cell<usize>,
}

/// One schedule of the family: the reference command, the correction knots δ and the shift c.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    reference: std::sync::Arc<RecordedCommand>,
    /// per segment: (clock at the start of its motion \[s\], its nominal moving duration \[s\])
    motions: Vec<(f64, f64)>,
    /// per segment: clock at the start of its rest \[s\] (where its offset begins)
    starts: Vec<f64>,
    knots_per_segment: usize,
    /// δ at the knots, segment after segment (`knots_per_segment` each) [-]
    pub delta: Vec<f64>,
    /// the equal-time shift c [-]
    pub shift: f64,
    /// per segment: an offset o_k added to the command from the start of segment k's rest to the start of the
    /// next one's (the last also after the path's end) [-]; the block search meets the budget with them
    pub offsets: Vec<f64>,
    /// α_min, the command's lower bound [-]
    alpha_min: f64,
}

impl Schedule {
    /// The reference's own schedule (δ = 0, c = 0) with `knots_per_segment` knots a segment on `clock`'s timeline.
    pub fn around(
        clock: &ClockModel,
        knots_per_segment: usize,
        reference: std::sync::Arc<RecordedCommand>,
    ) -> Self {
        let mut t = 0.0;
        let (mut motions, mut starts) = (Vec::new(), Vec::new());
        for &(rest, duration) in &clock.segments {
            starts.push(t);
            t += rest;
            motions.push((t, duration));
            t += duration;
        }
        Self {
            reference,
            delta: vec![0.0; motions.len() * knots_per_segment],
            offsets: vec![0.0; motions.len()],
            motions,
            starts,
            knots_per_segment: knots_per_segment.max(2),
            shift: 0.0,
            alpha_min: clock.alpha_min,
        }
    }

    /// Number of knots (the optimiser's dimension).
    pub fn len(&self) -> usize {
        self.delta.len()
    }

    pub fn is_empty(&self) -> bool {
        self.delta.is_empty()
    }

    pub fn knots_per_segment(&self) -> usize {
        self.knots_per_segment
    }

    /// Clock of knot j of segment k \[s\].
    fn knot_time(&self, k: usize, j: usize) -> f64 {
        let (start, duration) = self.motions[k];
        start + duration * j as f64 / (self.knots_per_segment - 1) as f64
    }

    /// The knots' clock times, in the order of `delta`.
    pub fn knot_times(&self) -> Vec<f64> {
        (0..self.motions.len())
            .flat_map(|k| (0..self.knots_per_segment).map(move |j| (k, j)))
            .map(|(k, j)| self.knot_time(k, j))
            .collect()
    }

    /// The knots that cancel the reference at every knot, δ_j = −a_ref(t_j): with a shift c the command is c at
    /// each knot (a constant slowdown there, the reference's own shape only between knots and in rests).
    pub fn constant_correction(&self) -> Vec<f64> {
        self.knot_times()
            .iter()
            .map(|t| -self.reference.at(*t))
            .collect()
    }

    /// δ(τ) of knot values `delta`: linear between the knots of the segment moving at τ, 0 in rests.
    fn correction(&self, delta: &[f64], tau: f64) -> f64 {
        for (k, &(start, duration)) in self.motions.iter().enumerate() {
            if tau >= start && tau < start + duration {
                return self.within_motion(delta, k, tau);
            }
        }
        0.0
    }

    /// δ(τ) at clock τ within motion k: linear between the two knots around τ.
    fn within_motion(&self, delta: &[f64], k: usize, tau: f64) -> f64 {
        let (start, duration) = self.motions[k];
        let m = self.knots_per_segment;
        let h = duration / (m - 1) as f64;
        let j = (((tau - start) / h) as usize).min(m - 2);
        let (d0, d1) = (delta[k * m + j], delta[k * m + j + 1]);
        d0 + (d1 - d0) * ((tau - start - h * j as f64) / h)
    }

    /// [`Schedule::correction`] for clocks that mostly increase from call to call (bit for bit the same):
    /// `cursor` keeps the index of the first motion that ends after the last τ (motions are ordered and
    /// disjoint, so τ lies in that one or in none).
    fn correction_from(&self, delta: &[f64], tau: f64, cursor: &Cell<usize>) -> f64 {
        let end = |k: usize| self.motions[k].0 + self.motions[k].1;
        let mut k = cursor.get().min(self.motions.len());
        if k > 0 && tau < end(k - 1) {
            k = 0;
        }
        while k < self.motions.len() && tau >= end(k) {
            k += 1;
        }
        cursor.set(k);
        match self.motions.get(k) {
            Some(&(start, _)) if tau >= start => self.within_motion(delta, k, tau),
            _ => 0.0,
        }
    }

    /// [`Schedule::offset_segment`] with a cursor: the count of segment starts ≤ the last τ.
    fn offset_segment_from(&self, tau: f64, cursor: &Cell<usize>) -> usize {
        let mut k = cursor.get().min(self.starts.len());
        if k > 0 && self.starts[k - 1] > tau {
            k = self.starts.partition_point(|s| *s <= tau);
        }
        while k < self.starts.len() && self.starts[k] <= tau {
            k += 1;
        }
        cursor.set(k);
        k.saturating_sub(1)
    }

    /// Index of the segment whose offset applies at clock τ (the last whose rest has started; the first before
    /// the path starts).
    fn offset_segment(&self, tau: f64) -> usize {
        self.starts.partition_point(|s| *s <= tau).saturating_sub(1)
    }

    /// Clock at the start of segment k's rest \[s\]: a schedule that differs from another only in the knots of
    /// segments ≥ k and their offsets commands the same before it.
    pub fn segment_start(&self, k: usize) -> f64 {
        self.starts[k]
    }

    /// The α command clip(a_ref(τ) + δ(τ) + c + o_k(τ), α_min, 1) of knots `delta`, shift `shift` and offsets
    /// `offsets` (clipped as the laws clip theirs).
    fn command_of(&self, delta: &[f64], shift: f64, offsets: &[f64], tau: f64) -> f64 {
        (self.reference.at(tau)
            + self.correction(delta, tau)
            + shift
            + offsets[self.offset_segment(tau)])
        .clamp(self.alpha_min, 1.0)
    }

    /// [`Schedule::command_of`] along a pass over mostly increasing τ (the clock passes of the equal-time map):
    /// bit for bit the same, each lookup kept by a cursor of `pass`.
    fn command_along(
        &self,
        delta: &[f64],
        shift: f64,
        offsets: &[f64],
        tau: f64,
        pass: &Pass,
    ) -> f64 {
        (self.reference.at_from(tau, &pass.reference)
            + self.correction_from(delta, tau, &pass.motion)
            + shift
            + offsets[self.offset_segment_from(tau, &pass.offset)])
        .clamp(self.alpha_min, 1.0)
    }

    /// Cycle time of knots `delta`, shift `shift` and offsets `offsets` \[s\] (see [`ClockModel::cycle_time`]).
    fn cycle_time_with(
        &self,
        clock: &ClockModel,
        delta: &[f64],
        shift: f64,
        offsets: &[f64],
    ) -> f64 {
        self.cycle_time_after(clock, clock.start(), delta, shift, offsets)
    }

    /// [`Schedule::cycle_time_with`] from clock state `state` on.
    fn cycle_time_after(
        &self,
        clock: &ClockModel,
        state: ClockState,
        delta: &[f64],
        shift: f64,
        offsets: &[f64],
    ) -> f64 {
        let pass = Pass::default();
        clock.cycle_time_from(state, |tau| {
            self.command_along(delta, shift, offsets, tau, &pass)
        })
    }

    /// This schedule's α command at clock τ (before the α filter).
    pub fn command(&self, tau: f64) -> f64 {
        self.command_of(&self.delta, self.shift, &self.offsets, tau)
    }

    /// Cycle time of knots `delta` with shift `shift` (and this schedule's offsets) \[s\] (see
    /// [`ClockModel::cycle_time`]).
    pub fn cycle_time_of(&self, clock: &ClockModel, delta: &[f64], shift: f64) -> f64 {
        self.cycle_time_with(clock, delta, shift, &self.offsets)
    }

    /// Shortest and longest cycle time of the family (every command at 1, every command at α_min) \[s\].
    pub fn cycle_time_range(clock: &ClockModel) -> (f64, f64) {
        (
            clock.cycle_time(|_| 1.0),
            clock.cycle_time(|_| clock.alpha_min),
        )
    }

    /// The equal-time map: the shift c that gives knots `delta` the cycle time `budget` (bisection on c to
    /// 1e-13; the cycle time is met to within a fraction of a control step, see `bisect_budget`; c = 0 when
    /// that already meets it exactly, so the reference's own schedule keeps c = 0). None if `delta` is not
    /// finite or the budget is outside [`Schedule::cycle_time_range`].
    pub fn equal_time(&self, clock: &ClockModel, delta: &[f64], budget: f64) -> Option<f64> {
        if delta.len() != self.delta.len() || !delta.iter().all(|d| d.is_finite()) {
            return None;
        }
        let (shortest, longest) = Self::cycle_time_range(clock);
        if !(budget >= shortest && budget <= longest) {
            return None;
        }
        bisect_budget(
            |c| self.cycle_time_of(clock, delta, c),
            self.bracket(delta),
            budget,
        )
    }

    /// The equal-time map of a block: the offsets that give knots `delta` the cycle time `budget` by one
    /// amount o added to this schedule's offsets of segments `from` onwards (bisection on o as in
    /// [`Schedule::equal_time`]; o = 0 when that already meets it exactly), so the command before
    /// [`Schedule::segment_start`]`(from)` is untouched. None if `delta` is not finite or no such o reaches the
    /// budget.
    pub fn equal_time_from(
        &self,
        clock: &ClockModel,
        delta: &[f64],
        from: usize,
        budget: f64,
    ) -> Option<Vec<f64>> {
        self.equal_time_within(clock, delta, from..self.offsets.len(), budget)
    }

    /// [`Schedule::equal_time_from`] with o added to the offsets of `segments` only: with one segment k the
    /// command changes only from [`Schedule::segment_start`]`(k)` to the next segment's start, so segment k's
    /// rest and motion take the time the budget leaves them and every later command, a function of the clock,
    /// is the same.
    pub fn equal_time_within(
        &self,
        clock: &ClockModel,
        delta: &[f64],
        segments: std::ops::Range<usize>,
        budget: f64,
    ) -> Option<Vec<f64>> {
        let from = segments.start;
        if delta.len() != self.delta.len()
            || from >= segments.end
            || segments.end > self.offsets.len()
            || !delta.iter().all(|d| d.is_finite())
        {
            return None;
        }
        let moved = |o: f64| -> Vec<f64> {
            let mut offsets = self.offsets.clone();
            offsets[segments.clone()].iter_mut().for_each(|v| *v += o);
            offsets
        };
        // the clock before segment `from` starts is the same for every o
        let pass = Pass::default();
        let prefix = clock.advance(
            clock.start(),
            |tau| self.command_along(delta, self.shift, &self.offsets, tau, &pass),
            self.starts[from],
        );
        let time = |o: f64| self.cycle_time_after(clock, prefix, delta, self.shift, &moved(o));
        let (low, high) = self.bracket(delta);
        // at o = low every command of `segments` clips to α_min, at o = high to 1
        if !(budget >= time(high) && budget <= time(low)) {
            return None;
        }
        bisect_budget(time, (low, high), budget).map(moved)
    }

    /// Clock at the end of segment k's motion \[s\] (where its samples stop being its moving ones).
    pub fn motion_end(&self, k: usize) -> f64 {
        let (start, duration) = self.motions[k];
        start + duration
    }

    /// A shift range wide enough that every command clips to α_min at its low end and to 1 at its high end.
    fn bracket(&self, delta: &[f64]) -> (f64, f64) {
        let largest = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let total = largest(&self.reference.command)
            + largest(delta)
            + largest(&self.offsets)
            + self.shift.abs();
        (-2.0 - 2.0 * total, 2.0 + 2.0 * total)
    }

    /// A copy with knots `delta` and shift `shift` (and these offsets).
    pub fn with(&self, delta: &[f64], shift: f64) -> Self {
        Self {
            delta: delta.to_vec(),
            shift,
            ..self.clone()
        }
    }

    /// A copy with offsets `offsets` (one per segment).
    pub fn with_offsets(&self, offsets: &[f64]) -> Self {
        Self {
            offsets: offsets.to_vec(),
            ..self.clone()
        }
    }

    /// Number of segments (of offsets).
    pub fn segments(&self) -> usize {
        self.offsets.len()
    }

    /// The same correction on 2m − 1 knots a segment (every old knot kept, a new one halfway between each
    /// pair): the command, hence every run, is the same up to rounding, so a finer search starts where the
    /// coarser one ended.
    pub fn refined(&self) -> Self {
        let m = self.knots_per_segment;
        let mut delta = Vec::with_capacity(self.motions.len() * (2 * m - 1));
        for k in 0..self.motions.len() {
            let d = &self.delta[k * m..(k + 1) * m];
            for j in 0..m {
                delta.push(d[j]);
                if j + 1 < m {
                    delta.push(0.5 * (d[j] + d[j + 1]));
                }
            }
        }
        Self {
            delta,
            knots_per_segment: 2 * m - 1,
            ..self.clone()
        }
    }
}

/// The shift c in `bracket` whose cycle time `time(c)` (decreasing in c) meets `budget`: c = 0 when that
/// already meets it exactly; else bisection to 1e-13, and of the bracket's last two ends the one closer to the
/// budget (the clock samples the command once a control step, so where a step's clock crosses a jump of the
/// command, at a segment's end, the cycle time jumps by a fraction of a step).
fn bisect_budget(time: impl Fn(f64) -> f64, bracket: (f64, f64), budget: f64) -> Option<f64> {
    if time(0.0) == budget {
        return Some(0.0);
    }
    let (mut a, mut b) = bracket;
    // the cycle times at a and b once a midpoint became them (each pass costs a run of the clock)
    let (mut at_a, mut at_b) = (None, None);
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        let t = time(c);
        if t > budget {
            (a, at_a) = (c, Some(t));
        } else {
            (b, at_b) = (c, Some(t));
        }
        if b - a < 1e-13 {
            break;
        }
    }
    let ta = at_a.unwrap_or_else(|| time(a));
    let tb = at_b.unwrap_or_else(|| time(b));
    Some(if (ta - budget).abs() < (tb - budget).abs() {
        a
    } else {
        b
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    use crate::control::path::RestClock;
    use crate::scaling::clock::tests::example as clock;

    #[test]
    fn the_cycle_time_is_nominal_at_one_and_the_equal_time_map_meets_the_budget() {
        let c = clock(RestClock::Scale);
        let (short, long) = Schedule::cycle_time_range(&c);
        assert!((short - 4.0).abs() < 1e-9, "{short}");
        // at α_min the clock runs at 0.3 after the filter's first few time constants
        assert!(long > 4.0 / 0.3 - 0.1 && long < 4.0 / 0.3, "{long}");
        let s = Schedule::around(&c, 5, Arc::new(RecordedCommand::constant(0.8)));
        let mut x = 0.37_f64;
        for budget in [4.5, 6.0, 9.0, 12.0] {
            let delta: Vec<f64> = (0..s.len())
                .map(|_| {
                    x = (x * 7.13 + 0.29).fract();
                    0.6 * x - 0.3
                })
                .collect();
            let shift = s.equal_time(&c, &delta, budget).unwrap();
            let t = s.cycle_time_of(&c, &delta, shift);
            assert!((t - budget).abs() < 0.5 * c.dt, "{budget}: {t}");
        }
        assert!(s.equal_time(&c, &vec![0.0; s.len()], 3.0).is_none());
        assert!(s.equal_time(&c, &vec![0.0; s.len()], 20.0).is_none());
        // the budget the schedule already meets keeps c = 0 exactly
        let own = s.cycle_time_of(&c, &s.delta, 0.0);
        assert_eq!(s.equal_time(&c, &s.delta, own), Some(0.0));
    }

    /// A reference command recorded at 1 kHz for 5 s, 0.65 ± 0.3 in a slow sine.
    fn wavy_reference() -> RecordedCommand {
        RecordedCommand {
            clock: (0..5000).map(|i| i as f64 * 1e-3).collect(),
            command: (0..5000)
                .map(|i| 0.65 + 0.3 * (i as f64 * 3e-3).sin())
                .collect(),
        }
    }

    #[test]
    fn the_constant_correction_puts_the_command_at_the_shift_on_every_knot() {
        let c = clock(RestClock::Scale);
        let s = Schedule::around(&c, 5, Arc::new(wavy_reference()));
        let delta = s.constant_correction();
        // the last knot of a segment ends its motion, where δ is no longer applied
        let m = s.knots_per_segment();
        for (i, t) in s
            .knot_times()
            .iter()
            .enumerate()
            .filter(|(i, _)| i % m != m - 1)
        {
            let a = s.command_of(&delta, 0.5, &s.offsets, *t);
            assert!((a - 0.5).abs() < 1e-12, "knot {i} at {t}: {a}");
        }
    }

    #[test]
    fn refining_keeps_the_command() {
        let c = clock(RestClock::Scale);
        let s = Schedule::around(&c, 4, Arc::new(RecordedCommand::constant(0.8)));
        let delta: Vec<f64> = (0..s.len()).map(|i| 0.05 * (i % 3) as f64 - 0.05).collect();
        let s = s.with(&delta, 0.01);
        let f = s.refined();
        assert_eq!(f.knots_per_segment(), 7);
        for i in 0..4000 {
            let tau = i as f64 * 1e-3;
            assert!((s.command(tau) - f.command(tau)).abs() < 1e-12, "{tau}");
        }
    }

    #[test]
    fn a_pass_commands_what_the_schedule_commands_bit_for_bit() {
        let c = clock(RestClock::Scale);
        let s = Schedule::around(&c, 5, Arc::new(wavy_reference()));
        let delta: Vec<f64> = (0..s.len()).map(|i| 0.04 * (i % 4) as f64 - 0.05).collect();
        let offsets: Vec<f64> = (0..s.segments()).map(|k| 0.01 * k as f64).collect();
        let pass = Pass::default();
        // forwards over the whole timeline and past its end, then jumps back and forth
        let taus = (0..5200)
            .map(|i| i as f64 * 1e-3 - 0.05)
            .chain([0.3, 2.0, 0.0, 4.9, 1.25, 1.25, -1.0, 3.0]);
        for tau in taus {
            assert_eq!(
                s.command_along(&delta, 0.02, &offsets, tau, &pass)
                    .to_bits(),
                s.command_of(&delta, 0.02, &offsets, tau).to_bits(),
                "{tau}"
            );
        }
    }
}
