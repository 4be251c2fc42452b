//! Front refinement (`[refine]`, `refine = true` on a sweep): points are added where neighbouring sweep points
//! lie more than `max_gap` apart in cycle time, deterministically, and only by a whole run.

use std::path::Path;
use tsbench::study::{load_with, run_cases_cached, Override};

fn run(refine: bool, rounds: usize) -> Vec<(String, f64, f64)> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/planar4r_hierarchy.toml");
    let sets = [
        r#"methods=["ts_hd"]"#.to_string(),
        "variants=[]".to_string(),
        r#"sweeps=[{method="ts_hd",axes={"scaling.laws.ts_hd.k_h"=[1.0,60.0]},refine=true}]"#
            .to_string(),
        format!("refine={{max_gap=0.15,rounds={rounds}}}"),
    ];
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    let loaded = load_with(&[file], &Default::default(), &overrides).unwrap();
    let results = run_cases_cached(&loaded, false, None, refine).unwrap();
    let mut out: Vec<(String, f64, f64)> = results
        .iter()
        .map(|r| {
            let k_h = r.key.sweep.first().map(|s| s.1).unwrap_or(10.0);
            (r.id.clone(), k_h, r.metrics["cycle_time"])
        })
        .collect();
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

#[test]
fn refinement_adds_deterministic_points_where_the_front_is_coarse() {
    let declared = run(false, 2);
    assert_eq!(declared.len(), 3, "base and two sweep points: {declared:?}");
    let widest = |f: &[(String, f64, f64)]| {
        f.windows(2)
            .map(|w| (w[1].2 - w[0].2).abs())
            .fold(0.0, f64::max)
    };
    assert!(widest(&declared) > 0.15, "the case must need refinement");
    let refined = run(true, 2);
    assert!(refined.len() > declared.len(), "{refined:?}");
    // the declared points are still there, with the same numbers
    for d in &declared {
        let r = refined.iter().find(|r| r.0 == d.0).unwrap();
        assert_eq!(r.2.to_bits(), d.2.to_bits());
    }
    for (id, k_h, _) in refined
        .iter()
        .filter(|r| !declared.iter().any(|d| d.0 == r.0))
    {
        // an added point: three significant digits in its id
        assert!(id.ends_with(&format!("k_h={k_h:?}")), "{id}");
        assert_eq!(format!("{k_h:.2e}").parse::<f64>().unwrap(), *k_h, "{id}");
    }
    assert!(widest(&refined) < widest(&declared));
    // a third round refines further; two runs give the same cases and numbers
    let more = run(true, 3);
    assert!(more.len() >= refined.len());
    let again = run(true, 2);
    assert_eq!(
        refined
            .iter()
            .map(|r| (r.0.clone(), r.2.to_bits()))
            .collect::<Vec<_>>(),
        again
            .iter()
            .map(|r| (r.0.clone(), r.2.to_bits()))
            .collect::<Vec<_>>()
    );
}
