//! Hierarchy-consistent Jacobians for r priority levels (Dietrich, Ott, Albu-Schäffer 2013; paper Sec. V).
//!
//! Task levels i = 1..L have Jacobians J_i (m_i×n). With the augmented J^A_i = [J_1; …; J_i] and
//! N_i = I − (J^A_i)^{M+} J^A_i (N_0 = I):   J̄_i = J_i N_{i−1},  Λ̄_i = (J̄_i M⁻¹ J̄_iᵀ)⁻¹,  J̄_i^{M+} = M⁻¹J̄_iᵀΛ̄_i,
//! and N_i = N_{i−1} − J̄_i^{M+} J̄_i. The last level (a configuration-space criterion) uses the minimal form
//! J̄_r = (Z M Zᵀ)⁻¹ Z M with Z spanning null(J^A_L), for which Λ̄_r = Z M Zᵀ and J̄_r^{M+} = Zᵀ.
//! Properties (tested): J̄ = [J̄_1; …; J̄_r] is square and invertible, J̄ M⁻¹ J̄ᵀ is block diagonal, and
//! q̇ = Σ J̄_i^{M+} v_i with v_i = J̄_i q̇.
//!
//! Per level with configuration-space gradient g_i = (∂H_i/∂x_i) J_i (1×n):
//! minimal gradient h_{n,i} = J̄_i M⁻¹ g_iᵀ (eq. 22), descent velocity q̇_{n,i} = J̄_i^{M+} h_{n,i},
//! rates Ḣ_{i,1} = g_i J̄_1^{M+} ẋ_1 and Ḣ_{i,i} = g_i J̄_i^{M+} v_i (eq. 20).

use crate::control::redundancy::NullSpace;
use crate::error::NumericError;
use crate::robot::algorithms::cholesky::{cholesky_into, cholesky_inverse_into};
use nalgebra::{DMatrix, DVector};

/// Workspace and results for one configuration; allocation-free after construction.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    /// m_i of every level; the last is n − Σ task dims
    pub dims: Vec<usize>,
    /// M⁻¹
    pub minv: DMatrix<f64>,
    /// J_i of the task levels (filled by the caller before [`Hierarchy::update`])
    pub jac: Vec<DMatrix<f64>>,
    /// J̄_i, m_i×n
    pub jbar: Vec<DMatrix<f64>>,
    /// Λ̄_i, m_i×m_i
    pub lambda_bar: Vec<DMatrix<f64>>,
    /// J̄_i^{M+}, n×m_i
    pub jbar_pinv: Vec<DMatrix<f64>>,
    /// N_i after level i, n×n (N of the last level is zero)
    pub null_proj: Vec<DMatrix<f64>>,
    /// null-space basis of the last level
    pub ns: NullSpace,
    stacked: DMatrix<f64>,
    jbar_minv: Vec<DMatrix<f64>>,
    lambda_inv: Vec<DMatrix<f64>>,
    factor: Vec<DMatrix<f64>>,
    col: DVector<f64>,
    col_m: Vec<DVector<f64>>,
}

fn mul(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    a.mul_to(b, out);
}

impl Hierarchy {
    /// `task_dims`: m_1, …, m_L of the task levels; a last, configuration-space level takes the rest.
    pub fn new(n: usize, task_dims: &[usize]) -> Self {
        let total: usize = task_dims.iter().sum();
        assert!(
            total < n,
            "the task levels leave no redundancy for the last level"
        );
        let mut dims = task_dims.to_vec();
        dims.push(n - total);
        let z = |r: usize, c: usize| DMatrix::zeros(r, c);
        Self {
            minv: z(n, n),
            jac: task_dims.iter().map(|&m| z(m, n)).collect(),
            jbar: dims.iter().map(|&m| z(m, n)).collect(),
            lambda_bar: dims.iter().map(|&m| z(m, m)).collect(),
            jbar_pinv: dims.iter().map(|&m| z(n, m)).collect(),
            null_proj: dims.iter().map(|_| z(n, n)).collect(),
            ns: NullSpace::new(n, total),
            stacked: z(total, n),
            jbar_minv: dims.iter().map(|&m| z(m, n)).collect(),
            lambda_inv: dims.iter().map(|&m| z(m, m)).collect(),
            factor: dims.iter().map(|&m| z(m, m)).collect(),
            col: DVector::zeros(n),
            col_m: dims.iter().map(|&m| DVector::zeros(m)).collect(),
            dims,
        }
    }

