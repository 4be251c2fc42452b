//! `tsbench run/check/list` end to end: determinism across thread counts, the regression check, and one clear
//! error per kind of bad input with the output directory left untouched.

use std::path::{Path, PathBuf};

mod common;

use common::cli::{experiment, tsbench_on as tsbench};

/// A fresh, empty temporary directory for one test.
fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("study", name)
}

/// Replace the (possibly multi-line) `methods = [...]` list.
fn with_methods(text: &str, methods: &[&str]) -> String {
    let a = text.find("methods = [").unwrap();
    let b = a + text[a..].find(']').unwrap() + 1;
    let list = methods
        .iter()
        .map(|m| format!("\"{m}\""))
        .collect::<Vec<_>>()
        .join(", ");
    format!("{}methods = [{list}]{}", &text[..a], &text[b..])
}

/// A copy of the 4R experiment without sweeps and with the paper's methods only (fast), `edit` applied.
fn variant(dir: &Path, file: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(experiment("planar4r_hierarchy.toml")).unwrap();
    let text = with_methods(&text, &["nominal", "ns", "ts_hd", "ts_hd_weighted"]);
    let cut = text.find("[[sweeps]]").unwrap_or(text.len());
    let p = dir.join(file);
    std::fs::write(&p, edit(text[..cut].to_string())).unwrap();
    p
}

#[test]
fn same_metrics_for_one_and_two_threads_and_check_catches_perturbations() {
    let dir = tmp("determinism");
    let exp = variant(&dir, "r4.toml", |t| {
        t.replace(
            r#"methods = ["nominal", "ns", "ts_hd", "ts_hd_weighted"]"#,
            r#"methods = ["ns", "ts_hd", "ts_hd_weighted"]"#,
        )
    });
    let (o1, o2) = (dir.join("one"), dir.join("two"));
    let e = exp.to_str().unwrap();
    assert_eq!(
        tsbench(
            &["run", e, "--out", o1.to_str().unwrap(), "--quiet"],
            Some("1")
        )
        .0,
        0
    );
    assert_eq!(
        tsbench(
            &["run", e, "--out", o2.to_str().unwrap(), "--quiet"],
            Some("2")
        )
        .0,
        0
    );
    let m1 = std::fs::read(o1.join("metrics.json")).unwrap();
    assert_eq!(
        m1,
        std::fs::read(o2.join("metrics.json")).unwrap(),
        "metrics differ between 1 and 2 threads"
    );
    for f in [
        "README.md",
        "metrics.csv",
        "timings.json",
        "fig4_planar4r_hierarchy.svg",
        "fronts_planar4r_hierarchy.svg",
    ] {
        assert!(o1.join(f).is_file(), "{f} written");
    }
    // the fresh run passes against itself
    let golden = o1.join("metrics.json");
    let (code, out, err) = tsbench(
        &["check", "--golden", golden.to_str().unwrap(), e, "--quiet"],
        None,
    );
    assert_eq!(code, 0, "{out}{err}");
    // a perturbed value fails with a table naming case and metric
    let text = String::from_utf8(m1).unwrap();
    let needle = "\"cycle_time\": ";
    let at = text.find(needle).unwrap() + needle.len();
    let end = at + text[at..].find([',', '\n']).unwrap();
    let perturbed = format!("{}{}{}", &text[..at], "1.5", &text[end..]);
    let bad = dir.join("perturbed.json");
    std::fs::write(&bad, perturbed).unwrap();
    let (code, out, err) = tsbench(
        &["check", "--golden", bad.to_str().unwrap(), e, "--quiet"],
        None,
    );
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        out.contains("case")
            && out.contains("metric")
            && out.contains("old")
            && out.contains("new"),
        "{out}"
    );
    assert!(
        out.contains("planar4r_hierarchy/ns")
            && out.contains("cycle_time")
            && out.contains("1.500000e0"),
        "{out}"
    );
    // a missing case fails too
    let fewer = variant(&dir, "fewer.toml", |t| {
        t.replace(
            r#"methods = ["nominal", "ns", "ts_hd", "ts_hd_weighted"]"#,
            r#"methods = ["ns", "ts_hd"]"#,
        )
    });
    let (code, out, _) = tsbench(
        &[
            "check",
            "--golden",
            golden.to_str().unwrap(),
            fewer.to_str().unwrap(),
            "--quiet",
        ],
        None,
    );
    assert_eq!(code, 1);
    assert!(
        out.contains("planar4r_hierarchy/ts_hd_weighted") && out.contains("missing"),
        "{out}"
    );
    // a corrupt golden file is an input error
    let corrupt = dir.join("corrupt.json");
    std::fs::write(&corrupt, "{\"a\": [1, 2").unwrap();
    let (code, _, err) = tsbench(
        &["check", "--golden", corrupt.to_str().unwrap(), e, "--quiet"],
        None,
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("corrupt.json") && err.contains("not a metrics file"),
        "{err}"
    );
}

