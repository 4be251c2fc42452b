//! `tsbench run/check/list` end to end: determinism across thread counts, the regression check, and one clear
//! error per kind of bad input with the output directory left untouched.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tsbench(args: &[&str], threads: Option<&str>) -> (i32, String, String) {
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

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsbench-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn experiment(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name)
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

#[test]
fn shards_partition_the_study_and_reproduce_the_full_run() {
    let dir = tmp("shards");
    let exp = experiment("planar4r_hierarchy.toml");
    let e = exp.to_str().unwrap();
    let sets = [
        "--set",
        "sweeps=[]",
        "--set",
        "variants=[]",
        "--set",
        r#"methods=["nominal","ns","ts_hd","constant"]"#,
    ];
    let ids = |extra: &[&str]| -> Vec<String> {
        let mut args = vec!["cases", e];
        args.extend_from_slice(&sets);
        args.extend_from_slice(extra);
        let (code, out, err) = tsbench(&args, None);
        assert_eq!(code, 0, "{err}");
        out.lines().map(String::from).collect()
    };
    let all = ids(&[]);
    let (a, b) = (ids(&["--shard", "1/2"]), ids(&["--shard", "2/2"]));
    let mut joined: Vec<String> = a.iter().chain(&b).cloned().collect();
    joined.sort();
    let mut sorted = all.clone();
    sorted.sort();
    assert_eq!(joined, sorted, "the shards partition the cases");
    assert!(!a.is_empty() && !b.is_empty());
    assert_eq!(
        ids(&["--only", "planar4r_hierarchy/ts_*"]),
        vec!["planar4r_hierarchy/ts_hd"]
    );
    let (code, _, err) = tsbench(&["cases", e, "--shard", "3/2"], None);
    assert!(code == 2 && err.contains("allowed: k/N"), "{err}");
    // a shard's metrics are the full run's metrics of those cases, bit for bit
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["run", e, "--out", out.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(&sets);
        args.extend_from_slice(extra);
        let (code, _, err) = tsbench(&args, None);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        v.as_object().unwrap().clone()
    };
    let full = run(&dir.join("full"), &[]);
    let mut merged = run(&dir.join("s1"), &["--shard", "1/2"]);
    merged.extend(run(&dir.join("s2"), &["--shard", "2/2"]));
    assert_eq!(merged, full);
}

