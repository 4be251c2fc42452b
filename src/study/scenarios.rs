//! Random tasks as data: `[scenarios]` turns one experiment into `count` pick-and-place paths drawn in a workspace
//! box. Scenario k is a pure function of (seed, k) — its own random stream — so ids and tasks are the same on every
//! machine and thread count. A draw whose points are too close, unreachable by inverse kinematics or too near a
//! joint limit is redrawn from the same stream and counted (`scenario_redraws`), never dropped.

use crate::control::path::Path;
use crate::control::TaskTerms;
use crate::robot::model::Model;
use crate::robot::spatial::Se3;
use crate::run::case::CaseSettings;
use crate::run::setup::solve_initial_q;
use nalgebra::{DVector, Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// `[scenarios]` of an experiment file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// number of scenarios
    pub count: usize,
    /// seed of the scenario streams
    pub seed: u64,
    /// workspace box for the points, base frame [m]
    pub box_min: Vec<f64>,
    pub box_max: Vec<f64>,
    /// number of segments of each path (points = segments + 1)
    #[serde(default = "four")]
    pub segments: usize,
    /// shortest segment [m]
    #[serde(default = "default_min_segment")]
    pub min_segment: f64,
    /// distance every joint keeps from its limits at every point [rad]
    #[serde(default = "default_margin")]
    pub limit_margin: f64,
    /// orientation: "fixed" (the file's) or "cone" (random within `cone_deg` of it)
    #[serde(default)]
    pub orientation: OrientationRule,
    /// half-angle of the orientation cone [deg]
    #[serde(default)]
    pub cone_deg: f64,
    /// start: "minimum" (the local minimum of H on the start pose's manifold) or "random" (a random point of the
    /// manifold within `start_spread` rad of the IK solution along the self-motion)
    #[serde(default)]
    pub start: StartRule,
    /// largest self-motion offset of a random start [rad]
    #[serde(default = "default_spread")]
    pub start_spread: f64,
    /// draws tried per scenario before the file is refused
    #[serde(default = "default_redraws")]
    pub max_draws: usize,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum OrientationRule {
    #[default]
    Fixed,
    Cone,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StartRule {
    #[default]
    Minimum,
    Random,
}

fn four() -> usize {
    4
}
fn default_min_segment() -> f64 {
    0.15
}
fn default_margin() -> f64 {
    0.15
}
fn default_spread() -> f64 {
    0.5
}
fn default_redraws() -> usize {
    200
}

impl ScenarioConfig {
    /// Every value within its allowed range (message: key = value: allowed …).
    pub fn validate(&self) -> Result<(), String> {
        let three = |k: &str, v: &[f64]| {
            if v.len() == 3 && v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(format!("{k} = {v:?}: allowed: three finite numbers [m]"))
            }
        };
        three("box_min", &self.box_min)?;
        three("box_max", &self.box_max)?;
        if (0..3).any(|i| self.box_min[i] > self.box_max[i]) {
            return Err("box_min must not exceed box_max in any coordinate".into());
        }
        if self.count == 0 || self.segments == 0 || self.max_draws == 0 {
            return Err("count, segments and max_draws: allowed: integers ≥ 1".into());
        }
        for (k, v) in [
            ("min_segment", self.min_segment),
            ("limit_margin", self.limit_margin),
            ("cone_deg", self.cone_deg),
            ("start_spread", self.start_spread),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v}: allowed: a finite number ≥ 0"));
            }
        }
        Ok(())
    }
}

/// SplitMix64: a small, fully specified generator, so that streams are the same everywhere.
#[derive(Clone, Debug)]
pub struct Stream(u64);

