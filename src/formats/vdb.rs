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

use std::collections::BTreeMap;
use std::io::{self, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use flate2::write::ZlibEncoder;
use flate2::{Compression, Decompress, FlushDecompress, Status};
use rayon::prelude::*;
use sha2::{Digest, Sha256};

/// `" BDV"` as a little-endian i64.
const MAGIC: i64 = 0x5644_4220;
/// OPENVDB_FILE_VERSION_MULTIPASS_IO, what OpenVDB 10 writes.
const FILE_VERSION: u32 = 224;
/// Below 222 leaves carried their own origin and the compression was per
/// file: a different layout, which this reader does not parse.
const MIN_READ_VERSION: u32 = 222;
const LIBRARY_VERSION: (u32, u32) = (10, 0);

const FLAG_ZIP: u32 = 0x1;
const FLAG_ACTIVE_MASK: u32 = 0x2;
const FLAG_BLOSC: u32 = 0x4;
/// Value-array metadata code "all values stored".
const CODE_ALL_VALUES: u8 = 6;

const LEAF_SLOTS: usize = 512;
const NODE4_SLOTS: usize = 4096;
const NODE5_SLOTS: usize = 32768;
/// Side of a node5 in voxels (its children are 128³, their leaves 8³).
const NODE5_DIM: i64 = 4096;

// ---------------------------------------------------------------- values

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for [f32; 3] {}
}

/// A value type a grid holds: `f32` (a `float` grid, `Tree_float_5_4_3`) or
/// `[f32; 3]` (a `vec3s` grid, `Tree_vec3s_5_4_3`, stored as x, y, z).
/// Sealed: these are the two tree types the writer and reader know.
pub trait Value: Copy + PartialEq + Send + Sync + std::fmt::Debug + sealed::Sealed + 'static {
    /// OpenVDB tree type name, without the `_HalfFloat` suffix.
    #[doc(hidden)]
    const TREE_TYPE: &'static str;
    #[doc(hidden)]
    const COMPONENTS: usize;
    #[doc(hidden)]
    const ZERO: Self;
    #[doc(hidden)]
    fn comps(&self) -> &[f32];
    #[doc(hidden)]
    fn from_comps(f: impl FnMut(usize) -> f32) -> Self;
}

impl Value for f32 {
    const TREE_TYPE: &'static str = "Tree_float_5_4_3";
    const COMPONENTS: usize = 1;
    const ZERO: Self = 0.0;
    fn comps(&self) -> &[f32] {
        std::slice::from_ref(self)
    }
    fn from_comps(mut f: impl FnMut(usize) -> f32) -> Self {
        f(0)
    }
}

impl Value for [f32; 3] {
    const TREE_TYPE: &'static str = "Tree_vec3s_5_4_3";
    const COMPONENTS: usize = 3;
    const ZERO: Self = [0.0; 3];
    fn comps(&self) -> &[f32] {
        &self[..]
    }
    fn from_comps(f: impl FnMut(usize) -> f32) -> Self {
        std::array::from_fn(f)
    }
}

fn neg<T: Value>(v: T) -> T {
    T::from_comps(|i| -v.comps()[i])
}

fn to_half_precision<T: Value>(v: T) -> T {
    T::from_comps(|i| f16_to_f32(f32_to_f16(v.comps()[i])))
}

fn all_finite<T: Value>(v: T) -> bool {
    v.comps().iter().all(|c| c.is_finite())
}

/// OpenVDB's `value < 0` of the sign fill; only scalar grids are level sets.
fn is_negative<T: Value>(v: T) -> bool {
    T::COMPONENTS == 1 && v.comps()[0] < 0.0
}

fn put_value<T: Value>(v: T, half: bool, out: &mut Vec<u8>) {
    for &c in v.comps() {
        if half {
            out.extend_from_slice(&f32_to_f16(c).to_le_bytes());
        } else {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

/// `bytes` holds exactly one value: COMPONENTS × 4 bytes, or × 2 when half.
fn get_value<T: Value>(bytes: &[u8], half: bool) -> T {
    if half {
        T::from_comps(|i| f16_to_f32(u16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]])))
    } else {
        T::from_comps(|i| f32::from_le_bytes([bytes[4 * i], bytes[4 * i + 1], bytes[4 * i + 2], bytes[4 * i + 3]]))
    }
}

/// IEEE binary16 bits of `x`, rounded to nearest, ties to even (what
/// OpenVDB's `half` does). Overflow gives ±infinity, NaN stays NaN.
pub fn f32_to_f16(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        let nan = if man != 0 { 0x200 | (man >> 13) as u16 } else { 0 };
        return sign | 0x7c00 | nan;
    }
    // Biased half exponent.
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        // Half subnormal: m × 2^-24 with m = (1.man) × 2^(e + 9), below 1024.
        if e < -10 {
            return sign;
        }
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let q = m >> shift;
        let rem = m & ((1 << shift) - 1);
        let halfway = 1 << (shift - 1);
        let q = if rem > halfway || (rem == halfway && q & 1 == 1) { q + 1 } else { q };
        // A carry into bit 10 is the smallest normal half: still correct.
        return sign | q as u16;
    }
    let mut h = ((e as u32) << 10) | (man >> 13);
    let rem = man & 0x1fff;
    if rem > 0x1000 || (rem == 0x1000 && h & 1 == 1) {
        // A carry into the exponent is correct too, up to infinity.
        h += 1;
    }
    sign | h as u16
}

/// The f32 value of binary16 bits (exact: every half is an f32).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h & 0x8000) as u32) << 16;
    let exp = ((h >> 10) & 0x1f) as u32;
    let man = (h & 0x3ff) as u32;
    match exp {
        0 => {
            // Zero or subnormal: man × 2^-24, exact in f32.
            let v = man as f32 * f32::from_bits(0x3380_0000);
            if sign != 0 {
                -v
            } else {
                v
            }
        }
        0x1f => f32::from_bits(sign | 0x7f80_0000 | (man << 13)),
        _ => f32::from_bits(sign | ((exp + 112) << 23) | (man << 13)),
    }
}

// ---------------------------------------------------------------- grids

/// What a grid means, which decides its inactive values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GridClass {
    /// Density-like data (`class = fog volume`): background 0, active where
    /// the density is > 0, every inactive value 0.
    FogVolume,
    /// A narrow-band signed distance field (`class = level set`), f32 only:
    /// values in world units (metres), negative inside the liquid; the
    /// background is the band's half width (usually 3 voxels), positive.
    /// Inactive values are written as exactly +background outside or
    /// −background inside, decided as OpenVDB's `tools::signedFloodFill`
    /// decides it, so that OpenVDB reading our file and flood-filling it
    /// again changes nothing:
    /// * in a leaf, a scan in slot order (z fastest) carries the sign of the
    ///   last active voxel met, except that each new x row starts from the
    ///   sign carried at the previous row's start (x, 0, 0), and each y row
    ///   from the sign at (x, y, 0); before the first active voxel the first
    ///   active voxel's sign is used. For a thin band this is "the sign of the
    ///   nearest preceding active voxel" of the simple description;
    /// * in node4s and node5s, the same scan over the slots, carrying the sign
    ///   of each child's last value (the first child's first value to start),
    ///   fills the slots without a child with ±background tiles;
    /// * at the root, node5-sized inactive −background tiles fill the gaps
    ///   between two node5s on the same z line when the lower one ends inside
    ///   and the upper one starts inside; all space not stored is +background
    ///   (outside).
    LevelSet,
    /// Plain data such as a velocity (`class = unknown`): inactive values are
    /// the background.
    Unknown,
}

impl GridClass {
    fn vdb_name(self) -> &'static str {
        match self {
            GridClass::FogVolume => "fog volume",
            GridClass::LevelSet => "level set",
            GridClass::Unknown => "unknown",
        }
    }
    fn from_vdb_name(s: &str) -> Option<Self> {
        match s {
            "fog volume" => Some(GridClass::FogVolume),
            "level set" => Some(GridClass::LevelSet),
            "unknown" => Some(GridClass::Unknown),
            _ => None,
        }
    }
}

/// One 8³ block of voxels: values in slot order (z fastest, index
/// `(x&7)*64 + (y&7)*8 + (z&7)`) and the active mask (bit n is bit n%64 of
/// word n/64). Inactive slots always hold the grid's background in memory;
/// the writer derives what the file stores for them from the class.
#[derive(Clone, PartialEq)]
pub struct Leaf<T: Value> {
    values: [T; LEAF_SLOTS],
    mask: [u64; 8],
}

