//! CRBA: against RNEA columns, the planar 4R closed form and the spec's LWR reference values.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use tsbench::robot::algorithms;
use tsbench::Data;

#[test]
fn crba_equals_rnea_columns_on_every_robot() {
    let mut rng = Rng::new(7);
    for (name, model) in all_robots() {
        let n = model.nv;
        let mut data = Data::new(&model);
        for _ in 0..5 {
            let q = rng.vector(n, -2.0, 2.0);
            let m = algorithms::crba(&model, &mut data, &q).clone();
            let zero = DVector::zeros(n);
            let g = algorithms::gravity(&model, &mut data, &q).clone();
            let mut from_rnea = DMatrix::zeros(n, n);
            for j in 0..n {
                let mut e = DVector::zeros(n);
                e[j] = 1.0;
                let col = algorithms::rnea(&model, &mut data, &q, &zero, &e) - &g;
                from_rnea.set_column(j, &col);
            }
            let err = max_abs_diff(&m, &from_rnea);
            assert!(
                err < 1e-12,
                "{name}: CRBA vs RNEA columns differ by {err:e}"
            );
            assert!(
                m.clone().cholesky().is_some(),
                "{name}: M not positive definite"
            );
            assert!(
                max_abs_diff(&m, &m.transpose()) == 0.0,
                "{name}: M not symmetric"
            );
        }
    }
}

/// Closed-form M(q) of the planar 4R with point masses at link centres (paper Sec. V-B).
fn planar4r_mass_matrix(q: &DVector<f64>) -> DMatrix<f64> {
    let (l, m) = (0.5, 0.5);
    let n = 4;
    let phi: Vec<f64> = (0..n).map(|k| q.iter().take(k + 1).sum()).collect();
    let mu = |k: usize| m * (n - 1 - k) as f64; // mass outboard of link k
    let a = |k: usize, p: usize| -> f64 {
        if k == p {
            l * l * (m / 4.0 + mu(k))
        } else {
            let (lo, hi) = (k.min(p), k.max(p));
            let _ = lo;
            l * l * (m / 2.0 + mu(hi))
        }
    };
    DMatrix::from_fn(n, n, |j, lcol| {
        let mut s = 0.0;
        for k in j..n {
            for p in lcol..n {
                s += a(k, p) * (phi[k] - phi[p]).cos();
            }
        }
        s
    })
}

#[test]
fn planar4r_closed_form_and_reference_values() {
    let model = robot("planar4r");
    let q0 = deg(&[135.0, -90.0, -45.0, -45.0]);
    let m = mass_matrix(&model, &q0);
    let row1 = [0.838388, 0.627221, 0.213388, 0.012944];
    for (c, v) in row1.iter().enumerate() {
        assert!(
            (m[(0, c)] - v).abs() < 5e-7,
            "M[0,{c}] = {} vs {v}",
            m[(0, c)]
        );
    }
    assert!((m[(3, 3)] - 0.031250).abs() < 5e-7);
    let mut rng = Rng::new(11);
    for _ in 0..20 {
        let q = rng.vector(4, -3.0, 3.0);
        let err = max_abs_diff(&mass_matrix(&model, &q), &planar4r_mass_matrix(&q));
        assert!(err < 1e-12, "closed form differs by {err:e}");
    }
}

#[test]
fn lwr4_reference_mass_matrix_diagonal() {
    let model = robot("lwr4");
    let m = mass_matrix(&model, &deg(&[0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0]));
    let diag = [1.3064, 2.2496, 0.3430, 0.4306, 0.0089, 0.0032, 4.7e-5];
    for (i, d) in diag.iter().enumerate() {
        // the spec rounds to 4 decimals (2 significant digits for M77)
        let tol = if i == 6 { 0.05e-5 } else { 0.5e-4 };
        assert!(
            (m[(i, i)] - d).abs() <= tol,
            "M[{i},{i}] = {} vs {d}",
            m[(i, i)]
        );
    }
    assert!(
        (model.total_mass() - 13.7).abs() < 0.05,
        "moving mass {}",
        model.total_mass()
    );
}

#[test]
fn armature_adds_to_the_diagonal_only() {
    let mut model = robot("lwr4");
    let q = deg(&[10.0, 30.0, -20.0, -60.0, 15.0, 60.0, 5.0]);
    let m0 = mass_matrix(&model, &q);
    model.armature = vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
    let m1 = mass_matrix(&model, &q);
    let diff = &m1 - &m0;
    assert!(
        max_abs_diff(
            &diff,
            &DMatrix::from_diagonal(&DVector::from_vec(model.armature.clone()))
        ) < 1e-15
    );
}
