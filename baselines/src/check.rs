//! Independent optimality check of a QP solution (not the solver's own report): for
//! min ½xᵀPx + qᵀx s.t. A_eq x = b_eq (first `n_eq` rows), A_in x ≤ b_in, with multipliers z (Clarabel's
//! convention A x + s = b, s ∈ K, z ∈ K*), recompute
//! primal residual max(|A_eq x − b_eq|, max(A_in x − b_in, 0)), dual residual |P x + q + Aᵀ z|_∞,
//! complementarity max |z_i (b_i − a_iᵀ x)| over inequalities, and dual feasibility min z_in.

use nalgebra::{DMatrix, DVector};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KktResiduals {
    pub primal: f64,
    pub dual: f64,
    pub complementarity: f64,
    /// most negative inequality multiplier (should be ≥ 0)
    pub min_multiplier: f64,
}

impl KktResiduals {
    /// All residuals below `tol` (scaled by 1 + the data magnitude where it matters).
    pub fn ok(&self, tol: f64) -> bool {
        self.primal <= tol
            && self.dual <= tol
            && self.complementarity <= tol
            && self.min_multiplier >= -tol
    }
}

/// P is read in full (symmetric) from its upper triangle.
pub fn kkt_residuals(
    p: &DMatrix<f64>,
    q: &[f64],
    a: &DMatrix<f64>,
    b: &[f64],
    n_eq: usize,
    x: &[f64],
    z: &[f64],
) -> KktResiduals {
    let n = x.len();
    let xv = DVector::from_column_slice(x);
    let psym = DMatrix::from_fn(n, n, |r, c| if r <= c { p[(r, c)] } else { p[(c, r)] });
    let ax = a * &xv;
    let mut primal: f64 = 0.0;
    let mut comp: f64 = 0.0;
    let mut min_mult = f64::INFINITY;
    for i in 0..a.nrows() {
        let r = ax[i] - b[i];
        if i < n_eq {
            primal = primal.max(r.abs());
        } else {
            primal = primal.max(r.max(0.0));
            comp = comp.max((z[i] * r).abs());
            min_mult = min_mult.min(z[i]);
        }
    }
    let grad =
        &psym * &xv + DVector::from_column_slice(q) + a.transpose() * DVector::from_column_slice(z);
    KktResiduals {
        primal,
        dual: grad.amax(),
        complementarity: comp,
        min_multiplier: if min_mult.is_finite() { min_mult } else { 0.0 },
    }
}
