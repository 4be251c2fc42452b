//! The output directory holds exactly one study's files: `all` does not replace another request's results, a
//! symbolic link stays a link (its target is written), a symbolic link inside is carried over as a link, what an
//! earlier run wrote and this one does not is dropped, a user's own files are kept, and staging directories of
//! killed runs are removed.

mod common;

use common::cli::{r4, tsbench};
use std::path::Path;

fn tmp(name: &str) -> std::path::PathBuf {
    common::cli::tmp("output", name)
}

/// A quick 4R study (two short cases) into `out` with `extra` overrides.
fn quick(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["--set", "settle_time=0.0"];
    args.extend_from_slice(extra);
    common::cli::run_r4(out, &args)
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn all_does_not_replace_the_results_of_another_request() {
    let dir = tmp("all");
    let out = dir.join("reports");
    std::fs::create_dir_all(&out).unwrap();
    // what `tsbench all` wrote over other experiments (or with other overrides)
    let record = serde_json::json!({
        "command": tsbench::report::output::ALL_COMMAND,
        "experiments": ["lwr_pick_place", "planar4r_hierarchy"],
        "overrides": [], "only": [], "shard": null
    });
    std::fs::write(out.join("run.json"), record.to_string()).unwrap();
    std::fs::write(out.join("metrics.json"), "{}\n").unwrap();
    let experiments = dir.join("experiments");
    std::fs::create_dir_all(&experiments).unwrap();
    std::fs::copy(r4(), experiments.join("planar4r_hierarchy.toml")).unwrap();
    let (e, o) = (experiments.to_str().unwrap(), out.to_str().unwrap());
    for extra in [&[][..], &["--set", "dt=0.002"][..]] {
        let mut args = vec!["all", "--experiments", e, "--out", o, "--quiet"];
        args.extend(extra);
        let (code, _, err) = tsbench(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains("this run would replace them"), "{err}");
        assert!(err.contains("lwr_pick_place, planar4r_hierarchy"), "{err}");
        assert_eq!(
            std::fs::read_to_string(out.join("metrics.json")).unwrap(),
            "{}\n"
        );
    }
}

#[test]
fn a_symbolic_link_as_the_output_is_kept_and_its_target_written() {
    let dir = tmp("link");
    let target = dir.join("target");
    std::fs::create_dir_all(&target).unwrap();
    let link = dir.join("link");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let (code, _, err) = quick(&link, &["--set", r#"methods=["ns"]"#]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(target.join("metrics.json").exists());
    // the library's writer keeps the link too
    tsbench::report::write::write_run(&link, &[], |_| Vec::new(), true, |_| Ok(())).unwrap();
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(target.join("metrics.json").exists());
}

#[test]
fn one_study_per_directory_own_files_kept_links_kept_as_links_and_abandoned_staging_removed() {
    let dir = tmp("stale");
    let out = dir.join("out");
    let (code, _, err) = quick(
        &out,
        &[
            "--set",
            r#"methods=["ts_hd","oracle"]"#,
            "--set",
            "baselines.oracle={max_evaluations=2}",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.join("oracle_planar4r_hierarchy.json").exists());
    let convergence =
        std::fs::read_to_string(out.join("oracle_convergence_planar4r_hierarchy.svg")).unwrap();
    assert!(convergence.contains("best objective after each evaluation"));
    // the user's own file, and a link to a big directory elsewhere
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("big.bin"), vec![0u8; 1 << 16]).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("data")).unwrap();
    // a run killed with SIGKILL left its staging and retired directories behind (a pid that is not alive)
    let dead = 4_194_000u32;
    assert!(!Path::new(&format!("/proc/{dead}")).exists());
    std::fs::create_dir_all(dir.join(format!(".tmp-out-{dead}"))).unwrap();
    std::fs::create_dir_all(dir.join(format!(".old-out-{dead}"))).unwrap();
    let (code, _, err) = quick(&out, &["--set", r#"methods=["ts_hd"]"#, "--force"]);
    assert_eq!(code, 0, "{err}");
    let now = names(&out);
    assert!(
        !now.iter().any(|n| n.starts_with("oracle_")),
        "the earlier study's oracle file is left: {now:?}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let data = std::fs::symlink_metadata(out.join("data")).unwrap();
    assert!(
        data.file_type().is_symlink(),
        "the link was replaced by a copy"
    );
    assert_eq!(
        names(&dir),
        vec!["elsewhere".to_string(), "out".to_string()]
    );
}

#[test]
fn the_wide_csv_has_one_row_per_case_and_the_values_of_metrics_json() {
    let dir = tmp("wide");
    let out = dir.join("out");
    let (code, _, err) = quick(&out, &["--set", r#"methods=["ns","ts_hd"]"#]);
    assert_eq!(code, 0, "{err}");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let metrics = metrics.as_object().unwrap();
    let text = std::fs::read_to_string(out.join("metrics_wide.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "case");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), metrics.len());
    for row in &rows {
        assert_eq!(row.len(), header.len());
        let m = metrics[row[0]].as_object().unwrap();
        for (k, cell) in header.iter().zip(row).skip(1) {
            match m.get(*k).and_then(|v| v.as_f64()) {
                Some(v) => assert_eq!(cell.parse::<f64>().unwrap(), v, "{} {k}", row[0]),
                None => assert!(cell.is_empty(), "{} {k}: {cell}", row[0]),
            }
        }
    }
}
