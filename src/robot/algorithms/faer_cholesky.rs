//! M's Cholesky factorisation through faer, for large chains (preallocated, no allocation per call).

use crate::error::NumericError;
use nalgebra::DMatrix;

/// From this many joints on, M is factored with faer instead of the scalar kernel: the crossover measured by the
/// `cholesky` group of `benches/step.rs` (see `docs/performance.md`).
pub const FAER_CHOLESKY_MIN_DOF: usize = 80;

/// Preallocated faer storage and scratch for the factorisation of a large M (no allocation per call).
pub struct FaerCholesky {
    a: faer::Mat<f64>,
    buffer: faer::dyn_stack::MemBuffer,
}

impl FaerCholesky {
    pub fn new(n: usize) -> Self {
        use faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch;
        Self {
            a: faer::Mat::zeros(n, n),
            buffer: faer::dyn_stack::MemBuffer::new(cholesky_in_place_scratch::<f64>(
                n,
                faer::Par::Seq,
                Default::default(),
            )),
        }
    }

    /// Factor `a = L Lᵀ` into the lower triangle of `l` (its strict upper triangle is left as it is).
    pub fn factor(&mut self, a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> Result<(), NumericError> {
        use faer::linalg::cholesky::llt::factor::{cholesky_in_place, LltError};
        let n = a.nrows();
        if !a.iter().all(|x| x.is_finite()) {
            return Err(NumericError::NonFinite {
                what: "Cholesky pivot",
            });
        }
        for j in 0..n {
            for i in j..n {
                self.a[(i, j)] = a[(i, j)];
            }
        }
        cholesky_in_place(
            self.a.as_mut(),
            Default::default(),
            faer::Par::Seq,
            faer::dyn_stack::MemStack::new(&mut self.buffer),
            Default::default(),
        )
        .map_err(|e| match e {
            LltError::NonPositivePivot { index } => NumericError::NotPositiveDefinite {
                pivot: index,
                value: f64::NAN,
            },
        })?;
        for j in 0..n {
            for i in j..n {
                l[(i, j)] = self.a[(i, j)];
            }
        }
        Ok(())
    }
}

impl Clone for FaerCholesky {
    fn clone(&self) -> Self {
        Self::new(self.a.nrows())
    }
}

impl std::fmt::Debug for FaerCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FaerCholesky({}×{})", self.a.nrows(), self.a.ncols())
    }
}
