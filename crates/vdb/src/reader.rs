//! The reader of the files this crate writes (and of OpenVDB's own files
//! of the same kinds): checked reads over a byte slice, errors instead of
//! panics on truncated, foreign or corrupt input.

use std::path::{Path, PathBuf};

use flate2::Decompress;

use crate::compression::ArrayReader;
use crate::metadata::{read_metadata, GridMeta};
use crate::tree::{bit, slot_offset, AnyGrid, Grid, GridClass, Leaf};
use crate::value::{get_value, Value};
use crate::{
    FILE_VERSION, FLAG_ACTIVE_MASK, FLAG_BLOSC, FLAG_ZIP, LEAF_SLOTS, MAGIC, MIN_READ_VERSION, NODE4_SLOTS, NODE5_SLOTS,
};

/// Why a `.vdb` file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum VdbError {
    #[error("{}: I/O error: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A read error, with the file it came from.
    #[error("{}: {source}", .path.display())]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<VdbError>,
    },
    #[error("not a .vdb file (wrong magic number)")]
    NotVdb,
    #[error("truncated .vdb file: {needed} bytes needed at offset {offset}, but the file has {len}")]
    Truncated { offset: u64, needed: u64, len: u64 },
    #[error("unsupported .vdb file version {0} (froth reads versions {MIN_READ_VERSION} to {FILE_VERSION})")]
    UnsupportedVersion(u32),
    #[error("grid `{grid}` is compressed with blosc, which froth does not read")]
    Blosc { grid: String },
    #[error("grid `{grid}` has type `{grid_type}`, which froth does not read")]
    UnknownGridType { grid: String, grid_type: String },
    #[error("grid `{grid}`: {what} offset {offset} is past the end of the file ({len} bytes): truncated or corrupt")]
    OffsetPastEnd { grid: String, what: &'static str, offset: i64, len: u64 },
    #[error("grid `{grid}` uses {what}, which froth does not read")]
    Unsupported { grid: String, what: String },
    #[error("corrupt .vdb file: {0}")]
    Corrupt(String),
}

/// Read every grid of the `.vdb` file at `path`.
pub fn read_file(path: &Path) -> Result<Vec<AnyGrid>, VdbError> {
    let bytes = std::fs::read(path).map_err(|source| VdbError::Io { path: path.to_path_buf(), source })?;
    read(&bytes).map_err(|e| VdbError::InFile { path: path.to_path_buf(), source: Box::new(e) })
}

/// Read every grid of a `.vdb` file held in memory. Reads what this module
/// writes (flags 0 and 1, full and half floats, float and vec3s grids) and
/// also value arrays with the ACTIVE_MASK flag (codes 0-6). It does not read
/// blosc, active tiles (OpenVDB's constant regions), instanced grids or
/// non-uniform transforms. Inactive voxel values are not kept: in the
/// returned grids they are the background.
pub fn read(bytes: &[u8]) -> Result<Vec<AnyGrid>, VdbError> {
    parse(bytes, false)
}

/// The file-level string metadata (`creator` and what
/// [`write_with`](crate::write_with) added), reading only the start of the
/// file: a cheap "is this frame up to date" test.
pub fn read_file_metadata(path: &Path) -> Result<Vec<(String, String)>, VdbError> {
    use std::io::Read;
    let io_err = |source| VdbError::Io { path: path.to_path_buf(), source };
    let in_file = |e| VdbError::InFile { path: path.to_path_buf(), source: Box::new(e) };
    let mut f = std::fs::File::open(path).map_err(io_err)?;
    let mut head = Vec::new();
    (&mut f).take(1 << 16).read_to_end(&mut head).map_err(io_err)?;
    match read_header(&head) {
        Err(VdbError::Truncated { .. }) if head.len() == 1 << 16 => {
            f.read_to_end(&mut head).map_err(io_err)?;
            read_header(&head).map(|(m, _)| m.strings).map_err(in_file)
        }
        r => r.map(|(m, _)| m.strings).map_err(in_file),
    }
}

