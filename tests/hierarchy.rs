//! Hierarchy-consistent Jacobians on the planar 4R (levels: EE x/y, height of joint 3, one remaining DOF) and
//! on the LWR (pose, elbow): the properties of Dietrich, Ott, Albu-Schäffer 2013 (paper Sec. V).

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use tsbench::control::hierarchy::Hierarchy;
use tsbench::robot::algorithms;
use tsbench::{Data, Model};

fn build(model: &Model, q: &DVector<f64>, levels: &[(&str, &[usize])]) -> Hierarchy {
    let n = model.nv;
    let mut data = Data::new(model);
    algorithms::crba(model, &mut data, q);
    algorithms::factor_mass_matrix(&mut data).unwrap();
    let dims: Vec<usize> = levels.iter().map(|l| l.1.len()).collect();
    let mut h = Hierarchy::new(n, &dims);
    for (i, (frame, rows)) in levels.iter().enumerate() {
        let j = jacobian(model, q, model.frame_id(frame).unwrap());
        for (a, &r) in rows.iter().enumerate() {
            for c in 0..n {
                h.jac[i][(a, c)] = j[(r, c)];
            }
        }
    }
    h.update(&data.mass_matrix, &data.mass_factor).unwrap();
    h
}

fn check_properties(
    model: &Model,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    levels: &[(&str, &[usize])],
) {
    let n = model.nv;
    let h = build(model, q, levels);
    let m = mass_matrix(model, q);
    let minv = m.clone().try_inverse().unwrap();
    // stacked J̄ is square and invertible
    let mut jbar = DMatrix::zeros(n, n);
    let mut row = 0;
    for l in 0..h.levels() {
        jbar.view_mut((row, 0), (h.dims[l], n))
            .copy_from(&h.jbar[l]);
        row += h.dims[l];
    }
    assert_eq!(row, n);
    assert!(jbar.determinant().abs() > 1e-8, "J̄ singular");
    // J̄ M⁻¹ J̄ᵀ block diagonal, blocks = Λ̄_i⁻¹
    let lam = &jbar * &minv * jbar.transpose();
    let mut r0 = 0;
    for a in 0..h.levels() {
        let mut c0 = 0;
        for b in 0..h.levels() {
            let block = lam.view((r0, c0), (h.dims[a], h.dims[b]));
            if a == b {
                let inv = h.lambda_bar[a].clone().try_inverse().unwrap();
                assert!(max_abs_diff(&block.into_owned(), &inv) < 1e-9, "Λ̄_{a}");
            } else {
                assert!(
                    block.amax() < 1e-10,
                    "off-diagonal block ({a},{b}) = {}",
                    block.amax()
                );
            }
            c0 += h.dims[b];
        }
        r0 += h.dims[a];
    }
    // q̇ = Σ J̄_i^{M+} v_i
    let mut rebuilt = DVector::zeros(n);
    for l in 0..h.levels() {
        let v = &h.jbar[l] * qd;
        rebuilt += &h.jbar_pinv[l] * v;
    }
    assert!((rebuilt - qd).amax() < 1e-10);
    // projectors: N_i equals I − (J^A)^{M+} J^A, and the last one vanishes
    let mut stacked = DMatrix::zeros(0, n);
    for (i, jl) in h.jac.iter().enumerate() {
        stacked = DMatrix::from_rows(&stacked.row_iter().chain(jl.row_iter()).collect::<Vec<_>>());
        let a = &stacked * &minv * stacked.transpose();
        let direct = DMatrix::identity(n, n)
            - &minv * stacked.transpose() * a.try_inverse().unwrap() * &stacked;
        assert!(max_abs_diff(&direct, &h.null_proj[i]) < 1e-9, "N_{i}");
    }
    assert!(h.null_proj[h.levels() - 1].amax() < 1e-9);
}

#[test]
fn planar4r_three_levels() {
    let model = robot("planar4r");
    let mut rng = Rng::new(51);
    check_properties(
        &model,
        &deg(&[135.0, -90.0, -45.0, -45.0]),
        &rng.vector(4, -1.0, 1.0),
        &[("ee", &[0, 1]), ("link3", &[1])],
    );
    for _ in 0..5 {
        let q = rng.vector(4, -2.5, 2.5);
        check_properties(
            &model,
            &q,
            &rng.vector(4, -1.0, 1.0),
            &[("ee", &[0, 1]), ("link3", &[1])],
        );
    }
}

