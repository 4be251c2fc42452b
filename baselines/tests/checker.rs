//! One checker for every QP baseline (the sns_ik pattern): seeded random problems that are feasible by
//! construction, each solution verified by an independent recomputation of feasibility, bounds, the criterion
//! row and the KKT residuals; closed-form optima; the unification of tangent relaxation and scaling;
//! infeasible instances come back with a status.

use nalgebra::{DMatrix, DVector};
use tsbench_baselines::check::kkt_residuals;
use tsbench_baselines::qp_relax::{QpRelax, QpRelaxParams, SlackBasis};
use tsbench_baselines::qp_scaling::{QpScaling, QpScalingParams};
use tsbench_baselines::{KktSolver, QpSettings, QpStatus, Snapshot};

/// Tight tolerances for comparisons with closed forms (the default 1e-8 gap gives ~1e-5 in s near a bound).
fn tight() -> QpSettings {
    QpSettings {
        max_iter: 200,
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        tol_feas: 1e-12,
        ..QpSettings::default()
    }
}

struct Rng(u64);
impl Rng {
    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        lo + (hi - lo) * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.u(-1.0, 1.0))
    }
}

/// A random snapshot whose constraints admit q̇ = J⁺(x′_d + K_p e) at s = 1 inside the box.
fn random_snapshot(rng: &mut Rng, n: usize, m: usize) -> Snapshot {
    let mut s = Snapshot::zeros(n, m);
    let b = rng.mat(n, n);
    s.mass = &b * b.transpose() + DMatrix::identity(n, n) * 0.2;
    s.jac = rng.mat(m, n);
    s.grad_h = DVector::from_fn(n, |_, _| rng.u(-2.0, 2.0));
    s.h = rng.u(1.0, 3.0);
    s.h_d = s.h - rng.u(0.0, 0.5);
    s.task_error = DVector::from_fn(m, |_, _| rng.u(-0.01, 0.01));
    s.path_tangent = DVector::from_fn(m, |_, _| rng.u(-0.5, 0.5));
    s.task_velocity = s.path_tangent.clone();
    s.q = DVector::from_fn(n, |_, _| rng.u(-1.0, 1.0));
    s.q_min = DVector::from_element(n, -2.5);
    s.q_max = DVector::from_element(n, 2.5);
    s.qd_max = DVector::from_element(n, 50.0);
    s.previous_scale = rng.u(0.4, 1.0);
    s
}

#[test]
fn qp_scaling_solutions_pass_the_independent_check() {
    let mut rng = Rng(1);
    for (n, m) in [(7, 6), (7, 3), (4, 2)] {
        let params = QpScalingParams::default();
        let mut qp = QpScaling::new(n, m, params, &QpSettings::default());
        for _ in 0..30 {
            let snap = random_snapshot(&mut rng, n, m);
            let sol = qp.solve(&snap);
            assert_eq!(sol.outcome.status, QpStatus::Solved);
            let (p, q, a, b, n_eq) = qp.problem();
            let (x, z) = qp.primal_dual();
            let r = kkt_residuals(p, q, a, b, n_eq, x, z);
            assert!(r.ok(1e-6), "{r:?}");
            // bounds and the criterion row, recomputed from the snapshot
            let step = params.s_rate * snap.dt;
            assert!(sol.s >= params.alpha_min.max(snap.previous_scale - step) - 1e-7);
            assert!(sol.s <= 1f64.min(snap.previous_scale + step) + 1e-7);
            let qd = DVector::from_column_slice(qp.qdot());
            let task = &snap.jac * &qd - &snap.path_tangent * sol.s - &snap.task_error * params.k_p;
            assert!(task.amax() < 1e-6, "task equality {}", task.amax());
            assert!(snap.grad_h.dot(&qd) - sol.xi <= -params.gamma * (snap.h - snap.h_d) + 1e-6);
            assert!(sol.xi >= -1e-8);
            for i in 0..n {
                let (lo, hi) = snap.velocity_box(params.limit_gain, i);
                assert!(qd[i] >= lo - 1e-6 && qd[i] <= hi + 1e-6);
            }
        }
    }
}

