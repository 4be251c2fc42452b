//! Hostile input, round two, one test per class: files that are not what they claim to be (FIFOs, devices, huge
//! robots), a reader that closes the pipe, thread counts without bound, and settings that used to be checked
//! only after the simulation. Every refusal is one line with exit code 2, within seconds, and nothing is written.

mod common;

use common::cli::r4;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_tsbench")
}

/// Run tsbench; a run still going after `limit` is killed and reported as a hang.
fn tsbench_within(args: &[&str], limit: Duration) -> (i32, String, String) {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run tsbench");
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let (mut out, mut err) = (String::new(), String::new());
            child
                .stdout
                .take()
                .unwrap()
                .read_to_string(&mut out)
                .unwrap();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code().unwrap_or(-1), out, err);
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("tsbench {args:?} still running after {limit:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("files", name)
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// One line, exit 2, every needle in it, no panic.
fn assert_refused(what: &str, (code, stdout, err): (i32, String, String), needles: &[&str]) {
    assert_eq!(code, 2, "{what}: {err}");
    assert!(stdout.is_empty(), "{what}: {stdout}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    for n in needles {
        assert!(err.contains(n), "{what}: expected `{n}` in: {err}");
    }
}

const LIMIT: Duration = Duration::from_secs(20);

#[test]
fn special_files_are_refused_without_blocking_or_reading_forever() {
    let dir = tmp("special");
    let fifo = dir.join("pipe.toml");
    mkfifo(&fifo);
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    assert_refused(
        "FIFO experiment",
        tsbench_within(&["run", fifo.to_str().unwrap(), "--out", o], LIMIT),
        &["pipe.toml", "not a regular file (a FIFO)"],
    );
    assert_refused(
        "/dev/zero experiment",
        tsbench_within(&["run", "/dev/zero", "--out", o], LIMIT),
        &["/dev/zero", "not a regular file (a device)"],
    );
    let robot = dir.join("robot.urdf");
    mkfifo(&robot);
    assert_refused(
        "FIFO robot",
        tsbench_within(
            &["model", "--robot", robot.to_str().unwrap(), "--q", "0"],
            LIMIT,
        ),
        &["robot.urdf", "not a regular file (a FIFO)"],
    );
    assert_refused(
        "/dev/urandom robot",
        tsbench_within(&["model", "--robot", "/dev/urandom", "--q", "0"], LIMIT),
        &["not a regular file (a device)"],
    );
    // a FIFO inside the output directory: refused before anything runs, the directory untouched
    std::fs::create_dir_all(&out).unwrap();
    let inner = out.join("stream");
    mkfifo(&inner);
    assert_refused(
        "FIFO inside --out",
        tsbench_within(&["run", &r4(), "--out", o, "--quiet"], LIMIT),
        &["--out", "stream", "a FIFO", "allowed: regular files"],
    );
    assert!(!out.join("metrics.json").exists());
    assert!(!dir.join("out").join("traces").exists());
}

/// A chain of `n` revolute joints as URDF text.
fn chain_urdf(n: usize) -> String {
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" \
             ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n<joint name=\"j{i}\" type=\"revolute\"><parent \
             link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/><limit \
             lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

#[test]
fn robots_beyond_the_element_limit_are_refused_before_anything_is_built() {
    let limit = tsbench::robot::urdf::MAX_URDF_ELEMENTS;
    let dir = tmp("big");
    let big = dir.join("big.urdf");
    // 40 000 joints (12.8 MB, under the byte limit) used to abort on an allocation of the dynamics workspaces
    std::fs::write(&big, chain_urdf(40_000)).unwrap();
    assert_refused(
        "40 000 joints",
        tsbench_within(
            &["model", "--robot", big.to_str().unwrap(), "--q", "0"],
            LIMIT,
        ),
        &[
            "big.urdf",
            "40000 <joint> elements",
            &format!("at most {limit}"),
        ],
    );
    // the library refuses the text the same way, and a chain just inside the limit loads
    let e = tsbench::robot::urdf::load_urdf_str(&chain_urdf(limit + 1), Path::new("x.urdf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("<joint> elements"), "{e}");
    let m = tsbench::robot::urdf::load_urdf_str(&chain_urdf(200), Path::new("x.urdf")).unwrap();
    assert_eq!(m.nv, 200);
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    for args in [
        &["list"][..],
        &["model", "--robot", "lwr4", "--q", "0,0,0,0,0,0,0", "--json"][..],
    ] {
        let mut child = Command::new(bin())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // the reader goes away at once (`| head -c 0`)
        drop(child.stdout.take());
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
        assert_eq!(status.code(), Some(0), "{args:?}");
    }
}

#[test]
fn thread_counts_outside_the_machine_are_refused_before_anything_runs() {
    let dir = tmp("threads");
    let out = dir.join("out");
    let max = tsbench::max_threads().to_string();
    for n in ["0", "1000000"] {
        assert_refused(
            n,
            tsbench_within(
                &["run", &r4(), "--threads", n, "--out", out.to_str().unwrap()],
                LIMIT,
            ),
            &[&format!("--threads {n}"), &format!("allowed: 1 … {max}")],
        );
    }
    assert!(!out.exists());
}

#[test]
fn outputs_and_caches_are_checked_before_the_first_simulation() {
    let dir = tmp("early");
    let file = dir.join("file");
    std::fs::write(&file, "not a directory").unwrap();
    let cache = dir.join("cache");
    // --out a file: refused before any case ran (the cache would hold its records otherwise)
    let (f, c) = (file.to_str().unwrap(), cache.to_str().unwrap());
    assert_refused(
        "--out FILE",
        tsbench_within(&["run", &r4(), "--out", f, "--cache", c, "--quiet"], LIMIT),
        &["--out", "exists and is not a directory"],
    );
    let records = std::fs::read_dir(&cache).map(|d| d.count()).unwrap_or(0);
    assert_eq!(records, 0, "cases ran before the refusal");
    // --cache a file, and a cache that is a symbolic link loop
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    assert_refused(
        "--cache FILE",
        tsbench_within(&["run", &r4(), "--out", o, "--cache", f, "--quiet"], LIMIT),
        &["--cache", "exists and is not a directory"],
    );
    let looped = dir.join("loop");
    std::os::unix::fs::symlink(&looped, &looped).unwrap();
    assert_refused(
        "--cache loop",
        tsbench_within(
            &[
                "run",
                &r4(),
                "--out",
                o,
                "--cache",
                looped.to_str().unwrap(),
                "--quiet",
            ],
            LIMIT,
        ),
        &["--cache", "symbolic link loop"],
    );
    assert_refused(
        "--out loop",
        tsbench_within(
            &["run", &r4(), "--out", looped.to_str().unwrap(), "--quiet"],
            LIMIT,
        ),
        &["--out", "does not resolve"],
    );
    assert!(!out.exists());
}

/// The shipped 4R's URDF with `edit` applied, written into `dir/name` (its path as text).
fn r4_urdf(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> String {
    common::cli::r4_urdf_variant(dir, name, edit)
        .display()
        .to_string()
}

#[test]
fn what_was_accepted_in_silence_is_refused_naming_the_element_or_argument() {
    let dir = tmp("silent");
    let limit4 = r#"<limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="50" velocity="3.0"/></joint>
  <joint name="ee_fixed""#;
    let no_limit = r4_urdf(&dir, "nolimit.urdf", |t| {
        t.replace(limit4, "</joint>\n  <joint name=\"ee_fixed\"")
    });
    let mimic = |target: &'static str| {
        move |t: &str| {
            t.replace(
                "<axis xyz=\"0 0 1\"/><limit lower=\"-6.283185307179586\"",
                &format!("<axis xyz=\"0 0 1\"/><mimic joint=\"{target}\"/><limit lower=\"-6.283185307179586\""),
            )
        }
    };
    let own = r4_urdf(&dir, "self.urdf", mimic("joint1"));
    let unknown = r4_urdf(&dir, "unknown.urdf", mimic("nosuch"));
    let q = "0,0,0,0";
    let model = |robot: &str, extra: &[&str]| {
        let mut args = vec!["model", "--robot", robot, "--q", q];
        args.extend(extra);
        tsbench_within(&args, LIMIT)
    };
    assert_refused(
        "revolute without <limit>",
        model(&no_limit, &[]),
        &[
            "nolimit.urdf",
            "<joint name=\"joint4\">",
            "without <limit>",
            "continuous",
        ],
    );
    assert_refused(
        "mimic itself",
        model(&own, &["--lock", "joint1=0"]),
        &[
            "self.urdf",
            "<mimic joint=\"joint1\">",
            "cannot mimic itself",
        ],
    );
    assert_refused(
        "mimic an unknown joint",
        model(&unknown, &["--lock", "joint1=0"]),
        &["unknown.urdf", "<mimic joint=\"nosuch\">", "no such joint"],
    );
    // a <mimic> on a fixed joint moves nothing: it loads, as the advice to lock it could not be followed
    let fixed = r4_urdf(&dir, "fixed.urdf", |t| {
        t.replace(
            "<child link=\"ee\"/>",
            "<child link=\"ee\"/><mimic joint=\"joint1\"/>",
        )
    });
    let (code, _, err) = model(&fixed, &[]);
    assert_eq!(code, 0, "{err}");
    assert_refused(
        "--lock twice",
        model("planar4r", &["--lock", "joint1=0", "--lock", "joint1=0.5"]),
        &["--lock joint1=0.5", "locked twice", "one --lock per joint"],
    );
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let run = |set: &str| tsbench_within(&["run", &r4(), "--out", o, "--set", set], LIMIT);
    // clap's own refusal of an argument (exit 2, with its usage hint on a second line)
    let (code, _, err) = run("methods x=1");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`methods x` is not a dotted key"), "{err}");
    // a parameter table's bad value names the key inside the table; budgets no schedule reaches are refused
    // before the reference runs
    for (set, needles) in [
        (
            "baselines.oracle.max_evaluations=-1",
            &["`baselines.oracle`", "`max_evaluations`", "-1"][..],
        ),
        (
            r#"baselines.oracle.objective="nosuch""#,
            &["`objective`", "unknown variant `nosuch`", "h_mean_sigma"][..],
        ),
        (
            "baselines.oracle.budget_pct=500.0",
            &["budget_pct = 500", "allowed: [-70.0, 233.3] %"][..],
        ),
    ] {
        assert_refused(set, run(set), needles);
    }
    assert!(!out.exists());
}
