//! The `tsbench` command line.

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tsbench::methods::table::MethodTable;
use tsbench::{robot::urdf, study, Experiment, RunOptions, WriteOptions};

/// `println!` that ends the program quietly when stdout is closed (`tsbench list | head`), instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let result = writeln!(std::io::stdout().lock(), $($arg)*);
        closed_stdout_ends(result);
    }};
}

/// `print!` with the same rule as [`say!`].
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let result = write!(std::io::stdout().lock(), $($arg)*);
        closed_stdout_ends(result);
    }};
}

/// A reader that closed its end of the pipe wants no more output: exit quietly (status 0); any other write error
/// is reported once and exits 2.
fn closed_stdout_ends(result: std::io::Result<()>) {
    match result {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("error: cannot write to standard output: {e}");
            std::process::exit(2);
        }
    }
}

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
    /// List the case ids of experiment files in run order (with --only/--shard applied).
    Cases(CasesArgs),
    /// Combine the output directories of partial runs (--only/--shard) into what one run writes.
    Merge(MergeArgs),
}

#[derive(Args)]
struct MergeArgs {
    /// output directories of `tsbench run --only/--shard`
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// output directory of the merged study
    #[arg(long)]
    out: PathBuf,
    /// replace an output directory that holds another study's results
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
struct CasesArgs {
    /// experiment files (TOML)
    #[arg(required = true)]
    experiments: Vec<PathBuf>,
    /// override a key of every experiment file: dotted.key=value (TOML value), repeatable
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<study::Override>,
    /// only the cases matching these ids or globs (`*`, `?`)
    #[arg(long, num_args = 1..)]
    only: Vec<String>,
    /// the k-th of N cost-balanced parts, e.g. 1/2
    #[arg(long)]
    shard: Option<study::Shard>,
    /// print JSON (id, experiment, expected cost) instead of one id per line
    #[arg(long)]
    json: bool,
}

fn cases(a: &CasesArgs) -> Result<(), Failure> {
    let mut loaded = study::load_with(&a.experiments, &Default::default(), &a.set)?;
    study::select(&mut loaded, &a.only, a.shard)?;
    if a.json {
        say!("{}", study::cases_json(&loaded));
    } else {
        for c in loaded.iter().flat_map(|l| l.cases.iter()) {
            say!("{}", c.id());
        }
    }
    Ok(())
}

#[derive(Args)]
struct RunArgs {
    /// experiment files (TOML)
    #[arg(required = true)]
    experiments: Vec<PathBuf>,
    /// only the cases matching these ids or globs (`*`, `?`)
    #[arg(long, num_args = 1..)]
    only: Vec<String>,
    /// the k-th of N cost-balanced parts of the study, e.g. 1/2
    #[arg(long)]
    shard: Option<study::Shard>,
    /// output directory (default: runs/<experiment file stems joined by +>)
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    study: StudyOptions,
}

#[derive(Args)]
struct AllArgs {
    /// output directory
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// folder of the experiment files
    #[arg(long, default_value = "experiments")]
    experiments: PathBuf,
    #[command(flatten)]
    study: StudyOptions,
}

#[derive(Args)]
struct CheckArgs {
    /// golden metrics file
    #[arg(long, default_value = "reports/metrics.json")]
    golden: PathBuf,
    /// experiment files (default: every file in experiments/)
    experiments: Vec<PathBuf>,
    #[command(flatten)]
    study: StudyOptions,
}

/// What `run`, `all` and `check` share.
#[derive(Args)]
struct StudyOptions {
    /// override a key of every experiment file: dotted.key=value (TOML value), repeatable
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<study::Override>,
    /// run a study larger than the documented limit (see README "Large studies")
    #[arg(long)]
    allow_large: bool,
    /// reuse finished cases from this directory and store new ones there (keyed by their resolved parameters)
    #[arg(long)]
    cache: Option<PathBuf>,
    /// worker threads (default: one per core); the results do not depend on it
    #[arg(long)]
    threads: Option<usize>,
    /// replace an output directory that holds another study's results
    #[arg(long)]
    force: bool,
    /// no progress bar and no summary
    #[arg(long)]
    quiet: bool,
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

impl From<tsbench::Error> for Failure {
    fn from(e: tsbench::Error) -> Self {
        Failure::Input(e.to_string())
    }
}

/// The default output directory of `tsbench run`: `runs/<stem>[+<stem>…]` (never `reports/`).
fn default_out(files: &[PathBuf]) -> PathBuf {
    let stems: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "experiment".into())
        })
        .collect();
    let name = if stems.len() <= 3 {
        stems.join("+")
    } else {
        format!("{}+{}-more", stems[0], stems.len() - 1)
    };
    Path::new("runs").join(name)
}

fn run_options(o: &StudyOptions, only: &[String], shard: Option<study::Shard>) -> RunOptions {
    RunOptions {
        only: only.to_vec(),
        shard,
        threads: o.threads,
        progress: !o.quiet,
        cache: o.cache.clone(),
        allow_large: o.allow_large,
        cancel: None,
    }
}

