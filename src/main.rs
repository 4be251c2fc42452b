//! The `tsbench` command line.

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tsbench::{Experiment, MethodTable, RunOptions, WriteOptions};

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
    /// Write the example experiments (and the own-robot example) into DIR, for an installed binary.
    Init(InitArgs),
}

#[derive(Args)]
struct InitArgs {
    /// folder to write `experiments/` and `examples/` into
    dir: PathBuf,
    /// replace example files that exist
    #[arg(long)]
    force: bool,
}

fn init(a: &InitArgs) -> Result<(), Failure> {
    let written = tsbench::write_examples(&a.dir, a.force)?;
    say!(
        "wrote {} files under {}; run the examples there with `tsbench all` (or `tsbench run experiments/<file>.toml`)",
        written.len(),
        a.dir.display()
    );
    Ok(())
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
    set: Vec<tsbench::Override>,
    /// only the cases matching these ids or globs (`*`, `?`)
    #[arg(long, num_args = 1..)]
    only: Vec<String>,
    /// the k-th of N cost-balanced parts, e.g. 1/2
    #[arg(long)]
    shard: Option<tsbench::Shard>,
    /// print JSON (id, experiment, expected cost) instead of one id per line
    #[arg(long)]
    json: bool,
}

fn cases(a: &CasesArgs) -> Result<(), Failure> {
    let experiment = Experiment::load(&a.experiments, &a.set, &MethodTable::default())?;
    let listed = experiment.selected_cases(&a.only, a.shard, a.json)?;
    if a.json {
        say!("{listed}");
    } else {
        say_raw!("{listed}");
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
    shard: Option<tsbench::Shard>,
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
    set: Vec<tsbench::Override>,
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
    /// write no traces/ and keep no samples of sweep points (large studies: metrics are unchanged, claim 5 is
    /// checked on the runs at the file's parameters)
    #[arg(long)]
    no_traces: bool,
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

fn run_options(o: &StudyOptions, only: &[String], shard: Option<tsbench::Shard>) -> RunOptions {
    RunOptions {
        only: only.to_vec(),
        shard,
        threads: o.threads,
        progress: !o.quiet,
        cache: o.cache.clone(),
        allow_large: o.allow_large,
        cancel: None,
        drop_joint_traces: o.no_traces,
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
        skip_traces: options.no_traces,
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
                    tsbench::describe_held(&l.model.held)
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
    let dir = out.join(tsbench::FAILED_DIR);
    let file = dir.join(format!("{}.csv", case.replace('/', "__")));
    match std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&file, trace)) {
        Ok(()) => format!("the trace up to the failure is in {}", file.display()),
        Err(e) => format!("the trace up to the failure could not be kept ({e})"),
    }
}

fn check(a: &CheckArgs) -> Result<(), Failure> {
    let files = if a.experiments.is_empty() {
        tsbench::experiment_files(Path::new("experiments"))?
    } else {
        a.experiments.clone()
    };
    let experiment = Experiment::load(&files, &a.study.set, &MethodTable::default())?;
    let study = experiment.run(&run_options(&a.study, &[], None))?;
    let outcome = experiment.check_against(&study, &a.golden)?;
    if outcome.violations == 0 {
        say!(
            "check: {} cases, {} metrics within tolerance of {}",
            outcome.cases,
            outcome.metrics,
            a.golden.display()
        );
        Ok(())
    } else {
        say_raw!("{}", outcome.table);
        Err(Failure::Regression(format!(
            "{} of {} metrics outside tolerance (or missing) against {}",
            outcome.violations,
            outcome.metrics,
            a.golden.display()
        )))
    }
}

fn list() -> Result<(), Failure> {
    let c = tsbench::catalogue(Path::new("experiments"));
    say!("robots (built in; any other is a path to a URDF file):");
    for r in &c.robots {
        match (&r.joints, &r.error) {
            (Some(n), _) => say!(
                "  {:<12} {n} joints, {:.2} kg moving, gravity {:?} m/s²",
                r.name,
                r.moving_mass_kg,
                r.gravity
            ),
            (None, e) => say!(
                "  {:<12} (as it is: {})",
                r.name,
                e.as_deref().unwrap_or("")
            ),
        }
    }
    say!("criteria:");
    for name in &c.criteria {
        say!("  {name}");
    }
    say!("methods (family; parameter table and its defaults):");
    for m in &c.methods {
        let runs = if m.runs == "everywhere" {
            String::new()
        } else {
            format!(" ({})", m.runs)
        };
        say!("  {:<26} {}{runs}: {}", m.name, m.family, m.doc);
        if let (Some(key), Some(defaults)) = (&m.params_key, &m.defaults) {
            say!("  {:<26} [{key}] {defaults}", "");
        }
    }
    if c.experiments.is_empty() {
        say!("experiments: none in ./experiments (`tsbench init .` writes the examples)");
        return Ok(());
    }
    say!("experiments (experiments/*.toml):");
    for e in &c.experiments {
        match (&e.name, &e.error) {
            (Some(name), _) => say!("  {:<22} {} cases  ({})", name, e.cases, e.file.display()),
            (None, err) => say!(
                "  {} (invalid: {})",
                e.file.display(),
                err.as_deref().unwrap_or("")
            ),
        }
    }
    Ok(())
}

#[derive(Args)]
struct ModelArgs {
    /// built-in robot name (`tsbench list`) or path to a URDF file
    #[arg(long)]
    robot: String,
    /// end-effector link (default: a built-in robot's own, e.g. panda_hand_tcp; else `ee`)
    #[arg(long)]
    ee: Option<String>,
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
fn parse_locks(pairs: &[String]) -> Result<tsbench::Locked, String> {
    let mut locked = tsbench::Locked::new();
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
    let vec3 = |key: &str, s: &Option<String>| -> Result<Option<[f64; 3]>, String> {
        s.as_ref()
            .map(|s| parse_vec(key, s, Some(3)).map(|v| [v[0], v[1], v[2]]))
            .transpose()
    };
    let query = tsbench::ModelQuery {
        robot: a.robot.clone(),
        ee: a.ee.clone(),
        joints: a.joints.clone(),
        locked: parse_locks(&a.lock)?,
        q: a.q.as_ref().map(|s| parse_vec("q", s, None)).transpose()?,
        qd: a
            .qd
            .as_ref()
            .map(|s| parse_vec("qd", s, None))
            .transpose()?,
        direction: vec3("direction", &a.direction)?,
        gravity: vec3("gravity", &a.gravity)?,
    };
    let inspection = tsbench::inspect_model(&query).map_err(|e| e.to_string())?;
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&inspection.report).map_err(|e| e.to_string())?
        );
    } else {
        say_raw!("{}", inspection.text());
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
        Command::All(a) => tsbench::experiment_files(&a.experiments)
            .map_err(Failure::from)
            .and_then(|files| {
                run_and_report(
                    &files,
                    &a.study,
                    run_options(&a.study, &[], None),
                    &a.out,
                    tsbench::ALL_COMMAND,
                )
            }),
        Command::Check(a) => check(a),
        Command::List => list(),
        Command::Model(a) => run_model(a).map_err(Failure::Input),
        Command::Cases(a) => cases(a),
        Command::Merge(a) => tsbench::merge(&a.dirs, &a.out, a.force).map_err(Failure::from),
        Command::Init(a) => init(a),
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