impl<T: Value> Leaf<T> {
    fn new(background: T) -> Box<Self> {
        Box::new(Leaf { values: [background; LEAF_SLOTS], mask: [0; 8] })
    }
    pub fn values(&self) -> &[T; LEAF_SLOTS] {
        &self.values
    }
    pub fn active_mask(&self) -> &[u64; 8] {
        &self.mask
    }
    pub fn is_active(&self, slot: usize) -> bool {
        slot < LEAF_SLOTS && self.mask[slot / 64] >> (slot % 64) & 1 == 1
    }
    fn active_count(&self) -> u64 {
        self.mask.iter().map(|w| w.count_ones() as u64).sum()
    }
}

/// A sparse grid of active voxels on a uniform lattice: voxel (i, j, k) is
/// centred at world position `translation + voxel_size * (i, j, k)` metres.
#[derive(Clone, PartialEq)]
pub struct Grid<T: Value> {
    name: String,
    class: GridClass,
    voxel_size: f64,
    translation: [f64; 3],
    background: T,
    /// Keyed by leaf origin (the coordinates with the low 3 bits cleared).
    leaves: BTreeMap<[i32; 3], Box<Leaf<T>>>,
}

impl<T: Value> std::fmt::Debug for Grid<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Grid")
            .field("name", &self.name)
            .field("class", &self.class)
            .field("voxel_size", &self.voxel_size)
            .field("translation", &self.translation)
            .field("background", &self.background)
            .field("leaves", &self.leaves.len())
            .field("active_voxels", &self.active_voxels())
            .finish()
    }
}

fn leaf_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !7)
}
fn node4_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !127)
}
fn node5_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !4095)
}
/// A voxel's slot in its leaf (z fastest).
pub fn leaf_slot(ijk: [i32; 3]) -> usize {
    ((ijk[0] & 7) as usize) << 6 | ((ijk[1] & 7) as usize) << 3 | (ijk[2] & 7) as usize
}
fn node4_slot(ijk: [i32; 3]) -> usize {
    (((ijk[0] & 127) >> 3) as usize) << 8 | (((ijk[1] & 127) >> 3) as usize) << 4 | ((ijk[2] & 127) >> 3) as usize
}
fn node5_slot(ijk: [i32; 3]) -> usize {
    (((ijk[0] & 4095) >> 7) as usize) << 10 | (((ijk[1] & 4095) >> 7) as usize) << 5 | ((ijk[2] & 4095) >> 7) as usize
}
/// Offset of `slot` from its node's origin, for a node of side 2^`log2`
/// slots each 2^`child_log2` voxels wide.
fn slot_offset(slot: usize, log2: u32, child_log2: u32) -> [i32; 3] {
    let m = (1usize << log2) - 1;
    [slot >> (2 * log2), (slot >> log2) & m, slot & m].map(|c| (c as i32) << child_log2)
}

fn set_bit(words: &mut [u64], n: usize) {
    words[n / 64] |= 1 << (n % 64);
}
fn bit(words: &[u64], n: usize) -> bool {
    words[n / 64] >> (n % 64) & 1 == 1
}

impl<T: Value> Grid<T> {
    /// An empty grid. `voxel_size` is in metres; `background` is the value of
    /// all space that is not stored: 0 for fog volumes, the band half width
    /// (metres, > 0) for level sets. Both are checked when writing.
    pub fn new(name: impl Into<String>, class: GridClass, voxel_size: f64, background: T) -> Self {
        Grid { name: name.into(), class, voxel_size, translation: [0.0; 3], background, leaves: BTreeMap::new() }
    }

    /// World position of voxel (0, 0, 0), metres.
    pub fn with_translation(mut self, translation: [f64; 3]) -> Self {
        self.translation = translation;
        self
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn class(&self) -> GridClass {
        self.class
    }
    pub fn voxel_size(&self) -> f64 {
        self.voxel_size
    }
    pub fn translation(&self) -> [f64; 3] {
        self.translation
    }
    pub fn background(&self) -> T {
        self.background
    }

    /// Set voxel `ijk` to `v` and make it active.
    pub fn set(&mut self, ijk: [i32; 3], v: T) {
        let bg = self.background;
        let leaf = self.leaves.entry(leaf_origin(ijk)).or_insert_with(|| Leaf::new(bg));
        let s = leaf_slot(ijk);
        leaf.values[s] = v;
        set_bit(&mut leaf.mask, s);
    }

    /// The value of voxel `ijk` if it is active.
    pub fn get(&self, ijk: [i32; 3]) -> Option<T> {
        let leaf = self.leaves.get(&leaf_origin(ijk))?;
        let s = leaf_slot(ijk);
        leaf.is_active(s).then(|| leaf.values[s])
    }

    pub fn active_voxels(&self) -> u64 {
        self.leaves.values().map(|l| l.active_count()).sum()
    }

    /// Inclusive index bounding box of the active voxels; `None` when empty.
    pub fn bbox(&self) -> Option<([i32; 3], [i32; 3])> {
        let mut bb: Option<([i32; 3], [i32; 3])> = None;
        for (p, _) in self.active() {
            let (lo, hi) = bb.get_or_insert((p, p));
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        bb
    }

    /// The active voxels and their values, leaf by leaf.
    pub fn active(&self) -> impl Iterator<Item = ([i32; 3], T)> + '_ {
        self.leaves.iter().flat_map(|(o, leaf)| {
            (0..LEAF_SLOTS).filter(|&s| leaf.is_active(s)).map(move |s| {
                let d = slot_offset(s, 3, 0);
                ([o[0] + d[0], o[1] + d[1], o[2] + d[2]], leaf.values[s])
            })
        })
    }

    pub fn leaf_count(&self) -> usize {
        self.leaves.len()
    }

    /// The leaves by origin, in ascending (x, y, z) order.
    pub fn leaves(&self) -> impl Iterator<Item = (&[i32; 3], &Leaf<T>)> {
        self.leaves.iter().map(|(o, l)| (o, &**l))
    }
}

/// A grid of either value type; a file holds several of both kinds.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyGrid {
    Float(Grid<f32>),
    Vec3(Grid<[f32; 3]>),
}

impl AnyGrid {
    pub fn name(&self) -> &str {
        match self {
            AnyGrid::Float(g) => g.name(),
            AnyGrid::Vec3(g) => g.name(),
        }
    }
    pub fn class(&self) -> GridClass {
        match self {
            AnyGrid::Float(g) => g.class(),
            AnyGrid::Vec3(g) => g.class(),
        }
    }
    pub fn active_voxels(&self) -> u64 {
        match self {
            AnyGrid::Float(g) => g.active_voxels(),
            AnyGrid::Vec3(g) => g.active_voxels(),
        }
    }
}

impl From<Grid<f32>> for AnyGrid {
    fn from(g: Grid<f32>) -> Self {
        AnyGrid::Float(g)
    }
}
impl From<Grid<[f32; 3]>> for AnyGrid {
    fn from(g: Grid<[f32; 3]>) -> Self {
        AnyGrid::Vec3(g)
    }
}

// ---------------------------------------------------------------- writing

/// How the value arrays are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// zlib-compress every value array (compression flags 1 instead of 0).
    /// Typically 5-10x smaller; both readers restore every value exactly.
    pub zip: bool,
    /// Store values as IEEE binary16 (`_HalfFloat` grids): half the size,
    /// about 3 significant digits. The background is rounded to half first.
    pub half: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions { zip: true, half: false }
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Write `grids` as one `.vdb` file to `w`, from its current position on
/// (offsets in the file are relative to that position, so the bytes are
/// the same wherever they go). Grid names must be unique, non-empty ASCII.
/// Invalid grids (see [`Grid::new`], [`GridClass`]) give `InvalidInput`
/// before anything is written.
pub fn write<W: Write + Seek>(w: &mut W, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_with(w, grids, opts, &[])
}

