//! Error types. Each variant carries what is needed to diagnose it: the file, the key, the allowed values.

use std::path::PathBuf;

/// Errors raised while loading a robot model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: cannot read URDF: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: joint `{joint}` has type `{kind}`; supported joint types: revolute, continuous, fixed")]
    UnsupportedJoint {
        path: PathBuf,
        joint: String,
        kind: String,
    },
    #[error("{path}: joint `{joint}` has a zero or non-finite axis")]
    BadAxis { path: PathBuf, joint: String },
    #[error("{path}: {message}")]
    Structure { path: PathBuf, message: String },
    #[error("{path}: link `{link}` has a non-physical inertia: {reason}")]
    BadInertia {
        path: PathBuf,
        link: String,
        reason: String,
    },
    #[error("{path}: non-finite number in `{key}`")]
    NonFinite { path: PathBuf, key: String },
    #[error("unknown robot `{name}`; known robots: {known}; or give a path to a .urdf file")]
    UnknownRobot { name: String, known: String },
    #[error("robot `{robot}` has no frame `{frame}`; frames: {known}")]
    UnknownFrame {
        robot: String,
        frame: String,
        known: String,
    },
    #[error("robot `{robot}` has no degrees of freedom")]
    NoJoints { robot: String },
}

/// Errors raised by numerical algorithms (never a panic: the caller counts and reports these).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NumericError {
    #[error("matrix is not positive definite (pivot {pivot} = {value:e})")]
    NotPositiveDefinite { pivot: usize, value: f64 },
    #[error("non-finite value in {what}")]
    NonFinite { what: &'static str },
    #[error("singular {what} (smallest pivot {value:e})")]
    Singular { what: &'static str, value: f64 },
}