#[test]
fn lwr_pose_and_elbow() {
    let mut model = robot("lwr4");
    model.armature = vec![0.01; 7];
    let mut rng = Rng::new(52);
    for _ in 0..5 {
        let q = rng.vector(7, -1.5, 1.5);
        check_properties(
            &model,
            &q,
            &rng.vector(7, -1.0, 1.0),
            &[("ee", &[0, 1, 2, 3, 4, 5])],
        );
        check_properties(
            &model,
            &q,
            &rng.vector(7, -1.0, 1.0),
            &[("ee", &[0, 1, 2]), ("link4", &[2])],
        );
    }
}

/// v̇_2 = J̄_2 q̈ + J̄̇_2 q̇ of level 2 under the 4R experiment's controller at (q, q̇ = Σ J̄_j^{M+} v_j), with the
/// coupling compensation on or off; J̄̇_2 q̇ by a forward difference independent of the controller's.
fn level2_acceleration(compensate: bool, v3: f64) -> f64 {
    use nalgebra::{Matrix3, Vector3, Vector6};
    use tsbench::control::criteria::criterion_by_name;
    use tsbench::control::impedance::TaskReference;
    use tsbench::control::levels::{Levels, MAX_LEVELS};
    use tsbench::control::TaskTerms;
    use tsbench::run::stack::{SearchCounts, Stack};
    use tsbench::scaling::laws::LawInputs;
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/planar4r_hierarchy.toml");
    let l = tsbench::study::load_experiment(&file).unwrap();
    let mut st = l.settings.clone();
    st.hierarchy.as_mut().unwrap().compensate_coupling = compensate;
    let model = &l.model;
    let crit = criterion_by_name(&st.criterion).unwrap();
    let u = -Vector3::y();
    let q = DVector::from_vec(vec![2.3, -1.5, -0.9, -0.6]);
    let aux: Vec<_> = st
        .hierarchy
        .as_ref()
        .unwrap()
        .levels
        .iter()
        .map(|x| tsbench::control::levels::AuxLevel {
            frame: x.frame,
            axis: x.axis,
            target: x.target,
            form: x.form,
        })
        .collect();
    let new_levels = || Levels::new(model, TaskTerms::new(model, st.frame, st.task), aux.clone());
    let mut lv = new_levels();
    lv.evaluate(model, crit.as_ref(), &q, None, &u).unwrap();
    // q̇ from level velocities: primary (0.3, −0.2) m/s, level 2 0.1, level 3 `v3`
    let v = [vec![0.3, -0.2], vec![0.1], vec![v3]];
    let mut qd = DVector::zeros(4);
    for (i, vi) in v.iter().enumerate() {
        qd += &lv.hier.jbar_pinv[i] * DVector::from_vec(vi.clone());
    }
    let mut stack = Stack::new(model, &st);
    let mut inputs = [LawInputs::default(); MAX_LEVELS];
    stack
        .evaluate(
            model,
            crit.as_ref(),
            &q,
            &qd,
            &u,
            None,
            &mut SearchCounts::default(),
            &mut inputs,
        )
        .unwrap();
    let reference = TaskReference {
        position: stack.terms().pose.translation,
        rotation: Matrix3::identity(),
        velocity: Vector6::zeros(),
        acceleration: Vector6::zeros(),
    };
    let mut tau = DVector::zeros(4);
    stack.torque(&st.impedance, &reference, 0.0, &qd, true, &mut tau);
    let mut data = Data::new(model);
    let qdd = algorithms::forward_dynamics(model, &mut data, &q, &qd, &tau)
        .unwrap()
        .clone();
    let delta = 1e-7 / qd.norm();
    let mut ahead = new_levels();
    ahead
        .evaluate(model, crit.as_ref(), &(&q + &qd * delta), None, &u)
        .unwrap();
    let jdot_qd = ((&ahead.hier.jbar[1] - &lv.hier.jbar[1]) * &qd)[0] / delta;
    (&lv.hier.jbar[1] * &qdd)[0] + jdot_qd
}

