//! `tsbench model`: JSON interface for the shipped robots and any URDF file, and clean failures.

use serde_json::Value;
mod common;

use common::cli::tsbench;

fn rad(deg: &[f64]) -> String {
    deg.iter()
        .map(|d| d.to_radians().to_string())
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn json_has_exactly_the_documented_keys_and_correct_values() {
    let (code, out, err) = tsbench(&[
        "model",
        "--robot",
        "planar4r",
        "--q",
        &rad(&[135., -90., -45., -45.]),
        "--direction",
        "0,1,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    keys.sort();
    let mut expected = vec![
        "robot",
        "n",
        "q",
        "qd",
        "gravity_acceleration",
        "mass_matrix",
        "gravity",
        "nonlinear_effects",
        "jacobian",
        "ee_position",
        "ee_rotation",
        "reflected_mass",
    ];
    expected.sort();
    assert_eq!(keys, expected);
    assert_eq!(v["n"], 4);
    assert!((v["gravity"][1].as_f64().unwrap() - 8.881288).abs() < 1e-6);
    assert!((v["mass_matrix"][0][1].as_f64().unwrap() - 0.627221).abs() < 1e-6);
    assert!((v["ee_position"][0].as_f64().unwrap() - 0.853553).abs() < 1e-6);
    assert!((v["reflected_mass"].as_f64().unwrap() - 0.1853).abs() < 1e-4);
    assert_eq!(v["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(v["ee_rotation"].as_array().unwrap().len(), 3);

    let (code, out, _) = tsbench(&[
        "model",
        "--robot",
        "lwr4",
        "--q",
        &rad(&[0., 90., 0., 0., 0., 0., 0.]),
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!((v["gravity"][1].as_f64().unwrap() + 46.386).abs() < 1e-3);
    assert_eq!(v["mass_matrix"].as_array().unwrap().len(), 7);
}

#[test]
fn any_urdf_file_and_gravity_override() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/skewed_tree.urdf"
    );
    let (code, out, err) = tsbench(&[
        "model",
        "--robot",
        path,
        "--q",
        "0.1,0.2,0.3,0.4",
        "--qd",
        "1,0,0,0",
        "--gravity",
        "0,0,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["robot"], "skewed_tree");
    assert!(v["gravity"]
        .as_array()
        .unwrap()
        .iter()
        .all(|g| g.as_f64().unwrap() == 0.0));
    // the tree's second branch is off the chain to `ee`: held, and said so
    let (code, out, _) = tsbench(&["model", "--robot", path, "--q", "0.1,0.2,0.3,0.4"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("held [rad or m]: off the chain to ee: "),
        "{out}"
    );
    // text output works too, with q defaulting to zero
    let (code, out, _) = tsbench(&["model", "--robot", "lwr4"]);
    assert_eq!(code, 0);
    assert!(out.contains("reflected mass [kg]") && out.contains("EE position [m]"));
}

#[test]
fn bad_input_gives_one_line_errors_and_nonzero_exit() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["model", "--robot", "lwr4", "--q", "0,0,0"],
            "--q: expected 7 comma-separated values, got 3",
        ),
        (
            &["model", "--robot", "lwr4", "--q", "0,0,0,0,0,0,x"],
            "--q: entry 7 `x` is not a number",
        ),
        (
            &["model", "--robot", "lwr4", "--q", "0,0,0,0,0,0,inf"],
            "not finite",
        ),
        (
            &["model", "--robot", "nosuchbot", "--q", "0"],
            "unknown robot `nosuchbot`; known robots: lwr4, panda, planar4r, ur5, xarm7",
        ),
        (
            &[
                "model",
                "--robot",
                "lwr4",
                "--ee",
                "tool",
                "--q",
                "0,0,0,0,0,0,0",
            ],
            "ee: the robot has no link `tool`; allowed: base, ee, link1",
        ),
        (
            &["model", "--robot", "/no/such.urdf", "--q", "0"],
            "/no/such.urdf: cannot read URDF",
        ),
        (
            &[
                "model",
                "--robot",
                "lwr4",
                "--q",
                "0,0,0,0,0,0,0",
                "--direction",
                "0,0,0",
            ],
            "--direction: 0,0,0: allowed: a non-zero vector",
        ),
        (
            &[
                "model",
                "--robot",
                "lwr4",
                "--q",
                "0,0,0,0,0,0,0",
                "--qd",
                "1,2",
            ],
            "--qd: expected 7",
        ),
    ];
    for (args, msg) in cases {
        let (code, out, err) = tsbench(args);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?} printed {out}");
        assert!(err.contains(msg), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn the_built_in_panda_loads_with_its_fingers_held() {
    // its second finger mimics the first, which tsbench does not follow: both are held unless locked otherwise
    let (code, out, err) = tsbench(&["list"]);
    assert_eq!(code, 0, "{err}");
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("panda"))
        .unwrap();
    assert!(line.contains("7 joints"), "{line}");
    let (code, out, err) = tsbench(&[
        "model",
        "--robot",
        "panda",
        "--ee",
        "panda_hand",
        "--q",
        "0,0,0,-1.5,0,1.5,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["q"].as_array().unwrap().len(), 7);
    // a lock of one's own wins over the default
    let (code, _, err) = tsbench(&[
        "model",
        "--robot",
        "panda",
        "--ee",
        "panda_hand",
        "--q",
        "0,0,0,-1.5,0,1.5,0",
        "--lock",
        "panda_finger_joint1=0.04",
        "--lock",
        "panda_finger_joint2=0.04",
    ]);
    assert_eq!(code, 0, "{err}");
}
