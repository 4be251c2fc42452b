//! Frame Jacobian and J̇q̇ against finite differences of forward kinematics, and J̇q̇ against the closed-form
//! derivative of the world-aligned Jacobian.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector, Vector3};
use tsbench::robot::algorithms;
use tsbench::Data;

#[test]
fn jacobian_matches_finite_differences_of_pose() {
    let mut rng = Rng::new(21);
    let h = 1e-6;
    for (name, model) in all_robots() {
        let n = model.nv;
        let f = ee(&model);
        for _ in 0..5 {
            let q = rng.vector(n, -2.0, 2.0);
            let j = jacobian(&model, &q, f);
            for k in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                let (pp, rp) = pose(&model, &qp, f);
                let (pm, rm) = pose(&model, &qm, f);
                let dp = (pp - pm) / (2.0 * h);
                // small rotation R = exp([θ]×): vee((R − Rᵀ)/2) = sin|θ| θ/|θ|
                let d = (rp * rm.inverse()).into_inner();
                let w: Vector3<f64> = Vector3::new(
                    d[(2, 1)] - d[(1, 2)],
                    d[(0, 2)] - d[(2, 0)],
                    d[(1, 0)] - d[(0, 1)],
                ) / (4.0 * h);
                for r in 0..3 {
                    assert!((j[(r, k)] - dp[r]).abs() < 1e-8, "{name}: J_v[{r},{k}]");
                    assert!((j[(r + 3, k)] - w[r]).abs() < 1e-8, "{name}: J_w[{r},{k}]");
                }
            }
        }
    }
}

#[test]
fn jdot_qdot_matches_finite_differences_and_closed_form() {
    let mut rng = Rng::new(22);
    let h = 1e-6;
    for (name, model) in all_robots() {
        let n = model.nv;
        let f = ee(&model);
        let mut data = Data::new(&model);
        for _ in 0..5 {
            let q = rng.vector(n, -2.0, 2.0);
            let qd = rng.vector(n, -1.5, 1.5);
            let a = algorithms::frame_jdot_qdot(&model, &mut data, f, &q, &qd);
            // d/dt (J q̇) along q(t) = q + t q̇ at fixed q̇
            let jp = jacobian(&model, &(&q + &qd * h), f);
            let jm = jacobian(&model, &(&q - &qd * h), f);
            let fd: DVector<f64> = (jp - jm) * &qd / (2.0 * h);
            for r in 0..6 {
                assert!(
                    (a[r] - fd[r]).abs() < 1e-7 * (1.0 + fd.amax()),
                    "{name}: J̇q̇[{r}] {} vs {}",
                    a[r],
                    fd[r]
                );
            }
            // closed form: ∂J_v,j/∂q_k = z_k × J_v,j (k ⪯ j) or z_j × J_v,k; ∂z_j/∂q_k = z_k × z_j (k ⪯ j)
            algorithms::forward_kinematics(&model, &mut data, &q);
            let j = jacobian(&model, &q, f);
            let z = |i: usize| Vector3::new(j[(3, i)], j[(4, i)], j[(5, i)]);
            let jv = |i: usize| Vector3::new(j[(0, i)], j[(1, i)], j[(2, i)]);
            let mut lin = Vector3::zeros();
            let mut ang = Vector3::zeros();
            let chain = &model.support[model.frames[f].parent.unwrap()];
            for &jj in chain {
                for &k in chain {
                    if k <= jj {
                        lin += z(k).cross(&jv(jj)) * qd[k] * qd[jj];
                        ang += z(k).cross(&z(jj)) * qd[k] * qd[jj];
                    } else {
                        lin += z(jj).cross(&jv(k)) * qd[k] * qd[jj];
                    }
                }
            }
            for r in 0..3 {
                assert!(
                    (a[r] - lin[r]).abs() < 1e-10,
                    "{name}: closed-form J̇q̇ linear"
                );
                assert!(
                    (a[r + 3] - ang[r]).abs() < 1e-10,
                    "{name}: closed-form J̇q̇ angular"
                );
            }
        }
    }
}

#[test]
fn frames_fixed_to_the_base_have_zero_jacobian() {
    let model = robot("lwr4");
    let base = model.frame_id("base").unwrap();
    let j = jacobian(&model, &DVector::from_element(7, 0.3), base);
    assert_eq!(j, DMatrix::zeros(6, 7));
}
