//! The `tsbench` command line.

use clap::{Args, Parser, Subcommand};
use std::process::ExitCode;
use tsbench::urdf;

#[derive(Parser)]
#[command(
    name = "tsbench",
    version,
    about = "Time scaling vs task relaxation for auxiliary null-space objectives"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a robot's dynamics terms at one state (angles in rad).
    Model(ModelArgs),
    /// Run experiment files; writes DIR/metrics.json and DIR/traces/*.csv.
    Run(RunArgs),
}

#[derive(Args)]
struct RunArgs {
    /// experiment files (TOML)
    #[arg(required = true)]
    experiments: Vec<std::path::PathBuf>,
    /// output directory
    #[arg(long, default_value = "reports")]
    out: std::path::PathBuf,
    /// no progress output
    #[arg(long)]
    quiet: bool,
}

fn run_experiments(a: &RunArgs) -> Result<(), String> {
    use tsbench::experiment::{ExperimentError, ExperimentFile};
    // load and validate everything before simulating anything
    let mut loaded = Vec::new();
    for path in &a.experiments {
        let exp = ExperimentFile::load(path).map_err(|e| e.to_string())?;
        let mut model = urdf::load_robot(&exp.robot).map_err(|e| {
            ExperimentError::Model {
                path: path.clone(),
                source: e,
            }
            .to_string()
        })?;
        if let Some(arm) = &exp.armature {
            if arm.len() != model.nv || arm.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(format!(
                    "{}: `armature`: needs {} finite values ≥ 0 [kg·m²]",
                    path.display(),
                    model.nv
                ));
            }
            model.armature = arm.clone();
        }
        loaded.push((path.clone(), exp, model));
    }
    let mut cases = Vec::new();
    for (path, exp, model) in &loaded {
        for method in &exp.methods {
            let started = std::time::Instant::now();
            let r = tsbench::runner::run(exp, model, method, path).map_err(|e| e.to_string())?;
            if !a.quiet {
                eprintln!(
                    "{:<40} {:>6.2} s simulated in {:.2} s",
                    r.id,
                    r.samples.last().map(|s| s.t).unwrap_or(0.0),
                    started.elapsed().as_secs_f64()
                );
            }
            cases.push(r);
        }
    }
    let by_experiment: Vec<(
        &ExperimentFile,
        &tsbench::Model,
        Vec<&tsbench::runner::CaseResult>,
    )> = loaded
        .iter()
        .map(|(_, exp, model)| {
            let prefix = format!("{}/", exp.name);
            (
                exp,
                model,
                cases.iter().filter(|c| c.id.starts_with(&prefix)).collect(),
            )
        })
        .collect();
    tsbench::report::write_run(&a.out, &cases, |dir| {
        for (exp, model, cs) in &by_experiment {
            tsbench::figures::experiment_figures(dir, exp, model, cs)
                .map_err(|e| format!("figures of {}: {e}", exp.name))?;
        }
        Ok(())
    })
    .map_err(|e| format!("cannot write results: {e}"))?;
    if !a.quiet {
        eprintln!(
            "wrote {}/metrics.json and {} traces",
            a.out.display(),
            cases.len()
        );
    }
    Ok(())
}

#[derive(Args)]
struct ModelArgs {
    /// robot name (experiments/robots/<name>.urdf) or path to a URDF file
    #[arg(long)]
    robot: String,
    /// end-effector frame (URDF link name)
    #[arg(long, default_value = "ee")]
    ee: String,
    /// joint angles q1,…,qn [rad]
    #[arg(long, allow_hyphen_values = true)]
    q: String,
    /// joint velocities [rad/s] (default zero)
    #[arg(long, allow_hyphen_values = true)]
    qd: Option<String>,
    /// direction of the reflected mass ux,uy,uz (normalised; default +x)
    #[arg(long, allow_hyphen_values = true)]
    direction: Option<String>,
    /// gravitational acceleration gx,gy,gz [m/s²] (default: the robot's)
    #[arg(long, allow_hyphen_values = true)]
    gravity: Option<String>,
    /// print one JSON object instead of a summary
    #[arg(long)]
    json: bool,
}

fn parse_vec(key: &str, text: &str, expected: Option<usize>) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for (i, tok) in text.split(',').enumerate() {
        let t = tok.trim();
        let x: f64 = t
            .parse()
            .map_err(|_| format!("--{key}: entry {} `{t}` is not a number", i + 1))?;
        if !x.is_finite() {
            return Err(format!("--{key}: entry {} `{t}` is not finite", i + 1));
        }
        out.push(x);
    }
    if let Some(n) = expected {
        if out.len() != n {
            return Err(format!(
                "--{key}: expected {n} comma-separated values, got {}",
                out.len()
            ));
        }
    }
    Ok(out)
}

fn run_model(a: &ModelArgs) -> Result<(), String> {
    let mut model = urdf::load_robot(&a.robot).map_err(|e| e.to_string())?;
    let n = model.nv;
    let frame = model.frame_id(&a.ee).ok_or_else(|| {
        tsbench::error::ModelError::UnknownFrame {
            robot: model.name.clone(),
            frame: a.ee.clone(),
            known: model.frame_names(),
        }
        .to_string()
    })?;
    let q = parse_vec("q", &a.q, Some(n))?;
    let qd = match &a.qd {
        Some(s) => parse_vec("qd", s, Some(n))?,
        None => vec![0.0; n],
    };
    if let Some(g) = &a.gravity {
        let g = parse_vec("gravity", g, Some(3))?;
        model.gravity = nalgebra::Vector3::new(g[0], g[1], g[2]);
    }
    let dir = match &a.direction {
        Some(s) => {
            let d = parse_vec("direction", s, Some(3))?;
            let v = nalgebra::Vector3::new(d[0], d[1], d[2]);
            if v.norm() < 1e-12 {
                return Err("--direction: must be a non-zero vector".into());
            }
            v.normalize()
        }
        None => nalgebra::Vector3::x(),
    };
    let report = tsbench::inspect::inspect(&model, frame, &q, &qd, dir)
        .map_err(|e| format!("{}: {e}", a.robot))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", tsbench::inspect::render_text(&report));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Model(a) => run_model(a),
        Command::Run(a) => run_experiments(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}
