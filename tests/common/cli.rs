//! Helpers of the tests that run the `tsbench` binary.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Run the binary: (exit code, stdout, stderr).
pub fn tsbench(args: &[&str]) -> (i32, String, String) {
    tsbench_on(args, None)
}

/// [`tsbench`] with `RAYON_NUM_THREADS` set to `threads` when given.
pub fn tsbench_on(args: &[&str], threads: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tsbench"));
    cmd.args(args);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t);
    }
    let out = cmd.output().expect("run tsbench");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// The shipped experiment file `name`.
pub fn experiment(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name)
}

/// A fresh, empty temporary directory, unique per call (the tests run in parallel).
pub fn tmp(prefix: &str, name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!(
        "tsbench-{prefix}-{}-{name}-{k}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped 4R's URDF with `edit` applied to its text, written into `dir/name`; returns that path.
pub fn r4_urdf_variant(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/robots/planar4r.urdf"),
    )
    .unwrap();
    let p = dir.join(name);
    std::fs::write(&p, edit(&text)).unwrap();
    p
}

/// The shipped 4R hierarchy experiment, whose `--set` overrides make quick studies.
pub fn r4() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/planar4r_hierarchy.toml")
        .display()
        .to_string()
}

/// `tsbench run` of the shipped 4R hierarchy experiment into `out`, quiet, without its sweeps and variants, with
/// `extra` arguments (`--set` overrides, say) after those.
pub fn run_r4(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let (file, out) = (r4(), out.display().to_string());
    let mut args = vec![
        "run",
        file.as_str(),
        "--out",
        out.as_str(),
        "--quiet",
        "--set",
        "sweeps=[]",
        "--set",
        "variants=[]",
    ];
    args.extend_from_slice(extra);
    tsbench(&args)
}
