//! Bringing a robot of one's own: the chain to `ee` is simulated and every other movable joint is held, per-joint
//! settings by name, and the worked example (`examples/baxter_left_arm.toml`, a branched URDF) runs in one attempt.

mod common;

use common::cli::{tmp, tsbench};
use std::path::Path;
use tsbench::robot::select::{Held, Selection};
use tsbench::robot::urdf::{load_robot_selected, load_urdf_str_locked, Locked};

fn baxter() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/robots/baxter/baxter.urdf")
        .display()
        .to_string()
}

fn left_arm() -> Selection {
    Selection {
        ee: Some("left_gripper".into()),
        joints: None,
    }
}

#[test]
fn the_chain_to_ee_is_simulated_and_the_rest_of_the_tree_is_held() {
    let m = load_robot_selected(&baxter(), None, &Locked::new(), &left_arm()).unwrap();
    let left: Vec<String> = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
        .iter()
        .map(|j| format!("left_{j}"))
        .collect();
    assert_eq!(m.joint_names, left);
    assert_eq!(m.held.len(), 12, "{:?}", m.held);
    assert!(m
        .held
        .iter()
        .all(|h| h.why == Held::OffChain && h.value == 0.0));
    assert!(m.held.iter().any(|h| h.name == "right_s0"));
    assert!(m.held.iter().any(|h| h.name == "r_gripper_r_finger_joint"));
}

/// Holding a joint is lumping its subtree into the body it hangs from: the same model as the URDF with those
/// joints turned into fixed joints by hand.
#[test]
fn held_joints_give_the_dynamics_of_the_same_tree_with_those_joints_fixed() {
    let text = std::fs::read_to_string(baxter()).unwrap();
    let selected = load_robot_selected(&baxter(), None, &Locked::new(), &left_arm()).unwrap();
    let mut fixed = text.clone();
    for h in &selected.held {
        for kind in ["revolute", "prismatic", "continuous"] {
            fixed = fixed.replace(
                &format!("<joint name=\"{}\" type=\"{kind}\"", h.name),
                &format!("<joint name=\"{}\" type=\"fixed\"", h.name),
            );
        }
    }
    assert_ne!(fixed, text);
    let by_hand = load_urdf_str_locked(&fixed, Path::new("baxter_fixed.urdf"), &Locked::new())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(by_hand.joint_names, selected.joint_names);
    let q = nalgebra::DVector::from_vec(vec![0.3, -0.7, -1.1, 1.5, 0.6, 0.9, -0.4]);
    let mass = |m: &tsbench::robot::Model| {
        let mut d = tsbench::robot::Data::new(m);
        tsbench::robot::algorithms::crba(m, &mut d, &q);
        d.mass_matrix.clone()
    };
    let (a, b) = (mass(&selected), mass(&by_hand));
    assert!((a - b).abs().max() < 1e-12);
}

#[test]
fn joints_narrows_the_chain_and_names_what_it_allows() {
    let mut sel = left_arm();
    sel.joints = Some(vec!["left_s0".into(), "left_s1".into(), "left_e1".into()]);
    let m = load_robot_selected(&baxter(), None, &Locked::new(), &sel).unwrap();
    assert_eq!(m.nv, 3);
    let not_selected: Vec<&str> = m
        .held
        .iter()
        .filter(|h| h.why == Held::NotSelected)
        .map(|h| h.name.as_str())
        .collect();
    assert_eq!(not_selected, ["left_e0", "left_w0", "left_w1", "left_w2"]);
    sel.joints = Some(vec!["right_s0".into()]);
    let e = load_robot_selected(&baxter(), None, &Locked::new(), &sel)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joints: `right_s0` is not a movable joint between the root and `left_gripper`")
            && e.contains("allowed: left_s0, left_s1"),
        "{e}"
    );
    sel.ee = Some("left_grippr".into());
    let e = load_robot_selected(&baxter(), None, &Locked::new(), &sel)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ee: the robot has no link `left_grippr`"), "{e}");
}

