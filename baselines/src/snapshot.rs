//! What a baseline sees at one control step: plain matrices, built in one place by the root crate
//! (`MethodState::fill_snapshot` in `tsbench::methods`). Every baseline reads the same snapshot; none computes dynamics itself.

use nalgebra::{DMatrix, DVector};

/// Per-step problem data. Units: q \[rad\], velocities [rad/s], task \[m\] (and \[rad\] for orientation rows).
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// joint-space inertia M (n×n)
    pub mass: DMatrix<f64>,
    /// primary task Jacobian J (m×n)
    pub jac: DMatrix<f64>,
    /// criterion value H and gradient ∇H (n)
    pub h: f64,
    pub grad_h: DVector<f64>,
    /// desired criterion value H_d (the same search for every method)
    pub h_d: f64,
    /// task error fed to the QP, e = x_d − x (or x_d − x_r for set-point methods), m
    pub task_error: DVector<f64>,
    /// desired task velocity ẋ_d at the current clock rate (m)
    pub task_velocity: DVector<f64>,
    /// path tangent per unit clock time x′_d = dx_p/dτ (m); ẋ_d = α x′_d
    pub path_tangent: DVector<f64>,
    /// measured joint position and velocity (n)
    pub q: DVector<f64>,
    pub qd: DVector<f64>,
    /// joint position limits and velocity limits (n)
    pub q_min: DVector<f64>,
    pub q_max: DVector<f64>,
    pub qd_max: DVector<f64>,
    /// control period \[s\]
    pub dt: f64,
    /// the method's previous scaling value (s or α) [-]
    pub previous_scale: f64,
}

impl Snapshot {
    /// A zeroed snapshot of the given size (buffers for the root crate to fill).
    pub fn zeros(n: usize, m: usize) -> Self {
        Self {
            mass: DMatrix::identity(n, n),
            jac: DMatrix::zeros(m, n),
            h: 0.0,
            grad_h: DVector::zeros(n),
            h_d: 0.0,
            task_error: DVector::zeros(m),
            task_velocity: DVector::zeros(m),
            path_tangent: DVector::zeros(m),
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            q_min: DVector::from_element(n, f64::NEG_INFINITY),
            q_max: DVector::from_element(n, f64::INFINITY),
            qd_max: DVector::from_element(n, f64::INFINITY),
            dt: 1e-3,
            previous_scale: 1.0,
        }
    }

    pub fn dims(&self) -> (usize, usize) {
        (self.jac.ncols(), self.jac.nrows())
    }

    /// Joint-velocity box shaped by the position limits: max(−q̇_max, k (q_min − q)) ≤ q̇ ≤ min(q̇_max, k (q_max − q)),
    /// `k` [1/s] the limit-approach gain. Infinite limits stay infinite (the caller clamps to a large finite value).
    pub fn velocity_box(&self, k: f64, i: usize) -> (f64, f64) {
        let lo = (-self.qd_max[i]).max(k * (self.q_min[i] - self.q[i]));
        let hi = self.qd_max[i].min(k * (self.q_max[i] - self.q[i]));
        (lo, hi)
    }

    /// q̇_ns = −k_H M⁻¹ ∇Hᵀ, the criterion's desired joint velocity (−k_H ∇Hᵀ if M is not positive definite).
    pub fn null_space_velocity(&self, k_h: f64) -> DVector<f64> {
        let (mut factor, mut out) = (DMatrix::zeros(0, 0), DVector::zeros(self.grad_h.len()));
        self.null_space_velocity_into(k_h, &mut factor, &mut out);
        out
    }

    /// [`Snapshot::null_space_velocity`] into `out` (length n), with `factor` as the storage of M's Cholesky
    /// factor: no allocation once `factor` is n×n (it is given back after each successful factorisation).
    pub fn null_space_velocity_into(
        &self,
        k_h: f64,
        factor: &mut DMatrix<f64>,
        out: &mut DVector<f64>,
    ) {
        let mut storage = std::mem::replace(factor, DMatrix::zeros(0, 0));
        if storage.shape() == self.mass.shape() {
            storage.copy_from(&self.mass);
        } else {
            storage = self.mass.clone();
        }
        out.copy_from(&self.grad_h);
        if let Some(c) = storage.cholesky() {
            c.solve_mut(out);
            *factor = c.unpack_dirty();
        }
        *out *= -k_h;
    }
}

/// Finite stand-in for an infinite bound.
pub const BIG: f64 = 1e6;

/// Row builders shared by every QP over x = [q̇ (n); …]: the same regulariser, velocity box and criterion row in
/// every baseline, written once.
pub mod rows {
    use super::Snapshot;
    use super::BIG;
    use nalgebra::{DMatrix, DVector};

    /// P[0..n, 0..n] = εM and q[0..n] = −εM q̇_ns: the term ½(q̇ − q̇_ns)ᵀ(εM)(q̇ − q̇_ns).
    pub fn regulariser(
        p: &mut DMatrix<f64>,
        q: &mut [f64],
        snap: &Snapshot,
        epsilon: f64,
        qd_ns: &DVector<f64>,
    ) {
        let n = snap.q.len();
        for r in 0..n {
            for c in 0..n {
                p[(r, c)] = epsilon * snap.mass[(r, c)];
            }
        }
        for i in 0..n {
            q[i] = -epsilon * (0..n).map(|k| snap.mass[(i, k)] * qd_ns[k]).sum::<f64>();
        }
    }

    /// Rows row0 … row0 + 2n: q̇ ≤ q̇_hi and −q̇ ≤ −q̇_lo, the box shaped by the position limits.
    pub fn velocity_box(
        a: &mut DMatrix<f64>,
        b: &mut [f64],
        row0: usize,
        snap: &Snapshot,
        limit_gain: f64,
    ) {
        let n = snap.q.len();
        for i in 0..n {
            let (lo, hi) = snap.velocity_box(limit_gain, i);
            a[(row0 + i, i)] = 1.0;
            b[row0 + i] = hi.min(BIG);
            a[(row0 + n + i, i)] = -1.0;
            b[row0 + n + i] = (-lo).min(BIG);
        }
    }

    /// Rows `row`, `row + 1`: ∇H q̇ − ξ ≤ −γ(H − H_d) and −ξ ≤ 0, with ξ in column `xi`.
    pub fn criterion(
        a: &mut DMatrix<f64>,
        b: &mut [f64],
        row: usize,
        xi: usize,
        snap: &Snapshot,
        gamma: f64,
    ) {
        for i in 0..snap.q.len() {
            a[(row, i)] = snap.grad_h[i];
        }
        a[(row, xi)] = -1.0;
        b[row] = -gamma * (snap.h - snap.h_d);
        a[(row + 1, xi)] = -1.0;
        b[row + 1] = 0.0;
    }
}
