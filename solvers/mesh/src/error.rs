//! The error type of mesh I/O.

use std::path::{Path, PathBuf};

/// Why reading or writing a mesh file failed; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The operating system refused to read or write `path`.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `path` was read but its content is not what was expected (wrong shape, dtype, an index
    /// out of range, malformed JSON), or the mesh to be written is inconsistent.
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
}

impl MeshError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> MeshError {
        MeshError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn format(path: &Path, message: impl Into<String>) -> MeshError {
        MeshError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}
