//! PLY as froth's caches use it: a header (the `ply` line, `format
//! binary_little_endian 1.0`, comments, elements with typed scalar and list
//! properties) and a binary little-endian body, encoded from one getter per
//! property and decoded into one column per property; and [`PlyError`], the
//! error of every PLY reader and writer in `formats`, which names the file
//! and, where one value is at fault, its element, row and property.
//!
//! The particle, bubble and mesh formats check their own layout and
//! comments on top of this. Types are written with the classic names
//! (`float`, `uint`, `uchar`) and int8 as `int8`, the spelling meshio
//! reads; the reader takes either spelling of every type (`float32`,
//! `uint8`, ...).
//!
//! The `ply-rs` crate does not give these bytes or these errors: its writer
//! names int8 `char` and writes each binary list's length as the element's
//! row count cast to the count type; its parser panics on a count past
//! `u64` (`element vertex 99999999999999999999999`), merges duplicate
//! property names, ignores trailing bytes, and hands over each value by
//! property name. The header and body code here writes the bytes ply-rs
//! writes for these layouts with those two points right (`int8`, the
//! list's own length), and reads only what the header declares.

mod body;
mod header;
#[cfg(test)]
mod tests;

use std::fmt;
use std::path::{Path, PathBuf};

pub use body::{
    check_body_len, decode, encode, zip3, Column, Data, ElementData, ElementOut, NonFinite, PropertyData, Values,
};
pub use header::{parse_header, ElementDef, Header, PropType, PropertyDef, Scalar};

/// Error of reading or writing a PLY file: the file, then what is wrong.
#[derive(Debug)]
pub struct PlyError {
    /// The file (`<memory>` for bytes encoded but not yet written).
    pub path: PathBuf,
    pub kind: ErrorKind,
}

/// What is wrong with a PLY file, or with what was to be written to one.
#[derive(Debug)]
pub enum ErrorKind {
    /// Reading or writing the file failed.
    Io(std::io::Error),
    /// Not a valid file of kind `file` (such as "froth particle PLY"):
    /// foreign, corrupt or truncated.
    Format { file: &'static str, reason: String },
    /// Row `index` of `element` is not valid in a file of kind `file`.
    Row { file: &'static str, element: String, index: usize, reason: String },
    /// What was handed to the writer cannot be written as an `item`
    /// (such as "frame").
    Invalid { item: &'static str, reason: String },
    /// Property `property` of row `index` of `element` is NaN or infinite.
    NonFinite { item: &'static str, element: String, index: usize, property: String, value: f32 },
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Io(e) => write!(f, "I/O error: {e}"),
            ErrorKind::Format { file, reason } => write!(f, "not a valid {file}: {reason}"),
            ErrorKind::Row { file, element, index, reason } => {
                write!(f, "not a valid {file}: {element} {index}: {reason}")
            }
            ErrorKind::Invalid { item, reason } => write!(f, "cannot write {item}: {reason}"),
            ErrorKind::NonFinite { item, element, index, property, value } => {
                write!(f, "cannot write {item}: {element} {index} property `{property}` is not finite ({value})")
            }
        }
    }
}

impl fmt::Display for PlyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.kind)
    }
}

impl std::error::Error for PlyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// The path errors of encoded bytes name until they are written to a file.
fn memory() -> PathBuf {
    PathBuf::from("<memory>")
}

impl PlyError {
    pub fn io(path: &Path, source: std::io::Error) -> PlyError {
        PlyError { path: path.to_path_buf(), kind: ErrorKind::Io(source) }
    }

    /// `path` is not a valid `file`.
    pub fn format(path: &Path, file: &'static str, reason: impl Into<String>) -> PlyError {
        PlyError { path: path.to_path_buf(), kind: ErrorKind::Format { file, reason: reason.into() } }
    }

    /// Row `index` of `element` of `path` is not valid.
    pub fn row(path: &Path, file: &'static str, element: &str, index: usize, reason: impl Into<String>) -> PlyError {
        let kind = ErrorKind::Row { file, element: element.to_string(), index, reason: reason.into() };
        PlyError { path: path.to_path_buf(), kind }
    }

    /// An `item` that cannot be encoded (the path is `<memory>`).
    pub fn invalid(item: &'static str, reason: impl Into<String>) -> PlyError {
        PlyError { path: memory(), kind: ErrorKind::Invalid { item, reason: reason.into() } }
    }

    /// An `item` holding a NaN or infinite value (the path is `<memory>`).
    pub fn non_finite(item: &'static str, at: NonFinite) -> PlyError {
        let NonFinite { element, index, property, value } = at;
        PlyError { path: memory(), kind: ErrorKind::NonFinite { item, element, index, property, value } }
    }

    /// The same error, naming `path`.
    pub fn with_path(mut self, path: &Path) -> PlyError {
        self.path = path.to_path_buf();
        self
    }

    /// As an I/O error, for callers that report I/O errors with the path
    /// themselves: the I/O error itself, or one of kind `InvalidData` that
    /// says what is wrong.
    pub fn into_io(self) -> std::io::Error {
        match self.kind {
            ErrorKind::Io(e) => e,
            kind => std::io::Error::new(std::io::ErrorKind::InvalidData, kind.to_string()),
        }
    }
}

/// Read a whole file, an I/O error naming it.
pub fn read_file(path: &Path) -> Result<Vec<u8>, PlyError> {
    std::fs::read(path).map_err(|e| PlyError::io(path, e))
}
