//! `constant_matched`: the matched constant reproduces its reference's cycle time within the tolerance, the
//! study's reuse of the reference case gives bit-identical metrics to a standalone run, and the search on
//! 1/T(c) needs few runs.

use std::path::Path;
use tsbench::study::{LoadedExperiment, Override};

fn load(methods: &str) -> LoadedExperiment {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/planar4r_hierarchy.toml");
    let overrides: Vec<Override> = [format!("methods={methods}"), "sweeps=[]".to_string()]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    tsbench::study::load_with(&[file], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

#[test]
fn matched_constant_reuses_its_reference_and_matches_its_cycle_time() {
    let l = load(r#"["ts_hd","constant_matched"]"#);
    let results =
        tsbench::study::run_cases_cached(std::slice::from_ref(&l), false, None, true).unwrap();
    let by_method = |m: &str| results.iter().find(|r| r.key.method == m).unwrap();
    let reference = by_method("ts_hd");
    let matched = by_method("constant_matched");
    let t_ref = reference.metrics["cycle_time"];
    let t = matched.metrics["cycle_time"];
    assert!((t - t_ref).abs() <= 1e-3, "{t} vs {t_ref}");
    assert_eq!(matched.metrics["matched_cycle_error"], t - t_ref);
    let c = matched.metrics["matched_c"];
    assert!(c > l.settings.scaling.alpha_min && c < 1.0, "c = {c}");
    // c = 1 and the model's root T(1)/T*, at most one Illinois step after that
    assert!(
        matched.metrics["matched_runs"] <= 3.0,
        "{:?}",
        matched.metrics["matched_runs"]
    );
    // standalone (the reference simulated again inside the match): the same bits
    let case = l
        .cases
        .iter()
        .find(|c| c.key.method == "constant_matched")
        .unwrap();
    let alone = tsbench::run::run(&l.model, case).unwrap();
    assert_eq!(alone.metrics.len(), matched.metrics.len());
    for (k, v) in &alone.metrics {
        assert_eq!(v.to_bits(), matched.metrics[k].to_bits(), "{k}");
    }
}

#[test]
fn a_reference_with_other_settings_is_not_reused() {
    let l = load(r#"["ts_hd","constant_matched"]"#);
    let matched = l
        .cases
        .iter()
        .find(|c| c.key.method == "constant_matched")
        .unwrap();
    let reference = l.cases.iter().find(|c| c.key.method == "ts_hd").unwrap();
    assert!(matched.matched_reference_of(reference));
    assert!(!matched.matched_reference_of(matched));
    let mut other = reference.clone();
    other.settings.dt *= 0.5;
    assert!(!matched.matched_reference_of(&other));
    let mut other = reference.clone();
    other.key.scenario = Some(1);
    assert!(!matched.matched_reference_of(&other));
}
