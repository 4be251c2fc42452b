//! End-to-end runs of the LWR experiment: determinism, α bounds, geometry preserved by time scaling.

use std::path::Path;
use tsbench::run::run_case;
use tsbench::study::experiment::ExperimentFile;

fn setup() -> (ExperimentFile, tsbench::Model, std::path::PathBuf) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let exp = ExperimentFile::load(&file).unwrap();
    let mut model = tsbench::robot::urdf::load_robot(&exp.robot).unwrap();
    model.armature = exp.armature.clone().unwrap();
    (exp, model, file)
}

#[test]
fn time_scaling_runs_are_deterministic_bounded_and_keep_the_geometry() {
    let (exp, model, file) = setup();
    let ns = run_case(&exp, &model, "ns", &file).unwrap();
    let a = run_case(&exp, &model, "ts_hd", &file).unwrap();
    let b = run_case(&exp, &model, "ts_hd", &file).unwrap();
    assert_eq!(a.metrics.len(), b.metrics.len());
    for (k, v) in &a.metrics {
        assert_eq!(
            v.to_bits(),
            b.metrics[k].to_bits(),
            "{k} differs between identical runs"
        );
    }
    let am = &a.metrics;
    assert!(am["alpha_min"] >= exp.scaling.alpha_min - 1e-12);
    assert!(a
        .samples
        .iter()
        .all(|s| s.alpha <= 1.0 && s.alpha >= exp.scaling.alpha_min));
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
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/planar4r_hierarchy.toml");
    let exp = ExperimentFile::load(&file).unwrap();
    let model = tsbench::robot::urdf::load_robot(&exp.robot).unwrap();
    let ns = tsbench::run::run(&exp, &model, "ns", &file).unwrap();
    let ts = tsbench::run::run(&exp, &model, "ts_hd", &file).unwrap();
    let again = tsbench::run::run(&exp, &model, "ts_hd", &file).unwrap();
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
        .all(|s| (exp.scaling.alpha_min..=1.0).contains(&s.alpha)));
    assert!(ts.metrics["path_dev_max"] < 1e-4);
}