impl Stream {
    /// The stream of scenario k (or of any other sub-stream) of `seed`.
    pub fn new(seed: u64, k: u64) -> Self {
        let mut s = Stream(seed ^ 0x5851_F42D_4C95_7F2D);
        for _ in 0..=k % 7 {
            s.next_u64();
        }
        Stream(s.next_u64() ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// One drawn task.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub points: Vec<(String, Vector3<f64>)>,
    pub orientation: Matrix3<f64>,
    /// IK solution at the first point (possibly moved along the self-motion for a random start) [rad]
    pub initial_q: DVector<f64>,
    pub start_at_minimum: bool,
    /// draws rejected before this one
    pub redraws: usize,
}

/// Whether q keeps `margin` from every joint limit.
fn inside(model: &Model, q: &DVector<f64>, margin: f64) -> bool {
    (0..model.nv)
        .all(|i| q[i] >= model.lower_limits[i] + margin && q[i] <= model.upper_limits[i] - margin)
}

/// Draw scenario `k` for `base` (the file's settings give the robot frame, the task, the IK seed and the
/// orientation of "fixed").
pub fn draw(
    model: &Model,
    base: &CaseSettings,
    cfg: &ScenarioConfig,
    k: usize,
) -> Result<Scenario, String> {
    let mut rng = Stream::new(cfg.seed, k as u64);
    let base_rotation = match base.path.orientation {
        Some(r) => r,
        None => crate::run::setup::build_path(base, model).rotation,
    };
    let mut terms = TaskTerms::new(model, base.frame, base.task);
    for redraws in 0..cfg.max_draws {
        let orientation = match cfg.orientation {
            OrientationRule::Fixed => base_rotation,
            OrientationRule::Cone => {
                // a uniformly oriented axis perpendicular-ish tilt of at most cone_deg
                let axis = Vector3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                );
                let angle = rng.uniform(0.0, cfg.cone_deg.to_radians());
                let tilt = if axis.norm() > 1e-9 {
                    *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
                        .matrix()
                } else {
                    Matrix3::identity()
                };
                tilt * base_rotation
            }
        };
        let points: Vec<(String, Vector3<f64>)> = (0..=cfg.segments)
            .map(|i| {
                let p = Vector3::new(
                    rng.uniform(cfg.box_min[0], cfg.box_max[0]),
                    rng.uniform(cfg.box_min[1], cfg.box_max[1]),
                    rng.uniform(cfg.box_min[2], cfg.box_max[2]),
                );
                (format!("p{i}"), p)
            })
            .collect();
        let spread = rng.uniform(-1.0, 1.0) * cfg.start_spread;
        if points
            .windows(2)
            .any(|w| (w[1].1 - w[0].1).norm() < cfg.min_segment)
        {
            continue;
        }
        // every point reachable from the previous one's solution, inside the limits with the margin
        let mut q = base.path.initial_q.clone();
        let mut first = None;
        let mut ok = true;
        for (_, p) in &points {
            match solve_initial_q(model, &mut terms, &q, &Se3::new(orientation, *p)) {
                Some(sol) if inside(model, &sol, cfg.limit_margin) => {
                    if first.is_none() {
                        first = Some(sol.clone());
                    }
                    q = sol;
                }
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        let Some(mut q0) = first.filter(|_| ok) else {
            continue;
        };
        if cfg.start == StartRule::Random {
            // move along the self-motion (first null-space direction) and back onto the pose
            let mut ns = crate::control::redundancy::NullSpace::new(model.nv, base.task.dim());
            if terms.update_configuration(model, &q0).is_err() || ns.update(&terms).is_err() {
                continue;
            }
            for i in 0..model.nv {
                q0[i] += spread * ns.z[(0, i)];
            }
            match solve_initial_q(model, &mut terms, &q0, &Se3::new(orientation, points[0].1)) {
                Some(sol) if inside(model, &sol, cfg.limit_margin) => q0 = sol,
                _ => continue,
            }
        }
        return Ok(Scenario {
            points,
            orientation,
            initial_q: q0,
            start_at_minimum: cfg.start == StartRule::Minimum,
            redraws,
        });
    }
    Err(format!(
        "scenario {k}: no valid draw in {} tries (points ≥ {} m apart, reachable, {} rad from the limits): \
         allowed: a box the robot reaches",
        cfg.max_draws, cfg.min_segment, cfg.limit_margin
    ))
}

/// The settings of scenario `s` on top of `base`.
pub fn apply(base: &CaseSettings, s: &Scenario) -> CaseSettings {
    let mut st = base.clone();
    st.path.points = s.points.clone();
    st.path.orientation = Some(s.orientation);
    st.path.initial_q = s.initial_q.clone();
    st.path.start_at_minimum = s.start_at_minimum;
    st
}

/// The path of a scenario, for checks (segment lengths, nominal duration).
pub fn path_of(s: &Scenario, base: &CaseSettings) -> Path {
    Path::through(
        &s.points,
        base.path.peak_speed,
        base.path.rest,
        s.orientation,
    )
}
