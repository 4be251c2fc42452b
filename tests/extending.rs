//! Extending tsbench: the joint-limit criterion (`src/criteria/joint_limits.rs`), the synchronisation-only law
//! (`src/laws/ts_sync.rs`) and the switch-triggered slowdown baseline (`src/methods/switch_slowdown.rs`) were each
//! added as one file and one registry line; these tests check that they are
//! found by name, that the criterion's gradient is right, and that experiments run them unchanged.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use std::path::Path;
use tsbench::control::criteria::{criterion_by_name, names};
use tsbench::control::{TaskSpace, TaskTerms};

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

#[test]
fn a_registered_law_runs_as_a_method() {
    assert!(tsbench::scaling::laws::names().contains(&"ts_sync"));
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let text = text[..text.find("[[sweeps]]").unwrap()].to_string();
    let a = text.find("methods = [").unwrap();
    let b = a + text[a..].find(']').unwrap() + 1;
    let with = format!(
        "{}methods = [\"ns\", \"ts_sync\"]{}",
        &text[..a],
        &text[b..]
    );
    let file =
        std::env::temp_dir().join(format!("tsbench-extending-law-{}.toml", std::process::id()));
    std::fs::write(&file, &with).unwrap();
    let loaded = tsbench::study::load(std::slice::from_ref(&file)).unwrap();
    let cases = tsbench::study::run_cases(&loaded, false).unwrap();
    let (ns, sync) = (&cases[0], &cases[1]);
    assert!(
        sync.metrics["cycle_time"] > ns.metrics["cycle_time"],
        "the law slows the robot down"
    );
    assert!(sync.metrics["alpha_min"] >= 0.3 - 1e-12);
    // without its gains table the experiment is rejected, naming the key
    let without = with.replace("laws = { ts_sync = { k_h = 0.0, k_hdot = 0.5 } }", "");
    std::fs::write(&file, &without).unwrap();
    let err = tsbench::study::load(std::slice::from_ref(&file))
        .err()
        .unwrap();
    assert!(err.contains("scaling.laws.ts_sync"), "{err}");
}

#[test]
fn a_registered_baseline_runs_as_a_method() {
    assert!(tsbench::methods::names().contains(&"switch_slowdown"));
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/lwr_pick_place.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let text = text[..text.find("[[sweeps]]").unwrap()].to_string();
    let a = text.find("methods = [").unwrap();
    let b = a + text[a..].find(']').unwrap() + 1;
    let with = format!(
        "{}methods = [\"ns\", \"switch_slowdown\"]{}",
        &text[..a],
        &text[b..]
    );
    let file = std::env::temp_dir().join(format!(
        "tsbench-extending-baseline-{}.toml",
        std::process::id()
    ));
    std::fs::write(&file, &with).unwrap();
    let loaded = tsbench::study::load(std::slice::from_ref(&file)).unwrap();
    let cases = tsbench::study::run_cases(&loaded, false).unwrap();
    let (ns, slow) = (&cases[0], &cases[1]);
    assert!(slow.metrics["cycle_time"] > ns.metrics["cycle_time"]);
    assert!(slow.metrics["alpha_min"] >= 0.3 - 1e-12);
    let jump = slow
        .samples
        .windows(2)
        .map(|w| (w[1].alpha - w[0].alpha).abs())
        .fold(0.0, f64::max);
    assert!(jump < 0.05, "smooth activation: {jump}");
}