    pub fn levels(&self) -> usize {
        self.dims.len()
    }

    /// Compute every level from M (and its Cholesky factor L) and the task Jacobians in `self.jac`.
    pub fn update(
        &mut self,
        mass: &DMatrix<f64>,
        mass_factor: &DMatrix<f64>,
    ) -> Result<(), NumericError> {
        self.update_inverse_mass(mass_factor);
        self.update_projections(mass, usize::MAX)
    }

    /// The first part of [`Hierarchy::update`]: M⁻¹ from the factor (all a task projection needs).
    pub fn update_inverse_mass(&mut self, mass_factor: &DMatrix<f64>) {
        cholesky_inverse_into(mass_factor, &mut self.minv, &mut self.col);
    }

    /// The rest of [`Hierarchy::update`], after [`Hierarchy::update_inverse_mass`] at the same M, for the
    /// levels 0..=`up_to` (each level depends only on the ones above it, so a search of level l stops there).
    pub fn update_projections(
        &mut self,
        mass: &DMatrix<f64>,
        up_to: usize,
    ) -> Result<(), NumericError> {
        let n = mass.nrows();
        let task_levels = self.jac.len();
        let mut row0 = 0;
        for i in 0..task_levels.min(up_to.saturating_add(1)) {
            let m = self.dims[i];
            if i == 0 {
                self.jbar[0].copy_from(&self.jac[0]);
            } else {
                mul(&self.jac[i], &self.null_proj[i - 1], &mut self.jbar[i]);
            }
            mul(&self.jbar[i], &self.minv, &mut self.jbar_minv[i]);
            // column-major slices (entry (a, k) of an m×n matrix at a + k·m): the sums are those of the
            // written-out formulas, in the same order
            let jm = self.jbar_minv[i].as_slice();
            let jb = self.jbar[i].as_slice();
            let li = self.lambda_inv[i].as_mut_slice();
            for a in 0..m {
                for b in 0..m {
                    li[a + b * m] = (0..n).map(|k| jm[a + k * m] * jb[b + k * m]).sum();
                }
            }
            cholesky_into(&self.lambda_inv[i], &mut self.factor[i]).map_err(|_| {
                NumericError::Singular {
                    what: "J̄ M⁻¹ J̄ᵀ of a task level",
                    value: 0.0,
                }
            })?;
            cholesky_inverse_into(&self.factor[i], &mut self.lambda_bar[i], &mut self.col_m[i]);
            // J̄^{M+} = (J̄ M⁻¹)ᵀ Λ̄ (M⁻¹ symmetric)
            let lb = self.lambda_bar[i].as_slice();
            let jp = self.jbar_pinv[i].as_mut_slice();
            for k in 0..n {
                for a in 0..m {
                    jp[k + a * n] = (0..m).map(|b| jm[b + k * m] * lb[b + a * m]).sum();
                }
            }
            let jp = self.jbar_pinv[i].as_slice();
            let (above, here) = self.null_proj.split_at_mut(i);
            let np = here[0].as_mut_slice();
            for r in 0..n {
                for c in 0..n {
                    let prev = match above.last() {
                        None => {
                            if r == c {
                                1.0
                            } else {
                                0.0
                            }
                        }
                        Some(p) => p.as_slice()[r + c * n],
                    };
                    let p: f64 = (0..m).map(|a| jp[r + a * n] * jb[a + c * m]).sum();
                    np[r + c * n] = prev - p;
                }
            }
            for a in 0..m {
                for k in 0..n {
                    self.stacked[(row0 + a, k)] = self.jac[i][(a, k)];
                }
            }
            row0 += m;
        }
        if up_to < task_levels {
            return Ok(());
        }
        // last level: minimal form
        let last = task_levels;
        self.ns.update_basis(&self.stacked, mass)?;
        let r = self.dims[last];
        for c in 0..n {
            for k in 0..n {
                self.col[k] = mass[(k, c)];
            }
            self.ns
                .minimal_coordinates(&self.col, &mut self.col_m[last]);
            for a in 0..r {
                self.jbar[last][(a, c)] = self.col_m[last][a];
            }
        }
        mul(&self.jbar[last], &self.minv, &mut self.jbar_minv[last]);
        let z = self.ns.z.as_slice();
        let mv = mass.as_slice();
        let lb = self.lambda_bar[last].as_mut_slice();
        let jp = self.jbar_pinv[last].as_mut_slice();
        for a in 0..r {
            for b in 0..r {
                lb[a + b * r] = (0..n)
                    .map(|i| {
                        z[a + i * r] * (0..n).map(|k| mv[i + k * n] * z[b + k * r]).sum::<f64>()
                    })
                    .sum();
            }
            for k in 0..n {
                jp[k + a * n] = z[a + k * r];
            }
        }
        let jp = self.jbar_pinv[last].as_slice();
        let jb = self.jbar[last].as_slice();
        let (above, here) = self.null_proj.split_at_mut(last);
        let prev = above[last - 1].as_slice();
        let np = here[0].as_mut_slice();
        for rr in 0..n {
            for c in 0..n {
                let p: f64 = (0..r).map(|a| jp[rr + a * n] * jb[a + c * r]).sum();
                np[rr + c * n] = prev[rr + c * n] - p;
            }
        }
        Ok(())
    }