#[test]
fn compensated_levels_follow_their_own_dynamics_whatever_the_levels_below_do() {
    // level 2's acceleration must not depend on the criterion level's velocity v_3 (only on level 2's own state)
    let slow = level2_acceleration(true, 0.0);
    let fast = level2_acceleration(true, 2.0);
    let coupled = (level2_acceleration(false, 2.0) - level2_acceleration(false, 0.0)).abs();
    eprintln!("v̇_2: compensated {slow} / {fast}, uncompensated change {coupled}");
    assert!(
        (fast - slow).abs() < 1e-5 * (1.0 + slow.abs()),
        "compensated: v̇_2 = {slow} vs {fast} with v_3 = 0 / 2"
    );
    assert!(
        coupled > 1e3 * (fast - slow).abs() && coupled > 1e-2,
        "without compensation v_3 changes v̇_2 by {coupled}"
    );
}

#[test]
fn level_projection_with_chord_steps_lands_on_the_task_values_it_holds() {
    // The criterion-level probe of planar4r_hierarchy (primary x/y, joint-3 height above it) evaluated at q0;
    // a trial 0.02 rad along its descent, pushed off the manifold by 1e-3 rad per joint, is projected back:
    // the first steps reuse q0's operator (chord), and the result must satisfy both task rows to 1e-12 when
    // checked by a fresh evaluation, as must the projection of a probe that never held q0's matrices (its
    // first step is a Newton step at the trial).
    use tsbench::control::criteria::criterion_by_name;
    use tsbench::control::hd_search::Probe;
    use tsbench::control::levels::{AuxLevel, LevelProbe, Levels};
    use tsbench::control::{TaskSpace, TaskTerms};
    let model = robot("planar4r");
    let crit = criterion_by_name("reflected_mass").unwrap();
    let ee = model.frame_id("ee").unwrap();
    let aux = vec![AuxLevel {
        frame: model.frame_id("link3").unwrap(),
        axis: 1,
        target: 0.5,
        form: tsbench::control::levels::LevelCriterion::HalfSquared,
    }];
    let u = nalgebra::Vector3::new(0.0, -1.0, 0.0);
    let q0 = deg(&[135.0, -90.0, -45.0, -45.0]);
    let mut reference = Levels::new(&model, TaskTerms::new(&model, ee, TaskSpace::PlanarXY), aux);
    reference.evaluate(&model, &*crit, &q0, None, &u).unwrap();
    let pose0 = reference.terms.pose;
    let x0 = reference.x.clone();
    let project = |hold_q0: bool| {
        let mut probe = LevelProbe::new(&model, &reference, 2);
        probe.eval(&model, &*crit, &q0, &u).unwrap();
        let mut q = q0.clone();
        q.axpy(0.02, probe.direction(), 1.0);
        q.add_scalar_mut(1e-3);
        let start = q.clone();
        if !hold_q0 {
            // a fresh probe holds nothing: every step is a Newton step
            probe = LevelProbe::new(&model, &reference, 2);
        }
        probe.fix_task(&pose0, Some(&x0));
        let reached = probe.project(&model, &*crit, &u, &mut q).unwrap();
        assert!(
            reached,
            "projection (holding q0: {hold_q0}) did not converge"
        );
        (start, q)
    };
    let ((start, chord), (_, newton)) = (project(true), project(false));
    for q in [&chord, &newton] {
        let mut check = Levels::new(
            &model,
            TaskTerms::new(&model, ee, TaskSpace::PlanarXY),
            reference.aux.clone(),
        );
        check.evaluate(&model, &*crit, q, None, &u).unwrap();
        let e = (check.terms.pose.translation - pose0.translation)
            .xy()
            .norm();
        assert!(e < 1e-12, "primary error {e:e}");
        assert!(
            (check.x[1] - x0[1]).abs() < 1e-12,
            "level-2 error {:e}",
            check.x[1] - x0[1]
        );
    }
    // the operators differ (q0's against the trial's own), so the landing points differ along the manifold,
    // but by less than the correction itself: the chord does not wander along the self-motion
    let (moved_chord, moved_newton) = ((&start - &chord).norm(), (&start - &newton).norm());
    assert!(
        moved_chord < 1.5 * moved_newton && (&chord - &newton).norm() < 0.5 * moved_newton,
        "chord moved {moved_chord:e}, Newton {moved_newton:e}, apart {:e}",
        (&chord - &newton).norm()
    );
}
