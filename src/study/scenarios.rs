//! Random tasks as data: `[scenarios]` turns one experiment into `count` tasks of one shape:
//! - `box` (default): straight moves between points drawn in a workspace box;
//! - `pick_place`: the paper's LWR task 1→2→1→3→4→3→5 (Sec. IV, Fig. 2) with its fixed moves (a vertical drop and a
//!   lateral move of given lengths) and our free choices (plane x₀, pick height, lateral centre, retreat height of
//!   point 5, rest) drawn over stated ranges;
//! - `file_path`: the file's own path and start (e.g. the paper's 4R task, Sec. V-B).
//!
//! Any shape may also draw the peak speed (`peak_speed = [lo, hi]`) and the target of the first auxiliary level
//! of a hierarchy (`level_target = [lo, hi]`). Scenario k is a pure function of (seed, k) — its own random stream
//! — so ids and tasks are the same on every machine and thread count. A draw whose points are too close,
//! unreachable by inverse kinematics or too near a joint limit is redrawn from the same stream and counted
//! (`scenario_redraws`), never dropped.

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
    /// what a scenario is: "box" (default), "pick_place" or "file_path" (see the module doc)
    #[serde(default)]
    pub shape: ScenarioShape,
    /// box: workspace box for the points, base frame \[m\]
    #[serde(default)]
    pub box_min: Vec<f64>,
    #[serde(default)]
    pub box_max: Vec<f64>,
    /// pick_place: the paper's moves and the ranges of our free choices
    #[serde(default)]
    pub pick_place: Option<PickPlaceConfig>,
    /// range of the drawn peak speed [m/s] (absent: the file's)
    #[serde(default)]
    pub peak_speed: Option<[f64; 2]>,
    /// range of the drawn target of the first auxiliary level of a hierarchy \[m\] (absent: the file's)
    #[serde(default)]
    pub level_target: Option<[f64; 2]>,
    /// number of segments of each path (points = segments + 1)
    #[serde(default = "four")]
    pub segments: usize,
    /// shortest segment \[m\]
    #[serde(default = "default_min_segment")]
    pub min_segment: f64,
    /// distance every joint keeps from its limits at every point \[rad\]
    #[serde(default = "default_margin")]
    pub limit_margin: f64,
    /// orientation: "fixed" (the file's) or "cone" (random within `cone_deg` of it)
    #[serde(default)]
    pub orientation: OrientationRule,
    /// half-angle of the orientation cone \[deg\]
    #[serde(default)]
    pub cone_deg: f64,
    /// start: "minimum" (the local minimum of H on the start pose's manifold) or "random" (a random point of the
    /// manifold within `start_spread` rad of the IK solution along the self-motion)
    #[serde(default)]
    pub start: StartRule,
    /// largest self-motion offset of a random start \[rad\]
    #[serde(default = "default_spread")]
    pub start_spread: f64,
    /// draws tried per scenario before the file is refused
    #[serde(default = "default_redraws")]
    pub max_draws: usize,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioShape {
    #[default]
    Box,
    PickPlace,
    FilePath,
}

/// `[scenarios.pick_place]`: points 1 = (x₀, y_c − lateral/2, z₁), 2 = 1 − drop·z, 3 = (x₀, y_c + lateral/2, z₁),
/// 4 = 3 − drop·z, 5 = (x₀, y_c, z₁ + retreat), visited 1→2→1→3→4→3→5. Ranges are [lo, hi], drawn uniformly.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PickPlaceConfig {
    /// vertical move 1→2 and 3→4 \[m\] (the paper: 0.25)
    pub drop: f64,
    /// lateral move 1→3 along y₀ \[m\] (the paper: 0.5)
    pub lateral: f64,
    /// distance of the motion's plane from the base along x₀ \[m\]
    pub x0: [f64; 2],
    /// height z₀ of points 1 and 3 \[m\]
    pub z1: [f64; 2],
    /// y₀ of the middle between 1 and 3 \[m\]
    pub y_centre: [f64; 2],
    /// height of point 5 above 1 and 3 \[m\]
    pub retreat: [f64; 2],
    /// rest before each segment \[s\]
    pub rest: [f64; 2],
}

impl PickPlaceConfig {
    fn validate(&self) -> Result<(), String> {
        for (k, v) in [("drop", self.drop), ("lateral", self.lateral)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "pick_place.{k} = {v}: allowed: a finite number > 0 [m]"
                ));
            }
        }
        for (k, r) in [
            ("x0", self.x0),
            ("z1", self.z1),
            ("y_centre", self.y_centre),
            ("retreat", self.retreat),
            ("rest", self.rest),
        ] {
            range_ok(&format!("pick_place.{k}"), r)?;
        }
        if self.rest[0] < 0.0 || self.retreat[0] <= 0.0 {
            return Err(
                "pick_place.rest: allowed: ≥ 0 [s]; pick_place.retreat: allowed: > 0 [m]".into(),
            );
        }
        Ok(())
    }
}

