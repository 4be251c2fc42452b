//! Claims 2_tuned and 3_tuned: on each geometry every law is judged on the same grid of gains (the file's K_H
//! and its declared sweep, each at every K_Ḣ of the design), recomputed here from `metrics.json`: claim 3 on
//! each law's lower envelope, claim 2 on each law's best run.

mod common;

use common::cli::{tmp, tsbench};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The declared K_H sweep of each law in `experiments/lwr_paper_family.toml`, and the file's own K_H.
const GRID: [(&str, [f64; 4], f64); 3] = [
    ("ts_hd", [0.5, 8.0, 64.0, 1024.0], 2.0),
    ("ts_g", [0.03, 0.125, 1.0, 4.0], 0.5),
    ("ts_gh", [0.03, 0.125, 1.0, 4.0], 0.5),
];

/// The lower envelope of (cycle time, gap) points: sorted by time, each point below every faster one.
fn envelope(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| a.0 == b.0);
    let mut best = f64::INFINITY;
    pts.into_iter()
        .filter(|p| {
            let keep = p.1 < best;
            best = best.min(p.1);
            keep
        })
        .collect()
}

fn at(f: &[(f64, f64)], t: f64) -> f64 {
    let i = f.partition_point(|p| p.0 < t).clamp(1, f.len() - 1);
    let (a, b) = (f[i - 1], f[i]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
}

/// Share of 101 common cycle times where `a` is below `b`.
fn lower_share(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let lo = a[0].0.max(b[0].0);
    let hi = a[a.len() - 1].0.min(b[b.len() - 1].0);
    (0..101)
        .filter(|i| {
            let t = lo + (hi - lo) * *i as f64 / 100.0;
            at(a, t) < at(b, t)
        })
        .count() as f64
        / 101.0
}

#[test]
fn each_law_is_judged_on_the_envelope_of_the_same_grid_of_gains() {
    let out = tmp("claims_tuned", "run").join("r");
    let o = out.display().to_string();
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/lwr_paper_family.toml")
        .display()
        .to_string();
    let axes = "multiverse.axes={\"scaling.laws.ts_g.k_hdot\"=[0.5,2.0],\"scaling.laws.ts_gh.k_hdot\"=[0.5,2.0],\"scaling.laws.ts_hd.k_hdot\"=[0.5,2.0]}";
    let sweeps = "multiverse.sweeps=[\"scaling.laws.ts_g.k_hdot\",\"scaling.laws.ts_gh.k_hdot\",\"scaling.laws.ts_hd.k_hdot\"]";
    let (code, _, stderr) = tsbench(&[
        "run",
        &file,
        "--set",
        "scenarios.count=1",
        "--set",
        "variants=[]",
        "--set",
        axes,
        "--set",
        sweeps,
        "--set",
        "multiverse.pairs=[]",
        "--set",
        "refine.rounds=1",
        "--no-traces",
        "--out",
        &o,
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let metrics: BTreeMap<String, BTreeMap<String, Value>> =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let value = |m: &BTreeMap<String, Value>, k: &str| m[k].as_f64().unwrap_or(f64::NAN);
    let ns = &metrics["lwr_paper_family/ns/scenario=0"];
    // segments 3 and 4 are 1→3 and 3→4 of 1→2→1→3→4→3→5
    let closed_on_worse = |m: &BTreeMap<String, Value>| {
        [3, 4]
            .iter()
            .map(|k| {
                let h = |m: &BTreeMap<String, Value>| value(m, &format!("h_mean_sigma@seg{k}"));
                (h(ns) - h(m)) / value(ns, &format!("hd_gap_mean_sigma@seg{k}"))
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut best_closed = f64::INFINITY;
    let mut fronts = BTreeMap::new();
    let mut refined_runs = 0;
    for (law, sweep, own) in GRID {
        let variant = format!("variant=mv_scaling_laws_{law}_k_hdot_2/");
        let mut pts = Vec::new();
        let mut best = f64::NEG_INFINITY;
        for (id, m) in &metrics {
            let Some(rest) = id.strip_prefix(&format!("lwr_paper_family/{law}/")) else {
                continue;
            };
            let rest = rest.strip_prefix(&variant).unwrap_or(rest);
            assert!(!rest.starts_with("variant="), "{id}");
            let k_h = match rest.split_once("/k_h=") {
                None => own,
                Some((_, v)) => v.parse().unwrap(),
            };
            if k_h == own || sweep.contains(&k_h) {
                pts.push((value(m, "cycle_time"), value(m, "hd_gap_mean_sigma")));
                if value(m, "cycle_time") > value(ns, "cycle_time") {
                    best = best.max(closed_on_worse(m));
                }
            } else {
                refined_runs += 1;
            }
        }
        assert_eq!(pts.len(), 10, "{law}: 5 K_H × 2 K_Ḣ");
        best_closed = best_closed.min(best);
        fronts.insert(law, envelope(pts));
    }
    assert!(
        refined_runs > 0,
        "refinement added points the grid leaves out"
    );
    let least = ["ts_g", "ts_gh"]
        .iter()
        .map(|m| lower_share(&fronts["ts_hd"], &fronts[m]))
        .fold(f64::INFINITY, f64::min);

    let claims: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let rows = claims["lwr_paper_family"].as_array().unwrap();
    let tuned = rows.iter().find(|r| r["id"] == "3_tuned").unwrap();
    assert_eq!(tuned["n"], 1);
    assert!(
        (tuned["median"].as_f64().unwrap() - least).abs() < 1e-12,
        "{} vs {least}",
        tuned["median"]
    );
    assert_eq!(tuned["fraction"].as_f64().unwrap(), f64::from(least == 1.0));
    // the claim at one K_Ḣ is judged on fewer points, and refinement is a sensitivity value
    let sens = tuned["across"]["sensitivity"].as_array().unwrap();
    let values: Vec<(&str, &str)> = sens
        .iter()
        .map(|s| (s["axis"].as_str().unwrap(), s["value"].as_str().unwrap()))
        .collect();
    assert_eq!(
        values,
        [
            ("points", "declared grid"),
            ("points", "with refinement"),
            ("tolerance", "0 %"),
            ("tolerance", "2 %"),
            ("tolerance", "5 %")
        ]
    );
    let numbers = tuned["numbers"].as_str().unwrap();
    assert!(numbers.contains("of 10"), "{numbers}");

    // claim 2 at each law's best run of the same grid: the least over the laws of the share closed on the
    // worse of 1→3 and 3→4
    let two = rows.iter().find(|r| r["id"] == "2_tuned").unwrap();
    assert!(
        (two["median"].as_f64().unwrap() - best_closed).abs() < 1e-12,
        "{} vs {best_closed}",
        two["median"]
    );
    assert_eq!(
        two["fraction"].as_f64().unwrap(),
        f64::from(best_closed >= 0.25)
    );
    let numbers = two["numbers"].as_str().unwrap();
    assert!(numbers.contains("at best of 10 runs"), "{numbers}");
    // the fidelity table's row of gains per geometry: each claim at the file's gains → at each law's best
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    let row = readme
        .lines()
        .find(|l| l.contains("each law at its best of the same grid on each geometry"))
        .expect("a fidelity row of gains per geometry");
    let holds = |id: &str| {
        let r = rows.iter().find(|r| r["id"] == id).unwrap();
        format!("{:.0} % of 1", 100.0 * r["fraction"].as_f64().unwrap())
    };
    for (a, b) in [("2", "2_tuned"), ("3", "3_tuned")] {
        let pair = format!("claim {a}: {} → {}", holds(a), holds(b));
        assert!(row.contains(&pair), "{pair} in {row}");
    }
}