/// [`write()`], with extra file-level string metadata beside `creator` (for
/// example a settings hash that tells whether a frame is up to date; see
/// [`read_file_metadata`]). Keys must be unique printable ASCII.
pub fn write_with<W: Write + Seek>(
    w: &mut W,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    check_grids(grids, opts)?;
    check_file_meta(file_meta)?;
    let base = w.stream_position()?;
    let mut out = Out { w, pos: 0 };
    out.i64(MAGIC)?;
    out.u32(FILE_VERSION)?;
    out.u32(LIBRARY_VERSION.0)?;
    out.u32(LIBRARY_VERSION.1)?;
    out.u8(1)?; // has grid offsets
    out.bytes(uuid(grids, opts, file_meta).as_bytes())?;
    let mut meta = vec![(CREATOR_KEY, Meta::Str(format!("froth {}", env!("CARGO_PKG_VERSION"))))];
    meta.extend(file_meta.iter().map(|(k, v)| (*k, Meta::Str(v.to_string()))));
    write_metadata(&mut out, meta)?;
    out.u32(grids.len() as u32)?;
    let mut arrays = ValueArrays::new(opts);
    for g in grids {
        match g {
            AnyGrid::Float(g) => write_grid(&mut out, base, g, opts, &mut arrays)?,
            AnyGrid::Vec3(g) => write_grid(&mut out, base, g, opts, &mut arrays)?,
        }
    }
    out.w.flush()
}

/// Write `grids` to `path` atomically (temporary name, then rename), so a
/// reader of a frame sequence never sees a partial frame.
pub fn write_file(path: &Path, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_file_with(path, grids, opts, &[])
}

/// [`write_file`] with extra file-level string metadata, as [`write_with`].
pub fn write_file_with(
    path: &Path,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    check_grids(grids, opts)?;
    check_file_meta(file_meta)?;
    crate::formats::atomic::write_atomic_with(path, |w| write_with(w, grids, opts, file_meta))
}

const CREATOR_KEY: &str = "creator";

fn check_file_meta(file_meta: &[(&str, &str)]) -> io::Result<()> {
    let mut keys = std::collections::BTreeSet::from([CREATOR_KEY]);
    for (k, v) in file_meta {
        if k.is_empty() || !k.bytes().all(|b| b.is_ascii_graphic() || b == b' ') || !keys.insert(k) {
            return Err(invalid(format!("file metadata key {k:?} is empty, not printable ASCII or repeated")));
        }
        if v.len() > u32::MAX as usize {
            return Err(invalid(format!("file metadata `{k}` is too long")));
        }
    }
    Ok(())
}

fn check_grids(grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    if grids.len() > u32::MAX as usize {
        return Err(invalid("too many grids".into()));
    }
    let mut names = std::collections::BTreeSet::new();
    for g in grids {
        let name = g.name();
        if name.is_empty() || !name.bytes().all(|b| b.is_ascii_graphic() || b == b' ') {
            return Err(invalid(format!("grid name {name:?} is not non-empty printable ASCII")));
        }
        if !names.insert(name) {
            return Err(invalid(format!("two grids are named `{name}`")));
        }
        match g {
            AnyGrid::Float(g) => check_grid(g, opts)?,
            AnyGrid::Vec3(g) => check_grid(g, opts)?,
        }
    }
    Ok(())
}

fn check_grid<T: Value>(g: &Grid<T>, opts: &WriteOptions) -> io::Result<()> {
    let name = &g.name;
    if !(g.voxel_size.is_finite() && g.voxel_size > 0.0) {
        return Err(invalid(format!("grid `{name}`: voxel size {} is not finite and > 0", g.voxel_size)));
    }
    if !g.translation.iter().all(|t| t.is_finite()) {
        return Err(invalid(format!("grid `{name}`: translation {:?} is not finite", g.translation)));
    }
    let bg = effective_background(g, opts);
    if !all_finite(g.background) || !all_finite(bg) {
        return Err(invalid(format!("grid `{name}`: background {:?} is not finite (in half: {bg:?})", g.background)));
    }
    match g.class {
        GridClass::FogVolume if g.background != T::ZERO => {
            Err(invalid(format!("grid `{name}`: a fog volume's background must be 0, not {:?}", g.background)))
        }
        GridClass::LevelSet if T::COMPONENTS != 1 => {
            Err(invalid(format!("grid `{name}`: a level set must hold f32 values, not vectors")))
        }
        GridClass::LevelSet if bg.comps()[0] <= 0.0 => Err(invalid(format!(
            "grid `{name}`: a level set's background (band half width) must be > 0, not {:?} (in half: {bg:?})",
            g.background
        ))),
        _ => Ok(()),
    }
}

/// The background as stored: rounded to half in half mode (OpenVDB does the
/// same), so that leaves' inactive values (halves) are still exactly ±bg.
/// A fog volume's is +0 even if the grid holds −0.
fn effective_background<T: Value>(g: &Grid<T>, opts: &WriteOptions) -> T {
    if g.class == GridClass::FogVolume {
        T::ZERO
    } else if opts.half {
        to_half_precision(g.background)
    } else {
        g.background
    }
}

/// A counting writer: `pos` is the offset from the start of the file.
struct Out<'a, W: Write> {
    w: &'a mut W,
    pos: u64,
}

