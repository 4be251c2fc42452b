//! End-to-end runs of the LWR experiment: determinism, α bounds, geometry preserved by time scaling.

use std::path::Path;
use tsbench::run::{run, CaseResult};
use tsbench::study::{load_experiment, LoadedExperiment};

fn load(name: &str) -> LoadedExperiment {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{name}.toml"));
    load_experiment(&file).unwrap()
}

/// Run the case of `method` at the file's own parameters.
fn run_method(l: &LoadedExperiment, method: &str) -> CaseResult {
    let case = l
        .cases
        .iter()
        .find(|c| c.key.method == method && c.key.sweep.is_empty())
        .unwrap();
    run(&l.model, case).unwrap()
}

#[test]
fn time_scaling_runs_are_deterministic_bounded_and_keep_the_geometry() {
    let l = load("lwr_pick_place");
    let ns = run_method(&l, "ns");
    let a = run_method(&l, "ts_hd");
    let b = run_method(&l, "ts_hd");
    assert_eq!(a.metrics.len(), b.metrics.len());
    for (k, v) in &a.metrics {
        assert_eq!(
            v.to_bits(),
            b.metrics[k].to_bits(),
            "{k} differs between identical runs"
        );
    }
    let am = &a.metrics;
    assert!(am["alpha_observed_min"] >= l.settings.scaling.alpha_min - 1e-12);
    assert!(a
        .samples
        .iter()
        .all(|s| s.alpha <= 1.0 && s.alpha >= l.settings.scaling.alpha_min));
    // α continuous: per-step change bounded by the filter
    let max_jump = a
        .samples
        .windows(2)
        .map(|w| (w[1].alpha - w[0].alpha).abs())
        .fold(0.0, f64::max);
    assert!(max_jump < 0.05, "α jumps by {max_jump}");
    assert!(
        am["cycle_time"] > ns.metrics["cycle_time"],
        "time scaling costs time"
    );
    assert!(
        am["h_mean_sigma"] < ns.metrics["h_mean_sigma"],
        "and lowers the mean reflected mass"
    );
    assert!(
        am["path_dev_max"] < 2.0 * ns.metrics["path_dev_max"].max(1e-4),
        "geometry kept: {}",
        am["path_dev_max"]
    );
    assert_eq!(am["hd_fail_count"], 0.0);
}

#[test]
fn planar4r_hierarchy_both_levels_converge_and_time_scaling_keeps_them_closer() {
    let l = load("planar4r_hierarchy");
    let ns = run_method(&l, "ns");
    let ts = run_method(&l, "ts_hd");
    let again = run_method(&l, "ts_hd");
    for (k, v) in &ts.metrics {
        assert_eq!(
            v.to_bits(),
            again.metrics[k].to_bits(),
            "{k} not deterministic"
        );
    }
    for r in [&ns, &ts] {
        assert!(
            r.metrics["h2_converge_time"].is_finite(),
            "{}: level 2 converges",
            r.id
        );
        assert!(
            r.metrics["h3_converge_time"].is_finite(),
            "{}: level 3 converges",
            r.id
        );
    }
    assert!(ts.metrics["h2_gap_mean_sigma"] < ns.metrics["h2_gap_mean_sigma"]);
    assert!(ts.metrics["h3_gap_mean_sigma"] < ns.metrics["h3_gap_mean_sigma"]);
    assert!(ts
        .samples
        .iter()
        .all(|s| (l.settings.scaling.alpha_min..=1.0).contains(&s.alpha)));
    assert!(ts.metrics["path_dev_max"] < 1e-4);
}

#[test]
fn every_metric_in_the_golden_file_is_defined() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/metrics.json");
    let golden = tsbench::study::read_golden(&file).unwrap();
    let mut undefined = std::collections::BTreeSet::new();
    for metrics in golden.values() {
        for k in metrics.keys() {
            if tsbench::run::metrics::definition_of(k).is_none() {
                undefined.insert(k.clone());
            }
        }
    }
    assert!(
        undefined.is_empty(),
        "metrics without a definition: {undefined:?}"
    );
    for d in tsbench::run::metrics::DEFINITIONS {
        assert!(
            !d.definition.contains('|'),
            "{}: a pipe breaks the table",
            d.key
        );
    }
}

#[test]
fn sigma_weighted_rising_fraction_is_recomputable_from_the_trace() {
    let l = load("lwr_pick_place");
    let ns = run_method(&l, "ns");
    for k in 0..ns.segment_labels.len() {
        let moving: Vec<_> = ns
            .samples
            .iter()
            .filter(|s| s.segment == k && s.moving)
            .collect();
        let (mut rising, mut total) = (0.0, 0.0);
        for w in moving.windows(2) {
            let ds = w[1].sigma - w[0].sigma;
            total += ds;
            if w[0].hdot > 0.0 {
                rising += ds;
            }
        }
        let metric = ns.metrics[&format!("hdot_pos_frac_sigma@seg{}", k + 1)];
        assert!((metric - rising / total).abs() < 1e-12, "segment {k}");
        // weighting by σ, not by time, is what the paper's plot over σ shows
        let by_time = ns.metrics[&format!("hdot_pos_frac@seg{}", k + 1)];
        assert!(metric.is_finite() && by_time.is_finite());
    }
}

/// Load `name` with overrides.
fn load_with(name: &str, sets: &[&str]) -> Result<LoadedExperiment, tsbench::Error> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{name}.toml"));
    let overrides: Vec<tsbench::study::Override> =
        sets.iter().map(|s| s.parse().unwrap()).collect();
    tsbench::study::load_with(&[file], &Default::default(), &overrides).map(|mut v| v.remove(0))
}

#[test]
fn the_deadline_law_meets_its_budget_where_the_criterion_wants_more_time() {
    // with K_H = 1024 TS_Hd alone takes ≈ 14.6 s on the LWR path (nominal 6.0 s); the budget wins
    for (name, sets, budget, wants_more) in [
        (
            "lwr_pick_place",
            vec![
                r#"methods=["ts_deadline"]"#,
                "sweeps=[]",
                "variants=[]",
                "scaling.laws.ts_deadline.budget=7.0",
            ],
            7.0,
            true,
        ),
        // on the 4R the criterion reaches its minimum before the budget is spent
        (
            "planar4r_hierarchy",
            vec![r#"methods=["ts_deadline"]"#, "sweeps=[]"],
            2.8,
            false,
        ),
    ] {
        let l = load_with(name, &sets).unwrap();
        let r = run(&l.model, &l.cases[0]).unwrap();
        let t = r.metrics["cycle_time"];
        assert_eq!(r.metrics["cycle_time_budget"], budget);
        assert!(
            t <= budget,
            "{name}: cycle time {t} over the budget {budget}"
        );
        if wants_more {
            assert!(
                t > 0.97 * budget,
                "{name}: the slack is spent ({t} of {budget} s)"
            );
        }
    }
    // a budget below nominal + the filter margin is refused with the nominal time
    let err = load_with(
        "lwr_pick_place",
        &[
            r#"methods=["ts_deadline"]"#,
            "sweeps=[]",
            "variants=[]",
            "scaling.laws.ts_deadline.budget=5.9",
        ],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.contains("`scaling.laws.ts_deadline`") && err.contains("nominal cycle time 5.99"),
        "{err}"
    );
    let err = load_with(
        "lwr_pick_place",
        &[
            r#"methods=["ts_deadline"]"#,
            "sweeps=[]",
            "variants=[]",
            "scaling.laws.ts_deadline.budget_pct=30.0",
        ],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("exactly one of `budget`"), "{err}");
}