#[test]
fn bad_inputs_give_one_line_errors_and_leave_the_output_untouched() {
    let dir = tmp("errors");
    let out = dir.join("out");
    type Edit = fn(String) -> String;
    let cases: Vec<(&str, Edit, &[&str])> = vec![
        (
            "malformed.toml",
            |t| t.replace("dt = 0.001", "dt = = 0.001"),
            &["malformed.toml", "line 8, column 6"],
        ),
        (
            "unknown_key.toml",
            |t| t.replace("dt = 0.001", "dt = 0.001\ntimestep = 2"),
            &["unknown_key.toml", "unknown field `timestep`"],
        ),
        (
            "unknown_method.toml",
            |t| t.replace(r#""ts_hd_weighted"]"#, r#""sns"]"#),
            &[
                "unknown_method.toml",
                "`methods`",
                "unknown method `sns`",
                "ts_hd_weighted",
            ],
        ),
        (
            "unknown_robot.toml",
            |t| t.replace(r#"robot = "planar4r""#, r#"robot = "kuka9""#),
            &[
                "unknown_robot.toml",
                "unknown robot `kuka9`",
                "lwr4, panda, planar4r, ur5, xarm7",
            ],
        ),
        (
            "unknown_criterion.toml",
            |t| {
                t.replace(
                    r#"criterion = "reflected_mass""#,
                    r#"criterion = "manipulability""#,
                )
            },
            &["unknown_criterion.toml", "`criterion`", "reflected_mass"],
        ),
        (
            "dt.toml",
            |t| t.replace("dt = 0.001", "dt = -0.001"),
            &["dt.toml", "`dt`", "> 0"],
        ),
        (
            "alpha.toml",
            |t| t.replace("alpha_min = 0.3", "alpha_min = 1.5"),
            &["alpha.toml", "alpha_min", "(0, 1]"],
        ),
        (
            "qlen.toml",
            |t| {
                t.replace(
                    "initial_q_deg = [135.0, -90.0, -45.0, -45.0]",
                    "initial_q_deg = [135.0, -90.0]",
                )
            },
            &[
                "qlen.toml",
                "initial_q_deg",
                "2 entries",
                "one per simulated joint (joint1, joint2, joint3, joint4)",
            ],
        ),
        (
            "armature.toml",
            |t| t.replace("substeps = 1", "substeps = 1\narmature = [0.1, 0.1]"),
            &["armature.toml", "armature", "has 2 entries: allowed: 4"],
        ),
        (
            "urdf.toml",
            |t| {
                t.replace(
                    r#"robot = "planar4r""#,
                    r#"robot = "/nonexistent/bot.urdf""#,
                )
            },
            &["urdf.toml", "/nonexistent/bot.urdf", "cannot read URDF"],
        ),
        (
            "weights.toml",
            |t| t.replace("weights = [0.6, 0.4]", "weights = [0.4, 0.6]"),
            &["weights.toml", "hierarchy.weights", "decreasing"],
        ),
        (
            "nonfinite.toml",
            |t| t.replace("target = 0.5", "target = nan"),
            &["nonfinite.toml", "hierarchy.levels[0]", "non-finite"],
        ),
    ];
    for (file, edit, needles) in cases {
        let p = variant(&dir, file, edit);
        let (code, stdout, err) = tsbench(
            &[
                "run",
                p.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ],
            None,
        );
        assert_eq!(code, 2, "{file}: {err}");
        assert!(stdout.is_empty(), "{file}: {stdout}");
        assert_eq!(err.trim_end().lines().count(), 1, "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        for n in needles {
            assert!(err.contains(n), "{file}: expected `{n}` in: {err}");
        }
        assert!(!out.exists(), "{file}: output directory was created");
    }
    let (code, _, err) = tsbench(
        &[
            "run",
            "/no/such/experiment.toml",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("/no/such/experiment.toml: cannot read"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn list_names_everything() {
    let (code, out, err) = tsbench(&["list"], None);
    assert_eq!(code, 0, "{err}");
    for n in [
        "lwr4",
        "planar4r",
        "reflected_mass",
        "ts_gh",
        "ts_hd_weighted",
        "lwr_pick_place",
        "planar4r_hierarchy",
        "k_h",
    ] {
        assert!(out.contains(n), "list lacks {n}:\n{out}");
    }
}

#[test]
fn figures_are_readable_and_label_every_method_from_the_method_table() {
    let dir = tmp("figures");
    let out = dir.join("out");
    let exp = experiment("planar4r_hierarchy.toml");
    let (code, _, err) = tsbench(
        &[
            "run",
            exp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--set",
            "sweeps=[]",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let table = tsbench::methods::table::builtin();
    let labels: Vec<&str> = table.entries().iter().map(|e| e.label).collect();
    let text = std::fs::read_to_string(&exp).unwrap();
    let file: toml::Table = toml::from_str(&text).unwrap();
    let methods: Vec<String> = file["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap().to_string())
        .collect();
    let mut legend_labels = std::collections::BTreeSet::new();
    for name in [
        "fig4_planar4r_hierarchy.svg",
        "baselines_planar4r_hierarchy.svg",
        "fronts_planar4r_hierarchy.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(svg.contains("width=\"1600\""), "{name}");
        let texts = tsbench::report::figures::svg_texts(&svg);
        assert!(!texts.is_empty(), "{name}");
        for (size, t) in &texts {
            assert!(*size >= 11.0, "{name}: `{t}` at {size} px");
            assert_ne!(t.trim(), "other", "{name}");
            assert_ne!(t.trim(), "unlisted method", "{name}");
        }
        legend_labels.extend(
            texts
                .iter()
                .map(|(_, t)| t.clone())
                .filter(|t| labels.contains(&t.as_str())),
        );
    }
    // every method of the file appears in a legend under its table label
    for m in &methods {
        let label = table.get(m).unwrap().label;
        assert!(
            legend_labels.contains(label),
            "no legend entry `{label}` for {m}"
        );
    }
    // the paper's figure holds the paper's variants only
    let fig4 = tsbench::report::figures::svg_texts(
        &std::fs::read_to_string(out.join("fig4_planar4r_hierarchy.svg")).unwrap(),
    );
    for (_, t) in &fig4 {
        assert_ne!(
            t,
            table.get("qp_relax").unwrap().label,
            "baselines belong to their own figure"
        );
    }
}
