//! Controllers shared by every method: per-step task terms, Cartesian impedance, null-space projection.

pub mod impedance;
pub mod terms;

pub use impedance::{orientation_error, ImpedanceGains};
pub use terms::{TaskSpace, TaskTerms};
