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
pub use front::tools::{
    catalogue, examples as init_files, inspect_model, merge, write_examples, Catalogue,
    ModelInspection, ModelQuery,
};
pub use front::{max_threads, CheckOutcome, Experiment, RunOptions, Study, WriteOptions};
pub use methods::table::MethodTable;
pub use report::output::ALL_COMMAND;
pub use report::write::FAILED_DIR;
pub use robot::select::describe as describe_held;
pub use robot::urdf::Locked;
pub use robot::{Data, Model};
pub use study::{experiment_files, Override, Shard};
