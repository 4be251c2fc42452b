//! Hostile input, one test per class: no hang, no abort, no silent accept, and the output untouched on every
//! failure. Every refusal is one line naming the file, the key (or XML element), the value and what is allowed,
//! with exit code 2 and nothing written. Experiments are the shipped 4R file with `--set` overrides (so no
//! simulation runs before the refusal).

mod common;

use common::cli::{r4, tsbench};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("hostile", name)
}

/// `tsbench run <file> --set …` into a fresh output path: must be refused with exit 2, one line containing every
/// needle, and no output directory.
fn refused(file: &str, sets: &[&str], needles: &[&str]) {
    let dir = tmp("refused");
    let out = dir.join("out");
    let mut args = vec!["run", file, "--out", out.to_str().unwrap(), "--quiet"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let (code, stdout, err) = tsbench(&args);
    let what = format!("{sets:?}");
    assert_eq!(code, 2, "{what}: {err}");
    assert!(stdout.is_empty(), "{what}: {stdout}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    for n in needles {
        assert!(err.contains(n), "{what}: expected `{n}` in: {err}");
    }
    assert!(!out.exists(), "{what}: output written");
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "{what}: left behind {left:?}");
}

#[test]
fn non_finite_orientation_is_refused_and_the_orientation_error_cannot_loop() {
    for v in ["[nan, 0.0, 0.0]", "[inf, 0.0, 0.0]"] {
        refused(
            &r4(),
            &[&format!("path.orientation_rpy={v}")],
            &[
                "planar4r_hierarchy.toml",
                "`path.orientation_rpy`",
                "three finite numbers",
            ],
        );
    }
    let nan = nalgebra::Matrix3::repeat(f64::NAN);
    let e = tsbench::control::orientation_error(&nan, &nalgebra::Matrix3::identity());
    assert!(e.iter().all(|x| x.is_nan()));
}

#[test]
fn unbounded_work_is_refused_unless_allowed() {
    for set in ["substeps=1000000000", "dt=1e-9"] {
        refused(&r4(), &[set], &["physics steps", "--allow-large"]);
    }
    // a sweep of 10^6 cases
    refused(
        &r4(),
        &["sweeps=[{method=\"ns\",axes={\"nullspace.k_ns\"=[1,2,3,4,5,6,7,8,9,10],\"nullspace.d_ns\"=[1,2,3,4,5,6,7,8,9,10],\"impedance.k_pos\"=[1,2,3,4,5,6,7,8,9,10],\"impedance.zeta\"=[1,2,3,4,5,6,7,8,9,10],\"path.peak_speed\"=[1,2,3,4,5,6,7,8,9,10],\"settle_time\"=[1,2,3,4,5,6,7,8,9,10]}}]"],
        &["`sweeps[0]`", "more than 100000 cases"],
    );
}

