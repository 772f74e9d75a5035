//! The liquid as the bubbles see it: particle quantities spread onto a
//! sparse lattice by cloud-in-cell (trilinear) weights, read back by the
//! same weights.
//!
//! Each particle shares itself among the 8 lattice nodes around it with
//! trilinear weights `phi_jn` that sum to 1, so a node's presence `sum_j
//! phi_jn dx^3 / c^3` is exactly 1 inside a particle lattice of spacing `dx`
//! (for a node spacing `c` that is a multiple of it) and falls to 1/2 at a
//! flat free surface, like the SPH colour field; its other channels are
//! volume-weighted sums (velocity, rest density, viscosity, dissolved gas).
//! A bubble reads 8 nodes instead of searching the particles, and the same
//! weights carry gas both ways (growth), so every transfer is a partition of
//! what is there and the gas total is kept to round-off.
//!
//! Written by hand rather than with a grid crate: what is needed is a sparse
//! lattice over an unbounded scene whose sums are the same whatever the
//! thread count, and the surface stage's block layout (8^3 nodes keyed by
//! block, `geometry::blocks`) does that already. Each node is owned by one
//! block and summed from the particles in a fixed order.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::geometry::blocks::{local, split, Key, KeyMap, B, BV};

/// Channels per node: presence, volume-weighted velocity (3), rest density
/// and viscosity, and the dissolved gas (m^3 of free gas).
pub const CHANNELS: usize = 7;
pub const PRESENCE: usize = 0;
pub const VELOCITY: usize = 1;
pub const DENSITY: usize = 4;
pub const VISCOSITY: usize = 5;
pub const GAS: usize = 6;

/// A node's index in the lattice's flat arrays, `u32::MAX` if absent.
pub const NONE: u32 = u32::MAX;

/// The 8 nodes around a point and their trilinear weights.
pub type Corners = [(u32, f64); 8];

/// The liquid lattice: blocks of `B^3` nodes of spacing `cube`.
pub struct Lattice {
    pub cube: f64,
    index: KeyMap,
    /// Per node, `CHANNELS` values (block-major, then node).
    pub values: Vec<f64>,
}

/// Lower corner node of the cell holding `p`, and `p`'s place in it.
#[inline]
fn cell(p: &Vector3<f64>, inv: f64) -> ([i32; 3], [f64; 3]) {
    let q = [p.x * inv, p.y * inv, p.z * inv];
    let base = q.map(|v| v.floor() as i32);
    (base, [0, 1, 2].map(|a| q[a] - base[a] as f64))
}

#[inline]
fn weight(o: [i32; 3], t: &[f64; 3]) -> f64 {
    (0..3).map(|a| if o[a] == 1 { t[a] } else { 1.0 - t[a] }).product()
}

const OFFSETS: [[i32; 3]; 8] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]];

/// The particles binned by the block of their lower corner node; those on
/// a block's last layer of cells (`border`) also reach the next block.
struct Binned {
    /// Per particle, its cell's lower corner node and its place in the cell.
    cells: Vec<([i32; 3], [f64; 3])>,
    /// (block, particle), sorted.
    kv: Vec<(Key, u32)>,
    /// The border particles, in `kv`'s order.
    edge: Vec<u32>,
    /// Per bin: its key, its particles in `kv`, its border ones in `edge`.
    bins: Vec<(Key, [usize; 2], [usize; 2])>,
    bin_of: KeyMap,
}

impl Binned {
    fn new(x: &[Vector3<f64>], inv: f64) -> Binned {
        let cells: Vec<([i32; 3], [f64; 3])> = x.par_iter().map(|p| cell(p, inv)).collect();
        let mut kv: Vec<(Key, u32)> =
            cells.par_iter().enumerate().map(|(j, c)| (c.0.map(|v| v.div_euclid(B)), j as u32)).collect();
        kv.par_sort_unstable();
        let border = |j: u32| cells[j as usize].0.iter().any(|&v| v.rem_euclid(B) == B - 1);
        let edge: Vec<u32> = kv.iter().map(|e| e.1).filter(|&j| border(j)).collect();
        let mut bins: Vec<(Key, [usize; 2], [usize; 2])> = Vec::new();
        let mut e = 0;
        for (n, &(k, j)) in kv.iter().enumerate() {
            match bins.last_mut() {
                Some(b) if b.0 == k => b.1[1] = n + 1,
                _ => bins.push((k, [n, n + 1], [e, e])),
            }
            if border(j) {
                e += 1;
                bins.last_mut().expect("just pushed").2[1] = e;
            }
        }
        let bin_of: KeyMap = bins.iter().enumerate().map(|(n, b)| (b.0, n as u32)).collect();
        Binned { cells, kv, edge, bins, bin_of }
    }

