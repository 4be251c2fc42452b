//! QP task relaxation (soft primary task; NEO, Haviland & Corke 2021; TSID-style slack): the primary task may be
//! violated at a weighted cost, the clock runs at wall time, and the impedance set-point becomes the relaxed
//! x_r with ẋ_r = J q̇*.
//!
//! Variables x = [q̇ (n); d (k); ξ], slack δ = B d with B = I (m×m, the full task) or B = x′_d (m×1, the path
//! tangent only):
//!
//!   minimise   ½ (q̇ − q̇_ns)ᵀ (εM) (q̇ − q̇_ns) + ½ dᵀ W_d d + w_ξ ξ
//!   subject to J q̇ − B d = ẋ_d + K_p e                  (e = x_d(t) − x_r)
//!              q̇_lo ≤ q̇ ≤ q̇_hi,   d_lo ≤ d ≤ d_hi
//!              ∇H q̇ − ξ ≤ −γ (H − H_d),  ξ ≥ 0
//!
//! With B = x′_d, d ∈ [α_min − 1, 0], W_d = w_s and ẋ_d = x′_d this is exactly [`crate::qp_scaling`] with
//! s = 1 + d (tested): relaxation along the tangent with an advancing clock is time scaling.

use crate::qp::{ConeBlock, CscBuilder, QpOutcome, QpSettings, ReusableQp};
use crate::snapshot::BIG;
use crate::snapshot::{rows, Snapshot};
use nalgebra::{DMatrix, DVector};

/// Which slack directions the primary task may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlackBasis {
    /// every task row (k = m)
    Full,
    /// along the path tangent x′_d only (k = 1)
    Tangent,
}

/// Parameters (experiment table `[baselines.qp_relax]`; the slack bounds are not keys of the table).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct QpRelaxParams {
    /// joint-velocity regulariser ε (default 1e-3)
    pub epsilon: f64,
    /// slack weight W_d (diagonal, the same for every slack) (default 1e3)
    pub w_delta: f64,
    /// criterion-slack weight (default 100)
    pub w_xi: f64,
    /// barrier rate γ [1/s] (default 2)
    pub gamma: f64,
    /// task error gain K_p [1/s] (default 10)
    pub k_p: f64,
    /// criterion velocity gain k_H (default 1)
    pub k_h: f64,
    /// position-limit approach gain of the velocity box [1/s] (default 10)
    pub limit_gain: f64,
    /// bounds of every slack coordinate d (default unbounded)
    #[cfg_attr(feature = "serde", serde(skip))]
    pub d_lo: f64,
    #[cfg_attr(feature = "serde", serde(skip))]
    pub d_hi: f64,
}

impl Default for QpRelaxParams {
    fn default() -> Self {
        Self {
            epsilon: 1e-3,
            w_delta: 1e3,
            w_xi: 100.0,
            gamma: 2.0,
            k_p: 10.0,
            k_h: 1.0,
            limit_gain: 10.0,
            d_lo: -BIG,
            d_hi: BIG,
        }
    }
}

impl QpRelaxParams {
    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [
            ("epsilon", self.epsilon),
            ("w_delta", self.w_delta),
            ("w_xi", self.w_xi),
            ("gamma", self.gamma),
            ("k_p", self.k_p),
            ("k_h", self.k_h),
            ("limit_gain", self.limit_gain),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{k} = {v} must be a finite number ≥ 0"));
            }
        }
        if self.epsilon == 0.0 || self.w_delta == 0.0 {
            return Err("epsilon and w_delta must be > 0 (strict convexity)".into());
        }
        if self.d_lo > self.d_hi || self.d_lo.is_nan() || self.d_hi.is_nan() {
            return Err(format!(
                "slack bounds [{}, {}] are empty",
                self.d_lo, self.d_hi
            ));
        }
        Ok(())
    }
}

/// Reusable solver for one (n, m, basis).
pub struct QpRelax {
    pub params: QpRelaxParams,
    pub basis: SlackBasis,
    n: usize,
    m: usize,
    k: usize,
    /// whether the slack-bound rows exist (only when a bound is finite)
    bounded: bool,
    qp: ReusableQp,
    p: DMatrix<f64>,
    q: Vec<f64>,
    a: DMatrix<f64>,
    b: Vec<f64>,
    /// q̇_ns and the storage of M's factor behind it
    qd_ns: DVector<f64>,
    factor: DMatrix<f64>,
}