/// Header and file metadata; returns the reader positioned at the grid count.
pub(crate) fn read_header(bytes: &[u8]) -> Result<(GridMeta, Reader<'_>), VdbError> {
    let mut c = Reader { b: bytes, pos: 0 };
    if bytes.len() < 8 || c.i64()? != MAGIC {
        return Err(VdbError::NotVdb);
    }
    let version = c.u32()?;
    if !(MIN_READ_VERSION..=FILE_VERSION).contains(&version) {
        return Err(VdbError::UnsupportedVersion(version));
    }
    let _library = (c.u32()?, c.u32()?);
    if c.u8()? != 1 {
        return Err(VdbError::Corrupt("the file has no grid offsets (has_grid_offsets is not 1)".into()));
    }
    let _uuid = c.take(36)?;
    let meta = read_metadata(&mut c)?;
    Ok((meta, c))
}

/// `keep_inactive`: leave the file's inactive leaf values in the leaves
/// (tests inspect the sign fill that way) instead of the background.
pub(crate) fn parse(bytes: &[u8], keep_inactive: bool) -> Result<Vec<AnyGrid>, VdbError> {
    let (_, mut c) = read_header(bytes)?;
    let count = c.u32()?;
    let mut grids = Vec::new();
    for _ in 0..count {
        let name = c.string()?;
        let grid_type = c.string()?;
        let parent = c.string()?;
        let desc_end = c.pos;
        let [grid_pos, block_pos, end_pos] = [c.i64()?, c.i64()?, c.i64()?];
        if !parent.is_empty() {
            return Err(VdbError::Unsupported { grid: name, what: format!("instancing (shares `{parent}`'s tree)") });
        }
        let len = bytes.len() as u64;
        for (what, off) in [("grid", grid_pos), ("block", block_pos), ("end", end_pos)] {
            if off < 0 || off as u64 > len {
                return Err(VdbError::OffsetPastEnd { grid: name, what, offset: off, len });
            }
        }
        // Every grid takes bytes: no loop over a huge grid count re-reading
        // the same grid.
        if !(desc_end as i64 + 24 <= grid_pos && grid_pos < block_pos && block_pos <= end_pos) {
            return Err(VdbError::Corrupt(format!(
                "grid `{name}`: offsets {grid_pos}, {block_pos}, {end_pos} are out of order"
            )));
        }
        let (base_type, half) = match grid_type.strip_suffix("_HalfFloat") {
            Some(t) => (t, true),
            None => (grid_type.as_str(), false),
        };
        let pos = [grid_pos as usize, block_pos as usize];
        let g = match base_type {
            t if t == f32::TREE_TYPE => AnyGrid::Float(read_grid(bytes, &name, half, pos, keep_inactive)?),
            t if t == <[f32; 3]>::TREE_TYPE => AnyGrid::Vec3(read_grid(bytes, &name, half, pos, keep_inactive)?),
            _ => return Err(VdbError::UnknownGridType { grid: name, grid_type }),
        };
        grids.push(g);
        c.pos = end_pos as usize;
    }
    Ok(grids)
}

/// Checked little-endian reads over a byte slice.
pub(crate) struct Reader<'a> {
    pub(crate) b: &'a [u8],
    pub(crate) pos: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], VdbError> {
        let truncated = || VdbError::Truncated { offset: self.pos as u64, needed: n as u64, len: self.b.len() as u64 };
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len()).ok_or_else(truncated)?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    pub(crate) fn array<const N: usize>(&mut self) -> Result<[u8; N], VdbError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub(crate) fn u8(&mut self) -> Result<u8, VdbError> {
        Ok(self.array::<1>()?[0])
    }
    pub(crate) fn u32(&mut self) -> Result<u32, VdbError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub(crate) fn i32(&mut self) -> Result<i32, VdbError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub(crate) fn i64(&mut self) -> Result<i64, VdbError> {
        Ok(i64::from_le_bytes(self.array()?))
    }
    pub(crate) fn f64(&mut self) -> Result<f64, VdbError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    pub(crate) fn vec3i(&mut self) -> Result<[i32; 3], VdbError> {
        Ok([self.i32()?, self.i32()?, self.i32()?])
    }
    pub(crate) fn vec3d(&mut self) -> Result<[f64; 3], VdbError> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    pub(crate) fn string(&mut self) -> Result<String, VdbError> {
        let n = self.u32()? as usize;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    pub(crate) fn words(&mut self, n: usize) -> Result<Vec<u64>, VdbError> {
        let b = self.take(n.checked_mul(8).ok_or_else(|| VdbError::Corrupt("mask size".into()))?)?;
        Ok(b.chunks_exact(8).map(|c| u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])).collect())
    }
    pub(crate) fn value<T: Value>(&mut self) -> Result<T, VdbError> {
        Ok(get_value(self.take(4 * T::COMPONENTS)?, false))
    }
}

