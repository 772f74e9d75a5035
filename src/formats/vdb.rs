//! OpenVDB `.vdb` volumes as froth writes them: the `froth-vdb` crate
//! (`crates/vdb`, which has the format's details), with froth's `creator`
//! metadata and atomic file writes (temporary name, then rename), so a
//! reader of a frame sequence never sees a partial frame.

use std::io::{self, Seek, Write};
use std::path::Path;

pub use froth_vdb::{
    f16_to_f32, f32_to_f16, leaf_slot, read, read_file, read_file_metadata, AnyGrid, Grid, GridClass, Leaf, Value,
    VdbError, WriteOptions,
};

/// The `creator` file metadata of froth's volumes: `froth <version>`.
pub const CREATOR: &str = concat!("froth ", env!("CARGO_PKG_VERSION"));

/// [`froth_vdb::write`] with froth's creator.
pub fn write<W: Write + Seek>(w: &mut W, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_with(w, grids, opts, &[])
}

/// [`froth_vdb::write_with`] with froth's creator and extra file-level
/// string metadata (keys unique printable ASCII, not `creator`).
pub fn write_with<W: Write + Seek>(
    w: &mut W,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    froth_vdb::write_with(w, grids, opts, CREATOR, file_meta)
}

/// Write `grids` to `path` atomically.
pub fn write_file(path: &Path, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_file_with(path, grids, opts, &[])
}

/// [`write_file`] with extra file-level string metadata, as [`write_with`];
/// invalid input is refused before any file is created.
pub fn write_file_with(
    path: &Path,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    froth_vdb::check(grids, opts, CREATOR, file_meta)?;
    crate::formats::atomic::write_atomic_with(path, |w| write_with(w, grids, opts, file_meta))
}
