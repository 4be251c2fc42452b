//! Model-independent checks of an experiment file (and of every sweep point): each refusal names the file, the
//! key, the value and what is allowed.

use super::experiment::{ExperimentError, ExperimentFile};
use crate::control::criteria;
use crate::control::levels::MAX_LEVELS;
use crate::control::TaskSpace;
use crate::methods::table::MethodTable;
use crate::run::metrics::definition_of;
use nalgebra::Vector3;
use std::path::Path;

/// Shortest segment the path accepts \[m\] (identical or sub-micrometre consecutive points are refused).
pub const MIN_SEGMENT: f64 = 1e-6;

pub(super) fn bad(path: &Path, key: &str, message: String) -> ExperimentError {
    ExperimentError::Invalid {
        path: path.to_path_buf(),
        key: key.into(),
        message,
    }
}

/// The task space of a `task` name.
pub fn task_space(name: &str) -> Result<TaskSpace, String> {
    match name {
        "pose" => Ok(TaskSpace::Pose),
        "position" => Ok(TaskSpace::Position),
        "planar_xy" => Ok(TaskSpace::PlanarXY),
        other => Err(format!(
            "unknown task `{other}`; allowed: pose, position, planar_xy"
        )),
    }
}

fn finite_nonneg(path: &Path, key: &str, v: f64) -> Result<(), ExperimentError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        let what = if v.is_finite() {
            ""
        } else {
            "non-finite value "
        };
        Err(bad(
            path,
            key,
            format!("{what}{v}: allowed: a finite number ≥ 0"),
        ))
    }
}

fn finite_positive(path: &Path, key: &str, v: f64, unit: &str) -> Result<(), ExperimentError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(
            path,
            key,
            format!("{v}: allowed: a finite number > 0 {unit}"),
        ))
    }
}

fn vector3(path: &Path, key: &str, v: &[f64]) -> Result<Vector3<f64>, ExperimentError> {
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            path,
            key,
            format!("{v:?}: allowed: three finite numbers"),
        ));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// Model-independent checks of one file (also of every sweep point).
pub fn validate_file(
    path: &Path,
    f: &ExperimentFile,
    table: &MethodTable,
) -> Result<(), ExperimentError> {
    let ok_name = !f.name.is_empty()
        && f.name != "."
        && f.name != ".."
        && f.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if !ok_name {
        return Err(bad(
            path,
            "name",
            format!(
                "{:?}: allowed: a non-empty name of letters, digits, `_`, `-`, `.` (it names files)",
                f.name
            ),
        ));
    }
    finite_positive(path, "dt", f.dt, "[s]")?;
    if f.substeps == 0 {
        return Err(bad(path, "substeps", "0: allowed: an integer ≥ 1".into()));
    }
    finite_nonneg(path, "settle_time", f.settle_time)?;
    task_space(&f.task).map_err(|m| bad(path, "task", m))?;
    if criteria::criterion_by_name(&f.criterion).is_none() {
        return Err(bad(
            path,
            "criterion",
            format!(
                "unknown criterion `{}`; allowed: {}",
                f.criterion,
                criteria::names().join(", ")
            ),
        ));
    }
    let hierarchy = f.hierarchy.is_some();
    if f.methods.is_empty() {
        return Err(bad(
            path,
            "methods",
            format!(
                "empty: allowed: one or more of {}",
                table.allowed(hierarchy).join(", ")
            ),
        ));
    }
    let mut seen = std::collections::BTreeSet::new();
    for m in &f.methods {
        if !seen.insert(m) {
            return Err(bad(path, "methods", format!("`{m}` is listed twice")));
        }
        table
            .check(m, hierarchy)
            .map_err(|e| bad(path, "methods", e))?;
    }
    validate_scaling(path, f)?;
    validate_hierarchy(path, f)?;
    f.impedance_gains()
        .validate()
        .map_err(|m| bad(path, "impedance", m))?;
    finite_nonneg(path, "nullspace.k_ns", f.nullspace.k_ns)?;
    finite_nonneg(path, "nullspace.d_ns", f.nullspace.d_ns)?;
    f.hd_search
        .validate()
        .map_err(|m| bad(path, "hd_search", m))?;
    validate_path(path, f)?;
    if let Some(sc) = &f.scenarios {
        sc.validate().map_err(|m| bad(path, "scenarios", m))?;
        let shortest = 1.875 * sc.min_segment.max(MIN_SEGMENT) / f.path.peak_speed;
        if sc.min_segment < MIN_SEGMENT || f.dt > shortest {
            return Err(bad(
                path,
                "scenarios.min_segment",
                format!(
                    "{} m: allowed: ≥ {:e} m and long enough that dt = {} s fits into its duration",
                    sc.min_segment, MIN_SEGMENT, f.dt
                ),
            ));
        }
    }
    for (k, t) in &f.tolerances {
        if k != "default" && definition_of(k).is_none() {
            return Err(bad(
                path,
                &format!("tolerances.{k}"),
                "unknown metric: allowed: `default` or a metric of the README's definitions table"
                    .into(),
            ));
        }
        finite_nonneg(path, &format!("tolerances.{k}.atol"), t.atol)?;
        finite_nonneg(path, &format!("tolerances.{k}.rtol"), t.rtol)?;
    }
    check_calibration(path, f)
}

