//! Null-space basis and decomposition (eq. 8–11): identities and basis independence.

mod common;
use common::*;
use nalgebra::{DVector, Vector3};
use tsbench::control::criteria::{Criterion, ReflectedMass};
use tsbench::control::redundancy::NullSpace;
use tsbench::control::{TaskSpace, TaskTerms};

#[test]
fn decomposition_reconstructs_qdot_and_laws_do_not_depend_on_the_sign_of_z() {
    let mut model = robot("lwr4");
    model.armature = vec![0.01; 7];
    let mut rng = Rng::new(41);
    for _ in 0..5 {
        let q = rng.vector(7, -1.5, 1.5);
        let qd = rng.vector(7, -1.0, 1.0);
        let mut terms = TaskTerms::new(&model, ee(&model), TaskSpace::Pose);
        terms.update(&model, &q, &qd).unwrap();
        let mut ns = NullSpace::new(7, 6);
        ns.update(&terms).unwrap();
        assert_eq!(ns.dim(), 1);
        // J Zᵀ = 0 and Z Zᵀ = I
        assert!((&terms.jac * ns.z.transpose()).amax() < 1e-12);
        assert!(((&ns.z * ns.z.transpose())[(0, 0)] - 1.0).abs() < 1e-12);
        // q̇ = J^{M+} J q̇ + Zᵀ v_n
        let xd = &terms.jac * &qd;
        let lam = terms.lambda.fixed_view::<6, 6>(0, 0).into_owned();
        let jmp_xd = &terms.minv_jt
            * DVector::from_column_slice(
                (lam * nalgebra::Vector6::from_column_slice(xd.as_slice())).as_slice(),
            );
        let mq = &terms.data.mass_matrix * &qd;
        let mut vn = DVector::zeros(1);
        ns.minimal_coordinates(&mq, &mut vn);
        let rebuilt = jmp_xd + ns.z.transpose() * &vn;
        assert!((rebuilt - &qd).amax() < 1e-10);
        let mut grad = DVector::zeros(7);
        ReflectedMass
            .evaluate(&model, &mut terms, &Vector3::y(), &mut grad)
            .unwrap();
        let mut h = DVector::zeros(1);
        ns.minimal_gradient(&grad, &mut h);
        let (hx, hns) = ns.hdot_split(&terms, &grad, &qd);
        assert!(
            (hx + hns - grad.dot(&qd)).abs() < 1e-10,
            "Ḣ_x + Ḣ_ns = ∇H q̇"
        );
        let (lift, norm) = {
            let mut l = DVector::zeros(7);
            ns.lift(&h, &mut l);
            (l, h.norm())
        };
        ns.z *= -1.0; // flip the basis: |h_n|, Zᵀh_n and the split must not change
        let mut ns2 = ns.clone();
        ns2.refactor(&terms).unwrap();
        let mut h2 = DVector::zeros(1);
        ns2.minimal_gradient(&grad, &mut h2);
        let mut lift2 = DVector::zeros(7);
        ns2.lift(&h2, &mut lift2);
        assert!((h2.norm() - norm).abs() < 1e-12);
        assert!((lift2 - lift).amax() < 1e-12);
        let (hx2, hns2) = ns2.hdot_split(&terms, &grad, &qd);
        assert!((hx2 - hx).abs() < 1e-12 && (hns2 - hns).abs() < 1e-12);
    }
}
