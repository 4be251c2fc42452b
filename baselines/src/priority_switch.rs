//! Priority switching (continuous task transitions: Han & Park 2013, Dietrich et al. 2012, Petrič & Žlajpah
//! 2013) between two lexicographic QP cascades (Kanoun et al. 2011, Escande et al. 2014).
//!
//! Each stage is the task QP over x = [q̇ (n); δ (m); ξ]:
//!
//!   minimise   ½ (q̇ − q̇_ns)ᵀ (εM) (q̇ − q̇_ns) + ½ w_δ |δ|² + w_ξ ξ
//!   subject to J q̇ − δ = ẋ_d + K_p e,   q̇_lo ≤ q̇ ≤ q̇_hi,   ∇H q̇ − ξ ≤ −γ (H − H_d),   0 ≤ ξ ≤ ξ_max
//!
//! * ordering P (primary over criterion): stage 1 ignores the criterion (its row is dropped) and yields δ₁*; stage 2 freezes
//!   the primary slack (δ = δ₁*, i.e. no slack with the right-hand side shifted) and minimises the criterion slack.
//! * ordering C (criterion over primary): stage 1 minimises the criterion slack (primary slack nearly free) and
//!   yields ξ₁*; stage 2 minimises the primary slack subject to ξ ≤ ξ₁*.
//!
//! The output is q̇ = (1 − S(h)) q̇_P + S(h) q̇_C with S(h) = 3h² − 2h³ and the activation h driven by
//! e_H = H − H_d with hysteresis (on above e_on, off below e_off) and rate limit; only P is solved when h = 0,
//! only C when h = 1.

use crate::qp::{ConeBlock, CscBuilder, QpOutcome, QpSettings, ReusableQp};
use crate::qp_relax::QpRelaxParams;
use crate::snapshot::BIG;
use crate::snapshot::{rows, Snapshot};
use nalgebra::{DMatrix, DVector};

/// Relative and absolute tolerance with which ordering C freezes its optimal criterion slack: stage 2 allows
/// ξ ≤ ξ₁*(1 + FREEZE_REL) + FREEZE_ABS.
pub const FREEZE_REL: f64 = 1e-4;
pub const FREEZE_ABS: f64 = 1e-5;

/// Smoothstep S(h) = 3h² − 2h³ on [0, 1].
pub fn smoothstep(h: f64) -> f64 {
    let h = h.clamp(0.0, 1.0);
    h * h * (3.0 - 2.0 * h)
}

/// Activation with hysteresis and a rate limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Activation {
    /// current activation h ∈ [0, 1]
    pub h: f64,
    /// hysteresis state
    pub on: bool,
    pub e_on: f64,
    pub e_off: f64,
    /// rate limit [1/s]
    pub rate: f64,
}

impl Activation {
    pub fn new(e_on: f64, e_off: f64, rate: f64) -> Self {
        Self {
            h: 0.0,
            on: false,
            e_on,
            e_off,
            rate,
        }
    }

    /// Update with the criterion error e_H over dt \[s\]; returns S(h).
    pub fn update(&mut self, e_h: f64, dt: f64) -> f64 {
        if e_h > self.e_on {
            self.on = true;
        } else if e_h < self.e_off {
            self.on = false;
        }
        let target = if self.on { 1.0 } else { 0.0 };
        let step = self.rate * dt;
        self.h = (self.h + (target - self.h).clamp(-step, step)).clamp(0.0, 1.0);
        smoothstep(self.h)
    }
}

/// One stage of a cascade (fixed structure).
struct Stage {
    n: usize,
    m: usize,
    slack: bool,
    /// whether the row ξ ≤ ξ_max exists (ordering C, stage 2)
    xi_cap: bool,
    qp: ReusableQp,
    p: DMatrix<f64>,
    q: Vec<f64>,
    a: DMatrix<f64>,
    b: Vec<f64>,
}

