//! Extending tsbench: the joint-limit criterion was added as one file (`src/criteria/joint_limits.rs`) and one
//! registry line; this test checks that it is found by name, that its gradient is right, and that an experiment
//! runs the paper's methods on it unchanged.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use std::path::Path;
use tsbench::control::{TaskSpace, TaskTerms};
use tsbench::criteria::{criterion_by_name, names};

#[test]
fn joint_limit_criterion_is_registered_with_a_correct_gradient() {
    assert!(names().contains(&"joint_limits"));
    let crit = criterion_by_name("joint_limits").unwrap();
    let model = robot("lwr4");
    let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
    let mut rng = Rng::new(61);
    let mut grad = DVector::zeros(7);
    let mut g2 = DVector::zeros(7);
    for _ in 0..5 {
        let q = rng.vector(7, -1.5, 1.5);
        terms.update_configuration(&model, &q).unwrap();
        let h = crit
            .evaluate(&model, &mut terms, &Vector3::x(), &mut grad)
            .unwrap();
        assert!(h > 0.0);
        for k in 0..7 {
            let eps = 1e-6;
            let mut hs = [0.0; 2];
            for (s, sign) in [-1.0, 1.0].iter().enumerate() {
                let mut qk = q.clone();
                qk[k] += sign * eps;
                terms.update_configuration(&model, &qk).unwrap();
                hs[s] = crit
                    .evaluate(&model, &mut terms, &Vector3::x(), &mut g2)
                    .unwrap();
            }
            assert!((grad[k] - (hs[1] - hs[0]) / (2.0 * eps)).abs() < 1e-8);
        }
    }
}

#[test]
fn an_experiment_runs_the_laws_on_the_new_criterion() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let text = text[..text.find("[[sweeps]]").unwrap()]
        .replace(
            r#"criterion = "reflected_mass""#,
            r#"criterion = "joint_limits""#,
        )
        .replace("start_at_minimum = true", "start_at_minimum = false");
    let text = {
        let a = text.find("methods = [").unwrap();
        let b = a + text[a..].find(']').unwrap() + 1;
        format!("{}methods = [\"ns\", \"ts_hd\"]{}", &text[..a], &text[b..])
    };
    let file = std::env::temp_dir().join(format!("tsbench-extending-{}.toml", std::process::id()));
    std::fs::write(&file, text).unwrap();
    let loaded = tsbench::study::load(std::slice::from_ref(&file)).unwrap();
    let cases = tsbench::study::run_cases(&loaded, false).unwrap();
    assert_eq!(cases.len(), 2);
    for c in &cases {
        assert!(
            c.metrics["h_mean_sigma"].is_finite() && c.metrics["hd_fail_count"] == 0.0,
            "{}",
            c.id
        );
    }
    assert!(
        cases[1].metrics["hd_gap_mean_sigma"] <= cases[0].metrics["hd_gap_mean_sigma"],
        "TS_Hd keeps closer to H_d"
    );
}
