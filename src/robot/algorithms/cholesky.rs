//! In-place dense Cholesky factorisation of M and solves with it (no allocation).

use crate::error::NumericError;
use crate::robot::data::Data;
use nalgebra::{DMatrix, DVector};

/// Factor `a = L Lᵀ` into the lower triangle of `l` (the strict upper triangle is zeroed).
pub fn cholesky_into(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<(), NumericError> {
    let n = a.nrows();
    assert_eq!(l.shape(), (n, n));
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if !d.is_finite() {
            return Err(NumericError::NonFinite {
                what: "Cholesky pivot",
            });
        }
        if d <= 0.0 {
            return Err(NumericError::NotPositiveDefinite { pivot: j, value: d });
        }
        let djj = d.sqrt();
        l[(j, j)] = djj;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / djj;
            l[(j, i)] = 0.0;
        }
    }
    Ok(())
}

/// Solve `L Lᵀ x = b` in place (`x` holds b on entry).
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

/// Factor `data.mass_matrix` into `data.mass_factor`.
pub fn factor_mass_matrix(data: &mut Data) -> Result<(), NumericError> {
    cholesky_into(&data.mass_matrix, &mut data.mass_factor)
}

/// x ← M⁻¹ x using `data.mass_factor`.
pub fn solve_mass(data: &Data, x: &mut DVector<f64>) {
    cholesky_solve_in_place(&data.mass_factor, x);
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matches_nalgebra_and_rejects_indefinite() {
        let b = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.1, 0.1, 1.0, 0.2, 0.0, 0.5, 3.0]);
        let a = &b * b.transpose() + DMatrix::identity(3, 3) * 0.1;
        let mut l = DMatrix::zeros(3, 3);
        cholesky_into(&a, &mut l).unwrap();
        assert_relative_eq!(&l * l.transpose(), a, epsilon = 1e-12);
        let rhs = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut x = rhs.clone();
        cholesky_solve_in_place(&l, &mut x);
        assert_relative_eq!(
            x,
            a.clone().cholesky().unwrap().solve(&rhs),
            epsilon = 1e-12
        );
        let mut bad = a.clone();
        bad[(2, 2)] = -1.0;
        assert!(matches!(
            cholesky_into(&bad, &mut l),
            Err(NumericError::NotPositiveDefinite { pivot: 2, .. })
        ));
    }
}
