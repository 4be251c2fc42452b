//! The `tsbench` command line.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use tsbench::{robot::urdf, study};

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
    /// Run experiment files and write metrics, traces, figures and a report into --out.
    Run(RunArgs),
    /// Run every experiment in experiments/ and regenerate reports/.
    All(AllArgs),
    /// Rerun the experiments and compare with the golden reports/metrics.json (exit 1 on regressions).
    Check(CheckArgs),
    /// List robots, criteria, methods (with parameters) and experiments.
    List,
    /// Print a robot's dynamics terms at one state (angles in rad).
    Model(ModelArgs),
}

#[derive(Args)]
struct RunArgs {
    /// experiment files (TOML)
    #[arg(required = true)]
    experiments: Vec<PathBuf>,
    /// output directory
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// no progress bar
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct AllArgs {
    /// output directory
    #[arg(long, default_value_os_t = root().join("reports"))]
    out: PathBuf,
    /// no progress bar
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct CheckArgs {
    /// golden metrics file
    #[arg(long, default_value_os_t = root().join("reports").join("metrics.json"))]
    golden: PathBuf,
    /// experiment files (default: every file in experiments/)
    experiments: Vec<PathBuf>,
    /// no progress bar
    #[arg(long)]
    quiet: bool,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Failure of a command: input errors exit 2, regressions exit 1.
enum Failure {
    Input(String),
    Regression(String),
}

impl From<String> for Failure {
    fn from(s: String) -> Self {
        Failure::Input(s)
    }
}

fn run_and_report(
    files: &[PathBuf],
    out: &std::path::Path,
    quiet: bool,
    command: &str,
) -> Result<(), Failure> {
    let loaded = study::load(files)?;
    let started = std::time::Instant::now();
    let cases = study::run_cases(&loaded, !quiet)?;
    study::write_reports(out, &loaded, &cases, command)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    if !quiet {
        eprintln!(
            "{} cases in {:.1} s; wrote {}",
            cases.len(),
            started.elapsed().as_secs_f64(),
            out.display()
        );
    }
    Ok(())
}

fn check(a: &CheckArgs) -> Result<(), Failure> {
    let golden = study::read_golden(&a.golden)?;
    let files = if a.experiments.is_empty() {
        study::experiment_files(&root().join("experiments"))?
    } else {
        a.experiments.clone()
    };
    let loaded = study::load(&files)?;
    let cases = study::run_cases(&loaded, !a.quiet)?;
    let tolerance = |case: &str, metric: &str| {
        loaded
            .iter()
            .find(|l| case.starts_with(&format!("{}/", l.base.name)))
            .map(|l| l.base.tolerance(metric))
            .unwrap_or_default()
    };
    let violations = study::compare(&golden, &cases, tolerance);
    let n_metrics: usize = cases.iter().map(|c| c.metrics.len()).sum();
    if violations.is_empty() {
        println!(
            "check: {} cases, {} metrics within tolerance of {}",
            cases.len(),
            n_metrics,
            a.golden.display()
        );
        Ok(())
    } else {
        print!("{}", study::violation_table(&violations));
        Err(Failure::Regression(format!(
            "{} of {} metrics outside tolerance (or missing) against {}",
            violations.len(),
            n_metrics,
            a.golden.display()
        )))
    }
}

fn list() -> Result<(), Failure> {
    println!("robots (experiments/robots/*.urdf):");
    for name in urdf::known_robots() {
        match urdf::load_robot(&name) {
            Ok(m) => println!(
                "  {name:<12} {} joints, {:.2} kg moving, gravity {:?} m/s²",
                m.nv,
                m.total_mass(),
                m.gravity.as_slice()
            ),
            Err(e) => println!("  {name:<12} (cannot load: {e})"),
        }
    }
    println!(
        "time-scaling laws (registry): {}",
        tsbench::scaling::laws::names().join(", ")
    );
    println!("criteria:");
    for c in tsbench::control::criteria::names() {
        println!("  {c}");
    }
    println!("methods (parameters in the experiment file; defaults in brackets):");
    for (m, doc) in [
        ("nominal", "no null-space control (damping only), α = 1"),
        ("ns", "null-space control, α = 1  [nullspace.k_ns, nullspace.d_ns]"),
        ("ts_g", "TS_G, e_H = |h_n| (eq. 12)  [scaling.ts_g.k_h, .k_hdot; scaling.alpha_min, filter_time_constant]"),
        ("ts_gh", "TS_GH, α_min where h′_n < 0 (eq. 16)  [scaling.ts_gh.*, scaling.hess_step (0.01 rad)]"),
        ("ts_hd", "TS_Hd, e_H = H − H_d (eq. 17); with [hierarchy]: α = min α_i (eq. 23)  [scaling.ts_hd.*, hd_search.* (max_iter 20, tol 1e-4, initial_step 1e-3, max_step 0.02)]"),
        ("ts_hd_weighted", "hierarchy only: α = Σ w_i α_i (eq. 24)  [hierarchy.weights]"),
        ("ts_sync", "ablation: e_H = 0, α from the synchronisation error only  [scaling.laws.ts_sync.*]"),
        ("constant", "α ≡ c  [baselines.constant.c (0.7)]"),
        ("constant_matched", "α ≡ c matched to a reference's cycle time  [baselines.constant_matched.reference (ts_hd), tol (1e-3 s)]"),
        ("qp_scaling", "QP task scaling, clock by s*  [baselines.qp_scaling.* (epsilon 1e-3, w_s 10, w_xi 100, gamma 2, k_p 10, k_h 1, s_rate 10, limit_gain 10)]"),
        ("qp_relax", "QP task relaxation, relaxed set-point  [baselines.qp_relax.* (epsilon 1e-3, w_delta 1e3, w_xi 100, gamma 2, k_p 10, k_h 1, limit_gain 10)]"),
        ("priority_switch", "P/C lexicographic cascades blended by S(h)  [baselines.priority_switch.* (e_on 0.1, e_off 0.03, rate 4, …)]"),
        ("priority_switch_projector", "criterion torque through (1 − S)Nᵀ + S·I  [baselines.priority_switch.e_on, e_off, rate]"),
        ("switch_slowdown", "the priority-switching activation drives the clock: α = 1 − S(h)(1 − α_min)  [baselines.priority_switch.e_on, e_off, rate]"),
    ] {
        println!("  {m:<16} {doc}");
    }
    println!("experiments (experiments/*.toml):");
    let files = study::experiment_files(&root().join("experiments"))?;
    for f in files {
        match tsbench::study::experiment::ExperimentFile::load_cases(&f) {
            Ok((base, cases)) => println!(
                "  {:<22} {} cases  ({})",
                base.name,
                cases.len(),
                f.display()
            ),
            Err(e) => println!("  {} (invalid: {e})", f.display()),
        }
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
    let report = tsbench::robot::inspect::inspect(&model, frame, &q, &qd, dir)
        .map_err(|e| format!("{}: {e}", a.robot))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", tsbench::robot::inspect::render_text(&report));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), Failure> = match &cli.command {
        Command::Run(a) => run_and_report(&a.experiments, &a.out, a.quiet, "tsbench run"),
        Command::All(a) => study::experiment_files(&root().join("experiments"))
            .map_err(Failure::from)
            .and_then(|files| {
                run_and_report(&files, &a.out, a.quiet, "cargo run --release -- all")
            }),
        Command::Check(a) => check(a),
        Command::List => list(),
        Command::Model(a) => run_model(a).map_err(Failure::Input),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Regression(msg)) => {
            eprintln!("check failed: {msg}");
            ExitCode::from(1)
        }
    }
}