/// One grid's body at `grid_pos` and its leaf buffers at `block_pos`.
pub(crate) fn read_grid<T: Value>(
    bytes: &[u8],
    name: &str,
    half: bool,
    [grid_pos, block_pos]: [usize; 2],
    keep_inactive: bool,
) -> Result<Grid<T>, VdbError> {
    let unsupported = |what: String| VdbError::Unsupported { grid: name.to_string(), what };
    let mut c = Reader { b: bytes, pos: grid_pos };
    let flags = c.u32()?;
    if flags & FLAG_BLOSC != 0 {
        return Err(VdbError::Blosc { grid: name.to_string() });
    }
    if flags & !(FLAG_ZIP | FLAG_ACTIVE_MASK) != 0 {
        return Err(unsupported(format!("compression flags {flags:#x}")));
    }
    let meta = read_metadata(&mut c)?;
    let class_name = meta.class.unwrap_or_else(|| "unknown".into());
    let class =
        GridClass::from_vdb_name(&class_name).ok_or_else(|| unsupported(format!("grid class `{class_name}`")))?;
    let (voxel_size, translation) = read_transform(&mut c, name)?;
    let (background, children) = read_root::<T>(&mut c, name)?;
    let mut arrays =
        ArrayReader { grid: name, flags, half, background, inflate: Decompress::new(true), inflated: Vec::new() };
    let leaves = read_topology(&mut c, name, children, &mut arrays)?;
    let mut grid = Grid::new(meta.name.unwrap_or_else(|| name.to_string()), class, voxel_size, background);
    grid.translation = translation;
    c.pos = block_pos;
    read_leaf_buffers(&mut c, name, leaves, &mut arrays, keep_inactive, &mut grid)?;
    Ok(grid)
}

/// The transform: a uniform scale, translated or not. Returns the voxel
/// size and the translation.
fn read_transform(c: &mut Reader, name: &str) -> Result<(f64, [f64; 3]), VdbError> {
    let unsupported = |what: String| VdbError::Unsupported { grid: name.to_string(), what };
    let map = c.string()?;
    let translation = match map.as_str() {
        "UniformScaleMap" | "ScaleMap" => [0.0; 3],
        "UniformScaleTranslateMap" | "ScaleTranslateMap" => c.vec3d()?,
        _ => return Err(unsupported(format!("a `{map}` transform"))),
    };
    let scale = c.vec3d()?;
    for _ in 0..4 {
        c.vec3d()?; // derived fields
    }
    let s = scale[0];
    if !(scale[1] == s && scale[2] == s && s.is_finite() && s > 0.0) {
        return Err(unsupported(format!("a non-uniform or invalid scale {scale:?}")));
    }
    Ok((s, translation))
}

/// The root: buffer count (one), background, its inactive tiles (read
/// past); returns the background and the number of node5 children.
fn read_root<T: Value>(c: &mut Reader, name: &str) -> Result<(T, u32), VdbError> {
    let unsupported = |what: String| VdbError::Unsupported { grid: name.to_string(), what };
    if c.i32()? != 1 {
        return Err(unsupported("several buffers per node".into()));
    }
    let background: T = c.value()?;
    let tiles = c.u32()?;
    let children = c.u32()?;
    for _ in 0..tiles {
        let origin = c.vec3i()?;
        let _value: T = c.value()?;
        if c.u8()? != 0 {
            return Err(unsupported(format!("an active root tile at {origin:?}")));
        }
    }
    Ok((background, children))
}

