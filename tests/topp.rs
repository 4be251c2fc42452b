//! The time-optimal parameterisation (`scaling::topp`) against toppra, an independent TOPP-RA implementation
//! (`tests/fixtures/toppra_lwr4.json`, made by `scripts/make_toppra_fixture.py` with Pinocchio's dynamics): the
//! same controllable sets, the same profile and the same traversal time on an LWR IV joint path at the URDF's
//! effort and velocity limits; and the profile meets every limit it was given.

mod common;
use common::*;
use nalgebra::DVector;
use serde_json::Value;
use tsbench::robot::algorithms;
use tsbench::scaling::topp::{time_optimal, JointPath, ToppStatus};
use tsbench::Data;

fn fixture() -> Value {
    let p =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/toppra_lwr4.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn vectors(v: &Value, order: &[usize]) -> Vec<DVector<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|row| {
            let r: Vec<f64> = row
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            DVector::from_iterator(order.len(), order.iter().map(|&k| r[k]))
        })
        .collect()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The fixture's path in the model's joint order.
fn load() -> (tsbench::Model, JointPath, Value) {
    let model = robot("lwr4");
    let f = fixture();
    let names: Vec<&str> = f["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    let order: Vec<usize> = model
        .joint_names
        .iter()
        .map(|n| names.iter().position(|m| m == n).unwrap())
        .collect();
    let path = JointPath {
        s: numbers(&f["s"]),
        q: vectors(&f["q"], &order),
        dq: vectors(&f["dq"], &order),
        ddq: vectors(&f["ddq"], &order),
    };
    (model, path, f)
}

#[test]
fn the_profile_and_time_equal_toppras() {
    let (model, path, f) = load();
    let ToppStatus::Solved { x, duration, .. } = time_optimal(&model, &path) else {
        panic!("the fixture path is feasible in toppra");
    };
    let reference = numbers(&f["x"]);
    let scale = reference.iter().cloned().fold(0.0, f64::max);
    for (i, (a, b)) in x.iter().zip(&reference).enumerate() {
        // toppra keeps each step a hair (≈1e-8) inside the controllable set for robustness
        assert!(
            (a - b).abs() <= 1e-6 * scale,
            "grid point {i}: x = {a}, toppra {b}"
        );
    }
    let t_ref = f["duration"].as_f64().unwrap();
    assert!(
        (duration - t_ref).abs() <= 1e-6 * t_ref,
        "duration {duration} s, toppra {t_ref} s"
    );
}

#[test]
fn the_profile_meets_every_limit() {
    let (model, path, _) = load();
    let ToppStatus::Solved { x, .. } = time_optimal(&model, &path) else {
        panic!("feasible");
    };
    let mut data = Data::new(&model);
    let last = path.s.len() - 1;
    let mut binding = 0;
    for i in 0..last {
        let u = (x[i + 1] - x[i]) / (2.0 * (path.s[i + 1] - path.s[i]));
        let sd = x[i].sqrt();
        let qd = &path.dq[i] * sd;
        let qdd = &path.dq[i] * u + &path.ddq[i] * x[i];
        let tau = algorithms::rnea(&model, &mut data, &path.q[i], &qd, &qdd).clone();
        let mut worst: f64 = 0.0;
        for j in 0..model.nv {
            let t = tau[j].abs() / model.effort_limits[j];
            let v = qd[j].abs() / model.velocity_limits[j];
            assert!(
                t <= 1.0 + 1e-9,
                "grid point {i}, joint {j}: |τ|/τ_max = {t}"
            );
            assert!(
                v <= 1.0 + 1e-9,
                "grid point {i}, joint {j}: |q̇|/q̇_max = {v}"
            );
            worst = worst.max(t).max(v);
        }
        if worst > 1.0 - 1e-6 {
            binding += 1;
        }
    }
    // time-optimal: away from the two rests some limit binds at (almost) every grid point
    assert!(
        binding >= last - 2,
        "a limit binds at only {binding} of {last} grid points"
    );
}

#[test]
fn the_controllable_sets_equal_toppras_and_too_weak_a_robot_is_infeasible() {
    let (model, path, f) = load();
    let sets: Vec<(f64, f64)> = f["controllable_sets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| (k[0].as_f64().unwrap(), k[1].as_f64().unwrap()))
        .collect();
    let ToppStatus::Solved { controllable, .. } = time_optimal(&model, &path) else {
        panic!("feasible");
    };
    let scale = sets.iter().map(|k| k.1).fold(0.0, f64::max);
    assert_eq!(controllable.len(), sets.len());
    for (i, (mine, theirs)) in controllable.iter().zip(&sets).enumerate() {
        assert!(
            (mine.0 - theirs.0).abs() <= 1e-6 * scale && (mine.1 - theirs.1).abs() <= 1e-6 * scale,
            "grid point {i}: K = {mine:?}, toppra {theirs:?}"
        );
    }
    // at 1 % of the effort limits gravity alone exceeds them: no profile exists
    let mut weak = model.clone();
    weak.effort_limits.iter_mut().for_each(|t| *t *= 0.01);
    assert!(matches!(
        time_optimal(&weak, &path),
        ToppStatus::Infeasible { .. }
    ));
}