#[test]
fn scenario_studies_are_pure_functions_of_seed_and_index_for_any_thread_count() {
    let dir = tmp("scenarios");
    let exp = experiment("planar4r_scenarios.toml");
    let e = exp.to_str().unwrap();
    let sets = [
        "--set",
        "scenarios.count=5",
        "--set",
        r#"methods=["ns","ts_hd"]"#,
    ];
    let run = |out: &Path, threads: &str| {
        let mut args = vec!["run", e, "--out", out.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(&sets);
        let (code, _, err) = tsbench(&args, Some(threads));
        assert_eq!(code, 0, "{err}");
        (
            std::fs::read_to_string(out.join("metrics.json")).unwrap(),
            std::fs::read_to_string(out.join("comparisons.json")).unwrap(),
        )
    };
    let (m1, c1) = run(&dir.join("one"), "1");
    let (m2, c2) = run(&dir.join("two"), "2");
    assert_eq!(m1, m2, "metrics differ between 1 and 2 threads");
    assert_eq!(c1, c2, "comparisons differ between 1 and 2 threads");
    let comparisons: serde_json::Value = serde_json::from_str(&c1).unwrap();
    let pairs = comparisons["planar4r_scenarios"]["pairs"]
        .as_array()
        .unwrap();
    assert_eq!(pairs.len(), 4, "one pair, four headline metrics");
    for p in pairs {
        assert_eq!(p["n"], 5);
        let (lo, hi) = (
            p["ci95"][0].as_f64().unwrap(),
            p["ci95"][1].as_f64().unwrap(),
        );
        assert!(lo <= p["mean_diff"].as_f64().unwrap() && p["mean_diff"].as_f64().unwrap() <= hi);
    }
    // scenario k does not depend on how many scenarios are drawn: the first two of a 2-scenario study are the
    // same tasks as in the 5-scenario one; with n = 2 < 5 pairs get a mean and no interval
    let metrics: serde_json::Value = serde_json::from_str(&m1).unwrap();
    let mut args = vec![
        "run",
        e,
        "--out",
        dir.join("fewer").to_str().unwrap().to_string().leak(),
        "--quiet",
    ];
    args.extend_from_slice(&[
        "--set",
        "scenarios.count=2",
        "--set",
        r#"methods=["ns","ts_hd"]"#,
    ]);
    let (code, _, err) = tsbench(&args, None);
    assert_eq!(code, 0, "{err}");
    let few: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fewer/comparisons.json")).unwrap())
            .unwrap();
    for p in few["planar4r_scenarios"]["pairs"].as_array().unwrap() {
        assert_eq!(p["n"], 2);
        assert!(p["ci95"][0].is_null() && p["mean_diff"].is_f64(), "{p}");
    }
    let fewer: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fewer/metrics.json")).unwrap())
            .unwrap();
    for (id, m) in fewer.as_object().unwrap() {
        assert_eq!(&metrics[id], m, "{id}");
    }
    let (code, out, _) = tsbench(
        &[
            "cases",
            e,
            "--set",
            "scenarios.count=2",
            "--set",
            r#"methods=["ns"]"#,
        ],
        None,
    );
    assert_eq!(code, 0);
    assert_eq!(
        out.lines().collect::<Vec<_>>(),
        vec![
            "planar4r_scenarios/ns/scenario=0",
            "planar4r_scenarios/ns/scenario=1"
        ]
    );
}

/// `tsbench merge` of `dir`'s shards `s1` and `s2` into `dir/merged`, which it returns (the merge must succeed).
fn merge_shards(dir: &std::path::Path) -> std::path::PathBuf {
    let merged = dir.join("merged");
    let (code, _, err) = tsbench(
        &[
            "merge",
            dir.join("s1").to_str().unwrap(),
            dir.join("s2").to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    merged
}

#[test]
fn merge_rebuilds_one_run_and_a_killed_cached_run_resumes() {
    let dir = tmp("merge");
    let exp = experiment("planar4r_scenarios.toml");
    let e = exp.to_str().unwrap().to_string();
    let sets: Vec<String> = [
        "--set",
        "scenarios.count=2",
        "--set",
        r#"methods=["ns","ts_hd","constant"]"#,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let run = |out: &str, extra: &[&str]| {
        let mut args: Vec<String> = vec![
            "run".into(),
            e.clone(),
            "--out".into(),
            dir.join(out).display().to_string(),
            "--quiet".into(),
        ];
        args.extend(sets.iter().cloned());
        args.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (code, _, err) = tsbench(&refs, None);
        assert_eq!(code, 0, "{err}");
    };
    run("full", &[]);
    run("s1", &["--shard", "1/2"]);
    run("s2", &["--shard", "2/2"]);
    let merged = merge_shards(&dir);
    for f in [
        "metrics.json",
        "comparisons.json",
        "claims.json",
        "README.md",
    ] {
        assert_eq!(
            std::fs::read(dir.join("full").join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f} differs from the single run"
        );
    }
    // a shard alone is incomplete, a shard twice is a duplicate: both named
    let (code, _, err) = tsbench(
        &[
            "merge",
            dir.join("s1").to_str().unwrap(),
            "--out",
            dir.join("bad").to_str().unwrap(),
        ],
        None,
    );
    assert!(
        code == 2 && err.contains("missing from the directories"),
        "{err}"
    );
    let s1 = dir.join("s1");
    let (code, _, err) = tsbench(
        &[
            "merge",
            s1.to_str().unwrap(),
            s1.to_str().unwrap(),
            "--out",
            dir.join("bad").to_str().unwrap(),
        ],
        None,
    );
    assert!(code == 2 && err.contains("is in both"), "{err}");
    // a run killed after some cases finished loses only the cases in flight; the rerun reuses the rest
    let cache = dir.join("cache");
    let mut args: Vec<String> = vec![
        "run".into(),
        e.clone(),
        "--out".into(),
        dir.join("killed").display().to_string(),
        "--quiet".into(),
        "--cache".into(),
        cache.display().to_string(),
    ];
    args.extend(sets.iter().cloned());
    let mut child = Command::new(env!("CARGO_BIN_EXE_tsbench"))
        .args(&args)
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    loop {
        let records = std::fs::read_dir(&cache)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                    .count()
            })
            .unwrap_or(0);
        if records >= 1 || started.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    let kept = std::fs::read_dir(&cache).unwrap().count();
    assert!(kept >= 2, "at least one finished record survives the kill");
    run("resumed", &["--cache", cache.to_str().unwrap()]);
    assert_eq!(
        std::fs::read(dir.join("full/metrics.json")).unwrap(),
        std::fs::read(dir.join("resumed/metrics.json")).unwrap()
    );
    // a second rerun reads everything from the cache
    run("cached", &["--cache", cache.to_str().unwrap()]);
    assert_eq!(
        std::fs::read(dir.join("full/metrics.json")).unwrap(),
        std::fs::read(dir.join("cached/metrics.json")).unwrap()
    );
}

/// A run without traces stores what it keeps (no joint traces, no samples of sweep points): its records serve
/// later runs without traces, byte for byte, and shards of such runs merge; a run with traces computes its own.
#[test]
fn a_cache_without_traces_serves_runs_without_traces_only() {
    let dir = tmp("trimmed_cache");
    let exp = experiment("planar4r_scenarios.toml");
    let cache = dir.join("cache");
    let run = |out: &str, extra: &[&str]| {
        let mut args: Vec<String> = vec![
            "run".into(),
            exp.display().to_string(),
            "--out".into(),
            dir.join(out).display().to_string(),
            "--quiet".into(),
            "--set".into(),
            "scenarios.count=2".into(),
            "--set".into(),
            r#"methods=["ns","ts_hd","constant"]"#.into(),
            "--set".into(),
            r#"sweeps=[{method="ts_hd",axes={"scaling.laws.ts_hd.k_h"=[1.0,8.0]}}]"#.into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let (code, _, err) = tsbench(&refs, None);
        assert_eq!(code, 0, "{err}");
    };
    let files = |d: &std::path::Path, ext: &str| {
        std::fs::read_dir(d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path().extension().is_some_and(|x| x == ext))
            .count()
    };
    let c = cache.to_str().unwrap();
    run("plain", &["--no-traces"]);
    run("stored", &["--no-traces", "--cache", c]);
    assert!(files(&cache, "json") > 0);
    assert_eq!(files(&cache, "joints"), 0, "no joint traces stored");
    run("read", &["--no-traces", "--cache", c]);
    for f in ["metrics.json", "claims.json", "README.md"] {
        assert_eq!(
            std::fs::read(dir.join("plain").join(f)).unwrap(),
            std::fs::read(dir.join("read").join(f)).unwrap(),
            "{f} differs when read from trimmed records"
        );
    }
    // a run with traces does not take the trimmed records: it simulates and stores whole ones
    run("traced", &["--cache", c]);
    assert!(dir.join("traced/traces").read_dir().unwrap().count() > 0);
    assert_eq!(files(&cache, "joints"), files(&cache, "json"));
    // whole records serve a run without traces too, with the same reports
    run("read_whole", &["--no-traces", "--cache", c]);
    let listing = |d: &str| {
        let mut names: Vec<String> = std::fs::read_dir(dir.join(d).join("traces"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    assert_eq!(listing("read_whole"), listing("plain"));
    assert_eq!(
        std::fs::read(dir.join("plain/metrics.json")).unwrap(),
        std::fs::read(dir.join("read_whole/metrics.json")).unwrap()
    );
    // shards run without traces merge into what the whole run writes
    run("s1", &["--no-traces", "--shard", "1/2"]);
    run("s2", &["--no-traces", "--shard", "2/2"]);
    let merged = merge_shards(&dir);
    assert_eq!(
        std::fs::read(dir.join("plain/metrics.json")).unwrap(),
        std::fs::read(merged.join("metrics.json")).unwrap()
    );
}