/// The masks of an internal node (`level` 5 or 4), read and checked: a
/// child slot, never an active tile. Its tile values are read past.
fn read_internal<T: Value>(
    c: &mut Reader,
    name: &str,
    level: u32,
    arrays: &mut ArrayReader<T>,
) -> Result<Vec<u64>, VdbError> {
    let slots = if level == 5 { NODE5_SLOTS } else { NODE4_SLOTS };
    let child = c.words(slots / 64)?;
    let value = c.words(slots / 64)?;
    check_internal_masks(&child, &value).map_err(|e| match e {
        MaskIssue::ActiveTile => VdbError::Unsupported {
            grid: name.to_string(),
            what: format!("active {}³ tiles", if level == 5 { 128 } else { 8 }),
        },
        MaskIssue::ActiveChild => {
            VdbError::Corrupt(format!("grid `{name}`: a node{level} child slot is marked active"))
        }
    })?;
    arrays.read(c, slots, &value, None)?;
    Ok(child)
}

/// A leaf as the topology gives it: its origin and active mask.
type LeafTopology = ([i32; 3], [u64; 8]);

/// The tree topology below the root: the leaves in file order.
fn read_topology<T: Value>(
    c: &mut Reader,
    name: &str,
    children: u32,
    arrays: &mut ArrayReader<T>,
) -> Result<Vec<LeafTopology>, VdbError> {
    let mut leaves: Vec<LeafTopology> = Vec::new();
    let mut node5_origins = std::collections::BTreeSet::new();
    for _ in 0..children {
        let o5 = c.vec3i()?;
        if o5.iter().any(|v| v & 4095 != 0) || !node5_origins.insert(o5) {
            let what = format!("root child origin {o5:?} is unaligned or repeated");
            return Err(VdbError::Corrupt(format!("grid `{name}`: {what}")));
        }
        let child5 = read_internal(c, name, 5, arrays)?;
        for s5 in (0..NODE5_SLOTS).filter(|&s| bit(&child5, s)) {
            let d = slot_offset(s5, 5, 7);
            let o4 = [o5[0] + d[0], o5[1] + d[1], o5[2] + d[2]];
            let child4 = read_internal(c, name, 4, arrays)?;
            for s4 in (0..NODE4_SLOTS).filter(|&s| bit(&child4, s)) {
                let d = slot_offset(s4, 4, 3);
                let mut mask = [0u64; 8];
                mask.copy_from_slice(&c.words(8)?);
                leaves.push(([o4[0] + d[0], o4[1] + d[1], o4[2] + d[2]], mask));
            }
        }
    }
    Ok(leaves)
}

/// The leaf buffers, in topology order, into `grid`: each leaf's mask
/// (checked against the topology's) and values. A leaf with no active
/// voxel is dropped unless `keep_inactive`.
fn read_leaf_buffers<T: Value>(
    c: &mut Reader,
    name: &str,
    leaves: Vec<LeafTopology>,
    arrays: &mut ArrayReader<T>,
    keep_inactive: bool,
    grid: &mut Grid<T>,
) -> Result<(), VdbError> {
    let mut scratch: Vec<T> = Vec::new();
    for (origin, mask) in leaves {
        if c.words(8)? != mask {
            let what = format!("the leaf at {origin:?} has different masks in topology and buffers");
            return Err(VdbError::Corrupt(format!("grid `{name}`: {what}")));
        }
        arrays.read(c, LEAF_SLOTS, &mask, Some(&mut scratch))?;
        if mask == [0; 8] && !keep_inactive {
            continue;
        }
        let mut leaf = Leaf::new(grid.background);
        leaf.mask = mask;
        for (s, (dst, &v)) in leaf.values.iter_mut().zip(scratch.iter()).enumerate() {
            if keep_inactive || bit(&mask, s) {
                *dst = v;
            }
        }
        grid.leaves.insert(origin, leaf);
    }
    Ok(())
}

pub(crate) enum MaskIssue {
    ActiveTile,
    ActiveChild,
}

pub(crate) fn check_internal_masks(child: &[u64], value: &[u64]) -> Result<(), MaskIssue> {
    for (c, v) in child.iter().zip(value) {
        if c & v != 0 {
            return Err(MaskIssue::ActiveChild);
        }
        if v & !c != 0 {
            return Err(MaskIssue::ActiveTile);
        }
    }
    Ok(())
}