/// Load, run and write a study; print its summary and where the report is.
fn run_and_report(
    files: &[PathBuf],
    options: &StudyOptions,
    run: RunOptions,
    out: &Path,
    command: &str,
) -> Result<(), Failure> {
    let experiment = Experiment::load(files, &options.set, &MethodTable::default())?;
    let write = WriteOptions {
        force: options.force,
        command: Some(command.into()),
    };
    experiment.check_output(out, &run, &write)?;
    if !options.quiet {
        for l in experiment.experiments() {
            if !l.model.held.is_empty() {
                say!(
                    "{}: robot `{}` simulates {} joints and holds {} [rad or m]",
                    l.base.name,
                    l.model.name,
                    l.model.nv,
                    tsbench::robot::select::describe(&l.model.held)
                );
            }
        }
    }
    let started = std::time::Instant::now();
    let study = match experiment.run(&run) {
        Err(tsbench::Error::Case {
            case,
            file,
            message,
            partial_trace: Some(trace),
        }) => {
            let kept = keep_failed_trace(out, &case, &trace);
            return Err(Failure::Input(format!(
                "{case}: {}: {message}; {kept}",
                file.display()
            )));
        }
        other => other?,
    };
    study.write_reports(out, &write)?;
    if !options.quiet {
        say_raw!("{}", study.summary());
        say!(
            "{} cases in {:.1} s; report: {}",
            study.results().len(),
            started.elapsed().as_secs_f64(),
            out.join("README.md").display()
        );
    }
    Ok(())
}

/// Keep a failed case's partial trace as `<out>/failed/<case>.csv` (nothing else of the output is touched);
/// returns a sentence saying where it is, or why it could not be kept.
fn keep_failed_trace(out: &Path, case: &str, trace: &str) -> String {
    let dir = out.join(tsbench::report::write::FAILED_DIR);
    let file = dir.join(format!("{}.csv", case.replace('/', "__")));
    match std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&file, trace)) {
        Ok(()) => format!("the trace up to the failure is in {}", file.display()),
        Err(e) => format!("the trace up to the failure could not be kept ({e})"),
    }
}

fn check(a: &CheckArgs) -> Result<(), Failure> {
    let golden = study::read_golden(&a.golden)?;
    let files = if a.experiments.is_empty() {
        study::experiment_files(Path::new("experiments"))?
    } else {
        a.experiments.clone()
    };
    let experiment = Experiment::load(&files, &a.study.set, &MethodTable::default())?;
    let study = experiment.run(&run_options(&a.study, &[], None))?;
    let tolerance = |case: &str, metric: &str| {
        experiment
            .experiments()
            .iter()
            .find(|l| case.split('/').next() == Some(l.base.name.as_str()))
            .map(|l| l.base.tolerance(metric))
            .unwrap_or_default()
    };
    let cases = study.results();
    let violations = study::compare(&golden, cases, tolerance);
    let n_metrics: usize = cases.iter().map(|c| c.metrics.len()).sum();
    if violations.is_empty() {
        say!(
            "check: {} cases, {} metrics within tolerance of {}",
            cases.len(),
            n_metrics,
            a.golden.display()
        );
        Ok(())
    } else {
        say_raw!("{}", study::violation_table(&violations));
        Err(Failure::Regression(format!(
            "{} of {} metrics outside tolerance (or missing) against {}",
            violations.len(),
            n_metrics,
            a.golden.display()
        )))
    }
}

fn list() -> Result<(), Failure> {
    say!("robots (built in; any other is a path to a URDF file):");
    for name in urdf::known_robots() {
        match urdf::load_robot(&name) {
            Ok(m) => say!(
                "  {name:<12} {} joints, {:.2} kg moving, gravity {:?} m/s²",
                m.nv,
                m.total_mass(),
                m.gravity.as_slice()
            ),
            Err(e) => say!("  {name:<12} (as it is: {e})"),
        }
    }
    say!("criteria:");
    for c in tsbench::control::criteria::names() {
        say!("  {c}");
    }
    say!("methods (family; parameter table and its defaults):");
    let table = tsbench::methods::table::builtin();
    for m in table.entries() {
        let runs = match m.runs {
            tsbench::methods::table::Runs::Everywhere => "",
            tsbench::methods::table::Runs::SingleTaskOnly(_) => " (single auxiliary task only)",
            tsbench::methods::table::Runs::HierarchyOnly(_) => " (hierarchy only)",
        };
        say!("  {:<26} {}{runs}: {}", m.name, m.family.describe(), m.doc);
        if let Some(key) = m.params_key {
            say!("  {:<26} [{key}] {}", "", (m.defaults)());
        }
    }
    let Ok(files) = study::experiment_files(Path::new("experiments")) else {
        say!("experiments: none in ./experiments");
        return Ok(());
    };
    say!("experiments (experiments/*.toml):");
    for f in files {
        match study::load_experiment(&f) {
            Ok(l) => say!(
                "  {:<22} {} cases  ({})",
                l.base.name,
                l.cases.len(),
                f.display()
            ),
            Err(e) => say!("  {} (invalid: {e})", f.display()),
        }
    }
    Ok(())
}

