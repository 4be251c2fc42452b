//! What the command line does is a library call too: the catalogue (`list`), model inspection (`model`), the
//! example files (`init`) and merging; the CLI prints what these calls return.

mod common;

use common::cli::{tmp, tsbench};
use std::path::Path;

#[test]
fn init_writes_every_shipped_experiment_and_an_installed_binary_runs_them() {
    let shipped =
        tsbench::experiment_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments"))
            .unwrap();
    for f in &shipped {
        let rel = format!("experiments/{}", f.file_name().unwrap().to_string_lossy());
        let (_, text) = tsbench::init_files()
            .iter()
            .find(|(p, _)| *p == rel)
            .unwrap_or_else(|| panic!("{rel} is not in the examples `tsbench init` writes"));
        assert_eq!(*text, std::fs::read_to_string(f).unwrap(), "{rel} is stale");
    }
    let dir = tmp("init", "dir");
    let (code, out, err) = tsbench(&["init", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("tsbench all"), "{out}");
    let (code, _, err) = tsbench(&["init", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("exists: allowed:") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(tsbench(&["init", dir.to_str().unwrap(), "--force"]).0, 0);
    // the written files load where they are: every experiment of the folder, and the own-robot example with its
    // URDF beside it
    let listed = tsbench::catalogue(&dir.join("experiments"));
    assert_eq!(listed.experiments.len(), shipped.len());
    assert!(
        listed.experiments.iter().all(|e| e.error.is_none()),
        "{:?}",
        listed.experiments
    );
    let own = dir.join("examples/baxter_left_arm.toml");
    let (code, out, err) = tsbench(&["cases", own.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 4, "{out}");
}

#[test]
fn the_catalogue_lists_every_built_in_robot_cleanly() {
    let c = tsbench::catalogue(Path::new("no-such-folder"));
    let names: Vec<&str> = c.robots.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["lwr4", "panda", "planar4r", "ur5", "xarm7"]);
    assert!(
        c.robots
            .iter()
            .all(|r| r.error.is_none() && r.joints.is_some()),
        "{:?}",
        c.robots
    );
    assert_eq!(
        c.robots[1].joints,
        Some(7),
        "the Panda's fingers are held by default"
    );
    assert!(c
        .methods
        .iter()
        .any(|m| m.name == "ts_hd" && m.params_key.is_some()));
    assert!(c.criteria.iter().any(|x| x == "reflected_mass"));
    assert!(c.experiments.is_empty());
    let (code, out, _) = tsbench(&["list"]);
    assert_eq!(code, 0);
    assert!(out.contains("panda        7 joints"), "{out}");
}

#[test]
fn model_inspection_is_the_call_tsbench_model_prints() {
    let query = tsbench::ModelQuery {
        robot: "panda".into(),
        ee: None,
        q: Some(vec![0.1, -0.4, 0.2, -2.0, 0.1, 1.6, 0.7]),
        ..Default::default()
    };
    let inspection = tsbench::inspect_model(&query).unwrap();
    assert_eq!(inspection.joints.len(), 7);
    assert_eq!(inspection.held.len(), 2);
    // the Panda's own end-effector link is the default
    let (code, out, err) = tsbench(&[
        "model",
        "--robot",
        "panda",
        "--q=0.1,-0.4,0.2,-2.0,0.1,1.6,0.7",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let printed: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(printed, serde_json::to_value(&inspection.report).unwrap());
    let (_, text, _) = tsbench(&[
        "model",
        "--robot",
        "panda",
        "--ee",
        "panda_hand_tcp",
        "--q=0.1,-0.4,0.2,-2.0,0.1,1.6,0.7",
    ]);
    assert_eq!(text, inspection.text());
    let wrong = tsbench::ModelQuery {
        q: Some(vec![0.0; 3]),
        ..query
    };
    let e = tsbench::inspect_model(&wrong).unwrap_err().to_string();
    assert_eq!(e, "--q: expected 7 comma-separated values, got 3");
}
