//! The file layout, written: header, file metadata, and per grid the
//! descriptor, body (flags, metadata, transform, topology) and leaf
//! buffers, streamed node by node with the offsets patched at the end.

use std::io::{self, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::Path;

use rayon::prelude::*;

use crate::compression::ValueArrays;
use crate::fill::{fill_leaf, SignFill};
use crate::metadata::{uuid, write_metadata, Meta};
use crate::tree::{bit, node4_origin, node4_slot, node5_origin, node5_slot, set_bit, AnyGrid, Grid, GridClass, Leaf};
use crate::value::{all_finite, neg, to_half_precision, Value};
use crate::{FILE_VERSION, FLAG_ZIP, LEAF_SLOTS, LIBRARY_VERSION, MAGIC, NODE4_SLOTS, NODE5_SLOTS};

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

pub(crate) fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// The `creator` file metadata [`write()`] and [`write_file`] put in a file.
pub const CREATOR: &str = concat!("froth-vdb ", env!("CARGO_PKG_VERSION"));

/// Write `grids` as one `.vdb` file to `w`, from its current position on
/// (offsets in the file are relative to that position, so the bytes are
/// the same wherever they go). Grid names must be unique, non-empty ASCII.
/// Invalid grids (see [`Grid::new`], [`GridClass`]) give `InvalidInput`
/// before anything is written. The `creator` metadata is [`CREATOR`].
pub fn write<W: Write + Seek>(w: &mut W, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_with(w, grids, opts, CREATOR, &[])
}

/// [`write()`], with the `creator` file metadata given and extra file-level
/// string metadata beside it (for example a settings hash that tells
/// whether a frame is up to date; see [`read_file_metadata`](crate::read_file_metadata)). Keys must be
/// unique printable ASCII other than `creator`.
pub fn write_with<W: Write + Seek>(
    w: &mut W,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    creator: &str,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    check(grids, opts, creator, file_meta)?;
    let base = w.stream_position()?;
    let mut out = Out { w, pos: 0 };
    out.i64(MAGIC)?;
    out.u32(FILE_VERSION)?;
    out.u32(LIBRARY_VERSION.0)?;
    out.u32(LIBRARY_VERSION.1)?;
    out.u8(1)?; // has grid offsets
    out.bytes(uuid(grids, opts, file_meta).as_bytes())?;
    let mut meta = vec![(CREATOR_KEY, Meta::Str(creator.to_string()))];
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

/// Write `grids` to a new file at `path`, through a buffer (not atomic: for
/// frame sequences, write to a temporary name with [`write_with`] and
/// rename it into place).
pub fn write_file(path: &Path, grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
    write_file_with(path, grids, opts, CREATOR, &[])
}

/// [`write_file`] with the creator and extra file-level string metadata, as
/// [`write_with`]. Invalid input gives `InvalidInput` before the file is
/// created.
pub fn write_file_with(
    path: &Path,
    grids: &[AnyGrid],
    opts: &WriteOptions,
    creator: &str,
    file_meta: &[(&str, &str)],
) -> io::Result<()> {
    check(grids, opts, creator, file_meta)?;
    let mut w = io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    write_with(&mut w, grids, opts, creator, file_meta)?;
    w.flush()
}

/// The checks [`write_with`] makes before writing anything: `Ok` when the
/// grids, options and metadata can be written.
pub fn check(grids: &[AnyGrid], opts: &WriteOptions, creator: &str, file_meta: &[(&str, &str)]) -> io::Result<()> {
    check_grids(grids, opts)?;
    if creator.len() > u32::MAX as usize {
        return Err(invalid("the creator is too long".into()));
    }
    check_file_meta(file_meta)
}

pub(crate) const CREATOR_KEY: &str = "creator";

pub(crate) fn check_file_meta(file_meta: &[(&str, &str)]) -> io::Result<()> {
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

pub(crate) fn check_grids(grids: &[AnyGrid], opts: &WriteOptions) -> io::Result<()> {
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

pub(crate) fn check_grid<T: Value>(g: &Grid<T>, opts: &WriteOptions) -> io::Result<()> {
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
pub(crate) fn effective_background<T: Value>(g: &Grid<T>, opts: &WriteOptions) -> T {
    if g.class == GridClass::FogVolume {
        T::ZERO
    } else if opts.half {
        to_half_precision(g.background)
    } else {
        g.background
    }
}

/// A counting writer: `pos` is the offset from the start of the file.
pub(crate) struct Out<'a, W: Write> {
    pub(crate) w: &'a mut W,
    pub(crate) pos: u64,
}

impl<W: Write> Out<'_, W> {
    pub(crate) fn bytes(&mut self, b: &[u8]) -> io::Result<()> {
        self.w.write_all(b)?;
        self.pos += b.len() as u64;
        Ok(())
    }
    pub(crate) fn u8(&mut self, v: u8) -> io::Result<()> {
        self.bytes(&[v])
    }
    pub(crate) fn u32(&mut self, v: u32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub(crate) fn i32(&mut self, v: i32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub(crate) fn i64(&mut self, v: i64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub(crate) fn f64(&mut self, v: f64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub(crate) fn vec3i(&mut self, v: [i32; 3]) -> io::Result<()> {
        v.iter().try_for_each(|&c| self.i32(c))
    }
    pub(crate) fn vec3d(&mut self, v: [f64; 3]) -> io::Result<()> {
        v.iter().try_for_each(|&c| self.f64(c))
    }
    pub(crate) fn string(&mut self, s: &str) -> io::Result<()> {
        self.u32(s.len() as u32)?;
        self.bytes(s.as_bytes())
    }
    pub(crate) fn words(&mut self, words: &[u64]) -> io::Result<()> {
        words.iter().try_for_each(|w| self.bytes(&w.to_le_bytes()))
    }
    /// A full-precision value (root background and root tiles are never half).
    pub(crate) fn value<T: Value>(&mut self, v: T) -> io::Result<()> {
        v.comps().iter().try_for_each(|c| self.bytes(&c.to_le_bytes()))
    }
}

/// Leaves encoded in parallel before they are written in order.
pub(crate) const LEAF_CHUNK: usize = 1024;
/// Leaves one encoder compresses in a row.
pub(crate) const LEAF_RUN: usize = 128;

pub(crate) struct Node4Info {
    pub(crate) origin: [i32; 3],
    pub(crate) leaves: Range<usize>,
}
pub(crate) struct Node5Info {
    pub(crate) origin: [i32; 3],
    pub(crate) node4s: Range<usize>,
}

/// The tree in file order: node5s sorted by (x, y, z) as signed integers
/// (OpenVDB reads the buffers in its std::map order and silently loads
/// wrong values otherwise), their node4s and leaves in ascending slot order.
/// Within one node5 (node4), slot order is the (x, y, z) order of the
/// children's origins, so one lexicographic sort gives the whole order.
pub(crate) struct Layout<'g, T: Value> {
    pub(crate) leaves: Vec<([i32; 3], &'g Leaf<T>)>,
    pub(crate) node4s: Vec<Node4Info>,
    pub(crate) node5s: Vec<Node5Info>,
}

impl<'g, T: Value> Layout<'g, T> {
    pub(crate) fn new(g: &'g Grid<T>) -> Self {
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

/// Estimate of the tree's size in memory, as OpenVDB's `file_mem_bytes`
/// (informational: readers only display it).
pub(crate) fn mem_bytes_estimate<T: Value>(layout: &Layout<T>) -> i64 {
    let size = 4 * T::COMPONENTS as i64;
    let slot = size.max(8);
    let leaf = 512 * size + 64 + 16;
    let node4 = 4096 * slot + 2 * 512 + 16;
    let node5 = 32768 * slot + 2 * 4096 + 16;
    64 + layout.leaves.len() as i64 * leaf
        + layout.node4s.len() as i64 * node4
        + layout.node5s.len() as i64 * (node5 + 48)
}

/// One grid: its descriptor, body (flags, metadata, transform, topology)
/// and leaf buffers, then the descriptor's three offsets patched in.
pub(crate) fn write_grid<T: Value, W: Write + Seek>(
    out: &mut Out<W>,
    base: u64,
    g: &Grid<T>,
    opts: &WriteOptions,
    arrays: &mut ValueArrays,
) -> io::Result<()> {
    let layout = Layout::new(g);
    let bg = effective_background(g, opts);
    let fill = (g.class == GridClass::LevelSet).then(|| SignFill::new(&layout, neg(bg), bg));
    let tile_count = fill.as_ref().map_or(0, |f| f.root_tiles(&layout, |_| {}));
    let tile_count = u32::try_from(tile_count)
        .map_err(|_| invalid(format!("grid `{}`: {tile_count} interior root tiles", g.name)))?;

    let offsets_at = write_descriptor(out, g, opts)?;
    let grid_pos = out.pos;
    out.u32(if opts.zip { FLAG_ZIP } else { 0 })?;
    write_grid_metadata(out, g, opts, &layout)?;
    write_transform(out, g)?;
    write_topology(out, &layout, fill.as_ref(), bg, tile_count, arrays)?;
    let block_pos = out.pos;
    write_leaf_buffers(out, &layout, g.class, bg, opts)?;
    let end_pos = out.pos;

    out.w.seek(SeekFrom::Start(base + offsets_at))?;
    for p in [grid_pos, block_pos, end_pos] {
        out.w.write_all(&(p as i64).to_le_bytes())?;
    }
    out.w.seek(SeekFrom::Start(base + end_pos))?;
    Ok(())
}

/// The grid descriptor: name, tree type, instance parent (none) and three
/// zero offsets; returns where the offsets are, for patching.
fn write_descriptor<T: Value, W: Write>(out: &mut Out<W>, g: &Grid<T>, opts: &WriteOptions) -> io::Result<u64> {
    let half_suffix = if opts.half { "_HalfFloat" } else { "" };
    out.string(&g.name)?;
    out.string(&format!("{}{half_suffix}", T::TREE_TYPE))?;
    out.string("")?; // instance parent
    let offsets_at = out.pos;
    out.bytes(&[0; 24])?;
    Ok(offsets_at)
}

/// The grid metadata OpenVDB writes: class, name, bounding box, voxel
/// count, memory estimate, storage; and the vector type of a vector grid.
fn write_grid_metadata<T: Value, W: Write>(
    out: &mut Out<W>,
    g: &Grid<T>,
    opts: &WriteOptions,
    layout: &Layout<T>,
) -> io::Result<()> {
    let (lo, hi) = g.bbox().unwrap_or(([i32::MAX; 3], [i32::MIN; 3])); // OpenVDB's empty bbox
    let mut meta = vec![
        ("class", Meta::Str(g.class.vdb_name().into())),
        ("name", Meta::Str(g.name.clone())),
        ("file_bbox_min", Meta::Vec3i(lo)),
        ("file_bbox_max", Meta::Vec3i(hi)),
        ("file_voxel_count", Meta::I64(g.active_voxels() as i64)),
        ("file_mem_bytes", Meta::I64(mem_bytes_estimate(layout))),
        ("is_saved_as_half_float", Meta::Bool(opts.half)),
        ("file_compression", Meta::Str(if opts.zip { "zip" } else { "none" }.into())),
    ];
    if T::COMPONENTS == 3 {
        // What OpenVDB writes for a vector grid whose vector type is set.
        meta.push(("vector_type", Meta::Str("invariant".into())));
    }
    write_metadata(out, meta)
}

/// The transform: index to world = voxel_size * ijk (+ translation). The
/// derived fields are stored, not recomputed by readers; computed as
/// OpenVDB's ScaleMap computes them.
fn write_transform<T: Value, W: Write>(out: &mut Out<W>, g: &Grid<T>) -> io::Result<()> {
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
    Ok(())
}

/// The topology: background, the root's interior tiles (a level set's) and
/// node5 children, each with its masks and tile values, then its node4s
/// with theirs and their leaves' active masks, depth first.
fn write_topology<T: Value, W: Write>(
    out: &mut Out<W>,
    layout: &Layout<T>,
    fill: Option<&SignFill>,
    bg: T,
    tile_count: u32,
    arrays: &mut ValueArrays,
) -> io::Result<()> {
    let (inside, outside) = (neg(bg), bg);
    out.i32(1)?; // buffer count
    out.value(bg)?;
    out.u32(tile_count)?;
    out.u32(layout.node5s.len() as u32)?;
    if let Some(fill) = fill {
        let mut res = Ok(());
        fill.root_tiles(layout, |o| {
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
        let neg5 = fill.map(|f| &f.node5_neg[i5]);
        arrays.write(out, (0..NODE5_SLOTS).map(|s| if bit(&child_mask5, s) { T::ZERO } else { tile(neg5, s) }))?;
        for i4 in n5.node4s.clone() {
            let n4 = &layout.node4s[i4];
            child_mask4.fill(0);
            for (o, _) in &layout.leaves[n4.leaves.clone()] {
                set_bit(&mut child_mask4, node4_slot(*o));
            }
            out.words(&child_mask4)?;
            out.bytes(&[0; NODE4_SLOTS / 8])?;
            let neg4 = fill.map(|f| &f.node4_neg[i4]);
            arrays.write(out, (0..NODE4_SLOTS).map(|s| if bit(&child_mask4, s) { T::ZERO } else { tile(neg4, s) }))?;
            for (_, leaf) in &layout.leaves[n4.leaves.clone()] {
                out.words(&leaf.mask)?;
            }
        }
    }
    Ok(())
}

/// The leaf buffers, in topology order: encoded (and compressed) in
/// parallel a chunk of leaves at a time, written in order, so memory
/// stays one chunk's buffers above the grid's own.
fn write_leaf_buffers<T: Value, W: Write>(
    out: &mut Out<W>,
    layout: &Layout<T>,
    class: GridClass,
    bg: T,
    opts: &WriteOptions,
) -> io::Result<()> {
    let (inside, outside) = (neg(bg), bg);
    let encode = |arrays: &mut ValueArrays, leaf: &Leaf<T>| -> io::Result<Vec<u8>> {
        let mut buf = Vec::new();
        let mut o = Out { w: &mut buf, pos: 0 };
        o.words(&leaf.mask)?;
        let mut values = [outside; LEAF_SLOTS];
        if class == GridClass::LevelSet {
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
    Ok(())
}