#[test]
fn sizes_that_would_abort_are_refused_before_any_allocation() {
    // a case count that overflows usize (256^8 = 2^64)
    let values: Vec<String> = (0..256).map(|v| v.to_string()).collect();
    let axis = format!("[{}]", values.join(","));
    let axes: Vec<String> = [
        "nullspace.k_ns",
        "nullspace.d_ns",
        "impedance.k_pos",
        "impedance.zeta",
        "impedance.k_rot",
        "path.peak_speed",
        "settle_time",
        "scaling.alpha_min",
    ]
    .iter()
    .map(|k| format!("\"{k}\"={axis}"))
    .collect();
    let sweep = format!("sweeps=[{{method=\"ns\",axes={{{}}}}}]", axes.join(","));
    refused(&r4(), &[&sweep], &["`sweeps[0]`", "more than 100000 cases"]);
    // duplicated method names are refused before any case is expanded
    refused(
        &r4(),
        &[r#"methods=["ns","ns"]"#],
        &["`methods`", "`ns` is listed twice"],
    );
    // an experiment file over 1 MiB
    let dir = tmp("big");
    let big = dir.join("big.toml");
    std::fs::write(&big, "# padding\n".repeat(120_000)).unwrap();
    refused(
        big.to_str().unwrap(),
        &[],
        &["big.toml", "bytes: allowed: at most 1048576 bytes"],
    );
    // a URDF with 100 000 nested elements
    let urdf = dir.join("deep.urdf");
    let deep = format!(
        "<robot name=\"x\">{}{}</robot>",
        "<link name=\"a\">".repeat(100_000),
        "</link>".repeat(100_000)
    );
    std::fs::write(&urdf, deep).unwrap();
    refused(
        &r4(),
        &[&format!("robot=\"{}\"", urdf.display())],
        &["deep.urdf", "nested 100001 deep: allowed: at most 64"],
    );
}

#[test]
fn values_that_were_accepted_silently_are_refused() {
    let cases: &[(&str, &[&str])] = &[
        ("scaling.laws.ts_hd.k_h=-1.0", &["`scaling.laws.ts_hd`", "k_h = -1", "≥ 0"]),
        ("scaling.laws.ts_hd.k_hdot=inf", &["`scaling.laws.ts_hd`", "k_hdot = inf"]),
        ("nullspace.k_ns=-1.0", &["`nullspace.k_ns`", "-1", "≥ 0"]),
        ("nullspace.d_ns=-5.0", &["`nullspace.d_ns`"]),
        ("hd_search.max_iter=0", &["`hd_search`", "max_iter = 0", "≥ 1"]),
        ("hd_search.tol=nan", &["`hd_search`", "tol = NaN", "> 0"]),
        ("hd_search.initial_step=0.0", &["`hd_search`", "initial_step = 0"]),
        ("hd_search.max_step=-1.0", &["`hd_search`", "max_step = -1"]),
        ("hierarchy.criterion_converge_eps=nan", &["`hierarchy.criterion_converge_eps`", "NaN"]),
        ("hierarchy.levels[0].k=-15.0", &[]),
        ("path.rest=-0.1", &["`path.rest`", "-0.1"]),
        ("dt=2.0", &["`dt`", "longer than segment start→end"]),
        ("path.points=[{name=\"start\",position=[0.85,0.35,0.0]},{name=\"end\",position=[0.85,0.35,0.0]}]", &["`path.sequence`", "consecutive points must differ"]),
        ("path.points=[{name=\"start\",position=[0.85,0.35,0.0,1.0]},{name=\"end\",position=[0.85,0.0,0.0]}]", &["`path.points[0].position`", "three finite numbers"]),
        ("scaling.laws.ts_bogus={k_h=1.0,k_hdot=0.0}", &["`scaling.laws.ts_bogus`", "unknown table; allowed: ts_deadline, ts_g, ts_gh, ts_hd, ts_hd_tank, ts_sync"]),
        ("scaling.tank_initial=-1.0", &["`scaling.tank_initial`", "-1"]),
        ("scaling.tank_initial=inf", &["`scaling.tank_initial`", "non-finite"]),
        ("baselines.no_such={c=1.0}", &["`baselines.no_such`", "allowed: constant, constant_matched"]),
        ("baselines.qp_relax.w_dleta=1.0", &["`baselines.qp_relax`", "unknown field `w_dleta`"]),
        ("tolerances.no_such_metric={atol=0.0,rtol=0.0}", &["`tolerances.no_such_metric`", "unknown metric"]),
        ("methods=[]", &["`methods`", "empty: allowed: one or more of nominal, ns"]),
        ("name=\"\"", &["`name`", "non-empty name"]),
        ("name=\"a/b\"", &["`name`", "\"a/b\""]),
        ("name=\"..\"", &["`name`", "\"..\""]),
    ];
    for (set, needles) in cases {
        let mut all = vec!["planar4r_hierarchy.toml"];
        all.extend_from_slice(needles);
        if set.starts_with("hierarchy.levels") {
            // arrays of tables cannot be addressed by --set; covered through the whole array below
            continue;
        }
        refused(&r4(), &[set], &all);
    }
    refused(
        &r4(),
        &["hierarchy.levels=[{frame=\"link3\",axis=1,target=0.5,k=-15.0,d=8.0,k_h=200.0,k_hdot=50.0,converge_eps=1e-5}]"],
        &["`hierarchy.levels[0].k`", "-15"],
    );
}

use common::cli::r4_urdf_variant as urdf_variant;

#[test]
fn malformed_robot_structures_are_refused() {
    let dir = tmp("urdf");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/robots/planar4r.urdf"),
    )
    .unwrap();
    let first_link = text.find("<link").unwrap();
    let link_end = first_link + text[first_link..].find("</link>").unwrap() + "</link>".len();
    let link = text[first_link..link_end].to_string();
    let extra_cycle = r#"<link name="c1"/><link name="c2"/>
  <joint name="cyc1" type="fixed"><parent link="c1"/><child link="c2"/></joint>
  <joint name="cyc2" type="fixed"><parent link="c2"/><child link="c1"/></joint></robot>"#;
    let variants: Vec<(&str, PathBuf, &[&str])> = vec![
        (
            "cycle",
            urdf_variant(&dir, "cycle.urdf", |t| t.replace("</robot>", extra_cycle)),
            &["cycle.urdf", "links not connected to the root", "c1"],
        ),
        (
            "duplicate link",
            urdf_variant(&dir, "duplink.urdf", |t| {
                t.replace("</robot>", &format!("{link}</robot>"))
            }),
            &[
                "duplink.urdf",
                "is defined twice: allowed: unique link names",
            ],
        ),
        (
            "limits",
            urdf_variant(&dir, "limits.urdf", |t| {
                let a = t.find("lower=\"").unwrap();
                let b = a + t[a..].find("upper=\"").unwrap();
                format!(
                    "{}lower=\"1.0\" upper=\"-1.0\"{}",
                    &t[..a],
                    &t[b + t[b..].find("\" ").unwrap() + 1..]
                )
            }),
            &[
                "limits.urdf",
                "<limit lower=\"1\" upper=\"-1\">",
                "finite lower ≤ upper",
            ],
        ),
    ];
    for (what, p, needles) in variants {
        let (code, _, err) = tsbench(&["model", "--robot", p.to_str().unwrap(), "--q", "0,0,0,0"]);
        assert_eq!(code, 2, "{what}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: expected `{n}` in: {err}");
        }
    }
    // a joint whose parent is its child, a joint name twice
    let own = r#"<robot name="own"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let p = dir.join("own.urdf");
    std::fs::write(&p, own).unwrap();
    let (code, _, err) = tsbench(&["model", "--robot", p.to_str().unwrap(), "--q", "0"]);
    assert!(
        code == 2 && err.contains("parent and child are both `a`"),
        "{err}"
    );
    let twice = r#"<robot name="twice"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let p = dir.join("twice.urdf");
    std::fs::write(&p, twice).unwrap();
    let (code, _, err) = tsbench(&["model", "--robot", p.to_str().unwrap(), "--q", "0,0"]);
    assert!(
        code == 2 && err.contains("<joint name=\"j\"> is defined twice"),
        "{err}"
    );
}

