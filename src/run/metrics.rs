//! The metrics of one run, computed from its samples (and the level log of a hierarchy), and their
//! definitions: [`DEFINITIONS`] is the one place a metric is described; `reports/README.md` renders it.

use super::result::Sample;
use crate::control::path::Path;
use crate::control::TaskSpace;
use crate::robot::model::Model;
use nalgebra::{DVector, Vector3};
use std::collections::BTreeMap;

/// One metric: key (with `{i}` for a hierarchy level, `@segK` allowed on the per-segment ones), unit and
/// definition.
#[derive(Clone, Copy, Debug)]
pub struct MetricDef {
    pub key: &'static str,
    pub unit: &'static str,
    pub definition: &'static str,
    /// also reported per segment with the suffix `@segK`
    pub per_segment: bool,
}

const fn def(
    key: &'static str,
    unit: &'static str,
    definition: &'static str,
    per_segment: bool,
) -> MetricDef {
    MetricDef {
        key,
        unit,
        definition,
        per_segment,
    }
}

/// Every metric a run reports.
pub const DEFINITIONS: &[MetricDef] = &[
    def("cycle_time", "s", "time at which the trajectory clock τ reaches the end of the path", false),
    def("extra_time_pct", "%", "100 · (cycle_time / nominal duration − 1), nominal = Σ (rest + T) of the segments", false),
    def("h_mean_sigma", "kg", "mean of H over the path parameter: ∫ H dσ per segment (trapezoid over the moving samples), the run value weighted by segment length", true),
    def("hd_gap_mean_sigma", "kg", "the same for H − H_d (H_d: next constrained local minimum, computed identically for every method)", true),
    def("h_max", "kg", "largest H while moving", true),
    def("h_final", "kg", "H at the last simulated step (per segment: at its last moving step)", true),
    def("hdot_pos_frac", "–", "fraction of moving steps with Ḣ = ∇H q̇ > 0", true),
    def("hdot_pos_frac_sigma", "–", "fraction of the path progress σ (moving phase) over which Ḣ > 0: Σ Δσ·[Ḣ > 0] / Σ Δσ, Ḣ at the start of each step; the run value weighted by segment length", true),
    def("path_dev_max", "m", "largest distance of the end-effector from the geometric segment (not from the timed reference)", true),
    def("orient_dev_max", "rad", "largest ‖log(R_d Rᵀ)‖ (pose tasks only)", true),
    def("track_err_max", "m", "largest ‖x_d(τ) − x‖ to the method's own reference", true),
    def("lag_max", "m", "largest abs(σ_ref − σ_ee)·L, σ_ee the end-effector's projection onto the segment", true),
    def("lag_time_max", "s", "largest along-path lag expressed in time, abs(lag) / ‖ẋ_d‖, over the moving steps where ‖ẋ_d‖ exceeds 10 % of its peak", true),
    def("alpha_observed_min", "–", "smallest α observed in the run (the parameter is `scaling.alpha_min`)", true),
    def("time_at_alpha_min", "s", "time with α ≤ α_min + 1e-3 (α_min the parameter)", true),
    def("tau_limit_ratio_max", "–", "largest max_i abs(τ_i) / τ_max,i", true),
    def("qd_limit_ratio_max", "–", "largest max_i abs(q̇_i) / q̇_max,i (the URDF's velocity limits)", true),
    def("joint_limit_margin_min", "rad", "smallest distance of a joint to its position limit", true),
    def("null_space_mobility", "–", "largest abs(Z ∇H) / abs(∇H) at the start configuration and at the 2r probes ±0.05 rad along the rows of the primary task's null-space basis Z; below 1e-6 self-motion cannot change the criterion near the start (flagged in the tables)", false),
    def("duration", "s", "time the reference is moving (summed over the segments; per segment: segment K)", true),
    def("concave_time", "s", "laws that compute h′_n only: time during which h′_n < 0", false),
    def("hd_fail_count", "–", "H_d searches that failed numerically (every level of a hierarchy counts)", false),
    def("hd_not_converged_count", "–", "H_d searches that spent their iteration budget (the best value so far is used)", false),
    def("qp_fail_count", "–", "QPs that did not return Solved", false),
    def("qp_fallback_count", "–", "steps at which a QP method held its previous decision (the shared fallback policy)", false),
    def("qp_iters_mean", "–", "mean interior-point iterations per QP solve (0 without QPs)", false),
    def("scenario_start_random", "–", "scenario studies: 1 when the scenario starts at a random point of its start manifold, 0 when at the local minimum of H (the claims' start axis)", false),
    def("scenario_redraws", "–", "scenario studies: draws of this scenario rejected (too close, unreachable, near a limit) before it", false),
    def("cycle_time_budget", "s", "ts_deadline only: the cycle-time budget the law must meet", false),
    def("energy_injected_scaling", "J", "clock methods: energy the scaling's feed-forward Λα̇x′ injects into the robot, ∫ max(P_α, 0) dt with P_α = α̇ ẋᵀΛx′ (run::energy)", false),
    def("tank_energy_min", "J", "clock methods: smallest energy of the tank E = scaling.tank_initial − ∫ P_α dt; negative means the scaling injected more than slowing down returned (only ts_hd_tank enforces E ≥ 0)", false),
    def("constant_c", "–", "constant_matched only: the constant c of the run", false),
    def("matched_c", "–", "constant_matched only: the matched constant c", false),
    def("matched_cycle_error", "s", "constant_matched only: cycle time minus the reference's", false),
    def("matched_runs", "–", "constant_matched only: whole runs spent by the matching search", false),
    def("floor_h_mean_sigma", "kg", "floor only: the manifold floor, the mean over σ (weighted as h_mean_sigma) of the global minimum of H on each path pose's self-motion manifold (multistart; the joint limits ignored unless `joint_limits = \"kept\"`); the case's other metrics are those of its run at α ≡ α_min", true),
    def("min_cycle_time_hd_track", "s", "floor only: the shortest cycle time along the track of H_d (the joint path that keeps H at its local minimum from the start, gap 0 everywhere), time-optimal at the URDF's effort and velocity limits per segment (TOPP-RA, rest to rest), rests nominal; NaN if a segment is infeasible", false),
    def("min_cycle_time_grid_effect", "s", "floor only: min_cycle_time_hd_track on every other grid point minus its value on the full grid (400 intervals a segment): the grid's resolution, about the error left (first-order scheme)", false),
    def("hd_track_unconverged", "–", "floor only: searches of the H_d track that spent their iterations before converging to 1e-10 (their points lie on the manifold)", false),
    def("floor_start_sensitivity", "kg", "floor only: the floor from the first half of the fresh starts alone minus the floor from every start (0: half the starts already find every minimum)", false),
    def("floor_searches", "–", "floor only: multistart searches tried (fresh starts and continuations, every pose)", false),
    def("floor_unreached_starts", "–", "floor only: starts inverse kinematics could not bring onto their pose (within the joint limits when they are kept; not used)", false),
    def("floor_unconverged_searches", "–", "floor only: descents that spent their iterations before converging (their end point lies on the manifold within the limits and is used)", false),
    def("floor_failed_searches", "–", "floor only: descents that failed numerically (not used)", false),
    def("oracle_budget", "s", "oracle only: the cycle-time budget (the reference's cycle time or the file's `budget`)", false),
    def("oracle_tau_cap", "–", "oracle only: the largest torque ratio max_i abs(τ_i) / τ_max,i a schedule may reach (1, the URDF's effort limits, or the start's own ratio when it is already above them: the reference's own schedule moved to the budget, the reference's run at its cycle time); a schedule beyond it is infeasible", false),
    def("oracle_qd_cap", "–", "oracle only: the same cap on max_i abs(q̇_i) / q̇_max,i (the URDF's velocity limits)", false),
    def("oracle_last_level_gain", "–", "oracle only: what the last refinement level gained, as a fraction of what `refine_relative_to` measures it against (the headroom J_const − J_best where it is positive, else the gain so far); NaN without refinements", false),
    def("oracle_converged", "–", "oracle only: 1 when the refinement ended because a level gained at most `refine_tol` of it after `level_rounds` whole rounds over its blocks, 0 when it ended at the cap `refinements`; NaN without refinements", false),
    def("oracle_evaluations", "–", "oracle only: whole closed-loop runs the search spent", false),
    def("oracle_objective_start", "objective units", "oracle only: the objective of the start, the reference's own α command through the α filter (δ = 0) on the budget: the reference's objective when the budget is its cycle time", false),
    def("oracle_start_spread", "objective units", "oracle only: largest minus smallest best objective of the coarse level's searches that found a feasible schedule (from the reference and from `random_starts` seeded random corrections; 0 with one start)", false),
    def("oracle_starts_infeasible", "–", "oracle only: searches of the coarse level that found no schedule within the caps (a random start beyond them); they do not count in oracle_start_spread", false),
    def("oracle_knots_per_segment", "–", "oracle only: knots of the correction δ per segment at the finest refinement level searched", false),
    def("oracle_objective_best", "objective units", "oracle only: the best objective the search found (≤ oracle_objective_start by construction); the case's metrics are those of its rerun", false),
    def("oracle_reference_objective", "objective units", "oracle only: the objective of the reference method's own run", false),
    def("h{i}_mean_sigma", "level units", "hierarchy level i (2 = first auxiliary level): mean of H_i over σ", false),
    def("h{i}_gap_mean_sigma", "level units", "hierarchy level i: mean of H_i − H_{i,d} over σ", false),
    def("h{i}_final", "level units", "hierarchy level i: H_i at the last step", false),
    def("h{i}_converge_time", "s", "hierarchy level i: first time after which abs(H_i − H_{i,d}) stays within the level's ε for the rest of the run", false),
    def("h{i}_converge_eps", "level units", "hierarchy level i: the threshold ε of h{i}_converge_time (the file's `converge_eps`)", false),
    def("h{i}_converge_sigma", "–", "hierarchy level i: σ at that time (1 = only after the motion ended)", false),
    def("h{i}_gap_max_band", "level units", "hierarchy level i: largest abs(H_i − H_{i,d}) while moving with σ in [0.2, 0.95] (a convergence measure without a threshold)", false),
];

