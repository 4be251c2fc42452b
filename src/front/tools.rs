//! What the command line does besides running studies, as calls any client makes: the catalogue of robots,
//! criteria, methods and experiments (`tsbench list`), a robot's dynamics terms at one state (`tsbench model`),
//! merging partial runs (`tsbench merge`) and writing the example experiments (`tsbench init`).

use crate::error::Error;
use crate::robot::select::{HeldJoint, Selection};
use crate::robot::urdf::Locked;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A built-in robot as `tsbench list` shows it.
#[derive(Clone, Debug, Serialize)]
pub struct RobotEntry {
    pub name: String,
    /// simulated joints (None when it does not load as it is)
    pub joints: Option<usize>,
    /// total mass of the moving bodies \[kg\]
    pub moving_mass_kg: f64,
    /// gravitational acceleration in the base frame [m/s²]
    pub gravity: [f64; 3],
    /// why it does not load as it is
    pub error: Option<String>,
}

/// A method of the built-in table.
#[derive(Clone, Debug, Serialize)]
pub struct MethodEntry {
    pub name: String,
    /// reference, clock, relaxation, … (`Family::describe`)
    pub family: String,
    /// where it runs: "everywhere", "single auxiliary task only" or "hierarchy only"
    pub runs: String,
    pub doc: String,
    /// its parameter table (`scaling.laws.ts_hd`, …) and the defaults, when it has one
    pub params_key: Option<String>,
    pub defaults: Option<String>,
}

/// An experiment file of a folder.
#[derive(Clone, Debug, Serialize)]
pub struct ExperimentEntry {
    pub file: PathBuf,
    pub name: Option<String>,
    pub cases: usize,
    /// why it does not load
    pub error: Option<String>,
}

/// Robots, criteria, methods and the experiments of a folder: what `tsbench list` prints.
#[derive(Clone, Debug, Serialize)]
pub struct Catalogue {
    pub robots: Vec<RobotEntry>,
    pub criteria: Vec<String>,
    pub methods: Vec<MethodEntry>,
    /// the experiments of the folder given (empty when it has none)
    pub experiments: Vec<ExperimentEntry>,
}

/// The catalogue, with the experiment files of `experiments_dir`.
pub fn catalogue(experiments_dir: &Path) -> Catalogue {
    let robots = crate::robot::urdf::known_robots()
        .into_iter()
        .map(|name| match crate::robot::urdf::load_robot(&name) {
            Ok(m) => RobotEntry {
                joints: Some(m.nv),
                moving_mass_kg: m.total_mass(),
                gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
                error: None,
                name,
            },
            Err(e) => RobotEntry {
                joints: None,
                moving_mass_kg: f64::NAN,
                gravity: [f64::NAN; 3],
                error: Some(e.to_string()),
                name,
            },
        })
        .collect();
    let methods = crate::methods::table::builtin()
        .entries()
        .iter()
        .map(|m| MethodEntry {
            name: m.name.to_string(),
            family: m.family.describe().to_string(),
            runs: match m.runs {
                crate::methods::table::Runs::Everywhere => "everywhere",
                crate::methods::table::Runs::SingleTaskOnly(_) => "single auxiliary task only",
                crate::methods::table::Runs::HierarchyOnly(_) => "hierarchy only",
            }
            .to_string(),
            doc: m.doc.to_string(),
            params_key: m.params_key.map(str::to_string),
            defaults: m.params_key.map(|_| (m.defaults)()),
        })
        .collect();
    let experiments = crate::study::experiment_files(experiments_dir)
        .unwrap_or_default()
        .into_iter()
        .map(|file| match crate::study::load_experiment(&file) {
            Ok(l) => ExperimentEntry {
                name: Some(l.base.name.clone()),
                cases: l.cases.len(),
                error: None,
                file,
            },
            Err(e) => ExperimentEntry {
                name: None,
                cases: 0,
                error: Some(e.to_string()),
                file,
            },
        })
        .collect();
    Catalogue {
        robots,
        criteria: crate::control::criteria::names()
            .iter()
            .map(|c| c.to_string())
            .collect(),
        methods,
        experiments,
    }
}

