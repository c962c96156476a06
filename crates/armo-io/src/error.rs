use std::path::PathBuf;

use armo_core::ModelError;
use thiserror::Error;

/// Everything that can go wrong reading or writing a file; each variant names the file.
#[derive(Debug, Error)]
pub enum IoError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error(
        "{}: unknown format {extension:?}; armo reads .glb .gltf .fbx .obj .ply .stl and RigNet .txt",
        path.display()
    )]
    UnknownFormat { path: PathBuf, extension: String },
    #[error("{}: not a valid {format} file: {message}", path.display())]
    Parse { path: PathBuf, format: &'static str, message: String },
    #[error("{}: cannot write {format}: {message}", path.display())]
    Write { path: PathBuf, format: &'static str, message: String },
    #[error("{}: invalid model: {source}", path.display())]
    Invalid { path: PathBuf, source: ModelError },
    #[error("{}: {what} is not supported for {format}", path.display())]
    Unsupported { path: PathBuf, format: &'static str, what: &'static str },
}

impl IoError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_owned(), source }
    }

    pub(crate) fn parse(path: &std::path::Path, format: &'static str, message: impl ToString) -> Self {
        Self::Parse { path: path.to_owned(), format, message: message.to_string() }
    }
}
