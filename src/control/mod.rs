//! Controllers shared by every method: per-step task terms, Cartesian impedance, null-space basis and
//! projection, the priority hierarchy, the criteria H(q) and the path with its trajectory clock.

pub mod criteria;
pub mod hd_search;
pub mod hierarchy;
pub mod impedance;
pub mod levels;
pub mod path;
pub mod redundancy;
pub mod task_matrices;
pub mod terms;

pub use impedance::{orientation_error, ImpedanceGains};
pub use terms::{TaskSpace, TaskTerms};
