//! tsbench: time scaling versus task relaxation for auxiliary null-space objectives of redundant robots.
//!
//! See `ARCHITECTURE.md` for the map of the crate.

pub mod algorithms;
pub mod claims;
pub mod control;
pub mod criteria;
pub mod data;
pub mod error;
pub mod experiment;
pub mod figures;
pub mod hd_search;
pub mod hierarchy;
pub mod inspect;
pub mod laws;
pub mod methods;
pub mod model;
pub mod multitask;
pub mod path;
pub mod redundancy;
pub mod report;
pub mod reports;
pub mod runner;
pub mod scaling;
pub mod sim;
pub mod spatial;
pub mod study;
pub mod urdf;

pub use data::Data;
pub use model::Model;
