//! Geometric paths with nominal minimum-jerk timing and the trajectory clock.
//!
//! A path is a sequence of straight segments x_p(σ) = a + σ (b − a), σ ∈ [0, 1], each preceded by a rest of
//! `rest` seconds (nominal time). Nominal timing per segment: σ(τ) = 10s³ − 15s⁴ + 6s⁵, s = τ/T, with
//! T = 1.875 L / v_peak so the peak speed is v_peak. The clock advances τ_i = τ_{i−1} + α Δt (eq. 4) and the
//! reference is x_d = x_p(σ(τ)), ẋ_d = α dx_p/dτ, ẍ_d = α² d²x_p/dτ² + α̇ dx_p/dτ: only the speed changes.

use nalgebra::{Matrix3, Vector3};

/// A straight segment with its nominal duration.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// start point \[m\]
    pub start: Vector3<f64>,
    /// end point \[m\]
    pub end: Vector3<f64>,
    /// nominal motion duration T \[s\]
    pub duration: f64,
    /// rest before the motion \[s\] (nominal time)
    pub rest: f64,
    /// human-readable label such as "1→2"
    pub label: String,
}

impl Segment {
    pub fn length(&self) -> f64 {
        (self.end - self.start).norm()
    }
    /// Unit direction of motion (x if degenerate).
    pub fn direction(&self) -> Vector3<f64> {
        let d = self.end - self.start;
        let l = d.norm();
        if l > 0.0 {
            d / l
        } else {
            Vector3::x()
        }
    }
    /// Distance \[m\] of `p` from the segment (the geometric path, not the timed reference).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        let d = self.end - self.start;
        let l2 = d.norm_squared();
        let s = if l2 > 0.0 {
            ((p - self.start).dot(&d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (self.start + d * s)).norm()
    }
}

/// Minimum-jerk profile: (σ, dσ/ds, d²σ/ds²) at s ∈ [0, 1] (clamped).
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let s2 = s * s;
    let s3 = s2 * s;
    (
        10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2,
        30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    )
}

/// When the criterion direction u (the direction of motion) switches to the next segment's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectionSwitch {
    /// when the next segment starts to move: u keeps the last motion's direction through a rest (the paper's
    /// reading: u is the direction of the current motion)
    #[default]
    MotionStart,
    /// when the rest before the next segment starts
    RestStart,
}

/// What the trajectory clock does during a rest (experiment key `scaling.in_rests`). The reference stands still
/// in a rest whatever α is, so α there only sets how long the rest lasts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RestClock {
    /// the method's α runs the clock in rests too: a rest lasts rest/α (up to rest/α_min)
    #[default]
    Scale,
    /// α = 1 in rests: every rest lasts exactly its nominal time (the paper's path has no rests); a law and its
    /// filter keep running there, only the clock ignores them
    Nominal,
}

/// Nominal motion duration of a straight segment of `length` \[m\] at peak speed `v_peak` [m/s]: T = 1.875 L / v.
pub fn segment_duration(length: f64, v_peak: f64) -> f64 {
    1.875 * length / v_peak
}

/// Nominal duration of the path through `points` \[s\]: Σ (rest + T) over the segments (the cycle time at α ≡ 1).
pub fn nominal_duration(points: &[(String, Vector3<f64>)], v_peak: f64, rest: f64) -> f64 {
    points
        .windows(2)
        .map(|w| rest + segment_duration((w[1].1 - w[0].1).norm(), v_peak))
        .sum()
}

/// Constant-orientation path through segments.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub segments: Vec<Segment>,
    /// desired end-effector orientation (world from ee), constant along the path
    pub rotation: Matrix3<f64>,
}

/// Where the clock is on the path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// segment index
    pub segment: usize,
    /// true while resting before the segment's motion
    pub resting: bool,
    /// path parameter σ ∈ [0, 1] of the segment
    pub sigma: f64,
    /// dσ/dτ [1/s]
    pub dsigma: f64,
    /// d²σ/dτ² [1/s²]
    pub ddsigma: f64,
}

/// Desired task-space state at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    pub point: PathPoint,
    /// x_d \[m\]
    pub position: Vector3<f64>,
    /// ẋ_d [m/s]
    pub velocity: Vector3<f64>,
    /// ẍ_d [m/s²]
    pub acceleration: Vector3<f64>,
}

impl Path {
    /// Segments through `points` at peak speed `v_peak` [m/s], each preceded by `rest` \[s\].
    pub fn through(
        points: &[(String, Vector3<f64>)],
        v_peak: f64,
        rest: f64,
        rotation: Matrix3<f64>,
    ) -> Self {
        let segments = points
            .windows(2)
            .map(|w| {
                let l = (w[1].1 - w[0].1).norm();
                Segment {
                    start: w[0].1,
                    end: w[1].1,
                    duration: segment_duration(l, v_peak),
                    rest,
                    label: format!("{}→{}", w[0].0, w[1].0),
                }
            })
            .collect();
        Self { segments, rotation }
    }

