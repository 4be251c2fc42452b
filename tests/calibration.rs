//! `[calibration]`: the predicates are recomputed here from `metrics.json` and must match the report's shares;
//! the setting with the most predicates met is chosen (ties: the file's own); bad predicates are refused with
//! the key named.

mod common;

use common::cli::{tmp, tsbench};
use serde_json::Value;
use std::path::Path;

fn family() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/lwr_paper_family.toml")
        .display()
        .to_string()
}

const SMALL: [&str; 6] = [
    "scenarios.count=3",
    "sweeps=[]",
    "variants=[]",
    r#"multiverse.axes={"nullspace.k_ns"=[20.0,60.0]}"#,
    "multiverse.pairs=[]",
    "calibration.geometries=2",
];

fn run(extra: &[&str]) -> (std::path::PathBuf, i32, String) {
    let out = tmp("calibration", "run").join("r");
    let (file, o) = (family(), out.display().to_string());
    let mut args = vec!["run", file.as_str(), "--out", o.as_str(), "--quiet"];
    for s in SMALL.iter().chain(extra) {
        args.extend(["--set", s]);
    }
    let (code, _, stderr) = tsbench(&args);
    (out, code, stderr)
}

#[test]
fn predicates_match_the_metrics_and_the_best_setting_is_chosen() {
    let (out, code, stderr) = run(&[]);
    assert_eq!(code, 0, "{stderr}");
    let cal: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
            .unwrap();
    let cal = &cal["lwr_paper_family"];
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(cal["calibration_geometries"], 2);
    let settings = cal["settings"].as_array().unwrap();
    assert_eq!(settings[0]["setting"], "file");
    assert_eq!(settings[1]["variant"], "mv_nullspace_k_ns_60");
    // brief_on_1_2 recomputed: every law's moving time on 1→2 (segment 1) ≤ 1.1 × NS's, scenarios 0 and 1
    for s in settings {
        let variant = s["variant"]
            .as_str()
            .map(|v| format!("/variant={v}"))
            .unwrap_or_default();
        let m = |method: &str, k: usize, name: &str| -> f64 {
            metrics[format!("lwr_paper_family/{method}{variant}/scenario={k}")][name]
                .as_f64()
                .unwrap()
        };
        let brief = (0..2)
            .filter(|k| {
                ["ts_g", "ts_gh", "ts_hd"]
                    .iter()
                    .all(|law| m(law, *k, "duration@seg1") <= 1.1 * m("ns", *k, "duration@seg1"))
            })
            .count() as f64
            / 2.0;
        assert_eq!(s["shares"]["brief_on_1_2"].as_f64().unwrap(), brief, "{s}");
        // close_on_1_2: NS's gap on 1→2 (seg 1) below 1→3 (seg 3) and 3→4 (seg 4)
        let close = (0..2)
            .filter(|k| {
                let g = |j: usize| m("ns", *k, &format!("hd_gap_mean_sigma@seg{j}"));
                g(1) < g(3) && g(1) < g(4)
            })
            .count() as f64
            / 2.0;
        assert_eq!(s["shares"]["close_on_1_2"].as_f64().unwrap(), close, "{s}");
        let met = s["shares"]
            .as_object()
            .unwrap()
            .values()
            .filter(|x| x.as_f64().is_some_and(|x| x >= 0.5))
            .count();
        assert_eq!(s["met"], met);
    }
    // the chosen setting meets the most; a tie goes to the earlier setting
    let best = settings
        .iter()
        .map(|s| s["met"].as_u64().unwrap())
        .max()
        .unwrap();
    let first = settings.iter().find(|s| s["met"] == best).unwrap();
    assert_eq!(cal["chosen"], first["setting"]);
    assert_eq!(
        cal["met"].as_array().unwrap().len() + cal["missed"].as_array().unwrap().len(),
        5
    );
    // the claims carry the calibrated setting, judged on the one scenario left out of sample
    let claims: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let one = claims["lwr_paper_family"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == "1" && r["variant"].is_null())
        .unwrap();
    let c = &one["across"]["calibrated"];
    assert_eq!(c["value"], cal["chosen"]);
    assert_eq!(c["n"], 1);
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("Calibrated setting: **"), "{readme}");
}

#[test]
fn bad_predicates_are_refused_naming_the_key() {
    for (set, key, says) in [
        (
            r#"calibration.predicates=[{id="x",cites="s",test={concave_from={segment="3→4",method="ts_gh",sigma=inf}}}]"#,
            "calibration.predicates[0].test",
            "a finite bound",
        ),
        (
            r#"calibration.predicates=[{id="x",cites="s",test={no_such_test={}}}]"#,
            "calibration.predicates[0].test",
            "unknown variant",
        ),
        (
            r#"calibration.predicates=[{id="a b",cites="s",test={duration_ratio_at_most={segment="1→2",max=1.1}}}]"#,
            "calibration.predicates[0].id",
            "letters, digits",
        ),
        ("calibration.geometries=0", "calibration", "geometries ≥ 1"),
    ] {
        let (out, code, stderr) = run(&[set]);
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(
            stderr.contains(key) && stderr.contains(says),
            "{set}: {stderr}"
        );
        assert!(!out.exists(), "{set}: nothing is written");
    }
}

#[test]
fn the_fig4_predicates_match_the_metrics_on_the_4r() {
    let out = tmp("calibration", "run4r").join("r");
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/planar4r_paper_family.toml")
        .display()
        .to_string();
    let o = out.display().to_string();
    let (code, _, stderr) = tsbench(&[
        "run",
        &file,
        "--out",
        &o,
        "--quiet",
        "--set",
        "scenarios.count=4",
        "--set",
        "variants=[]",
        "--set",
        r#"multiverse.axes={"nullspace.k_ns"=[0.5,1.0]}"#,
        "--set",
        "multiverse.pairs=[]",
        "--set",
        "calibration.geometries=4",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let cal: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
            .unwrap();
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for s in cal["planar4r_paper_family"]["settings"].as_array().unwrap() {
        let variant = s["variant"]
            .as_str()
            .map(|v| format!("/variant={v}"))
            .unwrap_or_default();
        let m = |method: &str, k: usize, name: &str| -> f64 {
            metrics[format!("planar4r_paper_family/{method}{variant}/scenario={k}")][name]
                .as_f64()
                .unwrap()
        };
        // better_with_ts: TS_Hd's mean gap over σ below NS's on levels 2 and 3
        let better = (0..4)
            .filter(|k| {
                ["h2_gap_mean_sigma", "h3_gap_mean_sigma"]
                    .iter()
                    .all(|g| m("ts_hd", *k, g) < m("ns", *k, g))
            })
            .count() as f64
            / 4.0;
        assert_eq!(
            s["shares"]["better_with_ts"].as_f64().unwrap(),
            better,
            "{s}"
        );
        for id in ["levels_converge", "faster_with_ts"] {
            let x = s["shares"][id].as_f64().unwrap();
            assert!([0.0, 0.25, 0.5, 0.75, 1.0].contains(&x), "{id}: {x}");
        }
    }
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("Calibrated setting: **"), "{readme}");
}