#[test]
fn both_kkt_backends_solve_the_same_scaling_problems() {
    // QDLDL (the default) and faer's sparse LDLᵀ factor the same KKT system: same status, same solution
    let mut rng = Rng(5);
    for (n, m) in [(7, 6), (4, 2)] {
        let params = QpScalingParams::default();
        let by = |kkt| {
            QpScaling::new(
                n,
                m,
                params,
                &QpSettings {
                    kkt_solver: kkt,
                    ..tight()
                },
            )
        };
        let (mut qdldl, mut faer) = (by(KktSolver::Qdldl), by(KktSolver::Faer));
        for _ in 0..10 {
            let snap = random_snapshot(&mut rng, n, m);
            let (a, b) = (qdldl.solve(&snap), faer.solve(&snap));
            assert_eq!(a.outcome.status, QpStatus::Solved);
            assert_eq!(b.outcome.status, QpStatus::Solved);
            assert!((a.s - b.s).abs() < 1e-7, "s: {} vs {}", a.s, b.s);
            let (xa, xb) = (qdldl.qdot().to_vec(), faer.qdot().to_vec());
            let diff = xa
                .iter()
                .zip(&xb)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-6, "q̇ differs by {diff}");
        }
    }
}

#[test]
fn qp_relax_solutions_pass_the_independent_check() {
    let mut rng = Rng(2);
    for (n, m) in [(7, 6), (4, 2)] {
        for basis in [SlackBasis::Full, SlackBasis::Tangent] {
            let mut qp = QpRelax::new(
                n,
                m,
                basis,
                QpRelaxParams::default(),
                &QpSettings::default(),
            );
            for _ in 0..20 {
                let snap = random_snapshot(&mut rng, n, m);
                let out = qp.solve(&snap);
                assert_eq!(out.status, QpStatus::Solved, "{basis:?}");
                let (p, q, a, b, n_eq) = qp.problem();
                let (x, z) = qp.primal_dual();
                assert!(kkt_residuals(p, q, a, b, n_eq, x, z).ok(1e-6));
            }
        }
    }
}

#[test]
fn scaling_matches_its_closed_form_when_no_inequality_is_active() {
    // square J: q̇ = J⁻¹(s x′ + K_p e), f(s) = ½ε(sa + c)ᵀM(sa + c) + ½w_s(1 − s)²  →  s* = (w_s − ε aᵀMc)/(ε aᵀMa + w_s)
    let mut rng = Rng(3);
    let (n, m) = (4, 4);
    let params = QpScalingParams {
        s_rate: f64::INFINITY,
        gamma: 0.0,
        alpha_min: 0.05,
        ..Default::default()
    };
    let mut qp = QpScaling::new(n, m, params, &tight());
    let mut checked = 0;
    for _ in 0..40 {
        let mut snap = random_snapshot(&mut rng, n, m);
        snap.jac += DMatrix::identity(n, n) * 2.0; // well conditioned
        snap.h_d = snap.h; // criterion row: ∇H q̇ ≤ ξ, inactive when ∇H q̇ ≤ 0 — checked below
        snap.grad_h *= 0.0;
        let jinv = snap.jac.clone().try_inverse().unwrap();
        let a = &jinv * &snap.path_tangent;
        let c = &jinv * &snap.task_error * params.k_p - snap.null_space_velocity(params.k_h);
        let s_free = (params.w_s - params.epsilon * a.dot(&(&snap.mass * &c)))
            / (params.epsilon * a.dot(&(&snap.mass * &a)) + params.w_s);
        if !(params.alpha_min..=1.0).contains(&s_free) {
            continue;
        }
        let sol = qp.solve(&snap);
        assert_eq!(sol.outcome.status, QpStatus::Solved);
        assert!((sol.s - s_free).abs() < 1e-6, "{} vs {s_free}", sol.s);
        checked += 1;
    }
    assert!(
        checked > 10,
        "only {checked} instances had an interior optimum"
    );
}

#[test]
fn tangent_relaxation_with_an_advancing_clock_equals_scaling() {
    let mut rng = Rng(4);
    let (n, m) = (7, 6);
    let sp = QpScalingParams {
        s_rate: f64::INFINITY,
        ..Default::default()
    };
    let rp = QpRelaxParams {
        epsilon: sp.epsilon,
        w_delta: sp.w_s,
        w_xi: sp.w_xi,
        gamma: sp.gamma,
        k_p: sp.k_p,
        k_h: sp.k_h,
        limit_gain: sp.limit_gain,
        d_lo: sp.alpha_min - 1.0,
        d_hi: 0.0,
    };
    let mut scaling = QpScaling::new(n, m, sp, &tight());
    let mut relax = QpRelax::new(n, m, SlackBasis::Tangent, rp, &tight());
    for _ in 0..20 {
        let mut snap = random_snapshot(&mut rng, n, m);
        snap.task_velocity = snap.path_tangent.clone(); // α = 1: ẋ_d = x′_d
        let s = scaling.solve(&snap);
        let r = relax.solve(&snap);
        assert!(s.outcome.status.is_solved() && r.status.is_solved());
        assert!(
            (s.s - (1.0 + relax.slack()[0])).abs() < 1e-6,
            "s = {} vs 1 + d = {}",
            s.s,
            1.0 + relax.slack()[0]
        );
        for i in 0..n {
            assert!((scaling.qdot()[i] - relax.qdot()[i]).abs() < 1e-5);
        }
    }
}