    /// The blocks the bins' particles reach, sorted: each bin's own, and
    /// the next along the axes where a border particle sits on the last
    /// layer.
    fn blocks(&self) -> Vec<Key> {
        let axes = |j: u32| {
            let b = self.cells[j as usize].0;
            (0..3).fold(0u8, |m, a| m | (((b[a].rem_euclid(B) == B - 1) as u8) << a))
        };
        let mut blocks: Vec<Key> = self
            .bins
            .iter()
            .flat_map(|b| {
                let mut reach = 1u8 << 0; // offset [0, 0, 0]
                for &j in &self.edge[b.2[0]..b.2[1]] {
                    let m = axes(j);
                    for (k, o) in OFFSETS.iter().enumerate() {
                        let need = (o[0] as u8) | ((o[1] as u8) << 1) | ((o[2] as u8) << 2);
                        if need & m == need {
                            reach |= 1 << k;
                        }
                    }
                }
                let key = b.0;
                OFFSETS
                    .iter()
                    .enumerate()
                    .filter(move |(k, _)| reach & (1 << k) != 0)
                    .map(move |(_, o)| [key[0] + o[0], key[1] + o[1], key[2] + o[2]])
            })
            .collect();
        blocks.sort_unstable();
        blocks.dedup();
        blocks
    }

    /// Add into `acc` (block `b`'s `BV * CHANNELS` values) the share of
    /// every particle that reaches it, bin by bin in a fixed order.
    fn spread(&self, b: &Key, vals: &[[f64; CHANNELS]], acc: &mut [f64]) {
        let o = [b[0] * B, b[1] * B, b[2] * B];
        let mut add = |j: u32| {
            let (base, t) = &self.cells[j as usize];
            for c in &OFFSETS {
                let l = [0, 1, 2].map(|a| base[a] + c[a] - o[a]);
                if l.iter().all(|&v| (0..B).contains(&v)) {
                    let w = weight(*c, t);
                    let at = local(l[0], l[1], l[2]) * CHANNELS;
                    for (a, v) in acc[at..at + CHANNELS].iter_mut().zip(&vals[j as usize]) {
                        *a += w * v;
                    }
                }
            }
        };
        for off in OFFSETS.iter().rev() {
            let from = [b[0] - off[0], b[1] - off[1], b[2] - off[2]];
            let Some(&n) = self.bin_of.get(&from) else { continue };
            let (_, all, rim) = self.bins[n as usize];
            if *off == [0, 0, 0] {
                self.kv[all[0]..all[1]].iter().for_each(|e| add(e.1));
            } else {
                self.edge[rim[0]..rim[1]].iter().for_each(|&j| add(j));
            }
        }
    }
}

impl Lattice {
    /// Spread `vals[j]` (already multiplied by what each particle carries)
    /// from the particles at `x` onto nodes of spacing `cube`.
    pub fn build(cube: f64, x: &[Vector3<f64>], vals: &[[f64; CHANNELS]]) -> Lattice {
        Self::build_in(cube, x, vals, Vec::new())
    }

    /// [`Lattice::build`] into the storage of an earlier lattice's `values`
    /// (every step builds one: reusing it saves mapping and zeroing fresh
    /// pages each time).
    pub fn build_in(cube: f64, x: &[Vector3<f64>], vals: &[[f64; CHANNELS]], mut values: Vec<f64>) -> Lattice {
        let binned = Binned::new(x, 1.0 / cube);
        let blocks = binned.blocks();
        let index: KeyMap = blocks.iter().enumerate().map(|(n, k)| (*k, n as u32)).collect();
        values.clear();
        values.resize(blocks.len() * BV * CHANNELS, 0.0);
        values.par_chunks_mut(BV * CHANNELS).zip(blocks.par_iter()).for_each(|(acc, b)| binned.spread(b, vals, acc));
        Lattice { cube, index, values }
    }

    /// Number of nodes (present or not, over the active blocks).
    pub fn nodes(&self) -> usize {
        self.values.len() / CHANNELS
    }