#[test]
fn a_caller_lock_wins_over_the_selection_and_a_mimic_off_the_chain_is_held() {
    let mut locked = Locked::new();
    locked.insert("right_s0".into(), 0.5);
    let m = load_robot_selected(&baxter(), None, &locked, &left_arm()).unwrap();
    let h = m.held.iter().find(|h| h.name == "right_s0").unwrap();
    assert_eq!((h.value, h.why), (0.5, Held::Caller));
    // the built-in Panda's fingers hang off its chain to the tool frame; its default lock comes first
    let p = load_robot_selected(
        "panda",
        None,
        &Locked::new(),
        &Selection {
            ee: Some("panda_hand_tcp".into()),
            joints: None,
        },
    )
    .unwrap();
    assert_eq!(p.nv, 7);
    assert!(p
        .held
        .iter()
        .all(|h| h.why == Held::Default && h.value == 0.02));
}

#[test]
fn the_worked_example_runs_in_one_attempt_and_says_what_it_held() {
    let dir = tmp("own", "baxter");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/baxter_left_arm.toml");
    let out = dir.join("out");
    let (code, stdout, stderr) = tsbench(&[
        "run",
        example.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    // standard error is a pipe here, not a terminal: progress comes as lines
    assert!(stderr.contains("progress: 4/4 cases"), "{stderr}");
    assert!(
        stdout.contains("simulates 7 joints and holds off the chain to ee: head_pan = 0"),
        "{stdout}"
    );
    let metrics = std::fs::read_to_string(out.join("metrics.json")).unwrap();
    assert!(metrics.contains("baxter_left_arm/ts_hd"));
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("7 simulated joints; held [rad or m]: off the chain to ee"));
    // a study of one path gets its paired table: differences, n = 1, no interval
    let comparisons: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("comparisons.json")).unwrap())
            .unwrap();
    let pairs = comparisons["baxter_left_arm"]["pairs"].as_array().unwrap();
    assert!(pairs.iter().any(|p| p["a"] == "ts_hd" || p["b"] == "ts_hd"));
    assert!(pairs
        .iter()
        .all(|p| p["n"] == 1 && p["ci95"][0].is_null() && p["mean_diff"].is_f64()));
    assert!(readme
        .contains("| NS, TS_Hd | NS, w/o TS | mean reflected mass over σ [kg] (`h_mean_sigma`) |"));
    // the summary on stdout: true counts, units, TS_Hd against each other method
    assert!(stdout.contains("median mean H over σ [kg]"), "{stdout}");
    assert!(
        stdout.contains("TS_Hd − other, mean H over σ (n = 1): ns -"),
        "{stdout}"
    );
}

#[test]
fn per_joint_settings_by_name_are_checked_against_the_simulated_joints() {
    let dir = tmp("own", "per-joint");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/baxter_left_arm.toml");
    let text = std::fs::read_to_string(&example).unwrap().replace(
        "robot = \"robots/baxter/baxter.urdf\"",
        &format!("robot = \"{}\"", baxter()),
    );
    let bad = |from: &str, to: &str| {
        let p = dir.join("bad.toml");
        std::fs::write(&p, text.replace(from, to)).unwrap();
        let (code, _, stderr) = tsbench(&["cases", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{stderr}");
        stderr
    };
    let e = bad("left_s0 = 0.01,", "right_s0 = 0.01,");
    assert!(
        e.contains("armature")
            && e.contains("`right_s0` is not a simulated joint; allowed: left_s0"),
        "{e}"
    );
    let e = bad("left_s0 = -5.0, ", "");
    assert!(
        e.contains("path.initial_q_deg") && e.contains("no value for left_s0"),
        "{e}"
    );
    let e = bad("armature = {", "armature = [0.01] #");
    assert!(
        e.contains("armature") && e.contains("has 1 entries: allowed: 7"),
        "{e}"
    );
}

#[test]
fn an_inverse_kinematics_failure_names_the_target_the_residual_and_the_joint_at_its_limit() {
    let dir = tmp("own", "ik");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/baxter_left_arm.toml");
    let text = std::fs::read_to_string(&example)
        .unwrap()
        .replace(
            "robot = \"robots/baxter/baxter.urdf\"",
            &format!("robot = \"{}\"", baxter()),
        )
        .replace("left_w1 = 59.0", "left_w1 = 150.0")
        .replace("left_e1 = 111.0", "left_e1 = 0.0");
    let p = dir.join("seed.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = tsbench(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    for part in [
        "`path.initial_q_deg`: inverse kinematics from the seed to the first point",
        "target (0.650, 0.250, 0.150) m",
        "position residual",
        "the joint nearest its limit there: `left_w0`",
    ] {
        assert!(stderr.contains(part), "{part}: {stderr}");
    }
    assert!(!out.exists());
}