/// A state of a robot to inspect: what `tsbench model` takes.
#[derive(Clone, Debug, Default)]
pub struct ModelQuery {
    /// built-in robot name or URDF path
    pub robot: String,
    /// end-effector link (default: a built-in robot's own, else `ee`)
    pub ee: Option<String>,
    /// the joints to simulate (default: the chain to `ee`)
    pub joints: Option<Vec<String>>,
    pub locked: Locked,
    /// joint positions \[rad\] or \[m\] (default: 0, or the range's middle where 0 is outside)
    pub q: Option<Vec<f64>>,
    /// joint velocities (default 0)
    pub qd: Option<Vec<f64>>,
    /// direction of the reflected mass (normalised; default +x)
    pub direction: Option<[f64; 3]>,
    /// gravitational acceleration [m/s²] (default: the robot's)
    pub gravity: Option<[f64; 3]>,
}

/// The dynamics terms of a robot at one state, with the joints it simulates and holds.
#[derive(Clone, Debug, Serialize)]
pub struct ModelInspection {
    pub joints: Vec<String>,
    pub held: Vec<HeldJoint>,
    pub report: crate::robot::inspect::ModelReport,
}

impl ModelInspection {
    /// The text `tsbench model` prints: the joints, the held joints, then the dynamics terms.
    pub fn text(&self) -> String {
        let mut s = format!("joints [{}]\n", self.joints.join(", "));
        if !self.held.is_empty() {
            s += &format!(
                "held [rad or m]: {}\n",
                crate::robot::select::describe(&self.held)
            );
        }
        s + &crate::robot::inspect::render_text(&self.report)
    }
}

/// Inspect the robot of `query` at its state; errors name the argument and what is allowed.
pub fn inspect_model(query: &ModelQuery) -> Result<ModelInspection, Error> {
    let ee = query
        .ee
        .clone()
        .unwrap_or_else(|| crate::robot::urdf::default_ee(&query.robot).to_string());
    let selection = Selection {
        ee: Some(ee.clone()),
        joints: query.joints.clone(),
    };
    let mut model =
        crate::robot::urdf::load_robot_selected(&query.robot, None, &query.locked, &selection)?;
    let n = model.nv;
    let frame = model
        .frame_id(&ee)
        .ok_or_else(|| crate::error::ModelError::UnknownFrame {
            robot: model.name.clone(),
            frame: ee.clone(),
            known: model.frame_names(),
        })?;
    let bad = |name: &'static str, message: String| Error::Argument { name, message };
    let check_len = |option: &'static str, v: &[f64], n: usize| {
        if v.len() != n {
            return Err(bad(
                option,
                format!("expected {n} comma-separated values, got {}", v.len()),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad(option, format!("entry {} is not finite", i + 1)));
        }
        Ok(())
    };
    let q = match &query.q {
        Some(q) => {
            check_len("--q", q, n)?;
            q.clone()
        }
        None => (0..n)
            .map(|i| {
                crate::robot::select::rest_position(model.lower_limits[i], model.upper_limits[i])
            })
            .collect(),
    };
    let qd = match &query.qd {
        Some(qd) => {
            check_len("--qd", qd, n)?;
            qd.clone()
        }
        None => vec![0.0; n],
    };
    if let Some(g) = query.gravity {
        check_len("--gravity", &g, 3)?;
        model.gravity = nalgebra::Vector3::from(g);
    }
    let direction = match query.direction {
        Some(d) => {
            check_len("--direction", &d, 3)?;
            let v = nalgebra::Vector3::from(d);
            // scale by the largest entry first so that |v| cannot overflow (1e308 entries are a direction too)
            let largest = v.amax();
            if largest == 0.0 {
                return Err(bad(
                    "--direction",
                    "0,0,0: allowed: a non-zero vector".into(),
                ));
            }
            (v / largest).normalize()
        }
        None => nalgebra::Vector3::x(),
    };
    let report = crate::robot::inspect::inspect(&model, frame, &q, &qd, direction)
        .map_err(|e| Error::io(&query.robot, e))?;
    if let Some(what) = report.first_non_finite() {
        return Err(bad(
            "--q/--qd/--gravity",
            format!("`{what}` overflows to a non-finite value: allowed: inputs whose dynamics terms stay finite"),
        ));
    }
    Ok(ModelInspection {
        joints: model.joint_names.clone(),
        held: model.held.clone(),
        report,
    })
}