#[test]
fn infeasible_instances_return_a_status() {
    let mut rng = Rng(5);
    let (n, m) = (4, 2);
    let mut snap = random_snapshot(&mut rng, n, m);
    // q beyond its upper limit with a zero velocity limit: the box is empty
    snap.q[0] = 3.0;
    snap.qd_max = DVector::from_element(n, 0.0);
    snap.task_error[0] = 0.5;
    let mut qp = QpScaling::new(n, m, QpScalingParams::default(), &QpSettings::default());
    let sol = qp.solve(&snap);
    assert!(!sol.outcome.status.is_solved(), "{:?}", sol.outcome.status);
    assert!(sol.s.is_nan());
    let mut relax = QpRelax::new(
        n,
        m,
        SlackBasis::Full,
        QpRelaxParams::default(),
        &QpSettings::default(),
    );
    assert!(!relax.solve(&snap).status.is_solved());
    // non-finite data
    snap.grad_h[1] = f64::NAN;
    assert_eq!(qp.solve(&snap).outcome.status, QpStatus::SetupFailed);
}

use tsbench_baselines::priority_switch::{
    smoothstep, Activation, PrioritySwitch, FREEZE_ABS, FREEZE_REL,
};

#[test]
fn activation_has_hysteresis_rate_limit_and_smoothstep() {
    let mut a = Activation::new(0.1, 0.03, 4.0);
    let dt = 0.01;
    for _ in 0..10 {
        a.update(0.2, dt);
    }
    assert!((a.h - 0.4).abs() < 1e-12, "rate limited: {}", a.h);
    for _ in 0..100 {
        a.update(0.05, dt); // between e_off and e_on: stays on
    }
    assert_eq!(a.h, 1.0);
    for _ in 0..10 {
        a.update(0.0, dt);
    }
    assert!((a.h - 0.6).abs() < 1e-12);
    assert_eq!(smoothstep(0.0), 0.0);
    assert_eq!(smoothstep(1.0), 1.0);
    assert_eq!(smoothstep(0.5), 0.5);
}

#[test]
fn cascades_respect_their_priorities() {
    let mut rng = Rng(6);
    let (n, m) = (7, 3);
    for _ in 0..10 {
        let mut snap = random_snapshot(&mut rng, n, m);
        snap.h_d = snap.h - 1.0; // large error: the criterion row asks for a strong decrease
        let residuals = |sw: &PrioritySwitch, snap: &Snapshot, k_p: f64, gamma: f64| {
            let qd = sw.qdot();
            let primary = (&snap.jac * qd - &snap.task_velocity - &snap.task_error * k_p).norm();
            let criterion = (snap.grad_h.dot(qd) + gamma * (snap.h - snap.h_d)).max(0.0);
            (primary, criterion)
        };
        let params = QpRelaxParams {
            w_delta: 10.0,
            ..Default::default()
        };
        // h = 0: ordering P only
        let mut p_only =
            PrioritySwitch::new(n, m, params, Activation::new(1e9, 1e8, 1.0), &tight());
        let out = p_only.solve(&snap);
        assert!(out.solved && out.blend == 0.0 && out.outcomes.len() == 2);
        let (prim_p, crit_p) = residuals(&p_only, &snap, params.k_p, params.gamma);
        // h = 1: ordering C only (activation saturated)
        let mut c_only = PrioritySwitch::new(
            n,
            m,
            params,
            Activation {
                h: 1.0,
                on: true,
                e_on: -1e9,
                e_off: -2e9,
                rate: 1.0,
            },
            &tight(),
        );
        let out = c_only.solve(&snap);
        assert!(out.solved && out.blend == 1.0 && out.outcomes.len() == 2);
        let (prim_c, crit_c) = residuals(&c_only, &snap, params.k_p, params.gamma);
        // each ordering wins on its own priority
        assert!(
            prim_p <= prim_c + 1e-7,
            "P keeps the primary better: {prim_p} vs {prim_c}"
        );
        assert!(
            crit_c <= crit_p + FREEZE_ABS + FREEZE_REL * crit_p + 1e-7,
            "C keeps the criterion better: {crit_c} vs {crit_p}"
        );
    }
}
