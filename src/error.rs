//! The library's error type. Every variant says what went wrong and where:
//! the file, and inside it a JSON path such as `meshes[2].primitives[0]`.

use std::path::PathBuf;

/// Errors from loading, annotating and writing glTF.
///
/// The CLI prints these as one line and exits with code 2 (bad input) or 1
/// (an I/O failure while writing); see [`Error::exit_code`].
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The GLB container is malformed (bad magic, truncated chunk, ...).
    #[error("{file}: invalid GLB: {message}")]
    Glb { file: PathBuf, message: String },

    /// The JSON could not be parsed or does not follow the glTF schema.
    #[error("{file}: invalid glTF JSON: {message}")]
    Json { file: PathBuf, message: String },

    /// The glTF is well-formed JSON but breaks a rule of the format.
    #[error("{file}: {path}: {message}")]
    Invalid {
        file: PathBuf,
        /// JSON path of the offending object, e.g. `accessors[3]`.
        path: String,
        message: String,
    },

    /// The file requires an extension that edgeflux cannot decode.
    #[error("{file}: requires extension {extension}, which edgeflux cannot decode{hint}")]
    UnsupportedExtension {
        file: PathBuf,
        extension: String,
        hint: String,
    },

    /// A buffer's URI could not be resolved.
    #[error("{file}: {path}: {message}")]
    Buffer {
        file: PathBuf,
        path: String,
        message: String,
    },

    /// Nothing to work on.
    #[error("{file}: {message}")]
    Empty { file: PathBuf, message: String },

    /// A command-line or option value is out of range.
    #[error("{0}")]
    Options(String),

    /// The output could not be written. Nothing is left half-written.
    #[error("{file}: cannot write: {source}")]
    Write {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// The documented exit code: 2 for bad input or options, 1 for a failure
    /// to write output.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Write { .. } => 1,
            _ => 2,
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, Error>;