/// Validate `[calibration]`: a family's design, unique ids, finite bounds (a predicate on a method or segment
/// the runs lack, e.g. after `--set` changed the path, is reported as not judged).
fn check_calibration(path: &Path, f: &ExperimentFile) -> Result<(), ExperimentError> {
    use super::experiment::PredicateTest as T;
    let Some(c) = &f.calibration else {
        return Ok(());
    };
    let family = f.scenarios.is_some();
    if family && (f.claims.is_none() || f.multiverse.is_none()) {
        return Err(bad(
            path,
            "calibration",
            "in a family, calibration scores the settings of its design: allowed only with `claims` and \
             [multiverse]"
                .into(),
        ));
    }
    if (family && c.geometries == 0) || c.predicates.is_empty() {
        return Err(bad(
            path,
            "calibration",
            "allowed: geometries ≥ 1 (a family) and at least one predicate".into(),
        ));
    }
    let mut ids = std::collections::BTreeSet::new();
    for (i, p) in c.predicates.iter().enumerate() {
        let key = format!("calibration.predicates[{i}]");
        let ok = !p.id.is_empty() && p.id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok || !ids.insert(p.id.clone()) {
            return Err(bad(
                path,
                &format!("{key}.id"),
                format!(
                    "`{}`: allowed: a unique name of letters, digits and `_`",
                    p.id
                ),
            ));
        }
        let bound = match &p.test {
            T::DurationRatioAtMost { max, .. } => Some(*max),
            T::GapClosedAtLeast { min, .. } => Some(*min),
            T::ConcaveFrom { sigma, .. } => Some(*sigma),
            _ => None,
        };
        if bound.is_some_and(|b| !b.is_finite()) {
            return Err(bad(
                path,
                &format!("{key}.test"),
                "allowed: a finite bound".into(),
            ));
        }
    }
    Ok(())
}

fn validate_scaling(path: &Path, f: &ExperimentFile) -> Result<(), ExperimentError> {
    let s = &f.scaling;
    if !(s.alpha_min > 0.0 && s.alpha_min <= 1.0) {
        return Err(bad(
            path,
            "scaling.alpha_min",
            format!("{}: allowed: (0, 1]", s.alpha_min),
        ));
    }
    finite_positive(
        path,
        "scaling.filter_time_constant",
        s.filter_time_constant,
        "[s]",
    )?;
    finite_positive(path, "scaling.hess_step", s.hess_step, "[rad]")?;
    finite_nonneg(path, "scaling.tank_initial", s.tank_initial)?;
    Ok(())
}

