//! tsbench-baselines: the QP baselines of tsbench as pure math over plain matrices, built on Clarabel.
//!
//! This crate never depends on `tsbench`: a per-step problem snapshot goes in, a solution and a status come
//! out. [`qp`] holds the plumbing every baseline shares (dense-to-CSC with a fixed pattern, settings, a
//! reusable solver, a status enum covering every Clarabel outcome).

pub mod qp;

pub use qp::{ConeBlock, CscBuilder, QpOutcome, QpSettings, QpStatus, ReusableQp};
