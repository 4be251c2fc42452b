//! `scaling.in_rests`: under "scale" a law's α also runs the clock through the rests (a rest lasts rest/α);
//! under "nominal" every rest lasts exactly its nominal time, for every clock method, and the motion is untouched.

use std::path::Path;
use tsbench::run::{run, CaseResult};
use tsbench::study::{LoadedExperiment, Override};

fn load(in_rests: &str, methods: &str) -> LoadedExperiment {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let overrides: Vec<Override> = [
        format!("methods={methods}"),
        "sweeps=[]".to_string(),
        "variants=[]".to_string(),
        format!("scaling.in_rests=\"{in_rests}\""),
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    tsbench::study::load_with(&[file], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

fn run_method(l: &LoadedExperiment, method: &str) -> CaseResult {
    let case = l.cases.iter().find(|c| c.key.method == method).unwrap();
    run(&l.model, case).unwrap()
}

/// Time spent in each rest [s] (samples standing before a segment's motion, one control period each), and the
/// largest |α − 1| among them.
fn rest_durations(r: &CaseResult, segments: usize, dt: f64) -> (Vec<f64>, f64) {
    let mut durations = vec![0.0; segments];
    let mut off = 0.0_f64;
    for s in r.samples.iter().filter(|s| !s.moving && s.sigma < 1.0) {
        durations[s.segment] += dt;
        off = off.max((s.alpha - 1.0).abs());
    }
    (durations, off)
}

#[test]
fn nominal_rests_last_their_nominal_time_and_scaled_rests_do_not() {
    let scaled = load("scale", r#"["ts_g"]"#);
    let nominal = load("nominal", r#"["ts_g","ts_hd","constant"]"#);
    let dt = nominal.settings.dt;
    let rest = nominal.settings.path.rest;
    let segments = nominal.settings.path.points.len() - 1;
    assert!(rest > 0.0 && segments > 1);
    let (d_scaled, off_scaled) = rest_durations(&run_method(&scaled, "ts_g"), segments, dt);
    assert!(
        off_scaled > 0.05 && d_scaled.iter().any(|d| *d > rest + 0.02),
        "the check must see a law that slows in a rest: {d_scaled:?}, |α − 1| ≤ {off_scaled}"
    );
    for method in ["ts_g", "ts_hd", "constant"] {
        let r = run_method(&nominal, method);
        let (d, off) = rest_durations(&r, segments, dt);
        assert_eq!(off, 0.0, "{method}: α = 1 in every rest");
        for (k, d) in d.iter().enumerate() {
            assert!(
                (d - rest).abs() <= 1.5 * dt,
                "{method}: rest before segment {k} lasts {d} s, nominal {rest} s"
            );
        }
        assert!(
            r.samples.iter().any(|s| s.moving && s.alpha < 0.99),
            "{method} still slows while moving"
        );
    }
}

#[test]
fn the_constant_while_moving_matches_its_reference_with_nominal_rests() {
    // the reference scales its rests (the file's rule); the constant while moving keeps them nominal
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let overrides: Vec<Override> = [
        r#"methods=["ts_g","constant_matched","constant_matched_moving"]"#,
        "sweeps=[]",
        "variants=[]",
        r#"baselines.constant_matched={reference="ts_g"}"#,
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let l2 = tsbench::study::load_with(&[file], &Default::default(), &overrides)
        .unwrap()
        .remove(0);
    let results =
        tsbench::study::run_cases_cached(std::slice::from_ref(&l2), false, None, true).unwrap();
    let by = |m: &str| results.iter().find(|r| r.key.method == m).unwrap();
    let (g, scaled, moving) = (
        by("ts_g"),
        by("constant_matched"),
        by("constant_matched_moving"),
    );
    let t = g.metrics["cycle_time"];
    for r in [scaled, moving] {
        assert!((r.metrics["cycle_time"] - t).abs() <= 1e-3, "{}", r.id);
    }
    let dt = l2.settings.dt;
    let rest = l2.settings.path.rest;
    let segments = l2.settings.path.points.len() - 1;
    let (d, off) = rest_durations(moving, segments, dt);
    assert_eq!(off, 0.0);
    assert!(d.iter().all(|d| (d - rest).abs() <= 1.5 * dt), "{d:?}");
    let (d, _) = rest_durations(scaled, segments, dt);
    assert!(d.iter().all(|d| *d > rest + 0.01), "scaled rests {d:?}");
    // the same cycle time from a slower motion: its constant is the smaller one
    assert!(moving.metrics["matched_c"] < scaled.metrics["matched_c"]);
}
