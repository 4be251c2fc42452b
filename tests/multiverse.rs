//! `[multiverse]`: the design expands into generated variants deterministically, bad designs are refused with
//! the key named, and a run's `claims.json` judges every claim across the design by the stated rule.

mod common;

use common::cli::{tmp, tsbench};
use std::path::Path;
use tsbench::study::{load_with, Override};

fn family(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name)
        .display()
        .to_string()
}

/// The LWR family file loaded with `sets` as `--set` overrides.
fn lwr_family(sets: &[&str]) -> tsbench::study::LoadedExperiment {
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    load_with(
        &[family("lwr_paper_family.toml").into()],
        &Default::default(),
        &overrides,
    )
    .unwrap()
    .remove(0)
}

#[test]
fn the_design_expands_into_one_variant_per_changed_value() {
    let l = &lwr_family(&["scenarios.count=2"]);
    let generated: Vec<(&str, &(String, String))> = l
        .base
        .variants
        .iter()
        .filter_map(|v| v.axis.as_ref().map(|a| (v.name.as_str(), a)))
        .collect();
    let names: Vec<&str> = generated.iter().map(|g| g.0).collect();
    assert_eq!(
        names,
        [
            "mv_nullspace_d_ns_5",
            "mv_nullspace_d_ns_20",
            "mv_nullspace_k_ns_10",
            "mv_nullspace_k_ns_60",
            "mv_scaling_in_rests_nominal",
            "mv_scaling_laws_ts_g_k_h_0p125",
            "mv_scaling_laws_ts_g_k_h_2",
            "mv_scaling_laws_ts_g_k_hdot_2",
            "mv_scaling_laws_ts_gh_k_h_0p125",
            "mv_scaling_laws_ts_gh_k_h_2",
            "mv_scaling_laws_ts_gh_k_hdot_2",
            "mv_scaling_laws_ts_hd_k_h_0p5",
            "mv_scaling_laws_ts_hd_k_h_8",
            "mv_scaling_laws_ts_hd_k_hdot_2",
            "mv_scenarios_pick_place_z1_0p45_0p55",
            "mv_scenarios_pick_place_z1_0p55_0p65",
            "mv_nullspace_k_ns_10__nullspace_d_ns_5",
            "mv_nullspace_k_ns_10__nullspace_d_ns_20",
            "mv_nullspace_k_ns_60__nullspace_d_ns_5",
            "mv_nullspace_k_ns_60__nullspace_d_ns_20"
        ]
    );
    // a generated variant runs every method (a law's gain: only that law) on every scenario, claims on, no
    // sweeps
    for (name, (axis, value)) in &generated {
        let v = l.base.variants.iter().find(|v| v.name == *name).unwrap();
        assert!(v.claims && !v.sweeps && v.generated);
        let law = axis
            .strip_prefix("scaling.laws.")
            .map(|k| k.split('.').next().unwrap());
        assert_eq!(v.methods, law.map(|m| vec![m.to_string()]), "{name}");
        // a pair `a × b` sets both keys to the values its label lists
        let keys: Vec<&str> = axis.split(" × ").collect();
        assert_eq!(v.set.keys().map(String::as_str).collect::<Vec<_>>(), {
            let mut k = keys.clone();
            k.sort();
            k
        });
        let labels: Vec<String> = keys
            .iter()
            .map(|k| tsbench::study::multiverse::label(&v.set[*k]))
            .collect();
        assert_eq!(&labels.join(", "), value, "{name}");
        let cases: Vec<_> = l
            .cases
            .iter()
            .filter(|c| c.key.variant.as_deref() == Some(*name))
            .collect();
        let methods = if law.is_some() {
            1
        } else {
            l.base.methods.len()
        };
        assert_eq!(cases.len(), 2 * methods, "{name}");
        if let Some(m) = law {
            assert!(cases.iter().all(|c| c.key.method == m));
        }
        assert!(cases.iter().all(|c| c.key.sweep.is_empty()));
        let id = cases[0].key.id();
        assert!(id.contains(&format!("variant={name}")), "{id} {value}");
    }
    // a law's sweep over the gain an axis also sets keeps its points outside the axis's values
    assert!(l.cases.iter().any(|c| c.key.method == "ts_g"
        && c.key.variant.is_none()
        && c.key.sweep == [("scaling.laws.ts_g.k_h".to_string(), 0.03)]));
    // a range axis draws its own geometries: the pick height of points 1 and 3 within its half of the range
    let pick_height = |variant: Option<&str>, k: usize| {
        let c = l
            .cases
            .iter()
            .find(|c| {
                c.key.method == "ns"
                    && c.key.variant.as_deref() == variant
                    && c.key.scenario == Some(k)
            })
            .unwrap();
        let z = |name: &str| {
            let p = c.settings.path.points.iter().find(|p| p.0 == name).unwrap();
            p.1.z
        };
        assert_eq!(z("1"), z("3"));
        z("1")
    };
    for k in 0..2 {
        let (low, high) = (
            pick_height(Some("mv_scenarios_pick_place_z1_0p45_0p55"), k),
            pick_height(Some("mv_scenarios_pick_place_z1_0p55_0p65"), k),
        );
        assert!(
            (0.45..=0.55).contains(&low) && (0.55..=0.65).contains(&high),
            "{low} {high}"
        );
        assert!((0.45..=0.65).contains(&pick_height(None, k)));
    }
    let mv = l.base.multiverse.as_ref().unwrap();
    assert_eq!(mv.own["scenarios.pick_place.z1"], "0.45–0.65");
    assert_eq!(mv.own["scaling.laws.ts_g.k_h"], "0.5");
    // a pair named in `multiverse.sweeps` runs them under each of its variants, and only it
    let swept = lwr_family(&[
        "scenarios.count=1",
        r#"multiverse.sweeps=["nullspace.k_ns × nullspace.d_ns"]"#,
    ]);
    for v in swept.base.variants.iter().filter(|v| v.generated) {
        assert_eq!(v.sweeps, v.name.contains("__"), "{}", v.name);
    }
    assert!(swept.cases.iter().any(|c| {
        c.key.variant.as_deref() == Some("mv_nullspace_k_ns_60__nullspace_d_ns_20")
            && !c.key.sweep.is_empty()
    }));
    assert_eq!(mv.own["nullspace.k_ns"], "20");
    assert_eq!(mv.own["scaling.in_rests"], "scale");
    assert_eq!(mv.own["nullspace.k_ns × nullspace.d_ns"], "20, 10");
}