/// Combine the output directories of partial runs (`--only`, `--shard`) into what one run writes into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<(), Error> {
    crate::report::output::merge(dirs, out, force)
}

/// The example experiments shipped with tsbench (`experiments/*.toml`) and the worked own-robot example with its
/// URDF, as (relative path, text).
pub const EXAMPLES: &[(&str, &str)] = &[
    (
        "experiments/lwr_paper_family.toml",
        include_str!("../../experiments/lwr_paper_family.toml"),
    ),
    (
        "experiments/lwr_pick_place.toml",
        include_str!("../../experiments/lwr_pick_place.toml"),
    ),
    (
        "experiments/lwr_pick_place_asym.toml",
        include_str!("../../experiments/lwr_pick_place_asym.toml"),
    ),
    (
        "experiments/lwr_scenarios.toml",
        include_str!("../../experiments/lwr_scenarios.toml"),
    ),
    (
        "experiments/lwr_scenarios_oracle.toml",
        include_str!("../../experiments/lwr_scenarios_oracle.toml"),
    ),
    (
        "experiments/panda_scenarios.toml",
        include_str!("../../experiments/panda_scenarios.toml"),
    ),
    (
        "experiments/planar4r_hierarchy.toml",
        include_str!("../../experiments/planar4r_hierarchy.toml"),
    ),
    (
        "experiments/planar4r_paper_family.toml",
        include_str!("../../experiments/planar4r_paper_family.toml"),
    ),
    (
        "experiments/planar4r_scenarios.toml",
        include_str!("../../experiments/planar4r_scenarios.toml"),
    ),
    (
        "experiments/ur5_scenarios.toml",
        include_str!("../../experiments/ur5_scenarios.toml"),
    ),
    (
        "experiments/xarm7_scenarios.toml",
        include_str!("../../experiments/xarm7_scenarios.toml"),
    ),
    (
        "examples/baxter_left_arm.toml",
        include_str!("../../examples/baxter_left_arm.toml"),
    ),
    (
        "examples/robots/baxter/baxter.urdf",
        include_str!("../../examples/robots/baxter/baxter.urdf"),
    ),
    (
        "examples/robots/baxter/LICENSE",
        include_str!("../../examples/robots/baxter/LICENSE"),
    ),
    (
        "examples/robots/baxter/README.md",
        include_str!("../../examples/robots/baxter/README.md"),
    ),
];

/// The files `tsbench init` writes: (relative path, text) of every shipped experiment and the own-robot example.
pub fn examples() -> &'static [(&'static str, &'static str)] {
    EXAMPLES
}

/// Write the example files under `dir` (created if needed), so that `tsbench all` run in `dir` works with an installed
/// binary; a file that exists is refused unless `force`. Returns the files written.
pub fn write_examples(dir: &Path, force: bool) -> Result<Vec<PathBuf>, Error> {
    let targets: Vec<PathBuf> = EXAMPLES.iter().map(|(p, _)| dir.join(p)).collect();
    if !force {
        if let Some(existing) = targets.iter().find(|p| p.exists()) {
            return Err(Error::io(
                existing,
                "exists: allowed: a folder without tsbench's example files, or --force to replace them",
            ));
        }
    }
    for ((_, text), target) in EXAMPLES.iter().zip(&targets) {
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        std::fs::write(target, text).map_err(|e| Error::io(target, e))?;
    }
    Ok(targets)
}