#[test]
fn model_overflow_is_an_error_and_huge_directions_normalise() {
    let (code, _, err) = tsbench(&[
        "model",
        "--robot",
        "planar4r",
        "--q",
        "0.1,0.2,0.3,0.4",
        "--qd",
        "1e200,1e200,1e200,1e200",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("overflows to a non-finite value"), "{err}");
    let (code, out, err) = tsbench(&[
        "model",
        "--robot",
        "lwr4",
        "--q",
        "0,0.5,0,-1,0,0.5,0",
        "--direction",
        "1e308,1e308,1e308",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (_, reference, _) = tsbench(&[
        "model",
        "--robot",
        "lwr4",
        "--q",
        "0,0.5,0,-1,0,0.5,0",
        "--direction",
        "1,1,1",
        "--json",
    ]);
    let r: serde_json::Value = serde_json::from_str(&reference).unwrap();
    assert!(v["reflected_mass"].as_f64().unwrap().is_finite());
    assert_eq!(v["reflected_mass"], r["reflected_mass"]);
    let (code, _, err) = tsbench(&[
        "model",
        "--robot",
        "lwr4",
        "--q",
        "0,0,0,0,0,0,0",
        "--direction",
        "0,0,0",
    ]);
    assert!(code == 2 && err.contains("non-zero vector"), "{err}");
}

#[test]
fn a_golden_file_with_a_duplicated_case_is_refused() {
    let dir = tmp("golden");
    let golden = dir.join("metrics.json");
    std::fs::write(
        &golden,
        "{\n  \"a/ns\": {\"cycle_time\": 1.0},\n  \"a/ns\": {\"cycle_time\": 2.0}\n}\n",
    )
    .unwrap();
    let (code, _, err) = tsbench(&[
        "check",
        "--golden",
        golden.to_str().unwrap(),
        &r4(),
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("key `a/ns` appears twice"), "{err}");
}

#[test]
fn output_is_checked_locked_and_never_half_written() {
    // not a directory: refused before simulating, nothing staged beside it
    let (code, _, err) = tsbench(&["run", &r4(), "--out", "/dev/null", "--quiet"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--out /dev/null: exists and is not a directory"),
        "{err}"
    );
    let staged: Vec<_> = std::fs::read_dir("/dev")
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp-null"))
        .collect();
    assert!(staged.is_empty(), "{staged:?}");
    // a locked output directory: the second run is refused with a clear message
    let dir = tmp("locked");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "previous").unwrap();
    let lock = tsbench::report::write::claim_output(&out).unwrap();
    let (code, _, err) = tsbench(&["run", &r4(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another tsbench run is writing there"),
        "{err}"
    );
    drop(lock);
    // a failure while staging leaves the previous output complete and removes the staging directory
    let err = tsbench::report::write::write_run(
        &out,
        &[],
        |_| Vec::new(),
        true,
        |_| Err("injected".into()),
    )
    .unwrap_err();
    assert_eq!(err, "injected");
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "previous"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["out".to_string()]);
    // a successful write replaces the directory as a whole and keeps what it does not produce
    tsbench::report::write::write_run(
        &out,
        &[],
        |_| Vec::new(),
        true,
        |d| std::fs::write(d.join("new.txt"), "new").map_err(|e| e.to_string()),
    )
    .unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "previous"
    );
    assert_eq!(std::fs::read_to_string(out.join("new.txt")).unwrap(), "new");
    assert!(out.join("metrics.json").exists());
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["out".to_string()]);
}

#[test]
fn bad_variants_levels_and_scenario_shapes_are_refused_naming_the_key() {
    let variant = |set: &str, name: &str| {
        format!(
            "variants=[{{name=\"{name}\",set={{{set}}},deviation=\"d\",why=\"w\",methods=[\"ns\"]}}]"
        )
    };
    refused(
        &r4(),
        &[&variant("robot=\"lwr4\"", "v")],
        &["`variants[0].set.robot`", "a variant may not set `robot`"],
    );
    refused(
        &r4(),
        &[&variant("\"path.peak_speed\"=0.5", "bad name")],
        &["`variants[0].name`", "letters, digits and `_`"],
    );
    refused(
        &r4(),
        &[&variant("\"path.peak_speed\"=-1.0", "slow")],
        &["variants[0]", "path.peak_speed"],
    );
    refused(
        &r4(),
        &["hierarchy.level_damping=\"global\""],
        &["planar4r_hierarchy.toml", "local", "task"],
    );
    refused(
        &r4(),
        &["hierarchy.levels=[{frame=\"link3\",axis=1,target=0.5,k=1.0,d=1.0,k_h=0.0,k_hdot=0.0,converge_eps=0.001,criterion=\"distance\",smoothing=0.0}]"],
        &["`hierarchy.levels[0].smoothing`", "[m]"],
    );
    refused(
        &r4(),
        &["scenarios={count=2,seed=1,shape=\"pick_place\"}"],
        &["`scenarios`", "[scenarios.pick_place]"],
    );
    refused(
        &r4(),
        &["scenarios={count=2,seed=1,shape=\"file_path\",peak_speed=[0.5,0.2]}"],
        &["`scenarios`", "peak_speed", "lo ≤ hi"],
    );
    refused(
        &r4(),
        &["refine={max_gap=0.0}"],
        &["`refine`", "max_gap > 0 [s]"],
    );
    refused(
        &r4(),
        &["sweeps=[{method=\"ts_hd\",axes={\"scaling.laws.ts_hd.k_h\"=[1.0],\"scaling.laws.ts_hd.k_hdot\"=[1.0]},refine=true}]"],
        &["`sweeps[0].refine`", "a sweep of one axis"],
    );
}

#[test]
fn a_task_without_redundancy_and_bad_locked_joints_are_refused() {
    refused(
        &r4(),
        &["task=\"pose\""],
        &[
            "`task`",
            "`pose` has 6 rows",
            "robot `planar4r` has 4 joints",
            "no null space",
        ],
    );
    refused(
        &r4(),
        &["locked_joints={nope=0.0}"],
        &["locked_joints: no joint `nope`: allowed: joint1, joint2, joint3, joint4"],
    );
    refused(
        &r4(),
        &["locked_joints={joint1=\"x\"}"],
        &["`locked_joints.joint1`: invalid type: string \"x\", expected f64"],
    );
}