impl Stage {
    fn new(n: usize, m: usize, slack: bool, xi_cap: bool, settings: &QpSettings) -> Self {
        let k = if slack { m } else { 0 };
        let nv = n + k + 1;
        let ineq = 2 * n + 2 + usize::from(xi_cap);
        let rows = m + ineq;
        let p_pat = CscBuilder::from_mask(nv, nv, true, move |r, c| {
            (r < n && c < n) || (r >= n && r < n + k && r == c)
        });
        let a_pat = CscBuilder::from_mask(rows, nv, false, move |r, c| {
            if r < m {
                c < n || (slack && c == n + r)
            } else if r < m + 2 * n {
                c == (r - m) % n
            } else if r == m + 2 * n {
                c < n || c == n + k
            } else {
                c == n + k
            }
        });
        Self {
            n,
            m,
            slack,
            xi_cap,
            qp: ReusableQp::new(
                p_pat,
                a_pat,
                &[ConeBlock::Zero(m), ConeBlock::Nonnegative(ineq)],
                settings,
            ),
            p: DMatrix::zeros(nv, nv),
            q: vec![0.0; nv],
            a: DMatrix::zeros(rows, nv),
            b: vec![0.0; rows],
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        snap: &Snapshot,
        pr: &QpRelaxParams,
        qd_ns: &DVector<f64>,
        w_delta: f64,
        w_xi: f64,
        rhs_shift: Option<&DVector<f64>>,
        xi_max: f64,
        criterion: bool,
    ) -> QpOutcome {
        let (n, m) = (self.n, self.m);
        let k = if self.slack { m } else { 0 };
        self.p.fill(0.0);
        self.q.iter_mut().for_each(|x| *x = 0.0);
        rows::regulariser(&mut self.p, &mut self.q, snap, pr.epsilon, qd_ns);
        for j in 0..k {
            self.p[(n + j, n + j)] = w_delta;
        }
        self.q[n + k] = w_xi;
        self.a.fill(0.0);
        for r in 0..m {
            for c in 0..n {
                self.a[(r, c)] = snap.jac[(r, c)];
            }
            if self.slack {
                self.a[(r, n + r)] = -1.0;
            }
            self.b[r] = snap.task_velocity[r]
                + pr.k_p * snap.task_error[r]
                + rhs_shift.map(|s| s[r]).unwrap_or(0.0);
        }
        rows::velocity_box(&mut self.a, &mut self.b, m, snap, pr.limit_gain);
        let r1 = m + 2 * n;
        // without the criterion (stage P1) the row degenerates to −ξ ≤ 0 and ξ = 0 at the optimum
        for i in 0..n {
            self.a[(r1, i)] = if criterion { snap.grad_h[i] } else { 0.0 };
        }
        self.a[(r1, n + k)] = -1.0;
        self.b[r1] = if criterion {
            -pr.gamma * (snap.h - snap.h_d)
        } else {
            0.0
        };
        self.a[(r1 + 1, n + k)] = -1.0;
        self.b[r1 + 1] = 0.0;
        if self.xi_cap {
            self.a[(r1 + 2, n + k)] = 1.0;
            self.b[r1 + 2] = xi_max;
        }
        self.qp.solve(&self.p, &self.q, &self.a, &self.b)
    }

    fn x(&self) -> &[f64] {
        self.qp.x()
    }
}

/// The outcomes of the stages that ran in one step, in P1, P2, C1, C2 order (skipped stages absent; at most
/// four, held without allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageOutcomes {
    items: [QpOutcome; 4],
    len: usize,
}

impl StageOutcomes {
    fn new() -> Self {
        let none = QpOutcome {
            status: crate::qp::QpStatus::SetupFailed,
            iterations: 0,
            objective: f64::NAN,
        };
        Self {
            items: [none; 4],
            len: 0,
        }
    }

    fn push(&mut self, o: QpOutcome) {
        self.items[self.len] = o;
        self.len += 1;
    }