impl<W: Write> Out<'_, W> {
    fn bytes(&mut self, b: &[u8]) -> io::Result<()> {
        self.w.write_all(b)?;
        self.pos += b.len() as u64;
        Ok(())
    }
    fn u8(&mut self, v: u8) -> io::Result<()> {
        self.bytes(&[v])
    }
    fn u32(&mut self, v: u32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn i32(&mut self, v: i32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn i64(&mut self, v: i64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    fn vec3i(&mut self, v: [i32; 3]) -> io::Result<()> {
        v.iter().try_for_each(|&c| self.i32(c))
    }
    fn vec3d(&mut self, v: [f64; 3]) -> io::Result<()> {
        v.iter().try_for_each(|&c| self.f64(c))
    }
    fn string(&mut self, s: &str) -> io::Result<()> {
        self.u32(s.len() as u32)?;
        self.bytes(s.as_bytes())
    }
    fn words(&mut self, words: &[u64]) -> io::Result<()> {
        words.iter().try_for_each(|w| self.bytes(&w.to_le_bytes()))
    }
    /// A full-precision value (root background and root tiles are never half).
    fn value<T: Value>(&mut self, v: T) -> io::Result<()> {
        v.comps().iter().try_for_each(|c| self.bytes(&c.to_le_bytes()))
    }
}

enum Meta {
    Str(String),
    Bool(bool),
    I64(i64),
    Vec3i([i32; 3]),
}

/// Entries sorted by name, as OpenVDB (a std::map) writes them.
fn write_metadata<W: Write>(out: &mut Out<W>, mut entries: Vec<(&str, Meta)>) -> io::Result<()> {
    entries.sort_by(|a, b| a.0.cmp(b.0));
    out.u32(entries.len() as u32)?;
    for (name, m) in entries {
        out.string(name)?;
        match m {
            Meta::Str(s) => {
                out.string("string")?;
                out.string(&s)?;
            }
            Meta::Bool(b) => {
                out.string("bool")?;
                out.u32(1)?;
                out.u8(b as u8)?;
            }
            Meta::I64(v) => {
                out.string("int64")?;
                out.u32(8)?;
                out.i64(v)?;
            }
            Meta::Vec3i(v) => {
                out.string("vec3i")?;
                out.u32(12)?;
                out.vec3i(v)?;
            }
        }
    }
    Ok(())
}

/// A deterministic version-8 UUID: SHA-256 of the options and every grid's
/// header and leaves, so equal content gives equal bytes and different
/// frames still get different UUIDs.
fn uuid(grids: &[AnyGrid], opts: &WriteOptions, file_meta: &[(&str, &str)]) -> String {
    fn grid<T: Value>(h: &mut Sha256, g: &Grid<T>, buf: &mut Vec<u8>) {
        h.update((g.name.len() as u64).to_le_bytes());
        h.update(g.name.as_bytes());
        h.update(T::TREE_TYPE.as_bytes());
        h.update(g.class.vdb_name().as_bytes());
        h.update(g.voxel_size.to_le_bytes());
        g.translation.iter().for_each(|t| h.update(t.to_le_bytes()));
        buf.clear();
        put_value(g.background, false, buf);
        h.update(&buf[..]);
        h.update((g.leaves.len() as u64).to_le_bytes());
        // Each leaf's content folded to 64 bits in parallel (FNV-1a over
        // its bytes), the digests then hashed in order: the UUID stays a
        // function of the content at a fraction of hashing every byte.
        let leaves: Vec<(&[i32; 3], &Leaf<T>)> = g.leaves.iter().map(|(o, l)| (o, &**l)).collect();
        let digests: Vec<u64> = leaves
            .par_iter()
            .map(|(o, leaf)| {
                let mut b = Vec::with_capacity(LEAF_SLOTS * 12 + 76);
                o.iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
                leaf.mask.iter().for_each(|w| b.extend_from_slice(&w.to_le_bytes()));
                leaf.values.iter().for_each(|&v| put_value(v, false, &mut b));
                b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| (h ^ x as u64).wrapping_mul(0x0100_0000_01b3))
            })
            .collect();
        buf.clear();
        digests.iter().for_each(|d| buf.extend_from_slice(&d.to_le_bytes()));
        h.update(&buf[..]);
    }
    let mut h = Sha256::new();
    h.update(b"froth vdb");
    h.update([opts.zip as u8, opts.half as u8]);
    for (k, v) in file_meta {
        for s in [k, v] {
            h.update((s.len() as u64).to_le_bytes());
            h.update(s.as_bytes());
        }
    }
    let mut buf = Vec::new();
    for g in grids {
        match g {
            AnyGrid::Float(g) => grid(&mut h, g, &mut buf),
            AnyGrid::Vec3(g) => grid(&mut h, g, &mut buf),
        }
    }
    let d = h.finalize();
    let mut b = [0u8; 16];
    b.copy_from_slice(&d[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8 (custom)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 4122 variant
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// Leaves encoded in parallel before they are written in order.
const LEAF_CHUNK: usize = 1024;
/// Leaves one encoder compresses in a row.
const LEAF_RUN: usize = 128;

/// zlib level: 1, the fastest, measured (`cargo bench --bench vdb`) at a
/// fraction of level 6's time for files a little larger.
const ZIP_LEVEL: u32 = 1;

/// Writes "code 6, all values" value arrays, zlib-compressing one at a time
/// with a reused encoder and buffers.
struct ValueArrays {
    half: bool,
    raw: Vec<u8>,
    spare: Vec<u8>,
    zip: Option<ZlibEncoder<Vec<u8>>>,
}

impl ValueArrays {
    fn new(opts: &WriteOptions) -> Self {
        ValueArrays {
            half: opts.half,
            raw: Vec::new(),
            spare: Vec::new(),
            // zlib format, as OpenVDB reads it; the level is ours (ZIP_LEVEL).
            zip: opts.zip.then(|| ZlibEncoder::new(Vec::new(), Compression::new(ZIP_LEVEL))),
        }
    }

    fn write<T: Value, W: Write>(&mut self, out: &mut Out<W>, values: impl Iterator<Item = T>) -> io::Result<()> {
        out.u8(CODE_ALL_VALUES)?;
        self.raw.clear();
        values.for_each(|v| put_value(v, self.half, &mut self.raw));
        let Some(enc) = self.zip.as_mut() else {
            return out.bytes(&self.raw);
        };
        enc.write_all(&self.raw)?;
        let mut z = enc.reset(std::mem::take(&mut self.spare))?;
        // Not smaller: a negative length and the raw bytes, as OpenVDB does.
        if z.len() < self.raw.len() {
            out.i64(z.len() as i64)?;
            out.bytes(&z)?;
        } else {
            out.i64(-(self.raw.len() as i64))?;
            out.bytes(&self.raw)?;
        }
        z.clear();
        self.spare = z;
        Ok(())
    }
}

struct Node4Info {
    origin: [i32; 3],
    leaves: Range<usize>,
}
struct Node5Info {
    origin: [i32; 3],
    node4s: Range<usize>,
}

/// The tree in file order: node5s sorted by (x, y, z) as signed integers
/// (OpenVDB reads the buffers in its std::map order and silently loads
/// wrong values otherwise), their node4s and leaves in ascending slot order.
/// Within one node5 (node4), slot order is the (x, y, z) order of the
/// children's origins, so one lexicographic sort gives the whole order.
struct Layout<'g, T: Value> {
    leaves: Vec<([i32; 3], &'g Leaf<T>)>,
    node4s: Vec<Node4Info>,
    node5s: Vec<Node5Info>,
}

impl<'g, T: Value> Layout<'g, T> {
    fn new(g: &'g Grid<T>) -> Self {
        let mut leaves: Vec<([i32; 3], &Leaf<T>)> = g.leaves.iter().map(|(o, l)| (*o, &**l)).collect();
        leaves.sort_unstable_by_key(|(o, _)| (node5_origin(*o), node4_origin(*o), *o));
        let mut node4s: Vec<Node4Info> = Vec::new();
        for (i, (o, _)) in leaves.iter().enumerate() {
            match node4s.last_mut() {
                Some(n) if n.origin == node4_origin(*o) => n.leaves.end = i + 1,
                _ => node4s.push(Node4Info { origin: node4_origin(*o), leaves: i..i + 1 }),
            }
        }
        let mut node5s: Vec<Node5Info> = Vec::new();
        for (i, n4) in node4s.iter().enumerate() {
            match node5s.last_mut() {
                Some(n) if n.origin == node5_origin(n4.origin) => n.node4s.end = i + 1,
                _ => node5s.push(Node5Info { origin: node5_origin(n4.origin), node4s: i..i + 1 }),
            }
        }
        Layout { leaves, node4s, node5s }
    }
}

/// Level-set sign fill of one leaf (OpenVDB's SignedFloodFillOp on a leaf):
/// `out` gets the active values and ±bg in the inactive slots.
fn fill_leaf<T: Value>(leaf: &Leaf<T>, inside: T, outside: T, out: &mut [T; LEAF_SLOTS]) {
    let active = |s: usize| bit(&leaf.mask, s);
    let v = &leaf.values;
    let Some(first) = (0..LEAF_SLOTS).find(|&s| active(s)) else {
        out.fill(if is_negative(v[0]) { inside } else { outside });
        return;
    };
    let mut x_in = is_negative(v[first]);
    for x in 0..8 {
        let x00 = x << 6;
        if active(x00) {
            x_in = is_negative(v[x00]);
        }
        let mut y_in = x_in;
        for y in 0..8 {
            let xy0 = x00 + (y << 3);
            if active(xy0) {
                y_in = is_negative(v[xy0]);
            }
            let mut z_in = y_in;
            for s in xy0..xy0 + 8 {
                if active(s) {
                    z_in = is_negative(v[s]);
                    out[s] = v[s];
                } else {
                    out[s] = if z_in { inside } else { outside };
                }
            }
        }
    }
}

/// Sign fill of an internal node of side 2^`log2` slots (OpenVDB's
/// SignedFloodFillOp on an internal node). `children` are (slot, first
/// value negative, last value negative), ascending by slot. Returns the
/// tile slots that get −bg (bit set) and the node's own first/last signs.
fn fill_internal(log2: u32, children: &[(usize, bool, bool)]) -> (Vec<u64>, bool, bool) {
    let dim = 1usize << log2;
    let n = dim * dim * dim;
    let mut neg = vec![0u64; n.div_ceil(64)];
    let Some(&(_, first_child_first, _)) = children.first() else {
        // Never happens in our trees (a node exists because of its leaves);
        // OpenVDB would spread tile 0's sign, which is +bg here.
        return (neg, false, false);
    };
    let mut next = 0;
    let child_at = |next: usize, slot: usize| children.get(next).filter(|c| c.0 == slot).map(|c| c.2);
    let mut x_in = first_child_first;
    for x in 0..dim {
        let x00 = x << (2 * log2);
        if let Some(last) = child_at(next, x00) {
            x_in = last;
        }
        let mut y_in = x_in;
        for y in 0..dim {
            let xy0 = x00 + (y << log2);
            if let Some(last) = child_at(next, xy0) {
                y_in = last;
            }
            let mut z_in = y_in;
            for s in xy0..xy0 + dim {
                if let Some(last) = child_at(next, s) {
                    z_in = last;
                    next += 1;
                } else if z_in {
                    set_bit(&mut neg, s);
                }
            }
        }
    }
    let first = if children[0].0 == 0 { children[0].1 } else { bit(&neg, 0) };
    let last = match children.last() {
        Some(&(s, _, last)) if s == n - 1 => last,
        _ => bit(&neg, n - 1),
    };
    (neg, first, last)
}

/// The sign fill of a whole level set, bottom up: which tile slots of each
/// node4 and node5 are inside, and the node5s' first/last signs.
struct SignFill {
    node4_neg: Vec<Vec<u64>>,
    node5_neg: Vec<Vec<u64>>,
    node5_ends: Vec<(bool, bool)>,
}

impl SignFill {
    fn new<T: Value>(layout: &Layout<T>, inside: T, outside: T) -> Self {
        let mut buf = [outside; LEAF_SLOTS];
        let leaf_ends: Vec<(bool, bool)> = layout
            .leaves
            .iter()
            .map(|(_, leaf)| {
                fill_leaf(leaf, inside, outside, &mut buf);
                (is_negative(buf[0]), is_negative(buf[LEAF_SLOTS - 1]))
            })
            .collect();
        let mut node4_neg = Vec::with_capacity(layout.node4s.len());
        let mut node4_ends = Vec::with_capacity(layout.node4s.len());
        for n4 in &layout.node4s {
            let children: Vec<(usize, bool, bool)> =
                n4.leaves.clone().map(|i| (node4_slot(layout.leaves[i].0), leaf_ends[i].0, leaf_ends[i].1)).collect();
            let (neg, first, last) = fill_internal(4, &children);
            node4_neg.push(neg);
            node4_ends.push((first, last));
        }
        let mut node5_neg = Vec::with_capacity(layout.node5s.len());
        let mut node5_ends = Vec::with_capacity(layout.node5s.len());
        for n5 in &layout.node5s {
            let children: Vec<(usize, bool, bool)> = n5
                .node4s
                .clone()
                .map(|i| (node5_slot(layout.node4s[i].origin), node4_ends[i].0, node4_ends[i].1))
                .collect();
            let (neg, first, last) = fill_internal(5, &children);
            node5_neg.push(neg);
            node5_ends.push((first, last));
        }
        SignFill { node4_neg, node5_neg, node5_ends }
    }

    /// Root tiles (OpenVDB's root scan line): for consecutive node5s `a`, `b`
    /// on one z line with a gap between them, `a` ending inside and `b`
    /// starting inside, the node5-sized gaps are inside. Calls `f` with each
    /// tile origin in ascending order; returns the count.
    fn root_tiles<T: Value>(&self, layout: &Layout<T>, mut f: impl FnMut([i32; 3])) -> u64 {
        let mut count = 0;
        for (i, pair) in layout.node5s.windows(2).enumerate() {
            let (a, b) = (pair[0].origin, pair[1].origin);
            if a[0] != b[0] || a[1] != b[1] || !self.node5_ends[i].1 || !self.node5_ends[i + 1].0 {
                continue;
            }
            let mut z = a[2] as i64 + NODE5_DIM;
            while z < b[2] as i64 {
                f([a[0], a[1], z as i32]);
                count += 1;
                z += NODE5_DIM;
            }
        }
        count
    }
}

/// Estimate of the tree's size in memory, as OpenVDB's `file_mem_bytes`
/// (informational: readers only display it).
fn mem_bytes_estimate<T: Value>(layout: &Layout<T>) -> i64 {
    let size = 4 * T::COMPONENTS as i64;
    let slot = size.max(8);
    let leaf = 512 * size + 64 + 16;
    let node4 = 4096 * slot + 2 * 512 + 16;
    let node5 = 32768 * slot + 2 * 4096 + 16;
    64 + layout.leaves.len() as i64 * leaf
        + layout.node4s.len() as i64 * node4
        + layout.node5s.len() as i64 * (node5 + 48)
}

fn write_grid<T: Value, W: Write + Seek>(
    out: &mut Out<W>,
    base: u64,
    g: &Grid<T>,
    opts: &WriteOptions,
    arrays: &mut ValueArrays,
) -> io::Result<()> {
    let layout = Layout::new(g);
    let bg = effective_background(g, opts);
    let level_set = g.class == GridClass::LevelSet;
    let (inside, outside) = (neg(bg), bg);
    let fill = level_set.then(|| SignFill::new(&layout, inside, outside));
    let tile_count = fill.as_ref().map_or(0, |f| f.root_tiles(&layout, |_| {}));
    let tile_count = u32::try_from(tile_count)
        .map_err(|_| invalid(format!("grid `{}`: {tile_count} interior root tiles", g.name)))?;

    // Descriptor, with the offsets patched below.
    let half_suffix = if opts.half { "_HalfFloat" } else { "" };
    out.string(&g.name)?;
    out.string(&format!("{}{half_suffix}", T::TREE_TYPE))?;
    out.string("")?; // instance parent
    let offsets_at = out.pos;
    out.bytes(&[0; 24])?;
    let grid_pos = out.pos;

    let flags = if opts.zip { FLAG_ZIP } else { 0 };
    out.u32(flags)?;
    let (lo, hi) = g.bbox().unwrap_or(([i32::MAX; 3], [i32::MIN; 3])); // OpenVDB's empty bbox
    let mut meta = vec![
        ("class", Meta::Str(g.class.vdb_name().into())),
        ("name", Meta::Str(g.name.clone())),
        ("file_bbox_min", Meta::Vec3i(lo)),
        ("file_bbox_max", Meta::Vec3i(hi)),
        ("file_voxel_count", Meta::I64(g.active_voxels() as i64)),
        ("file_mem_bytes", Meta::I64(mem_bytes_estimate(&layout))),
        ("is_saved_as_half_float", Meta::Bool(opts.half)),
        ("file_compression", Meta::Str(if opts.zip { "zip" } else { "none" }.into())),
    ];
    if T::COMPONENTS == 3 {
        // What OpenVDB writes for a vector grid whose vector type is set.
        meta.push(("vector_type", Meta::Str("invariant".into())));
    }
    write_metadata(out, meta)?;

    // Transform: index to world = voxel_size * ijk (+ translation). The
    // derived fields are stored, not recomputed by readers; computed as
    // OpenVDB's ScaleMap computes them.
    let s = g.voxel_size;
    if g.translation == [0.0; 3] {
        out.string("UniformScaleMap")?;
    } else {
        out.string("UniformScaleTranslateMap")?;
        out.vec3d(g.translation)?;
    }
    let inv = 1.0 / s;
    for v in [s, s.abs(), inv, inv * inv, inv * 0.5] {
        out.vec3d([v; 3])?;
    }

    // Topology.
    out.i32(1)?; // buffer count
    out.value(bg)?;
    out.u32(tile_count)?;
    out.u32(layout.node5s.len() as u32)?;
    if let Some(fill) = &fill {
        let mut res = Ok(());
        fill.root_tiles(&layout, |o| {
            if res.is_ok() {
                res = out.vec3i(o).and_then(|()| out.value(inside)).and_then(|()| out.u8(0));
            }
        });
        res?;
    }
    let tile = |neg: Option<&Vec<u64>>, s: usize| match neg {
        Some(n) if bit(n, s) => inside,
        _ => outside,
    };
    let mut child_mask5 = vec![0u64; NODE5_SLOTS / 64];
    let mut child_mask4 = vec![0u64; NODE4_SLOTS / 64];
    for (i5, n5) in layout.node5s.iter().enumerate() {
        out.vec3i(n5.origin)?;
        child_mask5.fill(0);
        for n4 in &layout.node4s[n5.node4s.clone()] {
            set_bit(&mut child_mask5, node5_slot(n4.origin));
        }
        out.words(&child_mask5)?;
        out.bytes(&[0; NODE5_SLOTS / 8])?; // value mask: no active tiles
        let neg5 = fill.as_ref().map(|f| &f.node5_neg[i5]);
        arrays.write(out, (0..NODE5_SLOTS).map(|s| if bit(&child_mask5, s) { T::ZERO } else { tile(neg5, s) }))?;
        for i4 in n5.node4s.clone() {
            let n4 = &layout.node4s[i4];
            child_mask4.fill(0);
            for (o, _) in &layout.leaves[n4.leaves.clone()] {
                set_bit(&mut child_mask4, node4_slot(*o));
            }
            out.words(&child_mask4)?;
            out.bytes(&[0; NODE4_SLOTS / 8])?;
            let neg4 = fill.as_ref().map(|f| &f.node4_neg[i4]);
            arrays.write(out, (0..NODE4_SLOTS).map(|s| if bit(&child_mask4, s) { T::ZERO } else { tile(neg4, s) }))?;
            for (_, leaf) in &layout.leaves[n4.leaves.clone()] {
                out.words(&leaf.mask)?;
            }
        }
    }

    // Leaf buffers, in the same order: encoded (and compressed) in
    // parallel a chunk of leaves at a time, written in order, so memory
    // stays one chunk's buffers above the grid's own.
    let block_pos = out.pos;
    let encode = |arrays: &mut ValueArrays, leaf: &Leaf<T>| -> io::Result<Vec<u8>> {
        let mut buf = Vec::new();
        let mut o = Out { w: &mut buf, pos: 0 };
        o.words(&leaf.mask)?;
        let mut values = [outside; LEAF_SLOTS];
        if level_set {
            fill_leaf(leaf, inside, outside, &mut values);
        } else {
            for (s, v) in values.iter_mut().enumerate() {
                *v = if bit(&leaf.mask, s) { leaf.values[s] } else { bg };
            }
        }
        arrays.write(&mut o, values.iter().copied())?;
        Ok(buf)
    };
    for chunk in layout.leaves.chunks(LEAF_CHUNK) {
        // One encoder per run of leaves: making one zeroes some 300 KB.
        let bufs: Vec<Vec<io::Result<Vec<u8>>>> = chunk
            .par_chunks(LEAF_RUN)
            .map(|run| {
                let mut arrays = ValueArrays::new(opts);
                run.iter().map(|(_, leaf)| encode(&mut arrays, leaf)).collect()
            })
            .collect();
        for b in bufs.into_iter().flatten() {
            out.bytes(&b?)?;
        }
    }
    let end_pos = out.pos;

    out.w.seek(SeekFrom::Start(base + offsets_at))?;
    for p in [grid_pos, block_pos, end_pos] {
        out.w.write_all(&(p as i64).to_le_bytes())?;
    }
    out.w.seek(SeekFrom::Start(base + end_pos))?;
    Ok(())
}

// ---------------------------------------------------------------- reading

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

/// `keep_inactive`: leave the file's inactive leaf values in the leaves
/// (tests inspect the sign fill that way) instead of the background.
/// The file-level string metadata (`creator` and what [`write_with`] added),
/// reading only the start of the file: a cheap "is this frame up to date"
/// test.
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
fn read_header(bytes: &[u8]) -> Result<(GridMeta, Reader<'_>), VdbError> {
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

fn parse(bytes: &[u8], keep_inactive: bool) -> Result<Vec<AnyGrid>, VdbError> {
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
struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], VdbError> {
        let truncated = || VdbError::Truncated { offset: self.pos as u64, needed: n as u64, len: self.b.len() as u64 };
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len()).ok_or_else(truncated)?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], VdbError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, VdbError> {
        Ok(self.array::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, VdbError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn i32(&mut self) -> Result<i32, VdbError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    fn i64(&mut self) -> Result<i64, VdbError> {
        Ok(i64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64, VdbError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    fn vec3i(&mut self) -> Result<[i32; 3], VdbError> {
        Ok([self.i32()?, self.i32()?, self.i32()?])
    }
    fn vec3d(&mut self) -> Result<[f64; 3], VdbError> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    fn string(&mut self) -> Result<String, VdbError> {
        let n = self.u32()? as usize;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    fn words(&mut self, n: usize) -> Result<Vec<u64>, VdbError> {
        let b = self.take(n.checked_mul(8).ok_or_else(|| VdbError::Corrupt("mask size".into()))?)?;
        Ok(b.chunks_exact(8).map(|c| u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])).collect())
    }
    fn value<T: Value>(&mut self) -> Result<T, VdbError> {
        Ok(get_value(self.take(4 * T::COMPONENTS)?, false))
    }
}

/// The string entries of a metadata block, and the two a grid needs.
#[derive(Default)]
struct GridMeta {
    class: Option<String>,
    name: Option<String>,
    strings: Vec<(String, String)>,
}

fn read_metadata(c: &mut Reader) -> Result<GridMeta, VdbError> {
    let mut m = GridMeta::default();
    let count = c.u32()?;
    for _ in 0..count {
        let key = c.string()?;
        let ty = c.string()?;
        let n = c.u32()? as usize;
        let payload = c.take(n)?;
        if ty == "string" {
            let s = String::from_utf8_lossy(payload).into_owned();
            match key.as_str() {
                "class" => m.class = Some(s.clone()),
                "name" => m.name = Some(s.clone()),
                _ => {}
            }
            m.strings.push((key, s));
        }
    }
    Ok(m)
}

/// How one grid's value arrays are stored, and reused buffers.
struct ArrayReader<'n, T: Value> {
    grid: &'n str,
    flags: u32,
    half: bool,
    background: T,
    inflate: Decompress,
    inflated: Vec<u8>,
}

impl<T: Value> ArrayReader<'_, T> {
    /// Read one value array of `slots` values whose active mask is `mask`
    /// into `out` (resized to `slots`), or only step over it when `out` is
    /// `None` (internal nodes' tile values, which froth does not keep: no
    /// inflating).
    fn read(&mut self, c: &mut Reader, slots: usize, mask: &[u64], out: Option<&mut Vec<T>>) -> Result<(), VdbError> {
        let grid = self.grid;
        let code = c.u8()?;
        if code > CODE_ALL_VALUES {
            return Err(VdbError::Corrupt(format!("grid `{grid}`: value array code {code} at offset {}", c.pos - 1)));
        }
        let a: T = if matches!(code, 2 | 4 | 5) { c.value()? } else { self.background };
        let b: T = if code == 5 { c.value()? } else { self.background };
        let selection = if matches!(code, 3..=5) { Some(c.words(slots / 64)?) } else { None };
        let masked = self.flags & FLAG_ACTIVE_MASK != 0 && code != CODE_ALL_VALUES;
        let n = if masked { mask.iter().map(|w| w.count_ones() as usize).sum() } else { slots };
        let size = if self.half { 2 } else { 4 } * T::COMPONENTS;
        let nbytes = n * size;
        let data: &[u8] = if self.half && n == 0 {
            // OpenVDB writes an empty half array as nothing at all.
            &[]
        } else if self.flags & FLAG_ZIP != 0 {
            let k = c.i64()?;
            if k <= 0 {
                if k.unsigned_abs() != nbytes as u64 {
                    return Err(VdbError::Corrupt(format!(
                        "grid `{grid}`: raw array of {} bytes where {nbytes} are expected",
                        k.unsigned_abs()
                    )));
                }
                c.take(nbytes)?
            } else {
                let at = c.pos;
                let z = c.take(usize::try_from(k).unwrap_or(usize::MAX))?;
                if out.is_none() {
                    return Ok(());
                }
                self.inflate.reset(true);
                self.inflated.clear();
                self.inflated.resize(nbytes, 0);
                let status = self.inflate.decompress(z, &mut self.inflated, FlushDecompress::Finish);
                match status {
                    Ok(Status::StreamEnd) if self.inflate.total_out() == nbytes as u64 => {}
                    _ => {
                        return Err(VdbError::Corrupt(format!(
                            "grid `{grid}`: zlib data at offset {at} does not inflate to {nbytes} bytes"
                        )))
                    }
                }
                &self.inflated
            }
        } else {
            c.take(nbytes)?
        };
        let Some(out) = out else { return Ok(()) };
        out.clear();
        let mut vals = data.chunks_exact(size).map(|b| get_value::<T>(b, self.half));
        if !masked {
            out.extend(vals);
            return Ok(());
        }
        let bg = self.background;
        for s in 0..slots {
            let v = if bit(mask, s) {
                // n counted exactly the set bits, so this never runs dry.
                vals.next().unwrap_or(bg)
            } else {
                let sel = selection.as_ref().is_some_and(|m| bit(m, s));
                match (code, sel) {
                    (0, _) | (3, true) | (4, true) => bg,
                    (1, _) | (3, false) => neg(bg),
                    (5, true) => b,
                    _ => a,
                }
            };
            out.push(v);
        }
        Ok(())
    }
}

fn read_grid<T: Value>(
    bytes: &[u8],
    name: &str,
    half: bool,
    [grid_pos, block_pos]: [usize; 2],
    keep_inactive: bool,
) -> Result<Grid<T>, VdbError> {
    let corrupt = |what: String| VdbError::Corrupt(format!("grid `{name}`: {what}"));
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
    let mut arrays =
        ArrayReader { grid: name, flags, half, background, inflate: Decompress::new(true), inflated: Vec::new() };
    let mut scratch: Vec<T> = Vec::new();
    // Leaves in file order: origin and topology mask.
    let mut leaves: Vec<([i32; 3], [u64; 8])> = Vec::new();
    let mut node5_origins = std::collections::BTreeSet::new();
    for _ in 0..children {
        let o5 = c.vec3i()?;
        if o5.iter().any(|v| v & 4095 != 0) || !node5_origins.insert(o5) {
            return Err(corrupt(format!("root child origin {o5:?} is unaligned or repeated")));
        }
        let child5 = c.words(NODE5_SLOTS / 64)?;
        let value5 = c.words(NODE5_SLOTS / 64)?;
        check_internal_masks(&child5, &value5).map_err(|e| match e {
            MaskIssue::ActiveTile => unsupported("active 128³ tiles".into()),
            MaskIssue::ActiveChild => corrupt("a node5 child slot is marked active".into()),
        })?;
        arrays.read(&mut c, NODE5_SLOTS, &value5, None)?;
        for s5 in (0..NODE5_SLOTS).filter(|&s| bit(&child5, s)) {
            let d = slot_offset(s5, 5, 7);
            let o4 = [o5[0] + d[0], o5[1] + d[1], o5[2] + d[2]];
            let child4 = c.words(NODE4_SLOTS / 64)?;
            let value4 = c.words(NODE4_SLOTS / 64)?;
            check_internal_masks(&child4, &value4).map_err(|e| match e {
                MaskIssue::ActiveTile => unsupported("active 8³ tiles".into()),
                MaskIssue::ActiveChild => corrupt("a node4 child slot is marked active".into()),
            })?;
            arrays.read(&mut c, NODE4_SLOTS, &value4, None)?;
            for s4 in (0..NODE4_SLOTS).filter(|&s| bit(&child4, s)) {
                let d = slot_offset(s4, 4, 3);
                let mut mask = [0u64; 8];
                mask.copy_from_slice(&c.words(8)?);
                leaves.push(([o4[0] + d[0], o4[1] + d[1], o4[2] + d[2]], mask));
            }
        }
    }

    let mut grid = Grid::new(meta.name.unwrap_or_else(|| name.to_string()), class, s, background);
    grid.translation = translation;
    c.pos = block_pos;
    for (origin, mask) in leaves {
        if c.words(8)? != mask {
            return Err(corrupt(format!("the leaf at {origin:?} has different masks in topology and buffers")));
        }
        arrays.read(&mut c, LEAF_SLOTS, &mask, Some(&mut scratch))?;
        if mask == [0; 8] && !keep_inactive {
            continue;
        }
        let mut leaf = Leaf::new(background);
        leaf.mask = mask;
        for (s, (dst, &v)) in leaf.values.iter_mut().zip(scratch.iter()).enumerate() {
            if keep_inactive || bit(&mask, s) {
                *dst = v;
            }
        }
        grid.leaves.insert(origin, leaf);
    }
    Ok(grid)
}

enum MaskIssue {
    ActiveTile,
    ActiveChild,
}

fn check_internal_masks(child: &[u64], value: &[u64]) -> Result<(), MaskIssue> {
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

// ---------------------------------------------------------------- tests

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn bytes_of(grids: &[AnyGrid], opts: WriteOptions) -> Vec<u8> {
        let mut c = Cursor::new(Vec::new());
        write(&mut c, grids, &opts).unwrap();
        c.into_inner()
    }

    #[test]
    fn half_round_trips_every_half_and_rounds_to_nearest_even() {
        for h in 0..=u16::MAX {
            let f = f16_to_f32(h);
            if f.is_nan() {
                assert!(f32_to_f16(f) & 0x7c00 == 0x7c00 && f32_to_f16(f) & 0x3ff != 0);
                continue;
            }
            assert_eq!(f32_to_f16(f), h, "half {h:#06x} = {f}");
        }
        // Between two adjacent finite positive halves: below, at and above
        // the midpoint (exact in f32).
        for h in 0..0x7bffu16 {
            let (a, b) = (f16_to_f32(h), f16_to_f32(h + 1));
            let mid = (a as f64 + b as f64) / 2.0;
            let m = mid as f32;
            assert_eq!(m as f64, mid);
            let even = if h & 1 == 0 { h } else { h + 1 };
            assert_eq!(f32_to_f16(m), even, "tie at {m}");
            assert_eq!(f32_to_f16(f32::from_bits(m.to_bits() - 1)), h);
            assert_eq!(f32_to_f16(f32::from_bits(m.to_bits() + 1)), h + 1);
            assert_eq!(f32_to_f16(-m), even | 0x8000);
        }
        assert_eq!(f32_to_f16(65519.0), 0x7bff);
        assert_eq!(f32_to_f16(65520.0), 0x7c00);
        assert_eq!(f32_to_f16(1e-10), 0);
        assert_eq!(f32_to_f16(f32::INFINITY), 0x7c00);
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f32_to_f16(0.3), 0x34cd);
        assert_eq!(f16_to_f32(0x34cd) as f64, 0.300048828125);
    }

    #[test]
    fn slot_indices_are_z_fastest() {
        assert_eq!(leaf_slot([1, 2, 3]), 64 + 16 + 3);
        assert_eq!(leaf_slot([-1, -1, -1]), 511);
        assert_eq!(node4_slot([8, 16, 24]), (1 << 8) | (2 << 4) | 3);
        assert_eq!(node5_slot([128, 0, -128]), (1 << 10) | 31);
        assert_eq!(slot_offset(node5_slot([128, 0, -128]), 5, 7), [128, 0, 31 * 128]);
        assert_eq!(leaf_origin([-1, 7, 8]), [-8, 0, 8]);
        assert_eq!(node5_origin([-1, 4095, i32::MAX]), [-4096, 0, i32::MAX - 4095]);
    }

    #[test]
    fn leaf_fill_follows_openvdb_scan_lines() {
        let mut g = Grid::new("s", GridClass::LevelSet, 1.0, 3.0f32);
        // Active voxels: (0,0,5) inside, (0,1,2) outside, (1,0,0) inside.
        g.set([0, 0, 5], -1.0);
        g.set([0, 1, 2], 1.0);
        g.set([1, 0, 0], -0.5);
        let leaf = &g.leaves[&[0, 0, 0]];
        let mut out = [0.0; LEAF_SLOTS];
        fill_leaf(leaf, -3.0, 3.0, &mut out);
        // Before the first active voxel: its sign (inside).
        assert_eq!(out[leaf_slot([0, 0, 0])], -3.0);
        assert_eq!(out[leaf_slot([0, 0, 7])], -3.0);
        // Row (0,1,*) starts from the x row's carried sign (inside) until
        // (0,1,2) switches to outside.
        assert_eq!(out[leaf_slot([0, 1, 1])], -3.0);
        assert_eq!(out[leaf_slot([0, 1, 3])], 3.0);
        // Row (0,2,*) starts from the sign at (0,1,0), which is inside:
        // not the last active voxel in linear order (outside).
        assert_eq!(out[leaf_slot([0, 2, 0])], -3.0);
        // x = 1 starts inside again at its active (1,0,0).
        assert_eq!(out[leaf_slot([1, 5, 5])], -3.0);
        assert_eq!(out[leaf_slot([0, 0, 5])], -1.0);
        // A leaf of outside voxels only.
        let mut g = Grid::new("s", GridClass::LevelSet, 1.0, 3.0f32);
        g.set([9, 9, 9], 0.5);
        fill_leaf(&g.leaves[&[8, 8, 8]], -3.0, 3.0, &mut out);
        assert!(out.iter().enumerate().all(|(s, &v)| v == if s == leaf_slot([9, 9, 9]) { 0.5 } else { 3.0 }));
    }

    #[test]
    fn internal_fill_carries_child_signs() {
        // Node of side 2 (8 slots) for readability: child at slot 1 ends
        // inside, child at slot 5 ends outside.
        let (neg, first, last) = fill_internal(1, &[(1, true, true), (5, false, false)]);
        let inside: Vec<bool> = (0..8).map(|s| bit(&neg, s)).collect();
        // Slot 0 takes the first child's first value; the y row (1, 1, *)
        // after the outside child at slot 5 restarts from the sign carried
        // at the x row's start (inside), as OpenVDB's scan does.
        assert_eq!(inside, [true, false, true, true, true, false, true, true]);
        assert!(first && last);
        let (neg, first, last) = fill_internal(4, &[(4095, false, true)]);
        assert!(!first && last && (0..4095).all(|s| !bit(&neg, s)));
    }

    #[test]
    fn value_arrays_with_active_mask_codes_decode() {
        // Hand-built arrays of 512 slots, active mask = first two slots.
        let mut mask = [0u64; 8];
        mask[0] = 0b11;
        let mut sel = [0u64; 8];
        sel[1] = 1; // slot 64 selected
        let bg = 2.0f32;
        for (zip, half) in [(false, false), (true, false), (false, true), (true, true)] {
            for code in 0..=6u8 {
                let mut b = vec![code];
                if matches!(code, 2 | 4 | 5) {
                    b.extend_from_slice(&7.0f32.to_le_bytes());
                }
                if code == 5 {
                    b.extend_from_slice(&9.0f32.to_le_bytes());
                }
                if matches!(code, 3..=5) {
                    sel.iter().for_each(|w| b.extend_from_slice(&w.to_le_bytes()));
                }
                let n = if code == 6 { 512 } else { 2 };
                let mut raw = Vec::new();
                (0..n).for_each(|i| put_value(if i < 2 { [0.5f32, -0.25][i] } else { 5.0 }, half, &mut raw));
                if zip {
                    let mut e = ZlibEncoder::new(Vec::new(), Compression::default());
                    e.write_all(&raw).unwrap();
                    let z = e.finish().unwrap();
                    b.extend_from_slice(&(z.len() as i64).to_le_bytes());
                    b.extend_from_slice(&z);
                } else {
                    b.extend_from_slice(&raw);
                }
                b.push(0xEE); // a sentinel after the array
                let flags = FLAG_ACTIVE_MASK | if zip { FLAG_ZIP } else { 0 };
                let mut r = ArrayReader {
                    grid: "t",
                    flags,
                    half,
                    background: bg,
                    inflate: Decompress::new(true),
                    inflated: Vec::new(),
                };
                let mut c = Reader { b: &b, pos: 0 };
                let mut out = Vec::new();
                r.read(&mut c, 512, &mask, Some(&mut out)).unwrap();
                assert_eq!(c.u8().unwrap(), 0xEE, "code {code} zip {zip} half {half}");
                assert_eq!(&out[..2], &[0.5, -0.25]);
                let (at64, at65) = (out[64], out[65]);
                let expect = match code {
                    0 => (2.0, 2.0),
                    1 => (-2.0, -2.0),
                    2 => (7.0, 7.0),
                    3 => (2.0, -2.0),
                    4 => (2.0, 7.0),
                    5 => (9.0, 7.0),
                    _ => (5.0, 5.0),
                };
                assert_eq!((at64, at65), expect, "code {code}");
            }
        }
        // Half + ACTIVE_MASK + zip with no active value: nothing at all.
        let mut r = ArrayReader {
            grid: "t",
            flags: FLAG_ACTIVE_MASK | FLAG_ZIP,
            half: true,
            background: bg,
            inflate: Decompress::new(true),
            inflated: Vec::new(),
        };
        let b = [0u8, 0xEE];
        let mut c = Reader { b: &b, pos: 0 };
        let mut out = Vec::new();
        r.read(&mut c, 512, &[0; 8], Some(&mut out)).unwrap();
        assert_eq!(c.u8().unwrap(), 0xEE);
        assert!(out.iter().all(|&v| v == 2.0));
    }

    /// A sphere level set: the file's inactive leaf values are exactly ±bg,
    /// −bg inside (read back through the raw parse, which keeps them), and
    /// the node4 tiles of the interior are inside.
    #[test]
    fn level_set_inactive_values_are_signed_background() {
        for half in [false, true] {
            let (r, bg) = (20.0f32, 0.3f32);
            let dx = 0.1f32;
            let mut g = Grid::new("surface", GridClass::LevelSet, dx as f64, bg);
            for i in -24..24 {
                for j in -24..24 {
                    for k in -24..24 {
                        let d = ((i * i + j * j + k * k) as f32).sqrt() - r;
                        if d.abs() < 3.0 {
                            g.set([i, j, k], d * dx);
                        }
                    }
                }
            }
            let bytes = bytes_of(&[g.clone().into()], WriteOptions { zip: true, half });
            let back = parse(&bytes, true).unwrap();
            let AnyGrid::Float(b) = &back[0] else { panic!() };
            let bg_file = b.background();
            assert_eq!(bg_file as f64, if half { 0.300048828125 } else { 0.3f32 as f64 });
            for (o, leaf) in b.leaves() {
                for s in 0..LEAF_SLOTS {
                    let off = slot_offset(s, 3, 0);
                    let p = [o[0] + off[0], o[1] + off[1], o[2] + off[2]];
                    if leaf.is_active(s) {
                        continue;
                    }
                    let d = ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) as f32).sqrt() - r;
                    let want = if d < 0.0 { -bg_file } else { bg_file };
                    assert_eq!(leaf.values()[s], want, "{p:?}");
                }
            }
            let layout = Layout::new(&g);
            let fill = SignFill::new(&layout, -bg, bg);
            for (p, inside) in [([0, 0, 0], true), ([-8, -8, -8], true), ([64, 64, 64], false), ([-72, 0, 0], false)] {
                let i4 = layout.node4s.iter().position(|n| n.origin == node4_origin(p)).unwrap();
                assert_eq!(bit(&fill.node4_neg[i4], node4_slot(p)), inside, "{p:?}");
            }
            // Normal read: same active voxels as written.
            let AnyGrid::Float(n) = &read(&bytes).unwrap()[0] else { panic!() };
            assert_eq!(n.active_voxels(), g.active_voxels());
            assert_eq!(n.bbox(), g.bbox());
        }
    }

    #[test]
    fn root_tiles_fill_gaps_between_inside_node5s() {
        // Three inside-ending/starting node5s along z with gaps: the filled
        // root tiles are the 4096-voxel steps between them.
        let mut g = Grid::new("ls", GridClass::LevelSet, 1.0, 3.0f32);
        for z in [0, 3 * 4096, 4 * 4096] {
            g.set([0, 0, z], -1.0);
        }
        let layout = Layout::new(&g);
        let fill = SignFill::new(&layout, -3.0, 3.0);
        let mut tiles = Vec::new();
        assert_eq!(fill.root_tiles(&layout, |o| tiles.push(o)), 2);
        assert_eq!(tiles, [[0, 0, 4096], [0, 0, 8192]]);
        let bytes = bytes_of(&[g.clone().into()], WriteOptions::default());
        assert_eq!(read(&bytes).unwrap(), vec![AnyGrid::Float(g)]);
    }

    #[test]
    fn invalid_grids_are_refused_before_writing() {
        let fog = |bg: f32| Grid::new("d", GridClass::FogVolume, 0.1, bg);
        let cases: Vec<(AnyGrid, bool)> = vec![
            (fog(1.0).into(), false),
            (Grid::new("s", GridClass::LevelSet, 0.1, 0.0f32).into(), false),
            (Grid::new("s", GridClass::LevelSet, 0.1, [0.3f32; 3]).into(), false),
            (Grid::new("d", GridClass::FogVolume, 0.0, 0.0f32).into(), false),
            (Grid::new("d", GridClass::FogVolume, f64::NAN, 0.0f32).into(), false),
            (Grid::new("", GridClass::FogVolume, 0.1, 0.0f32).into(), false),
            (Grid::new("d\u{e9}", GridClass::FogVolume, 0.1, 0.0f32).into(), false),
            (fog(0.0).with_translation([f64::INFINITY, 0.0, 0.0]).into(), false),
            // Not representable in half.
            (Grid::new("v", GridClass::Unknown, 0.1, [1e6f32, 0.0, 0.0]).into(), true),
            (Grid::new("s", GridClass::LevelSet, 0.1, 1e-9f32).into(), true),
        ];
        for (i, (g, half)) in cases.into_iter().enumerate() {
            let mut c = Cursor::new(Vec::new());
            let e = write(&mut c, &[g], &WriteOptions { zip: true, half }).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "case {i}: {e}");
            assert!(c.into_inner().is_empty());
        }
        let two = [fog(0.0).into(), Grid::new("d", GridClass::Unknown, 0.1, [0.0f32; 3]).into()];
        assert!(write(&mut Cursor::new(Vec::new()), &two, &WriteOptions::default()).is_err());
    }

    #[test]
    fn offsets_are_relative_to_the_start_position() {
        let mut g = Grid::new("d", GridClass::FogVolume, 0.1, 0.0f32);
        g.set([1, 2, 3], 0.5);
        let grids = [AnyGrid::Float(g)];
        let plain = bytes_of(&grids, WriteOptions::default());
        let mut c = Cursor::new(b"prefix".to_vec());
        c.seek(SeekFrom::End(0)).unwrap();
        write(&mut c, &grids, &WriteOptions::default()).unwrap();
        assert_eq!(&c.into_inner()[6..], &plain[..]);
        assert_eq!(read(&plain).unwrap(), grids);
    }
}
