//! The robot: spatial algebra, the constant [`Model`], the per-run [`Data`] workspace, the URDF loader and the
//! rigid-body algorithms (one per file).

pub mod algorithms;
pub mod builtin;
pub mod chains;
pub mod data;
pub mod inspect;
pub mod model;
pub mod select;
pub mod spatial;
pub mod urdf;
pub mod urdf_text;

pub use data::Data;
pub use model::Model;
