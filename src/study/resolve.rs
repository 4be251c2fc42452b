//! From an experiment file to typed, validated cases: the one place where the file's values are turned into
//! [`CaseSettings`] and method [`Driver`]s (after the checks of [`super::validate`]). Everything here runs before
//! any simulation, so a bad file is refused with its path, the key, the value and what is allowed, and nothing is
//! simulated.

use super::experiment::{ExperimentError, ExperimentFile, LevelCriterionName};
use super::validate::{bad, task_space, validate_file};
use crate::control::levels::LevelCriterion;
use crate::control::ImpedanceGains;
use crate::methods::table::{Driver, MethodInfo, MethodTable, ResolveInput};
use crate::robot::model::{JointKind, Model};
use crate::run::case::{
    CaseSettings, HierarchySettings, LevelSettings, NullSpaceGains, PathSettings, ScalingSettings,
};
use nalgebra::{DVector, Rotation3, Vector3};
use std::path::Path;

/// Validate a file and every method parameter table it has: each table must belong to a method of `table`
/// and is resolved (so checked) even if no listed method reads it.
pub fn check_file(
    path: &Path,
    f: &ExperimentFile,
    table: &MethodTable,
) -> Result<(), ExperimentError> {
    validate_file(path, f, table)?;
    // every parameter table present must belong to a method, and is validated even if no listed method reads it
    for (prefix, keys) in [
        ("scaling.laws.", f.scaling.laws.keys().collect::<Vec<_>>()),
        ("baselines.", f.baselines.keys().collect::<Vec<_>>()),
    ] {
        let known = table.parameter_tables(prefix);
        for k in keys {
            if !known.contains(&k.as_str()) {
                return Err(bad(
                    path,
                    &format!("{prefix}{k}"),
                    format!("unknown table; allowed: {}", known.join(", ")),
                ));
            }
            let key = format!("{prefix}{k}");
            let owner = table
                .entries()
                .iter()
                .find(|e| e.params_key == Some(key.as_str()))
                .expect("listed above");
            if owner.runs_on(f.hierarchy.is_some()).is_ok() {
                method(path, f, table, owner.name)?;
            }
        }
    }
    Ok(())
}

impl ExperimentFile {
    pub fn impedance_gains(&self) -> ImpedanceGains {
        let c = &self.impedance;
        ImpedanceGains {
            k_pos: c.k_pos,
            k_rot: c.k_rot,
            zeta: c.zeta,
            feedforward: c.feedforward,
        }
    }
}

/// The index of frame `name` of `model`, or an error at `key` listing the frames.
fn frame_id(path: &Path, model: &Model, key: &str, name: &str) -> Result<usize, ExperimentError> {
    model.frame_id(name).ok_or_else(|| {
        bad(
            path,
            key,
            format!(
                "robot has no frame `{name}`; allowed: {}",
                model.frame_names()
            ),
        )
    })
}

/// The typed settings of a (validated) file on `model`.
pub fn settings(
    path: &Path,
    f: &ExperimentFile,
    model: &Model,
) -> Result<CaseSettings, ExperimentError> {
    let frame_of = |key: &str, name: &str| frame_id(path, model, key, name);
    let frame = frame_of("ee", &f.ee)?;
    let task = task_space(&f.task).map_err(|m| bad(path, "task", m))?;
    let n = model.nv;
    if task.dim() >= n {
        return Err(bad(
            path,
            "task",
            format!(
                "`{}` has {} rows and robot `{}` has {n} joints: no null space is left for the criterion; allowed: \
                 a task with fewer rows than joints (`position` has 3, `planar_xy` 2)",
                f.task,
                task.dim(),
                model.name
            ),
        ));
    }
    let initial_q = f
        .path
        .initial_q_deg
        .resolve(&model.joint_names, None)
        .map_err(|m| bad(path, "path.initial_q_deg", m))?;
    let hierarchy = match &f.hierarchy {
        None => None,
        Some(h) => Some(hierarchy_settings(path, h, model, task)?),
    };
    let point = |name: &String| {
        let p = f
            .path
            .points
            .iter()
            .find(|p| &p.name == name)
            .expect("validated");
        (
            name.clone(),
            Vector3::new(p.position[0], p.position[1], p.position[2]),
        )
    };
    Ok(CaseSettings {
        frame,
        ee: f.ee.clone(),
        task,
        criterion: f.criterion.clone(),
        dt: f.dt,
        substeps: f.substeps,
        settle_time: f.settle_time,
        path: PathSettings {
            points: f.path.sequence.iter().map(point).collect(),
            peak_speed: f.path.peak_speed,
            rest: f.path.rest,
            orientation: f
                .path
                .orientation_rpy
                .as_ref()
                .map(|r| *Rotation3::from_euler_angles(r[0], r[1], r[2]).matrix()),
            initial_q: DVector::from_iterator(
                n,
                initial_q
                    .iter()
                    .zip(&model.kinds)
                    .map(|(v, kind)| match kind {
                        JointKind::Revolute => v.to_radians(),
                        JointKind::Prismatic => *v,
                    }),
            ),
            start_at_minimum: f.path.start_at_minimum,
            u_switch: f.path.u_switch,
        },
        impedance: f.impedance_gains(),
        nullspace: NullSpaceGains {
            k_ns: f.nullspace.k_ns,
            d_ns: f.nullspace.d_ns,
        },
        scaling: ScalingSettings {
            alpha_min: f.scaling.alpha_min,
            filter_time_constant: f.scaling.filter_time_constant,
            hess_step: f.scaling.hess_step,
            hess_probe: f.scaling.hess_probe,
            tank_initial: f.scaling.tank_initial,
            in_rests: f.scaling.in_rests,
        },
        search: f.hd_search,
        hierarchy,
    })
}

