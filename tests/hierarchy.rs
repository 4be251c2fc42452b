//! Hierarchy-consistent Jacobians on the planar 4R (levels: EE x/y, height of joint 3, one remaining DOF) and
//! on the LWR (pose, elbow): the properties of SPEC §6.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use tsbench::control::hierarchy::Hierarchy;
use tsbench::robot::algorithms;
use tsbench::{Data, Model};

fn build(model: &Model, q: &DVector<f64>, levels: &[(&str, &[usize])]) -> Hierarchy {
    let n = model.nv;
    let mut data = Data::new(model);
    algorithms::crba(model, &mut data, q);
    algorithms::factor_mass_matrix(&mut data).unwrap();
    let dims: Vec<usize> = levels.iter().map(|l| l.1.len()).collect();
    let mut h = Hierarchy::new(n, &dims);
    for (i, (frame, rows)) in levels.iter().enumerate() {
        let j = jacobian(model, q, model.frame_id(frame).unwrap());
        for (a, &r) in rows.iter().enumerate() {
            for c in 0..n {
                h.jac[i][(a, c)] = j[(r, c)];
            }
        }
    }
    h.update(&data.mass_matrix, &data.mass_factor).unwrap();
    h
}

fn check_properties(
    model: &Model,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    levels: &[(&str, &[usize])],
) {
    let n = model.nv;
    let h = build(model, q, levels);
    let m = mass_matrix(model, q);
    let minv = m.clone().try_inverse().unwrap();
    // stacked J̄ is square and invertible
    let mut jbar = DMatrix::zeros(n, n);
    let mut row = 0;
    for l in 0..h.levels() {
        jbar.view_mut((row, 0), (h.dims[l], n))
            .copy_from(&h.jbar[l]);
        row += h.dims[l];
    }
    assert_eq!(row, n);
    assert!(jbar.determinant().abs() > 1e-8, "J̄ singular");
    // J̄ M⁻¹ J̄ᵀ block diagonal, blocks = Λ̄_i⁻¹
    let lam = &jbar * &minv * jbar.transpose();
    let mut r0 = 0;
    for a in 0..h.levels() {
        let mut c0 = 0;
        for b in 0..h.levels() {
            let block = lam.view((r0, c0), (h.dims[a], h.dims[b]));
            if a == b {
                let inv = h.lambda_bar[a].clone().try_inverse().unwrap();
                assert!(max_abs_diff(&block.into_owned(), &inv) < 1e-9, "Λ̄_{a}");
            } else {
                assert!(
                    block.amax() < 1e-10,
                    "off-diagonal block ({a},{b}) = {}",
                    block.amax()
                );
            }
            c0 += h.dims[b];
        }
        r0 += h.dims[a];
    }
    // q̇ = Σ J̄_i^{M+} v_i
    let mut rebuilt = DVector::zeros(n);
    for l in 0..h.levels() {
        let v = &h.jbar[l] * qd;
        rebuilt += &h.jbar_pinv[l] * v;
    }
    assert!((rebuilt - qd).amax() < 1e-10);
    // projectors: N_i equals I − (J^A)^{M+} J^A, and the last one vanishes
    let mut stacked = DMatrix::zeros(0, n);
    for (i, jl) in h.jac.iter().enumerate() {
        stacked = DMatrix::from_rows(&stacked.row_iter().chain(jl.row_iter()).collect::<Vec<_>>());
        let a = &stacked * &minv * stacked.transpose();
        let direct = DMatrix::identity(n, n)
            - &minv * stacked.transpose() * a.try_inverse().unwrap() * &stacked;
        assert!(max_abs_diff(&direct, &h.null_proj[i]) < 1e-9, "N_{i}");
    }
    assert!(h.null_proj[h.levels() - 1].amax() < 1e-9);
}

#[test]
fn planar4r_three_levels() {
    let model = robot("planar4r");
    let mut rng = Rng::new(51);
    check_properties(
        &model,
        &deg(&[135.0, -90.0, -45.0, -45.0]),
        &rng.vector(4, -1.0, 1.0),
        &[("ee", &[0, 1]), ("link3", &[1])],
    );
    for _ in 0..5 {
        let q = rng.vector(4, -2.5, 2.5);
        check_properties(
            &model,
            &q,
            &rng.vector(4, -1.0, 1.0),
            &[("ee", &[0, 1]), ("link3", &[1])],
        );
    }
}

#[test]
fn lwr_pose_and_elbow() {
    let mut model = robot("lwr4");
    model.armature = vec![0.01; 7];
    let mut rng = Rng::new(52);
    for _ in 0..5 {
        let q = rng.vector(7, -1.5, 1.5);
        check_properties(
            &model,
            &q,
            &rng.vector(7, -1.0, 1.0),
            &[("ee", &[0, 1, 2, 3, 4, 5])],
        );
        check_properties(
            &model,
            &q,
            &rng.vector(7, -1.0, 1.0),
            &[("ee", &[0, 1, 2]), ("link4", &[2])],
        );
    }
}