/// A range [lo, hi] of finite numbers with lo ≤ hi.
fn range_ok(key: &str, r: [f64; 2]) -> Result<(), String> {
    if r.iter().all(|x| x.is_finite()) && r[0] <= r[1] {
        Ok(())
    } else {
        Err(format!("{key} = {r:?}: allowed: [lo, hi], finite, lo ≤ hi"))
    }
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
    /// minimum or random, each with probability ½ per scenario
    Either,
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
                Err(format!(
                    "{k} = {v:?}: allowed: three finite numbers [m] (shape = \"box\")"
                ))
            }
        };
        match self.shape {
            ScenarioShape::Box => {
                three("box_min", &self.box_min)?;
                three("box_max", &self.box_max)?;
                if (0..3).any(|i| self.box_min[i] > self.box_max[i]) {
                    return Err("box_min must not exceed box_max in any coordinate".into());
                }
            }
            ScenarioShape::PickPlace => match &self.pick_place {
                Some(p) => p.validate()?,
                None => {
                    return Err(
                        "shape = \"pick_place\" needs a [scenarios.pick_place] table: allowed: drop, lateral, \
                         x0, z1, y_centre, retreat, rest"
                            .into(),
                    )
                }
            },
            ScenarioShape::FilePath => {}
        }
        if let Some(r) = self.peak_speed {
            range_ok("peak_speed", r)?;
            if r[0] <= 0.0 {
                return Err(format!("peak_speed = {r:?}: allowed: speeds > 0 [m/s]"));
            }
        }
        if let Some(r) = self.level_target {
            range_ok("level_target", r)?;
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

pub use crate::run::case::Scenario;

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
    let mut s = match cfg.shape {
        ScenarioShape::Box => draw_box(model, base, cfg, k)?,
        ScenarioShape::PickPlace => draw_pick_place(model, base, cfg, k)?,
        ScenarioShape::FilePath => Scenario {
            points: base.path.points.clone(),
            orientation: base
                .path
                .orientation
                .unwrap_or_else(|| crate::run::setup::build_path(base, model).rotation),
            initial_q: base.path.initial_q.clone(),
            start_at_minimum: base.path.start_at_minimum,
            redraws: 0,
            rest: None,
            peak_speed: None,
            level_target: None,
        },
    };
    // the extra draws come from their own stream, so the shapes' draws are those of a file without them
    let mut extra = Stream::new(cfg.seed ^ 0xA5A5_5A5A_0F0F_F0F0, k as u64);
    if let Some(r) = cfg.peak_speed {
        s.peak_speed = Some(extra.uniform(r[0], r[1]));
    }
    if let Some(r) = cfg.level_target {
        s.level_target = Some(extra.uniform(r[0], r[1]));
    }
    Ok(s)
}

/// The orientation of one draw: the file's, or tilted by at most `cone_deg` about a random axis.
fn draw_orientation(
    rng: &mut Stream,
    cfg: &ScenarioConfig,
    base_rotation: Matrix3<f64>,
) -> Matrix3<f64> {
    match cfg.orientation {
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
                *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix()
            } else {
                Matrix3::identity()
            };
            tilt * base_rotation
        }
    }
}

/// The start configuration of a draw: IK at every point in turn (each from the previous solution) inside the
/// limits with the margin, the first point's solution moved `spread` rad along the self-motion for a random
/// start; None if any point fails.
fn place(
    model: &Model,
    base: &CaseSettings,
    cfg: &ScenarioConfig,
    terms: &mut TaskTerms,
    points: &[(String, Vector3<f64>)],
    orientation: Matrix3<f64>,
    random_start: Option<f64>,
) -> Option<DVector<f64>> {
    let mut q = base.path.initial_q.clone();
    let mut first = None;
    for (_, p) in points {
        match solve_initial_q(model, terms, &q, &Se3::new(orientation, *p)) {
            Some(sol) if inside(model, &sol, cfg.limit_margin) => {
                if first.is_none() {
                    first = Some(sol.clone());
                }
                q = sol;
            }
            _ => return None,
        }
    }
    let mut q0 = first?;
    if let Some(spread) = random_start {
        // move along the self-motion (first null-space direction) and back onto the pose
        let mut ns = crate::control::redundancy::NullSpace::new(model.nv, base.task.dim());
        if terms.update_configuration(model, &q0).is_err() || ns.update(terms).is_err() {
            return None;
        }
        for i in 0..model.nv {
            q0[i] += spread * ns.z[(0, i)];
        }
        match solve_initial_q(model, terms, &q0, &Se3::new(orientation, points[0].1)) {
            Some(sol) if inside(model, &sol, cfg.limit_margin) => q0 = sol,
            _ => return None,
        }
    }
    Some(q0)
}

