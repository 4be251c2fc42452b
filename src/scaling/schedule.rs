//! An open-loop time-scaling schedule over the nominal timeline: what the offline oracle optimises.
//!
//! The clock τ runs at dτ/dt = α. A schedule gives α as a function of τ: during each segment's nominal moving
//! time, u = 1/α is piecewise linear between `knots_per_segment` equally spaced knots (both ends included);
//! during rests α = 1. With u piecewise linear the cycle time is linear in the knot values,
//! T = Σ rests + Σ_segments ∫ u dτ (trapezoids, exact), so the equal-time map needs no simulation: a shift c of
//! every knot, u_j ← clip(u_j + c, 1, 1/α_min), found by bisection, puts a schedule on T = T_budget.

/// Knot times and values of one schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    /// per segment: (clock at the start of its motion [s], its nominal moving duration [s])
    segments: Vec<(f64, f64)>,
    /// rest before each segment [s]
    rests: Vec<f64>,
    knots_per_segment: usize,
    /// u = 1/α at the knots, segment after segment (knots_per_segment each), each in [1, 1/α_min]
    pub u: Vec<f64>,
    /// α_min
    alpha_min: f64,
}

/// The moving and resting parts of a path's nominal timeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Timeline {
    /// per segment: (rest before it \[s\], moving duration \[s\])
    pub segments: Vec<(f64, f64)>,
}

impl Timeline {
    /// The timeline of a path.
    pub fn of(path: &crate::control::path::Path) -> Self {
        Self {
            segments: path.segments.iter().map(|s| (s.rest, s.duration)).collect(),
        }
    }
}

impl Schedule {
    /// The schedule of constant knots `u` (one value for every knot) on `timeline`.
    pub fn constant(timeline: &Timeline, knots_per_segment: usize, u: f64, alpha_min: f64) -> Self {
        let mut clock = 0.0;
        let mut segments = Vec::new();
        let mut rests = Vec::new();
        for &(rest, duration) in &timeline.segments {
            clock += rest;
            segments.push((clock, duration));
            rests.push(rest);
            clock += duration;
        }
        Self {
            u: vec![u.clamp(1.0, 1.0 / alpha_min); segments.len() * knots_per_segment],
            segments,
            rests,
            knots_per_segment,
            alpha_min,
        }
    }

    /// Number of knots (the optimiser's dimension).
    pub fn len(&self) -> usize {
        self.u.len()
    }

    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// Clock of knot j of segment k [s].
    fn knot_time(&self, k: usize, j: usize) -> f64 {
        let (start, duration) = self.segments[k];
        start + duration * j as f64 / (self.knots_per_segment - 1) as f64
    }

    /// The knots' clock times, in the order of `u`.
    pub fn knot_times(&self) -> Vec<f64> {
        (0..self.segments.len())
            .flat_map(|k| (0..self.knots_per_segment).map(move |j| (k, j)))
            .map(|(k, j)| self.knot_time(k, j))
            .collect()
    }

    /// Cycle time of knot values `u` (clipped or not) in closed form: Σ rests + Σ trapezoids of u over τ \[s\].
    pub fn cycle_time_of(&self, u: &[f64]) -> f64 {
        let m = self.knots_per_segment;
        let mut t: f64 = self.rests.iter().sum();
        for (k, &(_, duration)) in self.segments.iter().enumerate() {
            let h = duration / (m - 1) as f64;
            for j in 0..m - 1 {
                t += 0.5 * h * (u[k * m + j] + u[k * m + j + 1]);
            }
        }
        t
    }

    /// The cycle time of this schedule \[s\].
    pub fn cycle_time(&self) -> f64 {
        self.cycle_time_of(&self.u)
    }

    /// Shortest and longest cycle time a schedule can have (all knots at 1, all at 1/α_min) \[s\].
    pub fn cycle_time_range(&self) -> (f64, f64) {
        let n = self.u.len();
        (
            self.cycle_time_of(&vec![1.0; n]),
            self.cycle_time_of(&vec![1.0 / self.alpha_min; n]),
        )
    }

