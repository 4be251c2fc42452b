//! Null-space basis and the kinematically decoupled velocity decomposition (paper eq. 8–11).
//!
//! Z ((n−m)×n) has orthonormal rows spanning null(J) (Euclidean; any other orthonormal basis Z' = T Z, T
//! orthogonal, gives the same |h_n|, Zᵀh_n and Ḣ split, which is what makes the laws basis independent).
//! With W = M:  q̇ = J^{W+} ẋ + Zᵀ v_n,  J^{W+} = M⁻¹Jᵀ Λ,  v_n = (Z M Zᵀ)⁻¹ Z M q̇,
//! Ḣ_x = ∇H J^{W+} ẋ,  Ḣ_ns = ∇H Zᵀ v_n,  h_n = (Z M Zᵀ)⁻¹ Z ∇Hᵀ (minimal gradient).

use crate::control::TaskTerms;
use crate::error::NumericError;
use crate::robot::algorithms::cholesky::{cholesky_into, cholesky_solve_in_place};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

/// Workspace for Z and the decomposition; allocation-free after construction.
#[derive(Clone, Debug)]
pub struct NullSpace {
    /// null-space basis, r×n with r = n − m, orthonormal rows
    pub z: DMatrix<f64>,
    /// Cholesky factor of Z M Zᵀ
    zmz_factor: DMatrix<f64>,
    zmz: DMatrix<f64>,
    proj: DMatrix<f64>,
    used: Vec<bool>,
    buf_n: DVector<f64>,
    buf_r: DVector<f64>,
}

impl NullSpace {
    pub fn new(n: usize, m: usize) -> Self {
        let r = n.saturating_sub(m);
        Self {
            z: DMatrix::zeros(r, n),
            zmz_factor: DMatrix::zeros(r, r),
            zmz: DMatrix::zeros(r, r),
            proj: DMatrix::zeros(n, n),
            used: vec![false; n],
            buf_n: DVector::zeros(n),
            buf_r: DVector::zeros(r),
        }
    }

    /// Degree of redundancy r = n − m.
    pub fn dim(&self) -> usize {
        self.z.nrows()
    }

    /// Compute Z at the state in `terms` (pivoted Gram–Schmidt on the columns of I − Jᵀ(JJᵀ)⁻¹J) and factor ZMZᵀ.
    pub fn update(&mut self, terms: &TaskTerms) -> Result<(), NumericError> {
        self.update_basis(&terms.jac, &terms.data.mass_matrix)
    }

    /// Compute Z for any Jacobian `j` (m×n, m ≤ 6, e.g. a stacked one) and factor Z M Zᵀ with `mass`.
    pub fn update_basis(
        &mut self,
        j: &DMatrix<f64>,
        mass: &DMatrix<f64>,
    ) -> Result<(), NumericError> {
        let (m, n) = j.shape();
        let r = self.dim();
        let mut jjt = Matrix6::<f64>::identity();
        for a in 0..m {
            for b in 0..m {
                jjt[(a, b)] = (0..n).map(|k| j[(a, k)] * j[(b, k)]).sum::<f64>();
            }
        }
        // (JJᵀ)⁻¹ on the m×m block: a stacked or planar task does not pay for the identity padding
        let inv = match m {
            0 => jjt,
            _ => super::task_matrices::inverse_spd(&jjt, m).ok_or(NumericError::Singular {
                what: "J J^T",
                value: 0.0,
            })?,
        };
        // proj = I − Jᵀ (JJᵀ)⁻¹ J
        for c in 0..n {
            let mut y = Vector6::<f64>::zeros();
            for a in 0..m {
                y[a] = (0..m).map(|b| inv[(a, b)] * j[(b, c)]).sum::<f64>();
            }
            for row in 0..n {
                let v: f64 = (0..m).map(|a| j[(a, row)] * y[a]).sum();
                self.proj[(row, c)] = if row == c { 1.0 } else { 0.0 } - v;
            }
        }
        self.used.iter_mut().for_each(|u| *u = false);
        for k in 0..r {
            // pick the remaining column with the largest norm
            let mut best = (usize::MAX, 0.0);
            for c in 0..n {
                if !self.used[c] {
                    let nrm = self.proj.column(c).norm();
                    if nrm > best.1 {
                        best = (c, nrm);
                    }
                }
            }
            if best.1 < 1e-9 {
                return Err(NumericError::Singular {
                    what: "null-space basis",
                    value: best.1,
                });
            }
            self.used[best.0] = true;
            for i in 0..n {
                self.buf_n[i] = self.proj[(i, best.0)] / best.1;
            }
            for i in 0..n {
                self.z[(k, i)] = self.buf_n[i];
            }
            // deflate the remaining columns
            for c in 0..n {
                if !self.used[c] {
                    let dot: f64 = (0..n).map(|i| self.proj[(i, c)] * self.buf_n[i]).sum();
                    for i in 0..n {
                        self.proj[(i, c)] -= dot * self.buf_n[i];
                    }
                }
            }
        }
        self.factor_zmz(mass)
    }