    pub fn as_slice(&self) -> &[QpOutcome] {
        &self.items[..self.len]
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Outcome of one switching step.
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchOutcome {
    /// statuses of the stages that ran (P1, P2, C1, C2 order; skipped stages absent)
    pub outcomes: StageOutcomes,
    /// blending weight S(h)
    pub blend: f64,
    /// true if every stage that ran solved
    pub solved: bool,
}

/// The two cascades and the activation.
pub struct PrioritySwitch {
    pub params: QpRelaxParams,
    pub activation: Activation,
    /// criterion-slack weight of the criterion stages
    pub w_xi: f64,
    p1: Stage,
    p2: Stage,
    c1: Stage,
    c2: Stage,
    qdot: DVector<f64>,
    /// q̇_ns, the storage of M's factor behind it, and P1's optimal primary slack δ₁*
    qd_ns: DVector<f64>,
    factor: DMatrix<f64>,
    delta: DVector<f64>,
}

impl PrioritySwitch {
    pub fn new(
        n: usize,
        m: usize,
        params: QpRelaxParams,
        activation: Activation,
        settings: &QpSettings,
    ) -> Self {
        Self {
            params,
            activation,
            w_xi: 100.0,
            p1: Stage::new(n, m, true, false, settings),
            p2: Stage::new(n, m, false, false, settings),
            c1: Stage::new(n, m, true, false, settings),
            c2: Stage::new(n, m, true, true, settings),
            qdot: DVector::zeros(n),
            qd_ns: DVector::zeros(n),
            factor: DMatrix::zeros(n, n),
            delta: DVector::zeros(m),
        }
    }

    /// One step: update the activation from e_H = H − H_d, run the needed stages, blend.
    pub fn solve(&mut self, snap: &Snapshot) -> SwitchOutcome {
        let pr = self.params;
        let n = snap.q.len();
        let m = snap.jac.nrows();
        let blend = self.activation.update(snap.h - snap.h_d, snap.dt);
        snap.null_space_velocity_into(pr.k_h, &mut self.factor, &mut self.qd_ns);
        let qd_ns = &self.qd_ns;
        let mut outcomes = StageOutcomes::new();
        let mut solved = true;
        self.qdot.fill(0.0);
        if blend < 1.0 {
            let o1 = self
                .p1
                .solve(snap, &pr, qd_ns, pr.w_delta, self.w_xi, None, BIG, false);
            outcomes.push(o1);
            solved &= o1.status.is_solved();
            if o1.status.is_solved() {
                self.delta.copy_from_slice(&self.p1.x()[n..n + m]);
                let o2 = self.p2.solve(
                    snap,
                    &pr,
                    qd_ns,
                    0.0,
                    self.w_xi,
                    Some(&self.delta),
                    BIG,
                    true,
                );
                outcomes.push(o2);
                solved &= o2.status.is_solved();
                for i in 0..n {
                    self.qdot[i] += (1.0 - blend) * self.p2.x()[i];
                }
            }
        }
        if blend > 0.0 {
            // stage 1: criterion first, primary slack nearly free (tiny weight keeps the QP strictly convex)
            let o1 = self.c1.solve(
                snap,
                &pr,
                qd_ns,
                pr.w_delta * 1e-6,
                self.w_xi,
                None,
                BIG,
                true,
            );
            outcomes.push(o1);
            solved &= o1.status.is_solved();
            if o1.status.is_solved() {
                let xi1 = self.c1.x()[n + m];
                // freeze the optimal criterion slack; the tolerance keeps the feasible set
                // from degenerating to a point, which otherwise ends in AlmostSolved
                let o2 = self.c2.solve(
                    snap,
                    &pr,
                    qd_ns,
                    pr.w_delta,
                    0.0,
                    None,
                    xi1 * (1.0 + FREEZE_REL) + FREEZE_ABS,
                    true,
                );
                outcomes.push(o2);
                solved &= o2.status.is_solved();
                for i in 0..n {
                    self.qdot[i] += blend * self.c2.x()[i];
                }
            }
        }
        SwitchOutcome {
            outcomes,
            blend,
            solved,
        }
    }

    /// Blended q̇ of the last step (valid when `solved`).
    pub fn qdot(&self) -> &DVector<f64> {
        &self.qdot
    }
}
