//! Error types. Each variant carries what is needed to diagnose it: the file, the key, the allowed values.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
/// Errors raised while reading, parsing and validating an experiment file.
pub enum ExperimentError {
    #[error("{path}: cannot read: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}`: {message}")]
    Invalid {
        path: PathBuf,
        key: String,
        message: String,
    },
    #[error("{path}: {source}")]
    Model { path: PathBuf, source: ModelError },
}

/// Errors raised while loading a robot model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: cannot read URDF: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: joint `{joint}` has type `{kind}`; supported joint types: revolute, continuous, prismatic, fixed (or hold it with `locked_joints`)")]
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

/// The error of the front door ([`crate::Experiment`], [`crate::Study`]) and of the command line. Every variant
/// names what was refused and, where a value was, what is allowed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An experiment file or text cannot be read, parsed or validated (the file, the key, what is allowed).
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// A robot model cannot be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A `dotted.key=value` override is malformed or cannot be applied.
    #[error("--set {text}: {message}")]
    Override { text: String, message: String },
    /// A case selection (`--only`, `--shard`) or the size of a study is refused.
    #[error("{option} {value}: {message}")]
    Selection {
        option: &'static str,
        value: String,
        message: String,
    },
    /// The study is larger than [`crate::study::MAX_STUDY_STEPS`] physics steps and `--allow-large` is not given.
    #[error(
        "{file}: the study needs up to {steps:.3e} physics steps (control steps × substeps over every case; the \
         largest case is `{largest_case}`): allowed: at most {limit:e} without --allow-large (check `dt`, \
         `substeps`, `scaling.alpha_min` and the sweeps)"
    )]
    TooLarge {
        file: PathBuf,
        steps: f64,
        largest_case: String,
        limit: f64,
    },
    /// A case failed while it ran (a numerical failure the case could not count and carry on from).
    #[error("{case}: {file}: {message}")]
    Case {
        case: String,
        file: PathBuf,
        message: String,
        /// the case's trace up to a numerical failure (the CSV of `traces/`, first line `# failed …`)
        partial_trace: Option<String>,
    },
    /// An argument of a call (a `tsbench model` option, say) is refused: its name and what is allowed.
    #[error("{name}: {message}")]
    Argument { name: &'static str, message: String },
    /// The run was stopped (`RunOptions::cancel`) before every case ran; nothing was written.
    #[error("the run was cancelled before every case ran; nothing was written")]
    Cancelled,
    /// A file or directory cannot be read or written, or an output directory is refused.
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
}

impl Error {
    /// An [`Error::Io`] at `path`.
    pub fn io(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.into(),
            message: message.to_string(),
        }
    }
}