    /// Refactor Z M Zᵀ after `z` was changed by hand (e.g. another basis of the same null space).
    pub fn refactor(&mut self, terms: &TaskTerms) -> Result<(), NumericError> {
        self.factor_zmz(&terms.data.mass_matrix)
    }

    fn factor_zmz(&mut self, mm: &DMatrix<f64>) -> Result<(), NumericError> {
        let n = self.z.ncols();
        let r = self.dim();
        for a in 0..r {
            for b in 0..=a {
                let mut s = 0.0;
                for i in 0..n {
                    let zi = self.z[(a, i)];
                    if zi != 0.0 {
                        for k in 0..n {
                            s += zi * mm[(i, k)] * self.z[(b, k)];
                        }
                    }
                }
                self.zmz[(a, b)] = s;
                self.zmz[(b, a)] = s;
            }
        }
        cholesky_into(&self.zmz, &mut self.zmz_factor)
    }

    /// out ← (Z M Zᵀ)⁻¹ Z v.
    pub fn minimal_coordinates(&self, v: &DVector<f64>, out: &mut DVector<f64>) {
        for a in 0..self.dim() {
            out[a] = self.z.row(a).iter().zip(v.iter()).map(|(x, y)| x * y).sum();
        }
        cholesky_solve_in_place(&self.zmz_factor, out);
    }

    /// Minimal gradient h_n = (Z M Zᵀ)⁻¹ Z ∇Hᵀ (eq. 11) into `out` (length r).
    pub fn minimal_gradient(&self, grad: &DVector<f64>, out: &mut DVector<f64>) {
        self.minimal_coordinates(grad, out)
    }

    /// out ← Zᵀ h (length n).
    pub fn lift(&self, h: &DVector<f64>, out: &mut DVector<f64>) {
        let n = out.len();
        for i in 0..n {
            out[i] = (0..self.dim()).map(|a| self.z[(a, i)] * h[a]).sum();
        }
    }

    /// out ← −Zᵀh: the descent direction of the minimal gradient h.
    pub fn descent(&self, h: &DVector<f64>, out: &mut DVector<f64>) {
        self.lift(h, out);
        *out *= -1.0;
    }

    /// |Z ∇Hᵀ| with orthonormal Z: the Euclidean null-space gradient, independent of the basis (the searches'
    /// stationarity measure).
    pub fn gradient_norm(&self, grad: &DVector<f64>) -> f64 {
        (0..self.dim())
            .map(|a| {
                self.z
                    .row(a)
                    .iter()
                    .zip(grad.iter())
                    .map(|(z, g)| z * g)
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt()
    }

    /// (Ḣ_x, Ḣ_ns) of eq. 9–10 from the measured q̇ and ẋ = J q̇.
    pub fn hdot_split(
        &mut self,
        terms: &TaskTerms,
        grad: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> (f64, f64) {
        let (m, n) = terms.jac.shape();
        // Ḣ_x = ∇H M⁻¹Jᵀ Λ (J q̇)
        let mut xd = Vector6::zeros();
        for a in 0..m {
            xd[a] = (0..n).map(|k| terms.jac[(a, k)] * qd[k]).sum();
        }
        let f = terms.lambda * xd;
        let mut hx = 0.0;
        for i in 0..n {
            hx += grad[i] * (0..m).map(|a| terms.minv_jt[(i, a)] * f[a]).sum::<f64>();
        }
        // v_n = (ZMZᵀ)⁻¹ Z M q̇,  Ḣ_ns = ∇H Zᵀ v_n
        let mm = &terms.data.mass_matrix;
        for i in 0..n {
            self.buf_n[i] = (0..n).map(|k| mm[(i, k)] * qd[k]).sum();
        }
        let mut vn = std::mem::take(&mut self.buf_r);
        let mq = std::mem::take(&mut self.buf_n);
        self.minimal_coordinates(&mq, &mut vn);
        self.buf_n = mq;
        let mut hns = 0.0;
        for i in 0..n {
            hns += grad[i] * (0..self.dim()).map(|a| self.z[(a, i)] * vn[a]).sum::<f64>();
        }
        self.buf_r = vn;
        (hx, hns)
    }
}