    /// The segment whose direction is the criterion direction u at `point` under `rule`.
    pub fn direction_segment(&self, point: &PathPoint, rule: DirectionSwitch) -> usize {
        match rule {
            DirectionSwitch::MotionStart if point.resting && point.segment > 0 => point.segment - 1,
            _ => point.segment,
        }
    }

    /// Nominal duration of the whole timeline \[s\] (the cycle time at α ≡ 1).
    pub fn nominal_duration(&self) -> f64 {
        self.segments.iter().map(|s| s.rest + s.duration).sum()
    }

    /// Locate clock time τ \[s\] on the path (τ beyond the end holds the last point).
    pub fn locate(&self, tau: f64) -> PathPoint {
        let mut t0 = 0.0;
        for (i, seg) in self.segments.iter().enumerate() {
            if tau < t0 + seg.rest {
                return PathPoint {
                    segment: i,
                    resting: true,
                    sigma: 0.0,
                    dsigma: 0.0,
                    ddsigma: 0.0,
                };
            }
            let t_motion = tau - t0 - seg.rest;
            if t_motion < seg.duration || i + 1 == self.segments.len() {
                let s = t_motion / seg.duration;
                let (sigma, ds, dds) = min_jerk(s);
                let moving = s < 1.0;
                return PathPoint {
                    segment: i,
                    resting: false,
                    sigma,
                    dsigma: if moving { ds / seg.duration } else { 0.0 },
                    ddsigma: if moving {
                        dds / (seg.duration * seg.duration)
                    } else {
                        0.0
                    },
                };
            }
            t0 += seg.rest + seg.duration;
        }
        unreachable!("a path has at least one segment")
    }

    /// Reference at clock τ with scaling α and its rate α̇ [1/s].
    pub fn reference(&self, tau: f64, alpha: f64, alpha_dot: f64) -> Reference {
        let p = self.locate(tau);
        let seg = &self.segments[p.segment];
        let d = seg.end - seg.start;
        Reference {
            point: p,
            position: seg.start + d * p.sigma,
            velocity: d * (alpha * p.dsigma),
            acceleration: d * (alpha * alpha * p.ddsigma + alpha_dot * p.dsigma),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> Path {
        let pts = vec![
            ("1".to_string(), Vector3::zeros()),
            ("2".to_string(), Vector3::new(0.0, 0.0, 0.25)),
        ];
        Path::through(&pts, 0.8, 0.2, Matrix3::identity())
    }

    #[test]
    fn min_jerk_peak_speed_and_duration() {
        let p = line();
        let seg = &p.segments[0];
        assert!((seg.duration - 1.875 * 0.25 / 0.8).abs() < 1e-15);
        let mid = p.reference(seg.rest + seg.duration / 2.0, 1.0, 0.0);
        assert!(
            (mid.velocity.norm() - 0.8).abs() < 1e-12,
            "peak speed {}",
            mid.velocity.norm()
        );
        assert!((mid.point.sigma - 0.5).abs() < 1e-12);
        let end = p.reference(10.0, 1.0, 0.0);
        assert_eq!(end.position, seg.end);
        assert_eq!(end.velocity, Vector3::zeros());
        assert!(p.reference(0.1, 1.0, 0.0).point.resting);
    }

    #[test]
    fn reference_derivatives_match_differences_of_the_clock() {
        // with α(t) varying, integrate the clock and compare ẋ_d, ẍ_d with differences of x_d(t)
        let p = line();
        let (dt, mut tau) = (1e-5, 0.35);
        let alpha = |t: f64| 0.6 + 0.3 * (5.0 * t).sin();
        let alpha_dot = |t: f64| 1.5 * (5.0 * t).cos();
        let t = 0.1;
        let xs: Vec<Vector3<f64>> = (0..3)
            .map(|k| {
                let tk = t + k as f64 * dt;
                let x = p.reference(tau, alpha(tk), alpha_dot(tk)).position;
                tau += alpha(tk + 0.5 * dt) * dt;
                x
            })
            .collect();
        let tau1 = 0.35 + alpha(t + 0.5 * dt) * dt;
        let r = p.reference(tau1, alpha(t + dt), alpha_dot(t + dt));
        let v_fd = (xs[2] - xs[0]) / (2.0 * dt);
        let a_fd = (xs[2] - xs[1] * 2.0 + xs[0]) / (dt * dt);
        assert!(
            (r.velocity - v_fd).norm() < 1e-6,
            "{} vs {}",
            r.velocity,
            v_fd
        );
        assert!(
            (r.acceleration - a_fd).norm() < 1e-3 * (1.0 + a_fd.norm()),
            "{} vs {}",
            r.acceleration,
            a_fd
        );
    }

    #[test]
    fn distance_to_segment() {
        let s = &line().segments[0];
        assert!((s.distance(&Vector3::new(0.1, 0.0, 0.1)) - 0.1).abs() < 1e-15);
        assert!((s.distance(&Vector3::new(0.0, 0.0, 0.35)) - 0.1).abs() < 1e-15);
    }
}