    /// v_i = J̄_i q̇ into `out` (length m_i).
    pub fn level_velocity(&self, level: usize, qd: &DVector<f64>, out: &mut DVector<f64>) {
        self.jbar[level].mul_to(qd, out);
    }

    /// h_{n,i} = J̄_i M⁻¹ g_iᵀ (eq. 22) into `out` (length m_i).
    pub fn minimal_gradient(&self, level: usize, g: &DVector<f64>, out: &mut DVector<f64>) {
        self.jbar_minv[level].mul_to(g, out);
    }

    /// out = J̄_i^{M+} v (length n).
    pub fn lift(&self, level: usize, v: &DVector<f64>, out: &mut DVector<f64>) {
        self.jbar_pinv[level].mul_to(v, out);
    }

    /// out = −J̄_i^{M+} h: the descent direction of level i's minimal gradient h (what its search follows).
    pub fn descent(&self, level: usize, h: &DVector<f64>, out: &mut DVector<f64>) {
        self.lift(level, h, out);
        *out *= -1.0;
    }

    /// g · J̄_i^{M+} v: the rate of H_i caused by local velocity v of level `level`.
    pub fn rate(&self, level: usize, g: &DVector<f64>, v: &DVector<f64>) -> f64 {
        let pinv = &self.jbar_pinv[level];
        (0..pinv.nrows())
            .map(|k| g[k] * (0..v.len()).map(|a| pinv[(k, a)] * v[a]).sum::<f64>())
            .sum()
    }

    /// τ += J̄_iᵀ Λ̄_i w: a feed-forward acceleration w (length m_i) of level i's own coordinates, e.g.
    /// w = −J̄̇_i q̇, which removes the coupling of the lower levels' motion into level i. `scratch`: length m_i.
    pub fn add_level_feedforward(
        &self,
        level: usize,
        w: &DVector<f64>,
        scratch: &mut DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        let m = self.dims[level];
        for a in 0..m {
            scratch[a] = (0..m).map(|b| self.lambda_bar[level][(a, b)] * w[b]).sum();
        }
        for j in 0..tau.len() {
            tau[j] += (0..m)
                .map(|a| self.jbar[level][(a, j)] * scratch[a])
                .sum::<f64>();
        }
    }

    /// τ += J̄_iᵀ F_i with F_i = −k (J̄_i^{M+})ᵀ gᵀ − d Λ̄_i v_i: gradient descent of H_i in the level's own
    /// coordinates, damped in its Λ̄ metric. `scratch` has length m_i.
    #[allow(clippy::too_many_arguments)]
    pub fn add_level_torque(
        &self,
        level: usize,
        k: f64,
        d: f64,
        g: &DVector<f64>,
        v: &DVector<f64>,
        scratch: &mut DVector<f64>,
        tau: &mut DVector<f64>,
    ) {
        let m = self.dims[level];
        let n = tau.len();
        for a in 0..m {
            let grad_part: f64 = (0..n)
                .map(|kk| self.jbar_pinv[level][(kk, a)] * g[kk])
                .sum();
            let damp_part: f64 = (0..m).map(|b| self.lambda_bar[level][(a, b)] * v[b]).sum();
            scratch[a] = -k * grad_part - d * damp_part;
        }
        for j in 0..n {
            tau[j] += (0..m)
                .map(|a| self.jbar[level][(a, j)] * scratch[a])
                .sum::<f64>();
        }
    }
}