impl QpRelax {
    pub fn new(
        n: usize,
        m: usize,
        basis: SlackBasis,
        params: QpRelaxParams,
        settings: &QpSettings,
    ) -> Self {
        let k = if basis == SlackBasis::Full { m } else { 1 };
        let bounded = params.d_lo > -BIG || params.d_hi < BIG;
        let kb = if bounded { k } else { 0 };
        let nv = n + k + 1;
        let rows = m + 2 * n + 2 * kb + 2;
        let p_pat = CscBuilder::from_mask(nv, nv, true, move |r, c| {
            (r < n && c < n) || (r >= n && r < n + k && r == c)
        });
        let a_pat = CscBuilder::from_mask(rows, nv, false, move |r, c| {
            if r < m {
                c < n || (c < n + k && (basis == SlackBasis::Tangent || c - n == r))
            } else if r < m + 2 * n {
                c == (r - m) % n
            } else if r < m + 2 * n + 2 * kb {
                c == n + (r - m - 2 * n) % k
            } else if r == m + 2 * n + 2 * kb {
                c < n || c == n + k
            } else {
                c == n + k
            }
        });
        Self {
            params,
            basis,
            n,
            m,
            k,
            bounded,
            qp: ReusableQp::new(
                p_pat,
                a_pat,
                &[
                    ConeBlock::Zero(m),
                    ConeBlock::Nonnegative(2 * n + 2 * kb + 2),
                ],
                settings,
            ),
            p: DMatrix::zeros(nv, nv),
            q: vec![0.0; nv],
            a: DMatrix::zeros(rows, nv),
            b: vec![0.0; rows],
            qd_ns: DVector::zeros(n),
            factor: DMatrix::zeros(n, n),
        }
    }

    /// Solve at `snap` (task_error = x_d(t) − x_r, task_velocity = ẋ_d(t)).
    pub fn solve(&mut self, snap: &Snapshot) -> QpOutcome {
        let (n, m, k, pr) = (self.n, self.m, self.k, self.params);
        assert_eq!(snap.dims(), (n, m), "snapshot size");
        snap.null_space_velocity_into(pr.k_h, &mut self.factor, &mut self.qd_ns);
        self.p.fill(0.0);
        self.q.iter_mut().for_each(|x| *x = 0.0);
        rows::regulariser(&mut self.p, &mut self.q, snap, pr.epsilon, &self.qd_ns);
        for j in 0..k {
            self.p[(n + j, n + j)] = pr.w_delta;
        }
        self.q[n + k] = pr.w_xi;
        self.a.fill(0.0);
        for r in 0..m {
            for c in 0..n {
                self.a[(r, c)] = snap.jac[(r, c)];
            }
            match self.basis {
                SlackBasis::Full => self.a[(r, n + r)] = -1.0,
                SlackBasis::Tangent => self.a[(r, n)] = -snap.path_tangent[r],
            }
            self.b[r] = snap.task_velocity[r] + pr.k_p * snap.task_error[r];
        }
        rows::velocity_box(&mut self.a, &mut self.b, m, snap, pr.limit_gain);
        let r0 = m + 2 * n;
        let kb = if self.bounded { k } else { 0 };
        for j in 0..kb {
            self.a[(r0 + j, n + j)] = 1.0;
            self.b[r0 + j] = pr.d_hi.min(BIG);
            self.a[(r0 + k + j, n + j)] = -1.0;
            self.b[r0 + k + j] = (-pr.d_lo).min(BIG);
        }
        let r1 = r0 + 2 * kb;
        rows::criterion(&mut self.a, &mut self.b, r1, n + k, snap, pr.gamma);
        self.qp.solve(&self.p, &self.q, &self.a, &self.b)
    }

    /// q̇* of the last solve.
    pub fn qdot(&self) -> &[f64] {
        &self.qp.x()[..self.n]
    }

    /// slack coordinates d* of the last solve (k).
    pub fn slack(&self) -> &[f64] {
        &self.qp.x()[self.n..self.n + self.k]
    }

    pub fn problem(&self) -> (&DMatrix<f64>, &[f64], &DMatrix<f64>, &[f64], usize) {
        (&self.p, &self.q, &self.a, &self.b, self.m)
    }

    pub fn primal_dual(&self) -> (&[f64], &[f64]) {
        (self.qp.x(), self.qp.z())
    }
}