    /// The equal-time map: knots clip(raw_j + c, 1, 1/α_min) with the shift c that gives cycle time `budget`
    /// (bisection to 1e-12 s; None if the budget is outside [`Schedule::cycle_time_range`]).
    pub fn equal_time(&self, raw: &[f64], budget: f64) -> Option<Vec<f64>> {
        let (lo_t, hi_t) = self.cycle_time_range();
        if !(budget >= lo_t && budget <= hi_t) || raw.len() != self.u.len() {
            return None;
        }
        let top = 1.0 / self.alpha_min;
        let shifted =
            |c: f64| -> Vec<f64> { raw.iter().map(|r| (r + c).clamp(1.0, top)).collect() };
        let finite = raw.iter().all(|r| r.is_finite());
        if !finite {
            return None;
        }
        let (min, max) = raw
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
                (a.min(r), b.max(r))
            });
        // at c = 1 − max every knot clips to 1, at c = top − min every knot clips to 1/α_min
        let (mut a, mut b) = (1.0 - max, top - min);
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if self.cycle_time_of(&shifted(c)) < budget {
                a = c;
            } else {
                b = c;
            }
            if (b - a).abs() < 1e-13 {
                break;
            }
        }
        Some(shifted(b))
    }

    /// A copy with knot values `u` (each clipped to [1, 1/α_min]).
    pub fn with_values(&self, u: &[f64]) -> Self {
        let top = 1.0 / self.alpha_min;
        Self {
            u: u.iter().map(|x| x.clamp(1.0, top)).collect(),
            ..self.clone()
        }
    }

    /// (α, α̇) at clock τ: 1/u with u linear between knots while a segment moves, (1, 0) at rest and after the
    /// end. α̇ = dα/dτ · dτ/dt = −u′/u³ with u′ = du/dτ.
    pub fn alpha_at(&self, tau: f64) -> (f64, f64) {
        let m = self.knots_per_segment;
        for (k, &(start, duration)) in self.segments.iter().enumerate() {
            if tau >= start && tau < start + duration {
                let h = duration / (m - 1) as f64;
                let j = (((tau - start) / h) as usize).min(m - 2);
                let (u0, u1) = (self.u[k * m + j], self.u[k * m + j + 1]);
                let f = (tau - start - h * j as f64) / h;
                let u = u0 + (u1 - u0) * f;
                let slope = (u1 - u0) / h;
                return (1.0 / u, -slope / (u * u * u));
            }
        }
        (1.0, 0.0)
    }

    /// The knots of a realized α(τ): at each knot the mean of 1/α over the samples whose clock lies within half
    /// a knot spacing of it (`samples` as (clock, α) in clock order), clipped to [1, 1/α_min].
    pub fn project(&self, samples: &[(f64, f64)]) -> Self {
        let m = self.knots_per_segment;
        let mut u = Vec::with_capacity(self.u.len());
        for (k, &(_, duration)) in self.segments.iter().enumerate() {
            let half = 0.5 * duration / (m - 1) as f64;
            for j in 0..m {
                let at = self.knot_time(k, j);
                let (sum, n) = samples
                    .iter()
                    .filter(|(c, _)| (c - at).abs() <= half)
                    .fold((0.0, 0usize), |(s, n), (_, a)| (s + 1.0 / a, n + 1));
                u.push(if n > 0 { sum / n as f64 } else { 1.0 });
            }
        }
        self.with_values(&u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timeline() -> Timeline {
        Timeline {
            segments: vec![(0.3, 0.8), (0.3, 1.7), (0.0, 0.9)],
        }
    }

    #[test]
    fn the_cycle_time_integrates_u_and_the_equal_time_map_meets_the_budget() {
        let s = Schedule::constant(&timeline(), 5, 1.0, 0.3);
        assert!((s.cycle_time() - (0.6 + 3.4)).abs() < 1e-12);
        let two = s.with_values(&vec![2.0; s.len()]);
        assert!((two.cycle_time() - (0.6 + 6.8)).abs() < 1e-12);
        // random knots land on the budget; the shift keeps their order
        let mut x = 0.37_f64;
        for budget in [4.5, 6.0, 9.0, 11.0] {
            let raw: Vec<f64> = (0..s.len())
                .map(|_| {
                    x = (x * 7.13 + 0.29).fract();
                    0.5 + 4.0 * x
                })
                .collect();
            let u = s.equal_time(&raw, budget).unwrap();
            assert!((s.cycle_time_of(&u) - budget).abs() < 1e-9, "{budget}");
            assert!(u.iter().all(|v| (1.0..=1.0 / 0.3).contains(v)));
        }
        assert!(
            s.equal_time(&vec![1.0; s.len()], 3.0).is_none(),
            "faster than nominal"
        );
        assert!(
            s.equal_time(&vec![1.0; s.len()], 20.0).is_none(),
            "slower than α_min"
        );
    }

    #[test]
    fn alpha_follows_one_over_the_linear_u_and_its_derivative() {
        let s = Schedule::constant(&timeline(), 3, 1.0, 0.3)
            .with_values(&[1.0, 2.0, 1.5, 1.0, 3.0, 1.0, 1.2, 1.2, 1.2]);
        assert_eq!(s.alpha_at(0.1), (1.0, 0.0), "rest");
        // segment 1 moves over [0.3, 1.1]: knots at 0.3, 0.7, 1.1
        let (a, _) = s.alpha_at(0.5);
        assert!((a - 1.0 / 1.5).abs() < 1e-12);
        let h = 1e-6;
        let tau = 0.9;
        let (a0, ad) = s.alpha_at(tau);
        let (ap, _) = s.alpha_at(tau + h);
        let (am, _) = s.alpha_at(tau - h);
        // α̇ = dα/dτ · α
        assert!(((ap - am) / (2.0 * h) * a0 - ad).abs() < 1e-6);
        assert_eq!(s.alpha_at(100.0), (1.0, 0.0));
    }

    #[test]
    fn projecting_a_constant_realization_gives_its_knots() {
        let s = Schedule::constant(&timeline(), 4, 1.0, 0.3);
        let samples: Vec<(f64, f64)> = (0..4000).map(|i| (i as f64 * 0.001, 0.5)).collect();
        let p = s.project(&samples);
        assert!(p.u.iter().all(|u| (u - 2.0).abs() < 1e-12));
    }
}
