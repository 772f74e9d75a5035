//! OpenVDB `.vdb` volumes, written by hand (no OpenVDB library), plus a small
//! reader of the files this writer produces.
//!
//! What is written: file format version 224 (library 10.0), one or more grids
//! of the standard 5-4-3 tree, either `float` (`Tree_float_5_4_3`: densities,
//! signed distances) or `vec3s` (`Tree_vec3s_5_4_3`: velocities), optionally
//! stored as 16-bit halves (`..._HalfFloat`). The readers we check against are
//! OpenVDB 10 (`vdb_print`, `pyopenvdb`, so Houdini and Blender) and the Rust
//! crate `vdb-rs` 0.6 (floats only: it cannot read vector grids).
//!
//! Layout, all little-endian: a 57-byte header (magic, version, library
//! version, "has grid offsets", a 36-character UUID), the file metadata
//! (`creator`), then per grid a descriptor (name, type, three absolute
//! offsets) followed by the grid body (compression flags, metadata,
//! transform, tree topology) and the leaf buffers. The topology is the root's
//! sorted node5 children, each with its node4 children and their leaves'
//! active masks, depth first; the buffers then hold the leaves' values in the
//! same order. Slots inside a node are numbered z fastest.
//!
//! Choices and their reasons:
//! * Compression flags are 1 (zlib) or 0, never ACTIVE_MASK: every value
//!   array is then "code 6, all values", the one layout both readers restore
//!   exactly (vdb-rs turns masked-out level-set values into 0 and cannot read
//!   empty half arrays).
//! * The writer streams: the descriptor goes out with zero offsets, the body
//!   and buffers are written node by node (one value array compressed at a
//!   time), then the offsets are patched by seeking back. Memory beyond the
//!   grids themselves is proportional to the number of leaves.
//! * Output is deterministic: the UUID is a SHA-256 of the content, so the
//!   same grids give byte-identical files (snapshot tests rely on it).
//! * Level sets are sign-filled the way OpenVDB's `tools::signedFloodFill`
//!   does it (see [`GridClass::LevelSet`]), so renderers see the interior as
//!   inside. Fog volumes have background 0 and every inactive value 0.
//! * Half storage rounds the background to half precision first, so inactive
//!   values stay exactly ±background after the 16-bit round trip.
//!
//! The reader takes a byte slice and uses checked reads only: truncated,
//! foreign or corrupt files give a [`VdbError`], never a panic, and no
//! allocation is sized by a count read from the file before that count is
//! checked against the bytes that are there.
//!
//! Modules: [`tree`] (grids, leaves, classes), [`value`] (value types and
//! halves), `metadata`, `compression` (value arrays), `fill` (the level-set
//! sign fill), `writer` (the file layout) and `reader`.
//!
//! ```
//! use froth_vdb::{AnyGrid, Grid, GridClass, WriteOptions};
//! let mut density = Grid::new("density", GridClass::FogVolume, 0.01, 0.0f32);
//! density.set([1, 2, 3], 0.5);
//! let grids: Vec<AnyGrid> = vec![density.into()];
//! let mut bytes = std::io::Cursor::new(Vec::new());
//! froth_vdb::write(&mut bytes, &grids, &WriteOptions::default()).unwrap();
//! assert_eq!(froth_vdb::read(bytes.get_ref()).unwrap(), grids);
//! ```

mod compression;
mod fill;
mod metadata;
mod reader;
pub mod tree;
pub mod value;
mod writer;

#[cfg(test)]
mod unit_tests;

pub use reader::{read, read_file, read_file_metadata, VdbError};
pub use tree::{leaf_slot, AnyGrid, Grid, GridClass, Leaf};
pub use value::{f16_to_f32, f32_to_f16, Value};
pub use writer::{check, write, write_file, write_file_with, write_with, WriteOptions, CREATOR};

/// `" BDV"` as a little-endian i64.
pub(crate) const MAGIC: i64 = 0x5644_4220;
/// OPENVDB_FILE_VERSION_MULTIPASS_IO, what OpenVDB 10 writes.
pub(crate) const FILE_VERSION: u32 = 224;
/// Below 222 leaves carried their own origin and the compression was per
/// file: a different layout, which this reader does not parse.
pub(crate) const MIN_READ_VERSION: u32 = 222;
pub(crate) const LIBRARY_VERSION: (u32, u32) = (10, 0);

pub(crate) const FLAG_ZIP: u32 = 0x1;
pub(crate) const FLAG_ACTIVE_MASK: u32 = 0x2;
pub(crate) const FLAG_BLOSC: u32 = 0x4;
/// Value-array metadata code "all values stored".
pub(crate) const CODE_ALL_VALUES: u8 = 6;

pub(crate) const LEAF_SLOTS: usize = 512;
pub(crate) const NODE4_SLOTS: usize = 4096;
pub(crate) const NODE5_SLOTS: usize = 32768;
/// Side of a node5 in voxels (its children are 128³, their leaves 8³).
pub(crate) const NODE5_DIM: i64 = 4096;
