//! QP task scaling (Flacco, De Luca, Khatib 2015 "saturation in the null space" / SNS task scaling; Drake's
//! DifferentialInverseKinematics with a scaled velocity): the primary task keeps its direction, only its
//! feed-forward is scaled by s, and the clock advances by s.
//!
//! Variables x = [q̇ (n); s; ξ]:
//!
//!   minimise   ½ (q̇ − q̇_ns)ᵀ (εM) (q̇ − q̇_ns) + ½ w_s (1 − s)² + w_ξ ξ
//!   subject to J q̇ − s x′_d = K_p e                      (task: only the feed-forward is scaled)
//!              q̇_lo ≤ q̇ ≤ q̇_hi                           (velocity box shaped by the position limits)
//!              max(α_min, s⁻ − ṡ_max Δt) ≤ s ≤ min(1, s⁻ + ṡ_max Δt)
//!              ∇H q̇ − ξ ≤ −γ (H − H_d),  ξ ≥ 0          (control-barrier condition on the criterion)
//!
//! with q̇_ns = −k_H M⁻¹∇Hᵀ. The optimal s is the method's time-scaling factor (τ += s Δt); q̇* is logged,
//! not applied: the shared impedance and null-space controllers act on the scaled reference.

use crate::qp::{ConeBlock, CscBuilder, QpOutcome, QpSettings, ReusableQp};
use crate::snapshot::{rows, Snapshot};
use nalgebra::{DMatrix, DVector};

pub use crate::snapshot::BIG;

/// Parameters (experiment table `[baselines.qp_scaling]`; α_min comes from `scaling.alpha_min`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(default, deny_unknown_fields)
)]
pub struct QpScalingParams {
    /// weight ε of the joint-velocity regulariser [-] (default 1e-3)
    pub epsilon: f64,
    /// weight w_s of (1 − s)² (default 10)
    pub w_s: f64,
    /// weight w_ξ of the criterion slack (default 100)
    pub w_xi: f64,
    /// barrier rate γ [1/s] (default 2; 0: H must not increase)
    pub gamma: f64,
    /// task error gain K_p [1/s] (default 10)
    pub k_p: f64,
    /// criterion velocity gain k_H of q̇_ns (default 1)
    pub k_h: f64,
    /// lower bound α_min of s (default 0.3; not a key of the table)
    #[cfg_attr(feature = "serde", serde(skip))]
    pub alpha_min: f64,
    /// rate limit |ṡ| [1/s] (default 10)
    pub s_rate: f64,
    /// position-limit approach gain of the velocity box [1/s] (default 10)
    pub limit_gain: f64,
}

impl Default for QpScalingParams {
    fn default() -> Self {
        Self {
            epsilon: 1e-3,
            w_s: 10.0,
            w_xi: 100.0,
            gamma: 2.0,
            k_p: 10.0,
            k_h: 1.0,
            alpha_min: 0.3,
            s_rate: 10.0,
            limit_gain: 10.0,
        }
    }
}

impl QpScalingParams {
    pub fn validate(&self) -> Result<(), String> {
        let nonneg = [
            ("epsilon", self.epsilon),
            ("w_s", self.w_s),
            ("w_xi", self.w_xi),
            ("gamma", self.gamma),
            ("k_p", self.k_p),
            ("k_h", self.k_h),
            ("s_rate", self.s_rate),
            ("limit_gain", self.limit_gain),
        ];
        for (k, v) in nonneg {
            let unbounded_rate = k == "s_rate" && v == f64::INFINITY;
            if !(v.is_finite() && v >= 0.0 || unbounded_rate) {
                return Err(format!("{k} = {v} must be a number ≥ 0"));
            }
        }
        if self.epsilon == 0.0 {
            return Err("epsilon must be > 0 (it makes the QP strictly convex in q̇)".into());
        }
        if !(self.alpha_min > 0.0 && self.alpha_min <= 1.0) {
            return Err(format!("alpha_min = {} must lie in (0, 1]", self.alpha_min));
        }
        Ok(())
    }
}

