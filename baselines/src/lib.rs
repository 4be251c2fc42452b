//! tsbench-baselines: the QP baselines of tsbench as pure math over plain matrices, built on Clarabel.
//!
//! This crate never depends on `tsbench`: a per-step [`Snapshot`] goes in, a solution and a status come out.
//! [`qp`] holds the plumbing every baseline shares (dense-to-CSC with a fixed pattern, settings, a reusable
//! solver, a status enum covering every Clarabel outcome); [`check`] recomputes feasibility and optimality of
//! any solution independently of the solver.

pub mod check;
pub mod priority_switch;
pub mod qp;
pub mod qp_relax;
pub mod qp_scaling;
pub mod snapshot;

pub use qp::{ConeBlock, CscBuilder, KktSolver, QpOutcome, QpSettings, QpStatus, ReusableQp};
pub use snapshot::Snapshot;
