//! Operations on the m×m task block of a 6×6 task-space matrix (Λ, Λ⁻¹, D), at the task's own size: a position
//! task (m = 3) or a planar task (m = 2) does not pay for a 6×6 decomposition of its identity padding.
//! Fixed-size nalgebra code per m, no allocation.

use nalgebra::{Matrix6, SMatrix, SymmetricEigen};

fn block<const M: usize>(a: &Matrix6<f64>) -> SMatrix<f64, M, M> {
    a.fixed_view::<M, M>(0, 0).into_owned()
}

fn padded<const M: usize>(b: &SMatrix<f64, M, M>, fill_identity: bool) -> Matrix6<f64> {
    let mut out = if fill_identity {
        Matrix6::identity()
    } else {
        Matrix6::zeros()
    };
    out.fixed_view_mut::<M, M>(0, 0).copy_from(b);
    out
}

/// The inverse of the SPD top-left M×M block of `a`, padded with the identity; None if a pivot is not > 0.
///
/// nalgebra's `Cholesky::new(block).map(|c| c.inverse())` operation for operation, on a stack array with M
/// known at compile time (nalgebra runs these loops on views of run-time length): the left-looking factor
/// l_ij = (a_ij − Σ_{k<j} l_ik l_jk) / l_jj in ascending k, l_jj = √(a_jj − Σ_{k<j} l_jk²); then per identity
/// column e_c the forward substitution by column updates (rows above c stay +0 in nalgebra too, so they are
/// skipped) and the back substitution with the dot product summed from 0 upward. A test compares both bit for
/// bit. The factor equals `robot::algorithms::cholesky`'s compile-time kernel, which is not called here because its
/// finiteness checks and set-up cost more at this size; the solves differ from it in rounding order.
fn spd_block_inverse<const M: usize>(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    // l[j][i]: column j, row i (column-major like nalgebra's storage)
    let mut l = [[0.0f64; M]; M];
    for j in 0..M {
        for i in 0..M {
            l[j][i] = a[(i, j)];
        }
    }
    for j in 0..M {
        for k in 0..j {
            let factor = l[k][j];
            for i in j..M {
                l[j][i] -= factor * l[k][i];
            }
        }
        let diag = l[j][j];
        // nalgebra: None for a zero pivot and for one whose square root fails (negative or NaN)
        let denom = match diag.partial_cmp(&0.0) {
            Some(std::cmp::Ordering::Greater) => diag.sqrt(),
            _ => return None,
        };
        l[j][j] = denom;
        for i in j + 1..M {
            l[j][i] /= denom;
        }
    }
    let mut out = Matrix6::identity();
    let mut b = [0.0f64; M];
    for c in 0..M {
        b.fill(0.0);
        b[c] = 1.0;
        for i in c..M {
            let coeff = b[i] / l[i][i];
            b[i] = coeff;
            for k in i + 1..M {
                b[k] -= coeff * l[i][k];
            }
        }
        for i in (0..M).rev() {
            let mut dot = 0.0;
            for k in i + 1..M {
                dot += l[i][k] * b[k];
            }
            b[i] = (b[i] - dot) / l[i][i];
        }
        for i in 0..M {
            out[(i, c)] = b[i];
        }
    }
    Some(out)
}

/// (inverse, square root) of the M×M top-left block, for each concrete M (nalgebra's decompositions need concrete
/// sizes for their allocator bounds).
macro_rules! block_ops {
    ($inv:ident, $sqrt:ident, $m:literal) => {
        fn $inv(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
            spd_block_inverse::<$m>(a)
        }
        fn $sqrt(a: &Matrix6<f64>) -> Matrix6<f64> {
            let eig = SymmetricEigen::new(block::<$m>(a));
            let vals = eig.eigenvalues.map(|x| x.max(0.0).sqrt());
            let s = eig.eigenvectors
                * SMatrix::<f64, $m, $m>::from_diagonal(&vals)
                * eig.eigenvectors.transpose();
            padded(&s, false)
        }
    };
}
block_ops!(inverse_1, sqrt_1, 1);
block_ops!(inverse_2, sqrt_2, 2);
block_ops!(inverse_3, sqrt_3, 3);
block_ops!(inverse_4, sqrt_4, 4);
block_ops!(inverse_5, sqrt_5, 5);
block_ops!(inverse_6, sqrt_6, 6);

