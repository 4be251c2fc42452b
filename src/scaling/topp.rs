//! Time-optimal path parameterisation by reachability analysis (TOPP-RA: H. Pham, Q.-C. Pham, "A new approach
//! to time-optimal path parameterization based on reachability analysis", IEEE T-RO 34(3), 2018).
//!
//! Problem: given a joint path q(s), s ∈ [s_0, s_N], find ṡ(s) ≥ 0 from rest to rest that minimises the
//! traversal time T = ∫ ds / ṡ subject to, at every grid point s_i (collocation),
//!   τ_min ≤ a_i u_i + b_i x_i + c_i ≤ τ_max,  a_i = M(q_i) q′_i,  b_i = M(q_i) q″_i + C(q_i, q′_i) q′_i,
//!   c_i = g(q_i)   (the torque limits; τ = M q̈ + C q̇ + g with q̇ = q′ṡ, q̈ = q′s̈ + q″ṡ²),
//!   x_i q′_{ij}² ≤ q̇_max,j²   (the joint-velocity limits),
//! with x = ṡ², u = s̈, and x_{i+1} = x_i + 2 Δ_i u_i (constant s̈ on each interval), x_0 = x_N = 0.
//! The backward pass computes the controllable sets K_i = {x_i : some admissible u_i leads into K_{i+1}},
//! K_N = {0}; the forward pass takes the largest admissible u_i from x_0 = 0 that stays in K_{i+1}. Each K_i
//! is the projection onto x of a polygon in (u, x): it is computed exactly by eliminating u (Fourier–Motzkin:
//! every pair of an upper and a lower bound on u gives one bound on x), as TOPP-RA's own 2-D LP does, so no
//! solver tolerance enters. T = Σ 2Δ_i / (√x_i + √x_{i+1}).

use crate::robot::algorithms;
use crate::robot::data::Data;
use crate::robot::model::Model;
use nalgebra::DVector;

/// The joint path at its grid points: s, q(s), q′(s), q″(s).
#[derive(Clone, Debug, PartialEq)]
pub struct JointPath {
    /// grid s_0 < … < s_N [-]
    pub s: Vec<f64>,
    /// q, dq/ds and d²q/ds² at each grid point \[rad or m\] (per unit of s)
    pub q: Vec<DVector<f64>>,
    pub dq: Vec<DVector<f64>>,
    pub ddq: Vec<DVector<f64>>,
}

/// The outcome of [`time_optimal`].
#[derive(Clone, Debug, PartialEq)]
pub enum ToppStatus {
    /// the profile x_i = ṡ² at the grid points [1/s²], its traversal time \[s\] and the controllable sets
    /// K_i = [lo, hi] of x
    Solved {
        x: Vec<f64>,
        duration: f64,
        controllable: Vec<(f64, f64)>,
    },
    /// no admissible profile: the controllable set at this grid point is empty, or the path cannot start
    /// from rest (the torque limits cannot hold the robot still there)
    Infeasible { at: usize },
}

/// One inequality α u + β x ≤ γ.
#[derive(Clone, Copy, Debug)]
struct Row {
    alpha: f64,
    beta: f64,
    gamma: f64,
}

/// The constraint coefficients at every grid point: the torque rows and the velocity bound on x.
fn stage_rows(model: &Model, path: &JointPath) -> Vec<Vec<Row>> {
    let n = model.nv;
    let mut data = Data::new(model);
    let zero = DVector::zeros(n);
    (0..path.s.len())
        .map(|i| {
            let (q, dq, ddq) = (&path.q[i], &path.dq[i], &path.ddq[i]);
            let c = algorithms::rnea(model, &mut data, q, &zero, &zero).clone();
            let a = algorithms::rnea(model, &mut data, q, &zero, dq) - &c;
            let b = algorithms::rnea(model, &mut data, q, dq, ddq) - &c;
            let mut rows = Vec::with_capacity(2 * n + 2);
            for j in 0..n {
                let tau = model.effort_limits[j];
                if tau.is_finite() {
                    rows.push(Row {
                        alpha: a[j],
                        beta: b[j],
                        gamma: tau - c[j],
                    });
                    rows.push(Row {
                        alpha: -a[j],
                        beta: -b[j],
                        gamma: tau + c[j],
                    });
                }
                let v = model.velocity_limits[j];
                if v.is_finite() && dq[j] != 0.0 {
                    rows.push(Row {
                        alpha: 0.0,
                        beta: 1.0,
                        gamma: (v / dq[j]).powi(2),
                    });
                }
            }
            rows.push(Row {
                alpha: 0.0,
                beta: -1.0,
                gamma: 0.0,
            });
            rows
        })
        .collect()
}

