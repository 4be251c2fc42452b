//! The shared Clarabel plumbing on small QPs with closed-form optima.

use nalgebra::{DMatrix, DVector};
use tsbench_baselines::{ConeBlock, CscBuilder, QpSettings, QpStatus, ReusableQp};

fn dense_qp(n: usize, cones: &[ConeBlock]) -> ReusableQp {
    let m = cones.iter().map(|c| c.rows()).sum();
    ReusableQp::new(
        CscBuilder::dense(n, n, true),
        CscBuilder::dense(m, n, false),
        cones,
        &QpSettings::default(),
    )
}

#[test]
fn equality_constrained_least_norm() {
    // min ½|x|² s.t. aᵀx = b  →  x = a b / |a|²
    let a = DVector::from_vec(vec![1.0, -2.0, 0.5]);
    let b = 1.7;
    let mut qp = dense_qp(3, &[ConeBlock::Zero(1)]);
    let out = qp.solve(
        &DMatrix::identity(3, 3),
        &[0.0; 3],
        &DMatrix::from_row_slice(1, 3, a.as_slice()),
        &[b],
    );
    assert_eq!(out.status, QpStatus::Solved);
    let expected = &a * (b / a.norm_squared());
    for i in 0..3 {
        assert!((qp.x()[i] - expected[i]).abs() < 1e-7, "x = {:?}", qp.x());
    }
    assert!((out.objective - 0.5 * expected.norm_squared()).abs() < 1e-7);
}

#[test]
fn box_constrained_projection_clamps() {
    // min ½|x − c|² s.t. lo ≤ x ≤ hi  →  clamp(c)
    let c: [f64; 3] = [2.0, -3.0, 0.2];
    let (lo, hi) = (-1.0f64, 1.0f64);
    let mut a = DMatrix::zeros(6, 3);
    let mut b = vec![0.0; 6];
    for i in 0..3 {
        a[(i, i)] = 1.0;
        b[i] = hi;
        a[(3 + i, i)] = -1.0;
        b[3 + i] = -lo;
    }
    let mut qp = ReusableQp::new(
        CscBuilder::from_mask(3, 3, true, |r, c| r == c),
        CscBuilder::from_mask(6, 3, false, |r, c| r % 3 == c),
        &[ConeBlock::Nonnegative(6)],
        &QpSettings::default(),
    );
    let q: Vec<f64> = c.iter().map(|x| -x).collect();
    let out = qp.solve(&DMatrix::identity(3, 3), &q, &a, &b);
    assert_eq!(out.status, QpStatus::Solved);
    for i in 0..3 {
        assert!((qp.x()[i] - c[i].clamp(lo, hi)).abs() < 1e-7);
    }
}

#[test]
fn reused_solver_matches_fresh_solves_and_keeps_structural_zeros() {
    // min ½xᵀPx + qᵀx s.t. x1 + x2 = 1 with P changing (including an off-diagonal that starts at zero)
    let mut reused = dense_qp(2, &[ConeBlock::Zero(1)]);
    let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    for k in 0..5 {
        let off = 0.2 * k as f64; // zero at k = 0: must stay in the pattern
        let p = DMatrix::from_row_slice(2, 2, &[2.0 + k as f64, off, off, 1.0]);
        let q = [0.3 * k as f64, -1.0];
        let out = reused.solve(&p, &q, &a, &[1.0]);
        let mut fresh = dense_qp(2, &[ConeBlock::Zero(1)]);
        let out_fresh = fresh.solve(&p, &q, &a, &[1.0]);
        assert_eq!(out.status, QpStatus::Solved);
        assert_eq!(out_fresh.status, QpStatus::Solved);
        // closed form via KKT: [P aᵀ; a 0][x; y] = [−q; 1]
        let mut kkt = DMatrix::zeros(3, 3);
        kkt.view_mut((0, 0), (2, 2)).copy_from(&p);
        kkt[(0, 2)] = 1.0;
        kkt[(1, 2)] = 1.0;
        kkt[(2, 0)] = 1.0;
        kkt[(2, 1)] = 1.0;
        let sol = kkt
            .lu()
            .solve(&DVector::from_vec(vec![-q[0], -q[1], 1.0]))
            .unwrap();
        for i in 0..2 {
            assert!((reused.x()[i] - sol[i]).abs() < 1e-7, "step {k}");
            assert!((fresh.x()[i] - reused.x()[i]).abs() < 1e-7);
        }
    }
}

#[test]
fn infeasible_problem_returns_a_status_not_a_panic() {
    // x ≤ 0 and −x ≤ −1 (x ≥ 1)
    let mut qp = dense_qp(1, &[ConeBlock::Nonnegative(2)]);
    let out = qp.solve(
        &DMatrix::identity(1, 1),
        &[0.0],
        &DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
        &[0.0, -1.0],
    );
    assert!(
        matches!(
            out.status,
            QpStatus::PrimalInfeasible | QpStatus::AlmostPrimalInfeasible
        ),
        "{:?}",
        out.status
    );
    assert!(!out.status.is_solved());
    assert!(out.objective.is_nan());
}

#[test]
fn non_finite_data_and_pattern_violations_are_setup_failures() {
    let mut qp = dense_qp(1, &[ConeBlock::Zero(1)]);
    let out = qp.solve(
        &DMatrix::identity(1, 1),
        &[f64::NAN],
        &DMatrix::identity(1, 1),
        &[0.0],
    );
    assert_eq!(out.status, QpStatus::SetupFailed);
    let mut diag = ReusableQp::new(
        CscBuilder::from_mask(2, 2, true, |r, c| r == c),
        CscBuilder::dense(1, 2, false),
        &[ConeBlock::Zero(1)],
        &QpSettings::default(),
    );
    let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 1.0]);
    let out = diag.solve(
        &p,
        &[0.0, 0.0],
        &DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        &[1.0],
    );
    assert_eq!(out.status, QpStatus::SetupFailed);
}

#[test]
fn settings_validate() {
    assert!(QpSettings::default().validate().is_ok());
    assert!(QpSettings {
        max_iter: 0,
        ..Default::default()
    }
    .validate()
    .is_err());
    assert!(QpSettings {
        tol_feas: -1.0,
        ..Default::default()
    }
    .validate()
    .is_err());
    let c = QpSettings::default().to_clarabel();
    assert!(!c.verbose && !c.presolve_enable && !c.input_sparse_dropzeros);
    assert_eq!(c.direct_solve_method, "qdldl");
    let faer = QpSettings {
        kkt_solver: tsbench_baselines::KktSolver::Faer,
        ..Default::default()
    };
    assert_eq!(faer.to_clarabel().direct_solve_method, "faer");
}