/// The σ band of `h{i}_gap_max_band`: after the start transient, before the end of the motion.
pub const CONVERGENCE_BAND: (f64, f64) = (0.2, 0.95);

/// The definition of a metric key as a run writes it (`h3_final`, `h_mean_sigma@seg2`).
pub fn definition_of(key: &str) -> Option<&'static MetricDef> {
    let (base, seg) = match key.split_once('@') {
        Some((b, s)) => (b, Some(s)),
        None => (key, None),
    };
    if let Some(s) = seg {
        let k = s.strip_prefix("seg")?;
        if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
    }
    DEFINITIONS.iter().find(|d| {
        (seg.is_none() || d.per_segment)
            && (d.key == base
                || d.key.split_once("{i}").is_some_and(|(a, b)| {
                    base.len() > a.len() + b.len()
                        && base.starts_with(a)
                        && base.ends_with(b)
                        && base[a.len()..base.len() - b.len()]
                            .bytes()
                            .all(|c| c.is_ascii_digit())
                }))
    })
}

/// Along-path lag \[m\]: (σ_ref − σ_ee)·L with σ_ee the projection of the end-effector onto the segment.
pub fn along_path_lag(
    task: TaskSpace,
    seg: &crate::control::path::Segment,
    sigma_ref: f64,
    p: &Vector3<f64>,
) -> f64 {
    let p = if task == TaskSpace::PlanarXY {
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
pub fn torque_fraction(model: &Model, tau: &DVector<f64>) -> f64 {
    (0..model.nv)
        .map(|i| tau[i].abs() / model.effort_limits[i])
        .fold(0.0, f64::max)
}

/// max_i |q̇_i| / q̇_max,i [-] (0 for joints without a velocity limit).
pub fn velocity_fraction(model: &Model, qd: &DVector<f64>) -> f64 {
    (0..model.nv)
        .map(|i| qd[i].abs() / model.velocity_limits[i])
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max)
}

/// Smallest distance of any joint to its position limits \[rad\] (infinite for continuous joints).
pub fn limit_margin(model: &Model, q: &DVector<f64>) -> f64 {
    (0..model.nv)
        .map(|i| (q[i] - model.lower_limits[i]).min(model.upper_limits[i] - q[i]))
        .fold(f64::INFINITY, f64::min)
}

pub fn task_distance(
    task: TaskSpace,
    seg: &crate::control::path::Segment,
    p: &Vector3<f64>,
) -> f64 {
    if task == TaskSpace::PlanarXY {
        let q = Vector3::new(p.x, p.y, seg.start.z);
        seg.distance(&q)
    } else {
        seg.distance(p)
    }
}

pub fn task_diff(task: TaskSpace, d: &Vector3<f64>) -> f64 {
    if task == TaskSpace::PlanarXY {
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
    // per-segment means over σ, weighted by segment length (σ restarts at 0 on every segment, so one window
    // over the whole run would subtract the jumps back)
    let mut weighted = (0.0, 0.0, 0.0, 0.0);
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
        weighted.3 += l * m["hdot_pos_frac_sigma"];
        for (key, v) in m {
            out.insert(format!("{key}@seg{}", k + 1), v);
        }
    }
    let all: Vec<&Sample> = samples.iter().filter(|x| x.moving).collect();
    let mut whole = window_metrics(&all, dt, alpha_min);
    whole.insert("h_mean_sigma".into(), weighted.0 / weighted.2);
    whole.insert("hd_gap_mean_sigma".into(), weighted.1 / weighted.2);
    whole.insert("hdot_pos_frac_sigma".into(), weighted.3 / weighted.2);
    whole.insert(
        "h_final".into(),
        samples.last().map(|s| s.h).unwrap_or(f64::NAN),
    );
    let alpha_all = samples
        .iter()
        .map(|s| s.alpha)
        .fold(f64::INFINITY, f64::min);
    whole.insert("alpha_observed_min".into(), alpha_all);
    // limits over the whole run, rests included
    whole.insert(
        "tau_limit_ratio_max".into(),
        samples.iter().map(|x| x.tau_frac).fold(0.0, f64::max),
    );
    whole.insert(
        "qd_limit_ratio_max".into(),
        samples.iter().map(|x| x.qd_frac).fold(0.0, f64::max),
    );
    whole.insert(
        "joint_limit_margin_min".into(),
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

/// Metric `key` of segment k alone (`h_mean_sigma`, `hd_gap_mean_sigma`, …): bit for bit what
/// [`compute_metrics`] writes as `key@seg{k+1}`, from the samples of a run that has passed the end of that
/// segment's motion (NaN for a key a window does not have).
pub fn segment_metric(samples: &[Sample], k: usize, alpha_min: f64, key: &str) -> f64 {
    let dt = if samples.len() > 1 {
        samples[1].t - samples[0].t
    } else {
        0.0
    };
    let s: Vec<&Sample> = samples
        .iter()
        .filter(|x| x.segment == k && x.moving)
        .collect();
    window_metrics(&s, dt, alpha_min)
        .get(key)
        .copied()
        .unwrap_or(f64::NAN)
}

fn window_metrics(s: &[&Sample], dt: f64, alpha_min: f64) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let mut integral = (0.0, 0.0, 0.0);
    let mut rising = 0.0;
    for w in s.windows(2) {
        let ds = w[1].sigma - w[0].sigma;
        integral.0 += 0.5 * (w[0].h + w[1].h) * ds;
        integral.1 += 0.5 * ((w[0].h - w[0].hd) + (w[1].h - w[1].hd)) * ds;
        integral.2 += ds;
        if w[0].hdot > 0.0 {
            rising += ds;
        }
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
        "alpha_observed_min".into(),
        s.iter().map(|x| x.alpha).fold(f64::INFINITY, f64::min),
    );
    m.insert(
        "time_at_alpha_min".into(),
        s.iter().filter(|x| x.alpha <= alpha_min + 1e-3).count() as f64 * dt,
    );
    m.insert("duration".into(), s.len() as f64 * dt);
    m.insert("lag_max".into(), fold_max(&|x| x.lag.abs()));
    m.insert("hdot_pos_frac_sigma".into(), rising / span);
    let peak_speed = fold_max(&|x| x.ref_speed);
    m.insert(
        "lag_time_max".into(),
        s.iter()
            .filter(|x| x.ref_speed > 0.1 * peak_speed)
            .map(|x| x.lag.abs() / x.ref_speed)
            .fold(0.0, f64::max),
    );
    m.insert("tau_limit_ratio_max".into(), fold_max(&|x| x.tau_frac));
    m.insert("qd_limit_ratio_max".into(), fold_max(&|x| x.qd_frac));
    m.insert(
        "joint_limit_margin_min".into(),
        s.iter().map(|x| x.qmargin).fold(f64::INFINITY, f64::min),
    );
    m
}

/// Metrics of the hierarchy levels l = 1..=last (named h{l+1}_… in the paper's numbering, the primary task
/// being level 1) from the per-step level log (t, H_l, H_{l,d}); `eps[l]` is level l's convergence threshold.
pub fn level_metrics(
    samples: &[Sample],
    log: &[LevelRecord],
    eps: &[f64],
    nominal: f64,
    out: &mut BTreeMap<String, f64>,
) {
    let last = eps.len() - 1;
    for l in 1..=last {
        let name = l + 1;
        if let Some((_, values, _)) = log.last() {
            out.insert(format!("h{name}_final"), values[l]);
        }
        // first time after which H_l − H_{l,d} stays within eps for the rest of the run
        let mut converge = f64::NAN;
        for (t, values, hd) in log.iter().rev() {
            if (values[l] - hd[l]).abs() <= eps[l] {
                converge = *t;
            } else {
                break;
            }
        }
        out.insert(format!("h{name}_converge_time"), converge);
        out.insert(format!("h{name}_converge_eps"), eps[l]);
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
        out.insert(format!("h{name}_converge_sigma"), converge_sigma);
        // mean over σ of H_l and of H_l − H_{l,d} (trapezoid over the moving samples)
        let (mut int_h, mut int_gap, mut span) = (0.0, 0.0, 0.0);
        let moving: Vec<(&Sample, &LevelRecord)> = samples
            .iter()
            .zip(log.iter())
            .filter(|(s, _)| s.moving)
            .collect();
        for w in moving.windows(2) {
            let ds = w[1].0.sigma - w[0].0.sigma;
            int_h += 0.5 * (w[0].1 .1[l] + w[1].1 .1[l]) * ds;
            int_gap += 0.5 * ((w[0].1 .1[l] - w[0].1 .2[l]) + (w[1].1 .1[l] - w[1].1 .2[l])) * ds;
            span += ds;
        }
        out.insert(format!("h{name}_mean_sigma"), int_h / span);
        out.insert(format!("h{name}_gap_mean_sigma"), int_gap / span);
        let (lo, hi) = CONVERGENCE_BAND;
        let band_max = moving
            .iter()
            .filter(|(s, _)| s.sigma >= lo && s.sigma <= hi)
            .map(|(_, r)| (r.1[l] - r.2[l]).abs())
            .fold(f64::NAN, f64::max);
        out.insert(format!("h{name}_gap_max_band"), band_max);
    }
}

/// One logged step of every level: (t, H_l, H_{l,d}).
pub type LevelRecord = (
    f64,
    [f64; crate::control::levels::MAX_LEVELS],
    [f64; crate::control::levels::MAX_LEVELS],
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_form_finds_its_definition() {
        for k in [
            "cycle_time",
            "h_mean_sigma@seg3",
            "h3_final",
            "h12_converge_time",
            "duration",
            "duration@seg1",
        ] {
            assert!(definition_of(k).is_some(), "{k}");
        }
        for k in [
            "cycle_time@seg1",
            "h_final@segx",
            "hx_final",
            "no_such_metric",
            "h_converge_time",
        ] {
            assert!(definition_of(k).is_none(), "{k}");
        }
    }
}