/// The typed hierarchy of a file: its task levels on `model` (frames resolved), weights and switches; refused when
/// the task rows leave the robot no redundancy.
fn hierarchy_settings(
    path: &Path,
    h: &super::experiment::HierarchyConfig,
    model: &Model,
    task: crate::control::TaskSpace,
) -> Result<HierarchySettings, ExperimentError> {
    let n = model.nv;
    let frame_of = |key: &str, name: &str| frame_id(path, model, key, name);
    let mut levels = Vec::new();
    for (i, l) in h.levels.iter().enumerate() {
        levels.push(LevelSettings {
            frame: frame_of(&format!("hierarchy.levels[{i}].frame"), &l.frame)?,
            axis: l.axis,
            target: l.target,
            k: l.k,
            d: l.d,
            k_h: l.k_h,
            k_hdot: l.k_hdot,
            converge_eps: l.converge_eps,
            form: match l.criterion {
                LevelCriterionName::HalfSquared => LevelCriterion::HalfSquared,
                LevelCriterionName::Distance => LevelCriterion::Distance {
                    smoothing: l.smoothing,
                },
            },
        });
    }
    if task.dim() + levels.len() >= n {
        return Err(bad(
            path,
            "hierarchy.levels",
            format!(
                "{} task rows leave no redundancy on a {n}-joint robot",
                task.dim() + levels.len()
            ),
        ));
    }
    Ok(HierarchySettings {
        levels,
        weights: h.weights.clone(),
        combine: h.combine,
        criterion_converge_eps: h.criterion_converge_eps,
        compensate_coupling: h.compensate_coupling,
        level_damping: h.level_damping,
    })
}

/// The table entry, driver and recorded parameters of method `name` in file `f`.
pub fn method(
    path: &Path,
    f: &ExperimentFile,
    table: &MethodTable,
    name: &str,
) -> Result<(MethodInfo, Driver, serde_json::Value), ExperimentError> {
    let info = *table
        .check(name, f.hierarchy.is_some())
        .map_err(|e| bad(path, "methods", e))?;
    let params = info.params_key.and_then(|key| {
        if let Some(k) = key.strip_prefix("scaling.laws.") {
            f.scaling.laws.get(k)
        } else if let Some(k) = key.strip_prefix("baselines.") {
            f.baselines.get(k)
        } else {
            None
        }
    });
    let other = |n: &str| -> Result<(MethodInfo, Driver), String> {
        method(path, f, table, n)
            .map(|(i, d, _)| (i, d))
            .map_err(|e| match e {
                ExperimentError::Invalid { key, message, .. } => format!("`{key}`: {message}"),
                e => e.to_string(),
            })
    };
    let input = ResolveInput {
        name,
        table: params,
        alpha_min: f.scaling.alpha_min,
        filter_time_constant: f.scaling.filter_time_constant,
        dt: f.dt,
        nominal_duration: nominal_duration(f),
        other: &other,
    };
    let resolved =
        (info.resolve)(&input).map_err(|m| bad(path, info.params_key.unwrap_or("methods"), m))?;
    Ok((info, resolved.driver, resolved.params))
}

/// The parameter tables of a file (laws, baselines, hierarchy) as text: what a case may read beyond its settings.
pub(super) fn fingerprint(f: &ExperimentFile) -> String {
    format!("{:?}|{:?}|{:?}", f.scaling.laws, f.baselines, f.hierarchy)
}

/// Nominal duration of a (validated) file's path: Σ (rest + 1.875 L / v_peak) \[s\].
pub fn nominal_duration(f: &ExperimentFile) -> f64 {
    let points: Vec<(String, Vector3<f64>)> = f
        .path
        .sequence
        .iter()
        .filter_map(|name| {
            let p = f.path.points.iter().find(|p| &p.name == name)?;
            Some((
                name.clone(),
                Vector3::new(p.position[0], p.position[1], p.position[2]),
            ))
        })
        .collect();
    crate::control::path::nominal_duration(&points, f.path.peak_speed, f.path.rest)
}

/// Parse a raw table into the schema, with the line and column of a syntax or type error where known, and
/// expand its `[multiverse]` design into variants.
pub fn parse_file(
    path: &Path,
    raw: &toml::Table,
    text: Option<&str>,
) -> Result<ExperimentFile, ExperimentError> {
    let mut f = parse_point(path, raw, text)?;
    super::multiverse::expand(path, raw, &mut f)?;
    Ok(f)
}

/// [`parse_file`] of a sweep point or a variant: the file with some keys set, whose design was expanded once
/// from the file itself (a sweep point's value need not be one of an axis's values).
pub(super) fn parse_point(
    path: &Path,
    raw: &toml::Table,
    text: Option<&str>,
) -> Result<ExperimentFile, ExperimentError> {
    let f: ExperimentFile = serde_path_to_error::deserialize(toml::Value::Table(raw.clone()))
        .map_err(|e: serde_path_to_error::Error<toml::de::Error>| {
            let at = match (e.inner().span(), text) {
                (Some(s), Some(t)) => {
                    let (line, col) = super::dotted::line_col(t, s.start);
                    format!("line {line}, column {col}: ")
                }
                _ => String::new(),
            };
            // the dotted key of a value of the wrong type (serde's own message does not name it)
            let key = e.path().to_string();
            let key = if key.is_empty() || key == "." {
                String::new()
            } else {
                format!("`{key}`: ")
            };
            ExperimentError::Parse {
                path: path.to_path_buf(),
                message: format!("{at}{key}{}", e.inner().message().trim()),
            }
        })?;
    Ok(f)
}