fn validate_hierarchy(path: &Path, f: &ExperimentFile) -> Result<(), ExperimentError> {
    let Some(h) = &f.hierarchy else {
        return Ok(());
    };
    if h.weights.len() != h.levels.len() + 1 {
        return Err(bad(
            path,
            "hierarchy.weights",
            format!(
                "needs {} weights (levels 2…r), got {}",
                h.levels.len() + 1,
                h.weights.len()
            ),
        ));
    }
    let sum: f64 = h.weights.iter().sum();
    if h.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || (sum - 1.0).abs() > 1e-9
        || h.weights.windows(2).any(|w| w[0] <= w[1])
    {
        return Err(bad(
            path,
            "hierarchy.weights",
            format!(
                "{:?}: allowed: ≥ 0, strictly decreasing, summing to 1 (eq. 24)",
                h.weights
            ),
        ));
    }
    if h.levels.len() + 2 > MAX_LEVELS {
        return Err(bad(
            path,
            "hierarchy.levels",
            format!(
                "{} levels: allowed: at most {} auxiliary task levels",
                h.levels.len(),
                MAX_LEVELS - 2
            ),
        ));
    }
    for (i, l) in h.levels.iter().enumerate() {
        let key = |k: &str| format!("hierarchy.levels[{i}].{k}");
        if l.axis > 2 {
            return Err(bad(
                path,
                &key("axis"),
                format!("{}: allowed: 0 (x), 1 (y) or 2 (z)", l.axis),
            ));
        }
        if !l.target.is_finite() {
            return Err(bad(
                path,
                &key("target"),
                format!(
                    "non-finite value {}: allowed: a finite number [m]",
                    l.target
                ),
            ));
        }
        for (k, v) in [
            ("k", l.k),
            ("d", l.d),
            ("k_h", l.k_h),
            ("k_hdot", l.k_hdot),
            ("converge_eps", l.converge_eps),
        ] {
            finite_nonneg(path, &key(k), v)?;
        }
        finite_positive(path, &key("smoothing"), l.smoothing, "[m]")?;
    }
    finite_nonneg(
        path,
        "hierarchy.criterion_converge_eps",
        h.criterion_converge_eps,
    )
}

fn validate_path(path: &Path, f: &ExperimentFile) -> Result<(), ExperimentError> {
    let p = &f.path;
    finite_positive(path, "path.peak_speed", p.peak_speed, "[m/s]")?;
    finite_nonneg(path, "path.rest", p.rest)?;
    for (i, pt) in p.points.iter().enumerate() {
        vector3(path, &format!("path.points[{i}].position"), &pt.position)?;
        if p.points[..i].iter().any(|o| o.name == pt.name) {
            return Err(bad(
                path,
                &format!("path.points[{i}].name"),
                format!("`{}` is defined twice", pt.name),
            ));
        }
    }
    if let Some(rpy) = &p.orientation_rpy {
        vector3(path, "path.orientation_rpy", rpy)?;
    }
    if p.initial_q_deg.values().iter().any(|x| !x.is_finite()) {
        return Err(bad(
            path,
            "path.initial_q_deg",
            format!("{:?}: allowed: finite angles [deg]", p.initial_q_deg),
        ));
    }
    if p.sequence.len() < 2 {
        return Err(bad(
            path,
            "path.sequence",
            "allowed: at least two points".into(),
        ));
    }
    let names: Vec<&str> = p.points.iter().map(|x| x.name.as_str()).collect();
    for s in &p.sequence {
        if !names.contains(&s.as_str()) {
            return Err(bad(
                path,
                "path.sequence",
                format!("unknown point `{s}`; allowed: {}", names.join(", ")),
            ));
        }
    }
    let pos = |name: &str| {
        let v = &p.points[names.iter().position(|n| *n == name).expect("checked")].position;
        Vector3::new(v[0], v[1], v[2])
    };
    for w in p.sequence.windows(2) {
        let l = (pos(&w[1]) - pos(&w[0])).norm();
        if l < MIN_SEGMENT {
            return Err(bad(
                path,
                "path.sequence",
                format!(
                    "segment {}→{} is {l:.3e} m long: allowed: ≥ {MIN_SEGMENT:e} m (consecutive points must differ)",
                    w[0], w[1]
                ),
            ));
        }
        let duration = 1.875 * l / p.peak_speed;
        if f.dt > duration {
            return Err(bad(
                path,
                "dt",
                format!(
                    "{} s is longer than segment {}→{} ({duration:.3e} s): allowed: dt ≤ the shortest segment duration",
                    f.dt, w[0], w[1]
                ),
            ));
        }
    }
    Ok(())
}