#[test]
fn bad_designs_are_refused_naming_the_key() {
    let file = family("lwr_paper_family.toml");
    let out = tmp("multiverse", "refused");
    let o = out.join("never").display().to_string();
    for (set, key, says) in [
        (
            r#"multiverse.axes={"nullspace.k_ns"=[10.0,60.0]}"#,
            "multiverse.axes.nullspace.k_ns",
            "the file's own value 20",
        ),
        (
            r#"multiverse.axes={"nullspace.not_a_key"=[1.0,2.0]}"#,
            "multiverse.axes.nullspace.not_a_key",
            "does not set",
        ),
        (
            r#"multiverse.axes={"robot"=["lwr4","panda"]}"#,
            "multiverse.axes.robot",
            "may not set `robot`",
        ),
        (
            r#"multiverse.axes={"scenarios.count"=[1,2]}"#,
            "multiverse.axes.scenarios.count",
            "only the geometry ranges",
        ),
        (
            r#"multiverse.judged="everything""#,
            "multiverse.judged",
            "fig3",
        ),
        (
            r#"multiverse.axes={"nullspace.k_ns"=[20.0,10.0,10.0]}"#,
            "multiverse.axes.nullspace.k_ns",
            "listed twice",
        ),
        (
            r#"multiverse.sweeps=["nullspace.zeta"]"#,
            "multiverse.sweeps",
            "not an axis",
        ),
        (
            r#"multiverse.sweeps=["nullspace.d_ns × nullspace.k_ns"]"#,
            "multiverse.sweeps",
            "a pair `<a> × <b>` of `multiverse.pairs`",
        ),
        (
            r#"multiverse.pairs=[["nullspace.k_ns","nullspace.zeta"]]"#,
            "multiverse.pairs[0]",
            "two keys of `multiverse.axes`",
        ),
        (
            r#"multiverse.pairs=[["nullspace.k_ns","nullspace.k_ns"]]"#,
            "multiverse.pairs[0]",
            "two different axes",
        ),
        (r#"multiverse.unknown=1"#, "unknown", "unknown field"),
    ] {
        let (code, stdout, stderr) = tsbench(&["run", &file, "--set", set, "--out", &o, "--quiet"]);
        assert_eq!(code, 2, "{set}: {stdout} {stderr}");
        assert!(
            stderr.contains(key) && stderr.contains(says),
            "{set}: {stderr}"
        );
        assert!(stderr.contains("lwr_paper_family.toml"), "{stderr}");
        assert!(!Path::new(&o).exists(), "{set}: nothing is written");
    }
}

#[test]
fn claims_are_judged_across_the_design_by_the_stated_rule() {
    let out = tmp("multiverse", "run").join("r");
    let o = out.display().to_string();
    let file = family("planar4r_paper_family.toml");
    let (code, _, stderr) = tsbench(&[
        "run",
        &file,
        "--set",
        "scenarios.count=3",
        "--set",
        "variants=[]",
        "--out",
        &o,
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let text = std::fs::read_to_string(out.join("claims.json")).unwrap();
    let claims: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = claims["planar4r_paper_family"].as_array().unwrap();
    let seven = rows.iter().find(|r| r["id"] == "7").unwrap();
    let across = &seven["across"];
    let sens = across["sensitivity"].as_array().unwrap();
    let cells: Vec<(String, String, bool)> = sens
        .iter()
        .map(|s| {
            (
                s["axis"].as_str().unwrap().to_string(),
                s["value"].as_str().unwrap().to_string(),
                s["own"].as_bool().unwrap(),
            )
        })
        .collect();
    let want = [
        ("hierarchy.level_damping", "local", true),
        ("hierarchy.level_damping", "task", false),
        ("nullspace.d_ns", "5", true),
        ("nullspace.d_ns", "2.5", false),
        ("nullspace.d_ns", "10", false),
        ("nullspace.k_ns", "0.5", true),
        ("nullspace.k_ns", "0.25", false),
        ("nullspace.k_ns", "1", false),
        ("nullspace.k_ns × nullspace.d_ns", "0.5, 5", true),
        ("nullspace.k_ns × nullspace.d_ns", "0.25, 2.5", false),
        ("nullspace.k_ns × nullspace.d_ns", "0.25, 10", false),
        ("nullspace.k_ns × nullspace.d_ns", "1, 2.5", false),
        ("nullspace.k_ns × nullspace.d_ns", "1, 10", false),
    ];
    assert_eq!(
        cells,
        want.map(|(a, v, o)| (a.to_string(), v.to_string(), o))
    );
    // the file's own values repeat the family row; every share is one of k/3
    let at_file = seven["fraction"].as_f64().unwrap();
    for s in sens {
        let f = s["fraction"].as_f64().unwrap();
        assert_eq!(s["n"], 3);
        assert!([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]
            .iter()
            .any(|x| (x - f).abs() < 1e-12));
        if s["own"].as_bool().unwrap() {
            assert_eq!(f, at_file);
        }
    }
    // robustness: the mean share over the ten settings, inside its interval
    assert_eq!(across["settings"], 10);
    let r = across["robustness"].as_f64().unwrap();
    let mean_of_cells = sens
        .iter()
        .filter(|s| !(s["own"].as_bool().unwrap() && s["axis"] != "hierarchy.level_damping"))
        .map(|s| s["fraction"].as_f64().unwrap())
        .sum::<f64>()
        / 10.0;
    assert!((r - mean_of_cells).abs() < 1e-12, "{r} {mean_of_cells}");
    let ci = across["robustness_ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= r && r <= ci[1].as_f64().unwrap());
    // the verdict word follows from the shares
    let fractions: Vec<f64> = sens
        .iter()
        .map(|s| s["fraction"].as_f64().unwrap())
        .collect();
    let verdict = across["verdict"].as_str().unwrap();
    if at_file >= 0.8 && fractions.iter().all(|f| *f >= 0.5) {
        assert_eq!(verdict, "holds");
    } else if at_file <= 0.2 && fractions.iter().all(|f| *f <= 0.5) {
        assert_eq!(verdict, "fails");
    } else {
        assert!(verdict.starts_with("depends on"), "{verdict}");
    }
    let five = rows.iter().find(|r| r["id"] == "5").unwrap();
    assert_eq!(five["across"]["verdict"], "by construction (checked)");
    assert!(out.join("multiverse_planar4r_paper_family.svg").exists());
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("![claims across the design](multiverse_planar4r_paper_family.svg)"));
}

#[test]
fn a_declared_variant_that_sets_exactly_an_axis_value_is_that_value() {
    let loaded = load_with(
        &[family("planar4r_paper_family.toml").into()],
        &Default::default(),
        &["scenarios.count=1".parse().unwrap()],
    )
    .unwrap();
    let v = &loaded[0].base.variants;
    let task = v.iter().find(|x| x.name == "task_damping").unwrap();
    assert_eq!(
        task.axis,
        Some(("hierarchy.level_damping".to_string(), "task".to_string()))
    );
    assert!(!task.generated);
    assert!(!v
        .iter()
        .any(|x| x.name.starts_with("mv_hierarchy_level_damping")));
    // a declared variant that changes more than the axis stays a variant of its own
    let both = v
        .iter()
        .find(|x| x.name == "distance_task_damping")
        .unwrap();
    assert_eq!(both.axis, None);
}