    /// The 8 nodes around `p` with their weights (`NONE` where no block is).
    #[inline]
    pub fn corners(&self, p: &Vector3<f64>) -> Corners {
        let (base, t) = cell(p, 1.0 / self.cube);
        let mut out = [(NONE, 0.0); 8];
        let (key, l0) = split(base);
        let inner = base.iter().all(|&v| v.rem_euclid(B) < B - 1);
        let first = if inner { self.index.get(&key).copied() } else { None };
        for (c, o) in out.iter_mut().zip(&OFFSETS) {
            let w = weight(*o, &t);
            let node = match first {
                Some(b) => Some(b as usize * BV + l0 + local(o[0], o[1], o[2])),
                None if inner => None,
                None => {
                    let (k, l) = split([base[0] + o[0], base[1] + o[1], base[2] + o[2]]);
                    self.index.get(&k).map(|&b| b as usize * BV + l)
                }
            };
            *c = (node.map_or(NONE, |n| n as u32), w);
        }
        out
    }

    /// Every channel at `p`, trilinearly.
    #[inline]
    pub fn sample(&self, corners: &Corners) -> [f64; CHANNELS] {
        let mut out = [0.0; CHANNELS];
        for &(n, w) in corners {
            if n != NONE && w != 0.0 {
                let v = &self.values[n as usize * CHANNELS..(n as usize + 1) * CHANNELS];
                for (o, v) in out.iter_mut().zip(v) {
                    *o += w * v;
                }
            }
        }
        out
    }

    /// A per-node scalar `field` at the point of `corners`, trilinearly.
    #[inline]
    pub fn read(field: &[f64], corners: &Corners) -> f64 {
        corners.iter().filter(|c| c.0 != NONE).map(|&(n, w)| w * field[n as usize]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice_block(n: i32, dx: f64, shift: f64) -> Vec<Vector3<f64>> {
        let mut x = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    x.push(Vector3::new(i as f64, j as f64, k as f64) * dx + Vector3::repeat(shift));
                }
            }
        }
        x
    }

    #[test]
    fn presence_is_one_inside_and_half_at_a_flat_surface() {
        let dx = 0.01;
        for shift in [0.0, 0.003, -0.0071] {
            let x = lattice_block(24, dx, shift);
            let vol = 1.0 / 8.0; // dx^3 / (2 dx)^3
            let vals: Vec<[f64; CHANNELS]> = x.iter().map(|_| [vol, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).collect();
            let lat = Lattice::build(2.0 * dx, &x, &vals);
            // Deep inside.
            let c = lat.corners(&Vector3::new(0.1213, 0.1107, 0.0951));
            assert!((lat.sample(&c)[PRESENCE] - 1.0).abs() < 1e-12, "shift {shift}");
            // Half a spacing beyond the top layer (the volume's end).
            let top = 23.0 * dx + shift + 0.5 * dx;
            let v = lat.sample(&lat.corners(&Vector3::new(0.1213, top, 0.0951)))[PRESENCE];
            // The profile is linear between nodes two spacings apart, so
            // where the layers fall among the nodes moves this by up to 1/16.
            assert!((v - 0.5).abs() <= 0.0625 + 1e-9, "shift {shift}: {v}");
            let far = lat.sample(&lat.corners(&Vector3::new(0.1213, top + 0.05, 0.0951)))[PRESENCE];
            assert_eq!(far, 0.0);
        }
    }

    #[test]
    fn weights_partition_each_particle_and_negative_coordinates_work() {
        // The nodes' sums total the particles' values, wherever they are.
        let x: Vec<Vector3<f64>> = (0..500)
            .map(|k| {
                let u = |p| crate::geometry::uniform(3, k, 0, p);
                Vector3::new(u(1) - 0.5, 40.0 + u(2), -7.0 - 0.3 * u(3))
            })
            .collect();
        let vals: Vec<[f64; CHANNELS]> = (0..x.len()).map(|j| [1.0, j as f64, 0.0, 0.0, 0.0, 0.0, 0.0]).collect();
        let lat = Lattice::build(0.037, &x, &vals);
        let total: f64 = lat.values.chunks(CHANNELS).map(|v| v[0]).sum();
        assert!((total - 500.0).abs() < 1e-9);
        let total1: f64 = lat.values.chunks(CHANNELS).map(|v| v[1]).sum();
        assert!((total1 - (0..500).sum::<usize>() as f64).abs() < 1e-6);
        // Each particle's corners are all present and their weights sum to 1.
        for p in &x {
            let c = lat.corners(p);
            assert!(c.iter().all(|c| c.0 != NONE));
            assert!((c.iter().map(|c| c.1).sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}