/// The interval of x for which some u satisfies every row (u eliminated pairwise); None if empty.
fn project_onto_x(rows: &[Row]) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    let mut bound = |beta: f64, gamma: f64| {
        // β x ≤ γ
        if beta > 0.0 {
            hi = hi.min(gamma / beta);
            true
        } else if beta < 0.0 {
            lo = lo.max(gamma / beta);
            true
        } else {
            gamma >= -1e-12 * gamma.abs().max(1.0)
        }
    };
    for r in rows.iter().filter(|r| r.alpha == 0.0) {
        if !bound(r.beta, r.gamma) {
            return None;
        }
    }
    for up in rows.iter().filter(|r| r.alpha > 0.0) {
        for down in rows.iter().filter(|r| r.alpha < 0.0) {
            // u ≤ (γ₁ − β₁x)/α₁ and u ≥ (γ₂ − β₂x)/α₂ (α₂ < 0): (γ₂ − β₂x)/α₂ ≤ (γ₁ − β₁x)/α₁
            let (p, m) = (up.alpha, -down.alpha);
            // multiply by p·m > 0: m(γ₁ − β₁x) + p(γ₂ − β₂x) ≥ 0
            if !bound(m * up.beta + p * down.beta, m * up.gamma + p * down.gamma) {
                return None;
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The largest u with every row satisfied at this x; None if none is.
fn largest_u(rows: &[Row], x: f64) -> Option<f64> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        let rest = r.gamma - r.beta * x;
        if r.alpha > 0.0 {
            hi = hi.min(rest / r.alpha);
        } else if r.alpha < 0.0 {
            lo = lo.max(rest / r.alpha);
        } else if rest < -1e-9 * r.gamma.abs().max(1.0) {
            return None;
        }
    }
    (lo <= hi + 1e-12 * hi.abs().max(1.0)).then_some(hi.max(lo))
}

/// The time-optimal rest-to-rest profile along `path` at `model`'s effort and velocity limits (see the module
/// doc).
pub fn time_optimal(model: &Model, path: &JointPath) -> ToppStatus {
    let rows = stage_rows(model, path);
    let last = path.s.len() - 1;
    // the step rows x_i + 2Δ_i u_i ∈ K_{i+1}
    let with_next = |i: usize, next: (f64, f64)| -> Vec<Row> {
        let d = 2.0 * (path.s[i + 1] - path.s[i]);
        let mut r = rows[i].clone();
        r.push(Row {
            alpha: d,
            beta: 1.0,
            gamma: next.1,
        });
        r.push(Row {
            alpha: -d,
            beta: -1.0,
            gamma: -next.0,
        });
        r
    };
    let mut sets = vec![(0.0, 0.0); last + 1];
    for i in (0..last).rev() {
        match project_onto_x(&with_next(i, sets[i + 1])) {
            Some(k) => sets[i] = k,
            None => return ToppStatus::Infeasible { at: i },
        }
    }
    if sets[0].0 > 0.0 {
        return ToppStatus::Infeasible { at: 0 };
    }
    let mut x = vec![0.0; last + 1];
    for i in 0..last {
        let Some(u) = largest_u(&with_next(i, sets[i + 1]), x[i]) else {
            return ToppStatus::Infeasible { at: i };
        };
        let d = 2.0 * (path.s[i + 1] - path.s[i]);
        // rounding may leave the step a hair outside the next set: keep it inside
        x[i + 1] = (x[i] + d * u).clamp(sets[i + 1].0, sets[i + 1].1);
    }
    let duration = (0..last)
        .map(|i| 2.0 * (path.s[i + 1] - path.s[i]) / (x[i].sqrt() + x[i + 1].sqrt()))
        .sum();
    ToppStatus::Solved {
        x,
        duration,
        controllable: sets,
    }
}