fn base_rotation(model: &Model, base: &CaseSettings) -> Matrix3<f64> {
    match base.path.orientation {
        Some(r) => r,
        None => crate::run::setup::build_path(base, model).rotation,
    }
}

fn draw_box(
    model: &Model,
    base: &CaseSettings,
    cfg: &ScenarioConfig,
    k: usize,
) -> Result<Scenario, String> {
    let mut rng = Stream::new(cfg.seed, k as u64);
    let base_rotation = base_rotation(model, base);
    let mut terms = TaskTerms::new(model, base.frame, base.task);
    for redraws in 0..cfg.max_draws {
        let orientation = draw_orientation(&mut rng, cfg, base_rotation);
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
        let random = (cfg.start == StartRule::Random).then_some(spread);
        let Some(q0) = place(model, base, cfg, &mut terms, &points, orientation, random) else {
            continue;
        };
        return Ok(Scenario {
            points,
            orientation,
            initial_q: q0,
            start_at_minimum: cfg.start == StartRule::Minimum,
            redraws,
            rest: None,
            peak_speed: None,
            level_target: None,
        });
    }
    Err(no_draw(cfg, k))
}

fn no_draw(cfg: &ScenarioConfig, k: usize) -> String {
    format!(
        "scenario {k}: no valid draw in {} tries (points ≥ {} m apart, reachable, {} rad from the limits): \
         allowed: a box the robot reaches",
        cfg.max_draws, cfg.min_segment, cfg.limit_margin
    )
}

fn draw_pick_place(
    model: &Model,
    base: &CaseSettings,
    cfg: &ScenarioConfig,
    k: usize,
) -> Result<Scenario, String> {
    let pp = cfg
        .pick_place
        .as_ref()
        .ok_or("shape = \"pick_place\" needs [scenarios.pick_place]")?;
    let mut rng = Stream::new(cfg.seed, k as u64);
    let base_rotation = base_rotation(model, base);
    let mut terms = TaskTerms::new(model, base.frame, base.task);
    let draw = |r: [f64; 2], rng: &mut Stream| rng.uniform(r[0], r[1]);
    for redraws in 0..cfg.max_draws {
        let orientation = draw_orientation(&mut rng, cfg, base_rotation);
        let x0 = draw(pp.x0, &mut rng);
        let z1 = draw(pp.z1, &mut rng);
        let yc = draw(pp.y_centre, &mut rng);
        let retreat = draw(pp.retreat, &mut rng);
        let rest = draw(pp.rest, &mut rng);
        let random = match cfg.start {
            StartRule::Minimum => false,
            StartRule::Random => true,
            StartRule::Either => rng.next_u64() & 1 == 1,
        };
        let spread = rng.uniform(-1.0, 1.0) * cfg.start_spread;
        let p1 = Vector3::new(x0, yc - 0.5 * pp.lateral, z1);
        let p3 = Vector3::new(x0, yc + 0.5 * pp.lateral, z1);
        let down = Vector3::new(0.0, 0.0, pp.drop);
        let p5 = Vector3::new(x0, yc, z1 + retreat);
        let named = |n: &str, p: Vector3<f64>| (n.to_string(), p);
        let unique = [
            named("1", p1),
            named("2", p1 - down),
            named("3", p3),
            named("4", p3 - down),
            named("5", p5),
        ];
        let Some(q0) = place(
            model,
            base,
            cfg,
            &mut terms,
            &unique,
            orientation,
            random.then_some(spread),
        ) else {
            continue;
        };
        let at = |i: usize| unique[i].clone();
        return Ok(Scenario {
            points: vec![at(0), at(1), at(0), at(2), at(3), at(2), at(4)],
            orientation,
            initial_q: q0,
            start_at_minimum: !random,
            redraws,
            rest: Some(rest),
            peak_speed: None,
            level_target: None,
        });
    }
    Err(no_draw(cfg, k))
}

/// The settings of scenario `s` on top of `base`.
pub fn apply(base: &CaseSettings, s: &Scenario) -> CaseSettings {
    s.apply(base)
}

/// The path of a scenario, for checks (segment lengths, nominal duration).
pub fn path_of(s: &Scenario, base: &CaseSettings) -> Path {
    Path::through(
        &s.points,
        s.peak_speed.unwrap_or(base.path.peak_speed),
        s.rest.unwrap_or(base.path.rest),
        s.orientation,
    )
}
