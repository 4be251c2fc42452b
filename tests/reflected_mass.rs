//! Reflected mass: the spec's check values, the definition via M and J, and the analytic gradient vs finite
//! differences on every robot.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector, Vector3};
use tsbench::robot::algorithms;
use tsbench::{Data, Model};

fn reflected(model: &Model, q: &DVector<f64>, u: &Vector3<f64>) -> f64 {
    let mut data = Data::new(model);
    algorithms::crba(model, &mut data, q);
    algorithms::factor_mass_matrix(&mut data).unwrap();
    let j = jacobian(model, q, ee(model));
    algorithms::reflected_mass(&mut data, &j, u).unwrap()
}

#[test]
fn planar4r_check_values() {
    let model = robot("planar4r");
    let q0 = deg(&[135.0, -90.0, -45.0, -45.0]);
    assert!((reflected(&model, &q0, &Vector3::x()) - 0.1240).abs() < 0.5e-4);
    assert!((reflected(&model, &q0, &Vector3::y()) - 0.1853).abs() < 0.5e-4);
}

#[test]
fn matches_definition_with_explicit_inverse() {
    let model = robot("lwr4");
    let q = deg(&[10.0, 40.0, -20.0, -70.0, 30.0, 50.0, -10.0]);
    let u = Vector3::new(0.3, -0.5, 0.8).normalize();
    let m = mass_matrix(&model, &q);
    let jv: DMatrix<f64> = jacobian(&model, &q, ee(&model)).rows(0, 3).into_owned();
    let lambda = (u.transpose() * &jv * m.try_inverse().unwrap() * jv.transpose() * u)[(0, 0)];
    assert!((reflected(&model, &q, &u) - 1.0 / lambda).abs() < 1e-12);
}

#[test]
fn gradient_matches_central_differences() {
    let mut rng = Rng::new(31);
    for (name, mut model) in all_robots() {
        let n = model.nv;
        model.armature = (0..n).map(|i| 0.01 * i as f64).collect();
        let f = ee(&model);
        let mut data = Data::new(&model);
        let mut grad = DVector::zeros(n);
        for _ in 0..6 {
            let q = rng.vector(n, -2.0, 2.0);
            let u = Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            )
            .normalize();
            let u = if name == "planar4r" {
                Vector3::new(u.x, u.y, 0.0).normalize()
            } else {
                u
            };
            algorithms::crba(&model, &mut data, &q);
            algorithms::factor_mass_matrix(&mut data).unwrap();
            let j = jacobian(&model, &q, f);
            let mu = algorithms::reflected_mass_gradient(&model, &mut data, f, &j, &u, &mut grad)
                .unwrap();
            assert!((mu - reflected(&model, &q, &u)).abs() < 1e-12);
            let h = 1e-6;
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                let fd = (reflected(&model, &qp, &u) - reflected(&model, &qm, &u)) / (2.0 * h);
                assert!(
                    (grad[k] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{name}: ∂m_u/∂q_{k} = {} vs {fd}",
                    grad[k]
                );
            }
        }
    }
}
