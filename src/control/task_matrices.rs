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

/// (inverse, square root) of the M×M top-left block, for each concrete M (nalgebra's decompositions need concrete
/// sizes for their allocator bounds).
macro_rules! block_ops {
    ($inv:ident, $sqrt:ident, $m:literal) => {
        fn $inv(a: &Matrix6<f64>) -> Option<Matrix6<f64>> {
            block::<$m>(a)
                .cholesky()
                .map(|c| padded(&c.inverse(), true))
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
