//! Everything written from finished runs: metrics and traces, tables and README, figures, the paper's claims.

pub mod claims;
pub mod comparisons;
pub mod fidelity;
pub mod figures;
pub mod headroom;
pub mod tables;
pub mod write;