/// Solution of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalingSolution {
    pub outcome: QpOutcome,
    /// optimal scaling s* (NaN unless solved)
    pub s: f64,
    /// criterion slack ξ*
    pub xi: f64,
}

/// Reusable solver for one (n, m).
pub struct QpScaling {
    pub params: QpScalingParams,
    n: usize,
    m: usize,
    qp: ReusableQp,
    p: DMatrix<f64>,
    q: Vec<f64>,
    a: DMatrix<f64>,
    b: Vec<f64>,
    /// q̇_ns and the storage of M's factor behind it
    qd_ns: DVector<f64>,
    factor: DMatrix<f64>,
}

impl QpScaling {
    pub fn new(n: usize, m: usize, params: QpScalingParams, settings: &QpSettings) -> Self {
        let nv = n + 2;
        let rows = m + 2 * n + 4;
        let p_pat = CscBuilder::from_mask(nv, nv, true, move |r, c| {
            (r < n && c < n) || (r == n && c == n)
        });
        let a_pat = CscBuilder::from_mask(rows, nv, false, move |r, c| {
            if r < m {
                c <= n // J and −x′_d
            } else if r < m + 2 * n {
                c == (r - m) % n
            } else {
                match r - m - 2 * n {
                    0 | 1 => c == n,
                    2 => c < n || c == n + 1,
                    _ => c == n + 1,
                }
            }
        });
        Self {
            params,
            n,
            m,
            qp: ReusableQp::new(
                p_pat,
                a_pat,
                &[ConeBlock::Zero(m), ConeBlock::Nonnegative(2 * n + 4)],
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

    /// Solve at `snap`; s⁻ = `snap.previous_scale`.
    pub fn solve(&mut self, snap: &Snapshot) -> ScalingSolution {
        let (n, m, pr) = (self.n, self.m, self.params);
        assert_eq!(snap.dims(), (n, m), "snapshot size");
        snap.null_space_velocity_into(pr.k_h, &mut self.factor, &mut self.qd_ns);
        // objective
        self.p.fill(0.0);
        rows::regulariser(&mut self.p, &mut self.q, snap, pr.epsilon, &self.qd_ns);
        self.p[(n, n)] = pr.w_s;
        self.q[n] = -pr.w_s;
        self.q[n + 1] = pr.w_xi;
        // constraints
        self.a.fill(0.0);
        for r in 0..m {
            for c in 0..n {
                self.a[(r, c)] = snap.jac[(r, c)];
            }
            self.a[(r, n)] = -snap.path_tangent[r];
            self.b[r] = pr.k_p * snap.task_error[r];
        }
        rows::velocity_box(&mut self.a, &mut self.b, m, snap, pr.limit_gain);
        let r0 = m + 2 * n;
        let step = pr.s_rate * snap.dt;
        self.a[(r0, n)] = 1.0;
        self.b[r0] = 1.0f64.min(snap.previous_scale + step);
        self.a[(r0 + 1, n)] = -1.0;
        self.b[r0 + 1] = -(pr.alpha_min.max(snap.previous_scale - step));
        rows::criterion(&mut self.a, &mut self.b, r0 + 2, n + 1, snap, pr.gamma);
        let outcome = self.qp.solve(&self.p, &self.q, &self.a, &self.b);
        let x = self.qp.x();
        let ok = outcome.status.is_solved();
        ScalingSolution {
            outcome,
            s: if ok { x[n] } else { f64::NAN },
            xi: if ok { x[n + 1] } else { f64::NAN },
        }
    }

    /// q̇* of the last solve (n).
    pub fn qdot(&self) -> &[f64] {
        &self.qp.x()[..self.n]
    }

    /// The last problem as (P, q, A, b, number of equality rows) for independent checking.
    pub fn problem(&self) -> (&DMatrix<f64>, &[f64], &DMatrix<f64>, &[f64], usize) {
        (&self.p, &self.q, &self.a, &self.b, self.m)
    }

    /// Primal and dual solution of the last solve.
    pub fn primal_dual(&self) -> (&[f64], &[f64]) {
        (self.qp.x(), self.qp.z())
    }
}
