//! In-place dense Cholesky factorisation of M and solves with it (no allocation).

use crate::error::NumericError;
use crate::robot::data::Data;
use nalgebra::{DMatrix, DVector};

/// Factor `a = L Lᵀ` into the lower triangle of `l` (the strict upper triangle is zeroed).
///
/// Up to [`FIXED_KERNEL_MAX_DOF`] joints the same loops run with n known at compile time (bit-identical, faster).
pub fn cholesky_into(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<(), NumericError> {
    let n = a.nrows();
    assert_eq!(l.shape(), (n, n));
    let (a_s, l_s) = (a.as_slice(), l.as_mut_slice());
    match n {
        2 => cholesky_fixed::<2>(a_s, l_s),
        3 => cholesky_fixed::<3>(a_s, l_s),
        4 => cholesky_fixed::<4>(a_s, l_s),
        5 => cholesky_fixed::<5>(a_s, l_s),
        6 => cholesky_fixed::<6>(a_s, l_s),
        7 => cholesky_fixed::<7>(a_s, l_s),
        8 => cholesky_fixed::<8>(a_s, l_s),
        _ => cholesky_dynamic(a, l),
    }
}

/// √d of pivot `j`, or why there is none (d not finite, or d ≤ 0: the matrix is not positive definite).
fn pivot_root(d: f64, j: usize) -> Result<f64, NumericError> {
    if !d.is_finite() {
        return Err(NumericError::NonFinite {
            what: "Cholesky pivot",
        });
    }
    if d <= 0.0 {
        return Err(NumericError::NotPositiveDefinite { pivot: j, value: d });
    }
    Ok(d.sqrt())
}

/// The largest n with compile-time kernels ([`cholesky_into`], [`cholesky_solve_in_place`]).
pub const FIXED_KERNEL_MAX_DOF: usize = 8;

fn cholesky_dynamic(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<(), NumericError> {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        let djj = pivot_root(d, j)?;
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

/// [`cholesky_into`] for a compile-time n (column-major slices): the same operations in the same order.
fn cholesky_fixed<const N: usize>(a: &[f64], l: &mut [f64]) -> Result<(), NumericError> {
    let a: &[f64] = &a[..N * N];
    let l: &mut [f64] = &mut l[..N * N];
    for j in 0..N {
        let mut d = a[j * N + j];
        for k in 0..j {
            d -= l[k * N + j] * l[k * N + j];
        }
        let djj = pivot_root(d, j)?;
        l[j * N + j] = djj;
        for i in (j + 1)..N {
            let mut s = a[j * N + i];
            for k in 0..j {
                s -= l[k * N + i] * l[k * N + j];
            }
            l[j * N + i] = s / djj;
            l[i * N + j] = 0.0;
        }
    }
    Ok(())
}

/// Solve `L Lᵀ x = b` in place (`x` holds b on entry).
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut DVector<f64>) {
    substitute(l, x, 0);
}

/// Forward substitution with L from row `first` on (the rows above are zero in x and stay zero), then back
/// substitution with Lᵀ. Up to [`FIXED_KERNEL_MAX_DOF`] joints with n known at compile time; above, the
/// two-index form, which keeps the bounds checks out of the inner loop.
fn substitute(l: &DMatrix<f64>, x: &mut DVector<f64>, first: usize) {
    let (l_s, x_s) = (l.as_slice(), x.as_mut_slice());
    match l.nrows() {
        2 => substitute_fixed::<2>(l_s, x_s, first),
        3 => substitute_fixed::<3>(l_s, x_s, first),
        4 => substitute_fixed::<4>(l_s, x_s, first),
        5 => substitute_fixed::<5>(l_s, x_s, first),
        6 => substitute_fixed::<6>(l_s, x_s, first),
        7 => substitute_fixed::<7>(l_s, x_s, first),
        8 => substitute_fixed::<8>(l_s, x_s, first),
        _ => substitute_dynamic(l, x, first),
    }
}

fn substitute_dynamic(l: &DMatrix<f64>, x: &mut DVector<f64>, first: usize) {
    let n = l.nrows();
    for i in first..n {
        let mut s = x[i];
        for k in first..i {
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

/// [`substitute`] for a compile-time n: the same operations in the same order (bit-identical), with constant
/// trip counts the compiler unrolls and bounds it proves.
fn substitute_fixed<const N: usize>(l: &[f64], x: &mut [f64], first: usize) {
    let l: &[f64] = &l[..N * N];
    let x: &mut [f64] = &mut x[..N];
    for i in first..N {
        let mut s = x[i];
        for k in first..i {
            s -= l[k * N + i] * x[k];
        }
        x[i] = s / l[i * N + i];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in (i + 1)..N {
            s -= l[i * N + k] * x[k];
        }
        x[i] = s / l[i * N + i];
    }
}

/// M⁻¹ = (L Lᵀ)⁻¹ into `out`, column by column as [`cholesky_solve_in_place`] of the unit vectors, `col` a
/// scratch of length n. The forward substitution of e_c starts at row c: the rows above stay exactly zero
/// and the terms they would add are ±0, so every column is the same to the bit as the full solve's.
pub fn cholesky_inverse_into(l: &DMatrix<f64>, out: &mut DMatrix<f64>, col: &mut DVector<f64>) {
    let n = l.nrows();
    assert_eq!(out.shape(), (n, n));
    for c in 0..n {
        col.fill(0.0);
        col[c] = 1.0;
        substitute(l, col, c);
        out.set_column(c, col);
    }
}

/// Factor `data.mass_matrix` into `data.mass_factor` (through faer from [`FAER_CHOLESKY_MIN_DOF`](crate::robot::algorithms::faer_cholesky::FAER_CHOLESKY_MIN_DOF) joints on).
pub fn factor_mass_matrix(data: &mut Data) -> Result<(), NumericError> {
    match data.faer_cholesky.as_mut() {
        Some(f) => f.factor(&data.mass_matrix, &mut data.mass_factor),
        None => cholesky_into(&data.mass_matrix, &mut data.mass_factor),
    }
}

/// x ← M⁻¹ x using `data.mass_factor`.
pub fn solve_mass(data: &Data, x: &mut DVector<f64>) {
    cholesky_solve_in_place(&data.mass_factor, x);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::algorithms::faer_cholesky::FAER_CHOLESKY_MIN_DOF;
    use approx::assert_relative_eq;

    #[test]
    fn the_faer_path_of_a_large_chain_matches_the_scalar_factor() {
        let n = FAER_CHOLESKY_MIN_DOF + 20;
        let text = crate::robot::chains::planar_chain_urdf(n);
        let model =
            crate::robot::urdf::load_urdf_str(&text, std::path::Path::new("planar.urdf")).unwrap();
        let mut data = Data::new(&model);
        assert!(data.faer_cholesky.is_some());
        let q = DVector::from_fn(n, |i, _| 0.3 * (i as f64 + 1.0).sin());
        crate::robot::algorithms::crba(&model, &mut data, &q);
        factor_mass_matrix(&mut data).unwrap();
        let mut scalar = DMatrix::zeros(n, n);
        cholesky_into(&data.mass_matrix, &mut scalar).unwrap();
        let scale = scalar.amax();
        assert!((&data.mass_factor - &scalar).amax() < 1e-10 * scale);
        // the factor reproduces M and solves with it
        let back = &data.mass_factor * data.mass_factor.transpose();
        assert!((back - &data.mass_matrix).amax() < 1e-10 * data.mass_matrix.amax());
        let b = DVector::from_fn(n, |i, _| (i as f64).cos());
        let mut x = b.clone();
        solve_mass(&data, &mut x);
        assert!((&data.mass_matrix * x - b).amax() < 1e-8);
        // an indefinite matrix is refused with its pivot
        data.mass_matrix[(3, 3)] = -1.0;
        assert!(matches!(
            factor_mass_matrix(&mut data),
            Err(NumericError::NotPositiveDefinite { .. })
        ));
    }

    #[test]
    fn the_compile_time_kernels_equal_the_run_time_loops_to_the_bit() {
        for n in 2..=FIXED_KERNEL_MAX_DOF + 1 {
            let b = DMatrix::from_fn(n, n, |i, j| ((3 * i + 7 * j) as f64 * 0.37).sin());
            let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.1;
            let (mut fast, mut slow) = (
                DMatrix::from_element(n, n, 9.0),
                DMatrix::from_element(n, n, 9.0),
            );
            cholesky_into(&a, &mut fast).unwrap();
            cholesky_dynamic(&a, &mut slow).unwrap();
            let bits = |m: &DMatrix<f64>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "factor, n = {n}");
            for first in 0..n {
                let rhs = DVector::from_fn(n, |i, _| {
                    if i < first {
                        0.0
                    } else {
                        (i as f64 + 0.5).cos()
                    }
                });
                let (mut x_fast, mut x_slow) = (rhs.clone(), rhs);
                substitute(&fast, &mut x_fast, first);
                substitute_dynamic(&slow, &mut x_slow, first);
                let bits_v = |v: &DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits_v(&x_fast),
                    bits_v(&x_slow),
                    "solve, n = {n}, first = {first}"
                );
            }
            // the pivot failures are the same too
            let mut bad = a.clone();
            bad[(n - 1, n - 1)] = -1.0;
            assert!(matches!(
                cholesky_into(&bad, &mut fast),
                Err(NumericError::NotPositiveDefinite { pivot, .. }) if pivot == n - 1
            ));
            bad[(0, 0)] = f64::NAN;
            assert!(matches!(
                cholesky_into(&bad, &mut fast),
                Err(NumericError::NonFinite { .. })
            ));
        }
    }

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
