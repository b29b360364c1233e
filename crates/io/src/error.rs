//! The I/O crate's error type.

use std::path::PathBuf;

/// Errors of reading and writing a run's files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The output folder holds a finished run (a `summary.json`) and replacing it was not
    /// asked for.
    #[error("{} holds a finished run (summary.json)", .0.display())]
    FinishedRunExists(PathBuf),
    /// The output folder holds an interrupted run (a checkpoint) and replacing it was not
    /// asked for.
    #[error("{} holds an interrupted run (checkpoint.bin)", .0.display())]
    InterruptedRunExists(PathBuf),
    /// The fluid's surface could not be reconstructed (`output.surface`).
    #[error("the fluid's surface could not be reconstructed: {0}")]
    Surface(String),
    /// A scene file that does not load.
    #[error(transparent)]
    Scene(#[from] springsph_scenes::SceneError),
}

impl OutputError {
    /// An [`OutputError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, err: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.into(),
            message: err.to_string(),
        }
    }
}
