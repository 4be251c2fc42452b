//! Per-function timing of the dynamics on one URDF, the Rust side of `scripts/compare_pinocchio.sh` (its C++ side,
//! `scripts/pinocchio_bench/bench.cpp`, times the same functions with Pinocchio at the same states).
//!
//! `cargo run --release --example dynamics_timing -- <urdf | planar:N> <frame> <pose|planar> [repeats]`
//! prints one line per function: `<name> <ns per call>`, the best of `repeats` rounds of a fixed number of calls
//! (the minimum is the least disturbed by other load; both sides use the same rule). `planar:N` is the generated
//! chain of `tsbench::robot::chains`; `--write planar:N <path>` writes its URDF for the C++ side. Every call
//! starts with `Data::forget_kinematics`: at a fixed q the kinematics skip of an unchanged configuration would
//! otherwise time a pass that never runs (Pinocchio recomputes it each call).

use nalgebra::DVector;
use std::hint::black_box;
use std::time::Instant;
use tsbench::control::{TaskSpace, TaskTerms};
use tsbench::robot::algorithms::{self, cholesky};
use tsbench::robot::data::Data;

/// Deterministic state: q_i = 0.3 sin(i + 1), q̇_i = 0.2 cos(i + 1), q̈_i = 0.1 sin(2i + 1) (as bench.cpp).
fn state(n: usize) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let f = |g: &dyn Fn(f64) -> f64| DVector::from_iterator(n, (0..n).map(|i| g(i as f64)));
    (
        f(&|i| 0.3 * (i + 1.0).sin()),
        f(&|i| 0.2 * (i + 1.0).cos()),
        f(&|i| 0.1 * (2.0 * i + 1.0).sin()),
    )
}

/// The URDF of `planar:N`, None for anything else.
fn planar(spec: &str) -> Option<String> {
    let n: usize = spec.strip_prefix("planar:")?.parse().ok()?;
    (n >= 1).then(|| tsbench::robot::chains::planar_chain_urdf(n))
}

fn best_ns(repeats: usize, calls: usize, mut body: impl FnMut()) -> f64 {
    for _ in 0..calls / 10 {
        body();
    }
    (0..repeats)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                body();
            }
            t.elapsed().as_nanos() as f64 / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 4 && args[1] == "--write" {
        let text = planar(&args[2]).unwrap_or_else(|| {
            eprintln!("`{}`: allowed: planar:N", args[2]);
            std::process::exit(2);
        });
        if let Err(e) = std::fs::write(&args[3], text) {
            eprintln!("{}: {e}", args[3]);
            std::process::exit(2);
        }
        return;
    }
    if args.len() < 4 {
        eprintln!("usage: dynamics_timing <urdf> <frame> <pose|planar> [repeats]");
        std::process::exit(2);
    }
    let loaded = match planar(&args[1]) {
        Some(text) => tsbench::robot::urdf::load_urdf_str(&text, std::path::Path::new(&args[1])),
        None => tsbench::robot::urdf::load_robot(&args[1]),
    };
    let model = match loaded {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{}: {e}", args[1]);
            std::process::exit(2);
        }
    };
    let Some(frame) = model.frame_id(&args[2]) else {
        eprintln!("{}: no frame `{}`", args[1], args[2]);
        std::process::exit(2);
    };
    let task = match args[3].as_str() {
        "pose" => TaskSpace::Pose,
        "planar" => TaskSpace::PlanarXY,
        other => {
            eprintln!("task `{other}`: allowed: pose, planar");
            std::process::exit(2);
        }
    };
    let repeats: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(7);
    let n = model.nv;
    // about 20 ms per round whatever the size
    let calls = (2_000_000 / (n * n + 20 * n)).max(50);
    let (q, qd, qdd) = state(n);
    let mut data = Data::new(&model);
    let mut jac = nalgebra::DMatrix::zeros(6, n);
    let mut terms = TaskTerms::new(&model, frame, task);
    let mut x = DVector::zeros(n);
    algorithms::crba(&model, &mut data, &q);
    let report = |name: &str, ns: f64| println!("{name} {ns:.1}");
    report(
        "crba",
        best_ns(repeats, calls, || {
            data.forget_kinematics();
            black_box(algorithms::crba(&model, &mut data, black_box(&q)));
        }),
    );
    report(
        "rnea",
        best_ns(repeats, calls, || {
            data.forget_kinematics();
            black_box(algorithms::rnea(&model, &mut data, &q, &qd, &qdd));
        }),
    );
    report(
        "jacobian",
        best_ns(repeats, calls, || {
            data.forget_kinematics();
            algorithms::forward_kinematics(&model, &mut data, black_box(&q));
            algorithms::frame_jacobian(&model, &data, frame, &mut jac);
            black_box(&jac);
        }),
    );
    report(
        "jdot_qdot",
        best_ns(repeats, calls, || {
            data.forget_kinematics();
            black_box(algorithms::frame_jdot_qdot(
                &model, &mut data, frame, &q, &qd,
            ));
        }),
    );
    algorithms::crba(&model, &mut data, &q);
    report(
        "cholesky",
        best_ns(repeats, calls, || {
            cholesky::factor_mass_matrix(&mut data).unwrap();
            x.copy_from(&qdd);
            cholesky::solve_mass(&data, &mut x);
            black_box(&x);
        }),
    );
    report(
        "set",
        best_ns(repeats, calls, || {
            data.forget_kinematics();
            algorithms::crba(&model, &mut data, &q);
            black_box(algorithms::rnea(&model, &mut data, &q, &qd, &qdd));
            algorithms::frame_jacobian(&model, &data, frame, &mut jac);
            cholesky::factor_mass_matrix(&mut data).unwrap();
            black_box(&data.mass_factor);
        }),
    );
    report(
        "terms",
        best_ns(repeats, calls, || {
            terms.data.forget_kinematics();
            terms.update(&model, black_box(&q), &qd).unwrap();
            black_box(&terms.lambda);
        }),
    );
}
