//! `tsbench cases/run/merge` over shards and caches: shards partition a study and reproduce the full run,
//! scenario studies are pure functions of seed and index for any thread count, `merge` rebuilds one run, a
//! killed cached run resumes, and a cache without traces serves runs without traces only.

mod common;

use common::cli::{experiment, tsbench_on as tsbench};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh, empty temporary directory for one test.
fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("shards", name)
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
