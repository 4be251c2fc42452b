//! `null_space_mobility`: a criterion of the task coordinates alone cannot move in the null space (and is
//! flagged); the reflected mass can, also from a start at its null-space minimum.

use nalgebra::{DVector, Vector3};
use tsbench::control::criteria::{criterion_by_name, Criterion};
use tsbench::control::TaskTerms;
use tsbench::error::NumericError;
use tsbench::robot::model::Model;
use tsbench::run::setup::{null_space_mobility, IMMOBILE_CRITERION};
use tsbench::study::LoadedExperiment;

mod common;

/// H = ‖p‖², p the end-effector position (the task's first rows): a function of the task coordinates only.
struct DistanceFromBase;

impl Criterion for DistanceFromBase {
    fn name(&self) -> &'static str {
        "distance_from_base"
    }
    fn evaluate(
        &self,
        model: &Model,
        terms: &mut TaskTerms,
        _direction: &Vector3<f64>,
        grad: &mut DVector<f64>,
    ) -> Result<f64, NumericError> {
        let p = terms.pose.translation;
        let rows = terms.jac.nrows().min(3);
        grad.fill(0.0);
        for a in 0..rows {
            for j in 0..model.nv {
                grad[j] += 2.0 * p[a] * terms.jac[(a, j)];
            }
        }
        Ok((0..rows).map(|a| p[a] * p[a]).sum())
    }
}

fn load(file: &str) -> LoadedExperiment {
    common::load_experiment_with_methods(file, r#"["ns"]"#)
}

#[test]
fn a_criterion_of_the_task_coordinates_alone_cannot_move_and_is_flagged() {
    for file in ["lwr_pick_place.toml", "planar4r_scenarios.toml"] {
        let l = load(file);
        let case = &l.cases[0];
        let result = tsbench::run::run(&l.model, case).unwrap();
        let q0 = DVector::from_column_slice(&result.q_start);
        let u = tsbench::run::setup::build_path(&case.settings, &l.model).segments[0].direction();
        let fixed = null_space_mobility(&l.model, &case.settings, &DistanceFromBase, &q0, &u);
        assert!(fixed < 1e-9, "{file}: {fixed}");
        let reflected = criterion_by_name("reflected_mass").unwrap();
        let free = null_space_mobility(&l.model, &case.settings, reflected.as_ref(), &q0, &u);
        eprintln!("{file}: fixed {fixed:e}, reflected mass {free:e}");
        assert!(free > 1e-4, "{file}: {free}");
        // the run's own metric: its criterion, from its start (a null-space minimum where the file says so)
        let m = result.metrics["null_space_mobility"];
        assert!(m > IMMOBILE_CRITERION, "{file}: {m}");
    }
}
