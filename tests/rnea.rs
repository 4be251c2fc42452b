//! RNEA: gravity reference values, planar 4R closed form, the Christoffel-symbol identity C(q,q̇)q̇ = n − g,
//! skew symmetry of Ṁ − 2C, and forward dynamics as its inverse.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use tsbench::robot::algorithms;
use tsbench::Data;

#[test]
fn lwr4_gravity_reference_values() {
    let model = robot("lwr4");
    let mut data = Data::new(&model);
    let cases = [
        (
            [0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, -46.386, -0.352, 12.684, -0.388, -0.033, 0.0],
        ),
        (
            [0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0],
            [0.0, -29.518, -0.176, 12.667, -0.388, -0.016, 0.0],
        ),
    ];
    for (q, g_ref) in cases {
        let g = algorithms::gravity(&model, &mut data, &deg(&q)).clone();
        for i in 0..7 {
            assert!(
                (g[i] - g_ref[i]).abs() <= 0.5e-3 + 1e-12,
                "g[{i}] = {} vs {}",
                g[i],
                g_ref[i]
            );
        }
    }
}

#[test]
fn planar4r_gravity_and_coriolis_closed_form() {
    let model = robot("planar4r");
    let mut data = Data::new(&model);
    let g_ref = [2.811660, 8.881288, 4.545840, 0.867090];
    let g = algorithms::gravity(&model, &mut data, &deg(&[135.0, -90.0, -45.0, -45.0])).clone();
    for i in 0..4 {
        assert!((g[i] - g_ref[i]).abs() < 5e-7, "g[{i}] = {}", g[i]);
    }
    let (l, m, grav) = (0.5, 0.5, 9.81);
    let mu = |k: usize| m * (3 - k) as f64;
    let a = |k: usize, p: usize| {
        if k == p {
            l * l * (m / 4.0 + mu(k))
        } else {
            l * l * (m / 2.0 + mu(k.max(p)))
        }
    };
    let mut rng = Rng::new(3);
    for _ in 0..20 {
        let q = rng.vector(4, -3.0, 3.0);
        let qd = rng.vector(4, -2.0, 2.0);
        let phi: Vec<f64> = (0..4).map(|k| q.iter().take(k + 1).sum()).collect();
        let phid: Vec<f64> = (0..4).map(|k| qd.iter().take(k + 1).sum()).collect();
        let nle = algorithms::nonlinear_effects(&model, &mut data, &q, &qd).clone();
        for j in 0..4 {
            let mut gj = 0.0;
            let mut cj = 0.0;
            for k in j..4 {
                gj += grav * l * (m / 2.0 + mu(k)) * phi[k].cos();
                for p in 0..4 {
                    cj += a(k, p) * (phi[k] - phi[p]).sin() * phid[p] * phid[p];
                }
            }
            assert!(
                (nle[j] - gj - cj).abs() < 1e-11,
                "joint {j}: {} vs {}",
                nle[j],
                gj + cj
            );
        }
    }
}

/// ∂M/∂q_k by central differences of CRBA.
fn dm_dq(model: &tsbench::Model, q: &DVector<f64>) -> Vec<DMatrix<f64>> {
    let h = 1e-6;
    (0..model.nv)
        .map(|k| {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[k] += h;
            qm[k] -= h;
            (mass_matrix(model, &qp) - mass_matrix(model, &qm)) / (2.0 * h)
        })
        .collect()
}

#[test]
fn coriolis_from_christoffel_symbols_matches_rnea_and_mdot_minus_2c_is_skew() {
    let mut rng = Rng::new(5);
    for (name, model) in all_robots() {
        let n = model.nv;
        let mut data = Data::new(&model);
        for _ in 0..4 {
            let q = rng.vector(n, -2.0, 2.0);
            let qd = rng.vector(n, -1.5, 1.5);
            let dm = dm_dq(&model, &q);
            // C_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)
            let c = DMatrix::from_fn(n, n, |i, j| {
                (0..n)
                    .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                    .sum::<f64>()
            });
            let mdot = (0..n).fold(DMatrix::zeros(n, n), |acc, k| acc + &dm[k] * qd[k]);
            let nle = algorithms::nonlinear_effects(&model, &mut data, &q, &qd).clone();
            let g = algorithms::gravity(&model, &mut data, &q).clone();
            let err = (&c * &qd - (&nle - &g)).amax();
            assert!(
                err < 1e-6 * (1.0 + nle.amax()),
                "{name}: C q̇ vs RNEA differ by {err:e}"
            );
            let s = &mdot - &c * 2.0;
            assert!(
                max_abs_diff(&s, &(-s.transpose())) < 1e-6,
                "{name}: Ṁ − 2C not skew"
            );
            // power balance q̇ᵀ Ṁ q̇ = 2 q̇ᵀ (n − g): independent of the choice of C
            let lhs = qd.dot(&(&mdot * &qd));
            let rhs = 2.0 * qd.dot(&(&nle - &g));
            assert!(
                (lhs - rhs).abs() < 1e-6 * (1.0 + lhs.abs()),
                "{name}: power balance {lhs} vs {rhs}"
            );
        }
    }
}

#[test]
fn forward_dynamics_inverts_rnea() {
    let mut rng = Rng::new(9);
    for (name, model) in all_robots() {
        let n = model.nv;
        let mut data = Data::new(&model);
        for _ in 0..5 {
            let q = rng.vector(n, -2.0, 2.0);
            let qd = rng.vector(n, -1.0, 1.0);
            let qdd = rng.vector(n, -3.0, 3.0);
            let tau = algorithms::rnea(&model, &mut data, &q, &qd, &qdd).clone();
            let back = algorithms::forward_dynamics(&model, &mut data, &q, &qd, &tau)
                .unwrap()
                .clone();
            let err = (&back - &qdd).amax();
            assert!(err < 1e-7, "{name}: forward dynamics residual {err:e}");
        }
    }
}
