//! tsbench: time scaling versus task relaxation for auxiliary null-space objectives of redundant robots.
//!
//! See `ARCHITECTURE.md` for the map of the crate: robot → control → scaling → methods → run → study → report.

pub mod control;
pub mod error;
pub mod files;
mod front;
pub mod methods;
pub mod report;
pub mod robot;
pub mod run;
pub mod scaling;
pub mod sim;
pub mod study;

pub use error::Error;
pub use front::{max_threads, Experiment, RunOptions, Study, WriteOptions};
pub use robot::{Data, Model};
