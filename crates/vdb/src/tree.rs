//! The sparse tree: grids of 8³ leaves keyed by origin, the grid classes,
//! and the slot numbering of the standard 5-4-3 tree (z fastest).

use std::collections::BTreeMap;

use crate::value::Value;
use crate::LEAF_SLOTS;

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
    pub(crate) fn vdb_name(self) -> &'static str {
        match self {
            GridClass::FogVolume => "fog volume",
            GridClass::LevelSet => "level set",
            GridClass::Unknown => "unknown",
        }
    }
    pub(crate) fn from_vdb_name(s: &str) -> Option<Self> {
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
    pub(crate) values: [T; LEAF_SLOTS],
    pub(crate) mask: [u64; 8],
}

impl<T: Value> Leaf<T> {
    pub(crate) fn new(background: T) -> Box<Self> {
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
    pub(crate) fn active_count(&self) -> u64 {
        self.mask.iter().map(|w| w.count_ones() as u64).sum()
    }
}

/// A sparse grid of active voxels on a uniform lattice: voxel (i, j, k) is
/// centred at world position `translation + voxel_size * (i, j, k)` metres.
#[derive(Clone, PartialEq)]
pub struct Grid<T: Value> {
    pub(crate) name: String,
    pub(crate) class: GridClass,
    pub(crate) voxel_size: f64,
    pub(crate) translation: [f64; 3],
    pub(crate) background: T,
    /// Keyed by leaf origin (the coordinates with the low 3 bits cleared).
    pub(crate) leaves: BTreeMap<[i32; 3], Box<Leaf<T>>>,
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

pub(crate) fn leaf_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !7)
}
pub(crate) fn node4_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !127)
}
pub(crate) fn node5_origin(ijk: [i32; 3]) -> [i32; 3] {
    ijk.map(|c| c & !4095)
}
/// A voxel's slot in its leaf (z fastest).
pub fn leaf_slot(ijk: [i32; 3]) -> usize {
    ((ijk[0] & 7) as usize) << 6 | ((ijk[1] & 7) as usize) << 3 | (ijk[2] & 7) as usize
}
pub(crate) fn node4_slot(ijk: [i32; 3]) -> usize {
    (((ijk[0] & 127) >> 3) as usize) << 8 | (((ijk[1] & 127) >> 3) as usize) << 4 | ((ijk[2] & 127) >> 3) as usize
}
pub(crate) fn node5_slot(ijk: [i32; 3]) -> usize {
    (((ijk[0] & 4095) >> 7) as usize) << 10 | (((ijk[1] & 4095) >> 7) as usize) << 5 | ((ijk[2] & 4095) >> 7) as usize
}
/// Offset of `slot` from its node's origin, for a node of side 2^`log2`
/// slots each 2^`child_log2` voxels wide.
pub(crate) fn slot_offset(slot: usize, log2: u32, child_log2: u32) -> [i32; 3] {
    let m = (1usize << log2) - 1;
    [slot >> (2 * log2), (slot >> log2) & m, slot & m].map(|c| (c as i32) << child_log2)
}

pub(crate) fn set_bit(words: &mut [u64], n: usize) {
    words[n / 64] |= 1 << (n % 64);
}
pub(crate) fn bit(words: &[u64], n: usize) -> bool {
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