/// The inverse of the symmetric positive-definite top-left m×m block of `a` by Cholesky, padded with the
/// identity; None if the block is not positive definite.
pub fn inverse_spd(a: &Matrix6<f64>, m: usize) -> Option<Matrix6<f64>> {
    match m {
        1 => inverse_1(a),
        2 => inverse_2(a),
        3 => inverse_3(a),
        4 => inverse_4(a),
        5 => inverse_5(a),
        6 => inverse_6(a),
        _ => panic!("task dimension {m} outside 1..=6"),
    }
}

/// The symmetric square root of the top-left m×m block of `a` (negative eigenvalues clipped to 0), zero
/// outside the block.
pub fn sqrt_psd(a: &Matrix6<f64>, m: usize) -> Matrix6<f64> {
    match m {
        1 => sqrt_1(a),
        2 => sqrt_2(a),
        3 => sqrt_3(a),
        4 => sqrt_4(a),
        5 => sqrt_5(a),
        6 => sqrt_6(a),
        _ => panic!("task dimension {m} outside 1..=6"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// nalgebra's own block inverse, the oracle of [`spd_block_inverse`].
    fn nalgebra_block_inverse<const M: usize>(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
        block::<M>(a).cholesky().map(|c| padded(&c.inverse(), true))
    }

    fn assert_bitwise(ours: Option<Matrix6<f64>>, theirs: Option<Matrix6<f64>>, what: &str) {
        match (ours, theirs) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                for (p, q) in x.iter().zip(y.iter()) {
                    assert_eq!(p.to_bits(), q.to_bits(), "{what}: {x} vs {y}");
                }
            }
            (x, y) => panic!("{what}: ours {x:?}, nalgebra {y:?}"),
        }
    }

    fn check_against_nalgebra<const M: usize>(seed: u64) {
        // xorshift: seeded, no dependency
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for trial in 0..200 {
            let mut g = Matrix6::<f64>::zeros();
            for x in g.iter_mut() {
                *x = next();
            }
            // SPD blocks from well to badly conditioned, plus indefinite and singular ones
            let mut a = g * g.transpose() + Matrix6::identity() * 10f64.powi(-(trial % 12));
            match trial % 10 {
                7 => a[(M - 1, M - 1)] = -a[(M - 1, M - 1)],
                8 => a.fixed_view_mut::<M, M>(0, 0).fill(0.0),
                9 => a[(0, 0)] = f64::NAN,
                _ => {}
            }
            let what = format!("M = {M}, trial {trial}");
            assert_bitwise(
                spd_block_inverse::<M>(&a),
                nalgebra_block_inverse::<M>(&a),
                &what,
            );
        }
    }

    #[test]
    fn the_block_inverse_equals_nalgebras_cholesky_inverse_to_the_bit() {
        check_against_nalgebra::<1>(1);
        check_against_nalgebra::<2>(2);
        check_against_nalgebra::<3>(3);
        check_against_nalgebra::<4>(4);
        check_against_nalgebra::<5>(5);
        check_against_nalgebra::<6>(6);
    }

    #[test]
    fn block_inverse_and_square_root_match_the_padded_6x6_ones() {
        let b = nalgebra::Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let mut a = Matrix6::identity();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&b);
        let full = a.cholesky().unwrap().inverse();
        let inv = inverse_spd(&a, 3).unwrap();
        assert!((inv - full).amax() < 1e-14);
        let s = sqrt_psd(&a, 3);
        let sb = s.fixed_view::<3, 3>(0, 0).into_owned();
        assert!((sb * sb - b).amax() < 1e-12);
        assert_eq!(s[(4, 4)], 0.0);
        // not positive definite
        let mut bad = a;
        bad[(1, 1)] = -1.0;
        assert!(inverse_spd(&bad, 3).is_none());
    }
}
