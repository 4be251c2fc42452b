//! The baselines' own per-step arithmetic does not touch the heap (Clarabel's solve does, and is not counted
//! here): q̇_ns = −k_H M⁻¹∇Hᵀ into preallocated storage, counted with a global allocator wrapper.

use nalgebra::{DMatrix, DVector};
use tsbench_baselines::snapshot::Snapshot;

#[path = "../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn null_space_velocity_into_preallocated_storage_does_not_allocate_and_matches() {
    let n = 7;
    let mut snap = Snapshot::zeros(n, 6);
    let b = DMatrix::from_fn(n, n, |i, j| ((3 * i + 5 * j) % 7) as f64 / 7.0);
    snap.mass = &b * b.transpose() + DMatrix::identity(n, n);
    snap.grad_h = DVector::from_fn(n, |i, _| 0.1 * i as f64 - 0.2);
    let expected = snap.mass.clone().cholesky().unwrap().solve(&snap.grad_h) * -2.0;
    let (mut factor, mut out) = (DMatrix::zeros(n, n), DVector::zeros(n));
    // the counter is live: an allocation of this thread is seen
    let seen = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(
        allocations() > seen,
        "the counting allocator is not installed"
    );
    let before = allocations();
    for _ in 0..3 {
        snap.null_space_velocity_into(2.0, &mut factor, &mut out);
    }
    assert_eq!(allocations(), before, "q̇_ns allocated");
    assert_eq!(out, expected);
    // not positive definite: −k_H ∇Hᵀ, as documented
    snap.mass[(0, 0)] = -1.0;
    snap.null_space_velocity_into(2.0, &mut factor, &mut out);
    assert_eq!(out, &snap.grad_h * -2.0);
}