#[derive(Args)]
struct ModelArgs {
    /// built-in robot name (`tsbench list`) or path to a URDF file
    #[arg(long)]
    robot: String,
    /// end-effector frame (URDF link name)
    #[arg(long, default_value = "ee")]
    ee: String,
    /// the joints to simulate, comma-separated (default: every movable joint between the root and --ee); the
    /// others are held at 0 or their range's middle, as an experiment's `joints` does
    #[arg(long, value_delimiter = ',')]
    joints: Option<Vec<String>>,
    /// joint positions q1,…,qn [rad] or [m] (default: 0, or the range's middle where 0 is outside)
    #[arg(long, allow_hyphen_values = true)]
    q: Option<String>,
    /// joint velocities [rad/s] (default zero)
    #[arg(long, allow_hyphen_values = true)]
    qd: Option<String>,
    /// direction of the reflected mass ux,uy,uz (normalised; default +x)
    #[arg(long, allow_hyphen_values = true)]
    direction: Option<String>,
    /// gravitational acceleration gx,gy,gz [m/s²] (default: the robot's)
    #[arg(long, allow_hyphen_values = true)]
    gravity: Option<String>,
    /// hold a joint at a value [rad] or [m], as an experiment's `locked_joints` does; repeatable
    #[arg(long = "lock", value_name = "JOINT=VALUE", allow_hyphen_values = true)]
    lock: Vec<String>,
    /// print one JSON object instead of a summary
    #[arg(long)]
    json: bool,
}

/// `--lock joint=value` pairs.
fn parse_locks(pairs: &[String]) -> Result<urdf::Locked, String> {
    let mut locked = urdf::Locked::new();
    for p in pairs {
        let (k, v) = p
            .split_once('=')
            .ok_or_else(|| format!("--lock {p}: allowed: JOINT=VALUE"))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("--lock {p}: `{v}` is not a number"))?;
        if locked.insert(k.trim().to_string(), v).is_some() {
            return Err(format!(
                "--lock {p}: joint `{}` is locked twice: allowed: one --lock per joint",
                k.trim()
            ));
        }
    }
    Ok(locked)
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
    let locked = parse_locks(&a.lock)?;
    let selection = tsbench::robot::select::Selection {
        ee: Some(a.ee.clone()),
        joints: a.joints.clone(),
    };
    let mut model = urdf::load_robot_selected(&a.robot, None, &locked, &selection)
        .map_err(|e| e.to_string())?;
    let n = model.nv;
    let frame = model.frame_id(&a.ee).ok_or_else(|| {
        tsbench::error::ModelError::UnknownFrame {
            robot: model.name.clone(),
            frame: a.ee.clone(),
            known: model.frame_names(),
        }
        .to_string()
    })?;
    let q = match &a.q {
        Some(s) => parse_vec("q", s, Some(n))?,
        None => (0..n)
            .map(|i| {
                let (lo, hi) = (model.lower_limits[i], model.upper_limits[i]);
                if lo <= 0.0 && 0.0 <= hi {
                    0.0
                } else {
                    0.5 * (lo + hi)
                }
            })
            .collect(),
    };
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
            // scale by the largest entry first so that |v| cannot overflow (1e308 entries are a direction too)
            let largest = v.amax();
            if largest == 0.0 {
                return Err("--direction: 0,0,0: allowed: a non-zero vector".into());
            }
            (v / largest).normalize()
        }
        None => nalgebra::Vector3::x(),
    };
    let report = tsbench::robot::inspect::inspect(&model, frame, &q, &qd, dir)
        .map_err(|e| format!("{}: {e}", a.robot))?;
    if let Some(what) = report.first_non_finite() {
        return Err(format!(
            "--q/--qd/--gravity: `{what}` overflows to a non-finite value: allowed: inputs whose dynamics terms stay finite"
        ));
    }
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    } else {
        say!("joints [{}]", model.joint_names.join(", "));
        if !model.held.is_empty() {
            say!(
                "held [rad or m]: {}",
                tsbench::robot::select::describe(&model.held)
            );
        }
        say_raw!("{}", tsbench::robot::inspect::render_text(&report));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), Failure> = match &cli.command {
        Command::Run(a) => {
            let out = a.out.clone().unwrap_or_else(|| default_out(&a.experiments));
            run_and_report(
                &a.experiments,
                &a.study,
                run_options(&a.study, &a.only, a.shard),
                &out,
                "tsbench run",
            )
        }
        Command::All(a) => study::experiment_files(&a.experiments)
            .map_err(Failure::from)
            .and_then(|files| {
                run_and_report(
                    &files,
                    &a.study,
                    run_options(&a.study, &[], None),
                    &a.out,
                    tsbench::report::output::ALL_COMMAND,
                )
            }),
        Command::Check(a) => check(a),
        Command::List => list(),
        Command::Model(a) => run_model(a).map_err(Failure::Input),
        Command::Cases(a) => cases(a),
        Command::Merge(a) => {
            tsbench::report::output::merge(&a.dirs, &a.out, a.force).map_err(Failure::from)
        }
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
