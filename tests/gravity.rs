//! g(q) two ways, checked against each other and against the oracle ∂U/∂q (central differences of the
//! potential energy): RNEA with q̇ = q̈ = 0, and the O(n) sum over CRBA's composite inertias.

mod common;
use common::{all_robots, Rng};
use tsbench::robot::algorithms::{
    self, energy::potential_energy, gravity::gravity_from_composites,
};
use tsbench::Data;

#[test]
fn gravity_from_composites_equals_rnea_and_the_gradient_of_the_potential() {
    let mut rng = Rng::new(7);
    for (name, model) in all_robots() {
        let n = model.nv;
        let mut d = Data::new(&model);
        for _ in 0..5 {
            let q = rng.vector(n, -1.5, 1.5);
            let by_rnea = algorithms::gravity(&model, &mut d, &q).clone();
            algorithms::crba(&model, &mut d, &q);
            let by_composites = gravity_from_composites(&model, &mut d).clone();
            let scale = by_rnea.amax().max(1.0);
            assert!(
                (&by_composites - &by_rnea).amax() < 1e-12 * scale,
                "{name}: {by_composites} vs {by_rnea}"
            );
            let h = 1e-6;
            for i in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let du = (potential_energy(&model, &mut d, &qp)
                    - potential_energy(&model, &mut d, &qm))
                    / (2.0 * h);
                assert!(
                    (du - by_composites[i]).abs() < 1e-6 * scale,
                    "{name}: joint {i}: ∂U/∂q = {du}, g = {}",
                    by_composites[i]
                );
            }
        }
    }
}
