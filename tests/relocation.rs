//! The binary stands alone: copied out of the checkout and run from another folder, it finds its built-in robots,
//! takes a robot path against the experiment file's folder, writes `run` outputs under `runs/`, and refuses to
//! replace another study's results without `--force`.

use std::path::{Path, PathBuf};
use std::process::Command;

const EXPERIMENT: &str = r#"
name = "NAME"
robot = "ROBOT"
task = "planar_xy"
dt = 0.004
methods = ["ns", "ts_hd"]
path = { points = [{ name = "a", position = [0.85, 0.35, 0.0] }, { name = "b", position = [0.85, 0.15, 0.0] }], sequence = ["a", "b"], peak_speed = 0.4, rest = 0.0, initial_q_deg = [135.0, -90.0, -45.0, -45.0] }
impedance = { k_pos = 500.0, k_rot = 0.0, zeta = 0.7 }
nullspace = { k_ns = 0.5, d_ns = 5.0 }
scaling = { alpha_min = 0.3, filter_time_constant = 0.02, laws = { ts_hd = { k_h = 10.0, k_hdot = 5.0 } } }
"#;

fn run(bin: &Path, cwd: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(bin)
        .args(args)
        .current_dir(cwd)
        .env_remove("CARGO_MANIFEST_DIR")
        .output()
        .expect("the copied binary starts");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

/// `metrics.json` of a run with the experiment name taken out of the case ids.
fn metrics(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join("metrics.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .replace(name, "X")
}

#[test]
fn the_binary_runs_outside_its_checkout() {
    let root = std::env::temp_dir().join(format!("tsbench-relocation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (bin_dir, files, elsewhere) =
        (root.join("bin"), root.join("files"), root.join("elsewhere"));
    for d in [&bin_dir, &files, &elsewhere] {
        std::fs::create_dir_all(d).unwrap();
    }
    let bin: PathBuf = bin_dir.join("tsbench");
    std::fs::copy(env!("CARGO_BIN_EXE_tsbench"), &bin).unwrap();
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/robots/planar4r.urdf");
    std::fs::copy(urdf, files.join("my_arm.urdf")).unwrap();
    let write = |file: &str, name: &str, robot: &str| {
        let text = EXPERIMENT.replace("NAME", name).replace("ROBOT", robot);
        std::fs::write(files.join(file), text).unwrap();
    };
    write("builtin.toml", "builtin", "planar4r");
    write("beside.toml", "beside", "my_arm.urdf");

    let (ok, text) = run(
        &bin,
        &elsewhere,
        &["run", "../files/builtin.toml", "--quiet"],
    );
    assert!(ok, "{text}");
    let (ok, text) = run(
        &bin,
        &elsewhere,
        &["run", "../files/beside.toml", "--quiet"],
    );
    assert!(ok, "{text}");
    // `run` writes under runs/ of the current folder; the URDF beside the file is the built-in robot's
    let (a, b) = (
        elsewhere.join("runs/builtin"),
        elsewhere.join("runs/beside"),
    );
    assert_eq!(metrics(&a, "builtin"), metrics(&b, "beside"));
    assert!(a.join("run.json").is_file() && a.join("README.md").is_file());

    // another study's results are not replaced without --force
    let into_a = [
        "run",
        "../files/beside.toml",
        "--quiet",
        "--out",
        "runs/builtin",
    ];
    let (ok, text) = run(&bin, &elsewhere, &into_a);
    assert!(
        !ok && text.contains("--force") && text.contains("builtin"),
        "{text}"
    );
    assert_eq!(metrics(&a, "builtin"), metrics(&b, "beside"));
    assert!(std::fs::read_to_string(a.join("metrics.json"))
        .unwrap()
        .contains("builtin/ts_hd"));
    let (ok, text) = run(&bin, &elsewhere, &[&into_a[..], &["--force"]].concat());
    assert!(ok, "{text}");
    assert!(std::fs::read_to_string(a.join("metrics.json"))
        .unwrap()
        .contains("beside/ts_hd"));
    // the same request again needs no --force
    let (ok, text) = run(&bin, &elsewhere, &into_a);
    assert!(ok, "{text}");

    // `all` and `check` read ./experiments and ./reports: outside a checkout they say so
    let (ok, text) = run(&bin, &elsewhere, &["all", "--quiet"]);
    assert!(!ok && text.contains("experiments"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}
