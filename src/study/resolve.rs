//! From an experiment file to typed, validated cases: the one place where the file's values are turned into
//! [`CaseSettings`] and method [`Driver`]s (after the checks of [`super::validate`]). Everything here runs before
//! any simulation, so a bad file is refused with its path, the key, the value and what is allowed, and nothing is
//! simulated.

use super::experiment::{
    set_dotted, ExperimentError, ExperimentFile, LevelCriterionName, VARIANT_FORBIDDEN_KEYS,
};
use super::validate::{bad, task_space, validate_file};
use crate::control::levels::LevelCriterion;
use crate::control::ImpedanceGains;
use crate::methods::table::{Driver, MethodInfo, MethodTable, ResolveInput};
use crate::robot::model::{JointKind, Model};
use crate::run::case::{
    Case, CaseKey, CaseSettings, HierarchySettings, LevelSettings, NullSpaceGains, PathSettings,
    ScalingSettings,
};
use nalgebra::{DVector, Rotation3, Vector3};
use std::path::Path;

/// Largest number of cases one experiment file may expand into.
pub const MAX_CASES: usize = 100_000;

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
fn fingerprint(f: &ExperimentFile) -> String {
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
fn parse_point(
    path: &Path,
    raw: &toml::Table,
    text: Option<&str>,
) -> Result<ExperimentFile, ExperimentError> {
    let f: ExperimentFile = serde_path_to_error::deserialize(toml::Value::Table(raw.clone()))
        .map_err(|e: serde_path_to_error::Error<toml::de::Error>| {
            let at = match (e.inner().span(), text) {
                (Some(s), Some(t)) => {
                    let (line, col) = super::experiment::line_col(t, s.start);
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

/// Expand a validated file into its cases on `model`: every listed method once, then every sweep point (in file
/// order, axes sorted by key, values in the given order). Sweep points are validated like the file itself.
pub fn cases(
    path: &Path,
    raw: &toml::Table,
    base: &ExperimentFile,
    model: &Model,
    table: &MethodTable,
) -> Result<Vec<Case>, ExperimentError> {
    let base_settings = settings(path, base, model)?;
    let source = std::sync::Arc::new(raw.clone());
    let total = count_cases(path, base, table)?;
    let mut out: Vec<Case> = Vec::with_capacity(total);
    for m in &base.methods {
        let (info, driver, params) = method(path, base, table, m)?;
        out.push(Case {
            key: CaseKey {
                experiment: base.name.clone(),
                method: m.clone(),
                variant: None,
                scenario: None,
                sweep: vec![],
            },
            settings: base_settings.clone(),
            method: info,
            driver,
            params,
            scenario_redraws: None,
            fingerprint: fingerprint(base),
            source: source.clone(),
            scenario: None,
        });
    }
    let templates = SweepTemplates {
        raw,
        source: &source,
    };
    for (si, sweep) in base.sweeps.iter().enumerate() {
        out.extend(sweep_cases(
            path, &templates, base, model, table, si, sweep,
        )?);
    }
    if let Some(cfg) = &base.scenarios {
        out = per_scenario(path, model, &base_settings, cfg, total, out)?;
    }
    out.extend(variant_cases(path, raw, base, model, table)?);
    let mut seen = std::collections::BTreeSet::new();
    for c in &out {
        if !seen.insert(c.id()) {
            return Err(bad(
                path,
                "sweeps",
                format!("duplicate case id `{}`", c.id()),
            ));
        }
    }
    Ok(out)
}

/// Check the sweeps and `[refine]` of a file and count its cases before any is built (at most [`MAX_CASES`]).
fn count_cases(
    path: &Path,
    base: &ExperimentFile,
    table: &MethodTable,
) -> Result<usize, ExperimentError> {
    let mut total = base.methods.len();
    for (si, sweep) in base.sweeps.iter().enumerate() {
        let key = format!("sweeps[{si}]");
        table
            .check(&sweep.method, base.hierarchy.is_some())
            .map_err(|e| bad(path, &format!("{key}.method"), e))?;
        if sweep.axes.is_empty() || sweep.axes.values().any(|v| v.is_empty()) {
            return Err(bad(
                path,
                &key,
                "allowed: at least one axis with at least one value".into(),
            ));
        }
        if sweep.refine && sweep.axes.len() != 1 {
            return Err(bad(
                path,
                &format!("{key}.refine"),
                format!("{} axes: allowed: a sweep of one axis", sweep.axes.len()),
            ));
        }
        let points = sweep
            .axes
            .values()
            .try_fold(1usize, |acc, v| acc.checked_mul(v.len()));
        total = points
            .and_then(|p| total.checked_add(p))
            .filter(|t| *t <= MAX_CASES)
            .ok_or_else(|| {
                bad(
                    path,
                    &key,
                    format!("the sweeps expand into more than {MAX_CASES} cases"),
                )
            })?;
    }
    let r = base.refine;
    if !(r.max_gap.is_finite() && r.max_gap > 0.0) || r.rounds > 8 {
        return Err(bad(
            path,
            "refine",
            format!(
                "max_gap = {}, rounds = {}: allowed: max_gap > 0 [s], rounds 0 … 8",
                r.max_gap, r.rounds
            ),
        ));
    }
    Ok(total)
}

/// The file's table, raw and shared, that every sweep point starts from.
struct SweepTemplates<'a> {
    raw: &'a toml::Table,
    source: &'a std::sync::Arc<toml::Table>,
}

/// The cases of sweep `si`: one per point of the Cartesian product of its axes, each validated like the file.
fn sweep_cases(
    path: &Path,
    templates: &SweepTemplates,
    base: &ExperimentFile,
    model: &Model,
    table: &MethodTable,
    si: usize,
    sweep: &super::experiment::SweepConfig,
) -> Result<Vec<Case>, ExperimentError> {
    let key = format!("sweeps[{si}]");
    let axes: Vec<(&String, &Vec<f64>)> = sweep.axes.iter().collect();
    let count: usize = axes.iter().map(|a| a.1.len()).product();
    let mut out = Vec::with_capacity(count);
    for mut k in 0..count {
        let mut point = templates.raw.clone();
        let mut values = vec![0.0; axes.len()];
        for (ai, (axis, vs)) in axes.iter().enumerate().rev() {
            let v = vs[k % vs.len()];
            k /= vs.len();
            values[ai] = v;
            set_dotted(&mut point, axis, v)
                .map_err(|m| bad(path, &key, format!("axis `{axis}`: {m}")))?;
        }
        let mut f = parse_point(path, &point, None)?;
        f.sweeps.clear();
        check_file(path, &f, table)?;
        let (info, driver, params) = method(path, &f, table, &sweep.method)?;
        out.push(Case {
            key: CaseKey {
                experiment: base.name.clone(),
                method: sweep.method.clone(),
                variant: None,
                scenario: None,
                sweep: axes
                    .iter()
                    .zip(values)
                    .map(|((a, _), v)| ((*a).clone(), v))
                    .collect(),
            },
            settings: settings(path, &f, model)?,
            method: info,
            driver,
            params,
            scenario_redraws: None,
            fingerprint: fingerprint(&f),
            source: templates.source.clone(),
            scenario: None,
        });
    }
    Ok(out)
}

/// Every case once per drawn scenario of `[scenarios]` (`total` cases before the draws).
fn per_scenario(
    path: &Path,
    model: &Model,
    base_settings: &CaseSettings,
    cfg: &super::scenarios::ScenarioConfig,
    total: usize,
    cases: Vec<Case>,
) -> Result<Vec<Case>, ExperimentError> {
    if total.checked_mul(cfg.count).is_none_or(|t| t > MAX_CASES) {
        return Err(bad(
            path,
            "scenarios.count",
            format!(
                "{} × {total} cases: allowed: at most {MAX_CASES} cases",
                cfg.count
            ),
        ));
    }
    let drawn: Vec<std::sync::Arc<super::scenarios::Scenario>> = (0..cfg.count)
        .map(|k| super::scenarios::draw(model, base_settings, cfg, k).map(std::sync::Arc::new))
        .collect::<Result<_, _>>()
        .map_err(|m| bad(path, "scenarios", m))?;
    Ok(cases
        .into_iter()
        .flat_map(|c| {
            drawn.iter().enumerate().map(move |(k, s)| Case {
                key: CaseKey {
                    scenario: Some(k),
                    ..c.key.clone()
                },
                settings: s.apply(&c.settings),
                scenario_redraws: Some(s.redraws),
                scenario: Some(s.clone()),
                ..c.clone()
            })
        })
        .collect())
}

/// The cases of every `[[variants]]` entry: the file with the variant's overrides, its methods and (if asked)
/// their sweeps, expanded like the file itself and tagged `variant=<name>`.
fn variant_cases(
    path: &Path,
    raw: &toml::Table,
    base: &ExperimentFile,
    model: &Model,
    table: &MethodTable,
) -> Result<Vec<Case>, ExperimentError> {
    let mut out = Vec::new();
    let mut names = std::collections::BTreeSet::new();
    for (vi, v) in base.variants.iter().enumerate() {
        let key = format!("variants[{vi}]");
        if v.name.is_empty()
            || !v
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
            || !names.insert(v.name.clone())
        {
            return Err(bad(
                path,
                &format!("{key}.name"),
                format!(
                    "`{}`: allowed: a unique name of letters, digits and `_`",
                    v.name
                ),
            ));
        }
        let methods = v.methods.clone().unwrap_or_else(|| base.methods.clone());
        if methods.is_empty() {
            return Err(bad(
                path,
                &format!("{key}.methods"),
                "allowed: at least one method".into(),
            ));
        }
        let mut point = raw.clone();
        point.remove("variants");
        point.remove("multiverse");
        point.remove("calibration");
        for (k, value) in &v.set {
            let top = k.split('.').next().unwrap_or(k);
            if VARIANT_FORBIDDEN_KEYS.contains(&top) {
                return Err(bad(
                    path,
                    &format!("{key}.set.{k}"),
                    format!(
                        "a variant may not set `{top}`: allowed: any other key of the file (not {})",
                        VARIANT_FORBIDDEN_KEYS.join(", ")
                    ),
                ));
            }
            let o = super::Override {
                key: k.clone(),
                value: value.clone(),
            };
            super::apply_override(&mut point, &o)
                .map_err(|e| bad(path, &format!("{key}.set"), e.to_string()))?;
        }
        point.insert(
            "methods".into(),
            toml::Value::Array(methods.iter().cloned().map(toml::Value::String).collect()),
        );
        let sweeps: Vec<toml::Value> = match point.get("sweeps").and_then(|s| s.as_array()) {
            Some(all) if v.sweeps => all
                .iter()
                .filter(|s| {
                    s.get("method")
                        .and_then(|m| m.as_str())
                        .is_some_and(|m| methods.iter().any(|x| x == m))
                })
                .cloned()
                .collect(),
            _ => Vec::new(),
        };
        point.insert("sweeps".into(), toml::Value::Array(sweeps));
        let f = parse_point(path, &point, None)?;
        check_file(path, &f, table).map_err(|e| match e {
            ExperimentError::Invalid {
                path,
                key: k,
                message,
            } => ExperimentError::Invalid {
                path,
                key: format!("{key} ({k})"),
                message,
            },
            other => other,
        })?;
        for mut c in cases(path, &point, &f, model, table)? {
            c.key.variant = Some(v.name.clone());
            out.push(c);
        }
    }
    Ok(out)
}

/// A sweep point added after the declared ones ran (front refinement, [`super::experiment::RefineConfig`]):
/// `template`'s source file with `axis = value`, resolved exactly as a declared sweep point is, for the same
/// method, variant and scenario.
pub fn refined_point(
    path: &Path,
    model: &Model,
    table: &MethodTable,
    template: &Case,
    axis: &str,
    value: f64,
) -> Result<Case, ExperimentError> {
    let mut point = (*template.source).clone();
    set_dotted(&mut point, axis, value).map_err(|m| bad(path, axis, m))?;
    let mut f = parse_point(path, &point, None)?;
    f.sweeps.clear();
    check_file(path, &f, table)?;
    let (info, driver, params) = method(path, &f, table, &template.key.method)?;
    let mut settings = settings(path, &f, model)?;
    if let Some(s) = &template.scenario {
        settings = s.apply(&settings);
    }
    Ok(Case {
        key: CaseKey {
            sweep: vec![(axis.to_string(), value)],
            ..template.key.clone()
        },
        settings,
        method: info,
        driver,
        params,
        scenario_redraws: template.scenario_redraws,
        fingerprint: fingerprint(&f),
        source: template.source.clone(),
        scenario: template.scenario.clone(),
    })
}
