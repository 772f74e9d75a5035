//! The scalar fields marching works on, sampled sparsely.
//!
//! For every material `m` (a polarity group or a fluid) the field is the SPH
//! colour field `f_m(x) = sum_j V w_jm W(|x - x_j|)`: particle volume `V =
//! dx^3`, the particle's share `w_jm` of the material (1 or 0 for a group, its
//! mass fraction for a fluid) and the cubic spline `W`. Their sum `L` is the
//! liquid presence, 1 in the bulk and 1/2 half a spacing beyond a flat layer
//! of particles (so the default threshold of 1/2 puts a flat surface where
//! the particles' volume ends).
//!
//! A grid vertex is air where `L < threshold`, else the material with the
//! largest field (the lowest index on a tie). Liu et al. §4.1 take the
//! interface where two groups' fields are equal; comparing the liquids with
//! each other and the total with the threshold (instead of every field with
//! the threshold) keeps an air gap from opening along an interface, where each
//! field is only about 1/2.
//!
//! The grid is an infinite lattice of cube size `c` anchored at the origin;
//! only blocks of `B^3` vertices (keyed as in `geometry::blocks`) within the
//! kernel's reach of a particle exist, so an unbounded scene costs what its
//! liquid covers. Each vertex is owned by one block and computed once, from
//! the particles in a fixed order, so values do not depend on the thread
//! count.

use rayon::prelude::*;

use crate::geometry::blocks::{local, vertex, Key, KeyMap, B, BV};
use crate::scene::KernelKind;
use crate::sph::kernel::Kernel;

/// A solid the liquid's surface reaches: its shape at rest and where it is.
pub type Wall = (crate::sph::boundary::Shape, nalgebra::Vector3<f64>);

/// Presence below which a vertex next to a wall is not lifted: outside the
/// solid, above a lone particle's own peak (1/pi), so spray on a glass
/// stays spray; inside it, lower, as the liquid's presence there is its
/// kernel's tail from the particles at the wall.
const WALL_MIN_OUTSIDE: f32 = 0.35;
const WALL_MIN_INSIDE: f32 = 0.2;

/// What the field is made from.
pub struct FieldInput<'a> {
    /// Solids the liquid's surface reaches (see [`Grid::build`]); empty:
    /// the plain colour field.
    pub walls: &'a [Wall],
    pub x: &'a [[f64; 3]],
    /// `n * materials` shares, row per particle.
    pub share: &'a [f32],
    pub materials: usize,
    /// Particle volume `dx^3`.
    pub volume: f64,
}

/// Sampled fields over the active blocks.
pub struct Grid {
    pub cube: f64,
    pub threshold: f32,
    pub materials: usize,
    /// Active blocks, sorted.
    pub blocks: Vec<Key>,
    index: KeyMap,
    /// Per block `BV * materials` field values, vertex-major.
    pub f: Vec<Vec<f32>>,
    /// Per block `BV` liquid presence `L`.
    pub total: Vec<Vec<f32>>,
    /// Per block `BV` labels: 0 air, `1 + m` material `m`.
    pub label: Vec<Vec<u8>>,
}

/// Particles binned by block key (same lattice as the grid's blocks).
pub struct Bins {
    pub keys: Vec<Key>,
    pub start: Vec<u32>,
    pub idx: Vec<u32>,
    map: KeyMap,
}

impl Bins {
    pub fn new(x: &[[f64; 3]], side: f64) -> Bins {
        let mut kv: Vec<(Key, u32)> = x
            .par_iter()
            .enumerate()
            .map(|(i, p)| ([0, 1, 2].map(|a| (p[a] / side).floor() as i32), i as u32))
            .collect();
        kv.par_sort_unstable();
        let (mut keys, mut start, mut idx) = (Vec::new(), Vec::new(), Vec::with_capacity(kv.len()));
        for (k, i) in kv {
            if keys.last() != Some(&k) {
                keys.push(k);
                start.push(idx.len() as u32);
            }
            idx.push(i);
        }
        start.push(idx.len() as u32);
        let map = keys.iter().enumerate().map(|(n, k)| (*k, n as u32)).collect();
        Bins { keys, start, idx, map }
    }

    /// Particle indices of bin `k` (empty if none), in input order.
    pub fn get(&self, k: &Key) -> &[u32] {
        match self.map.get(k) {
            Some(&n) => &self.idx[self.start[n as usize] as usize..self.start[n as usize + 1] as usize],
            None => &[],
        }
    }
}

/// Every channel's field `sum_j V s_jc W(|x - x_j|)` at the vertices of
/// the blocks the particles' support touches (sorted), per block `BV *
/// channels` sums, vertex-major. The channels are `FieldInput::share`'s
/// columns: material shares for marching, or any per-particle quantity
/// (mass fractions, velocity components) for the volume stage.
pub fn sample(input: &FieldInput, cube: f64, radius: f64) -> (Vec<Key>, Vec<Vec<f64>>) {
    let side = cube * B as f64;
    let kernel = Kernel::new(KernelKind::Cubic, radius);
    let bins = Bins::new(input.x, side);
    let blocks = touched_blocks(input, &bins, cube, radius);
    let reach = (radius / side).ceil() as i32;
    let acc: Vec<Vec<f64>> =
        blocks.par_iter().map(|b| block_sums(input, &bins, &kernel, b, cube, radius, reach)).collect();
    (blocks, acc)
}

/// The blocks any particle's support touches, sorted and unique; gathered
/// per bin first so the list never holds a key per particle.
fn touched_blocks(input: &FieldInput, bins: &Bins, cube: f64, radius: f64) -> Vec<Key> {
    let mut blocks: Vec<Key> = (0..bins.keys.len())
        .into_par_iter()
        .flat_map_iter(|b| {
            let mut keys: Vec<Key> = Vec::new();
            let mut limit = 4096;
            for &pi in &bins.idx[bins.start[b] as usize..bins.start[b + 1] as usize] {
                let p = &input.x[pi as usize];
                let lo = [0, 1, 2].map(|a| ((p[a] - radius) / cube).ceil() as i32).map(|v| v.div_euclid(B));
                let hi = [0, 1, 2].map(|a| ((p[a] + radius) / cube).floor() as i32).map(|v| v.div_euclid(B));
                for k in lo[2]..=hi[2] {
                    for j in lo[1]..=hi[1] {
                        for i in lo[0]..=hi[0] {
                            keys.push([i, j, k]);
                        }
                    }
                }
                if keys.len() > limit {
                    keys.sort_unstable();
                    keys.dedup();
                    limit = limit.max(2 * keys.len());
                }
            }
            keys.sort_unstable();
            keys.dedup();
            keys
        })
        .collect();
    blocks.par_sort_unstable();
    blocks.dedup();
    blocks
}

/// Block `b`'s `BV * channels` sums, gathered from the particles of the
/// bins within `reach` bins of it, in the bins' fixed order.
fn block_sums(
    input: &FieldInput,
    bins: &Bins,
    kernel: &Kernel,
    b: &Key,
    cube: f64,
    radius: f64,
    reach: i32,
) -> Vec<f64> {
    let nm = input.materials;
    let r2 = radius * radius;
    let inv = 1.0 / cube;
    let mut acc = vec![0.0f64; BV * nm];
    let o = [b[0] * B, b[1] * B, b[2] * B];
    for dk in -reach..=reach {
        for dj in -reach..=reach {
            for di in -reach..=reach {
                for &pi in bins.get(&[b[0] + di, b[1] + dj, b[2] + dk]) {
                    let p = &input.x[pi as usize];
                    let sh = &input.share[pi as usize * nm..(pi as usize + 1) * nm];
                    let rng = |a: usize| {
                        let lo = (((p[a] - radius) * inv).ceil() as i32 - o[a]).max(0);
                        let hi = (((p[a] + radius) * inv).floor() as i32 - o[a]).min(B - 1);
                        (lo, hi)
                    };
                    let (ri, rj, rk) = (rng(0), rng(1), rng(2));
                    for k in rk.0..=rk.1 {
                        let dz = (o[2] + k) as f64 * cube - p[2];
                        for j in rj.0..=rj.1 {
                            let dy = (o[1] + j) as f64 * cube - p[1];
                            let dyz = dy * dy + dz * dz;
                            if dyz >= r2 {
                                continue;
                            }
                            for i in ri.0..=ri.1 {
                                let dx = (o[0] + i) as f64 * cube - p[0];
                                let d2 = dx * dx + dyz;
                                if d2 >= r2 {
                                    continue;
                                }
                                let w = kernel.w2(d2) * input.volume;
                                let base = local(i, j, k) * nm;
                                for m in 0..nm {
                                    acc[base + m] += w * sh[m] as f64;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    acc
}

impl Grid {
    /// Sample every material's field with a cubic spline of support `radius`.
    ///
    /// With walls, a vertex within `w = radius / 2` of a solid's surface,
    /// either side of it, where there is liquid (presence at least
    /// `WALL_MIN_OUTSIDE` outside the solid, `WALL_MIN_INSIDE` in it), has its presence raised by `(1 - d / w) / 2` (`d` the
    /// signed distance, negative inside the solid): next to a wall the
    /// liquid's own presence falls to about 1/2 as at a free surface, and
    /// with the disorder of the particles there the surface wanders a third
    /// of a spacing either side of the wall, leaving gaps of air. Lifted,
    /// the vertices at and just inside the wall are liquid, so the surface
    /// reaches into the solid (by less than a cube, measured in
    /// `tests/surface_stage.rs`) instead of falling short of it: a renderer
    /// sees liquid meeting glass, the liquid's interior taking over inside
    /// the glass's.
    pub fn build(input: &FieldInput, cube: f64, radius: f64, threshold: f32) -> Grid {
        let nm = input.materials;
        let (blocks, sums) = sample(input, cube, radius);
        let w = 0.5 * radius;
        let lift = |b: &Key, v: usize, total: f32| -> f32 {
            let p = nalgebra::Vector3::from(vertex(b, v).map(|c| c as f64 * cube));
            let d = input.walls.iter().map(|(s, o)| s.distance(&(p - o))).fold(f64::INFINITY, f64::min);
            let gate = if d < 0.0 { WALL_MIN_INSIDE } else { WALL_MIN_OUTSIDE };
            if (-w..w).contains(&d) && total >= gate {
                (0.5 * (1.0 - d / w)) as f32
            } else {
                0.0
            }
        };
        let per_block: Vec<(Vec<f32>, Vec<f32>, Vec<u8>)> = sums
            .into_par_iter()
            .zip(blocks.par_iter())
            .map(|(acc, key)| {
                let mut total = vec![0.0f32; BV];
                let mut label = vec![0u8; BV];
                for v in 0..BV {
                    let row = &acc[v * nm..(v + 1) * nm];
                    let l: f64 = row.iter().sum();
                    total[v] = l as f32;
                    if !input.walls.is_empty() && total[v] >= WALL_MIN_INSIDE {
                        total[v] += lift(key, v, total[v]);
                    }
                    if total[v] >= threshold {
                        let mut best = 0;
                        for m in 1..nm {
                            if row[m] > row[best] {
                                best = m;
                            }
                        }
                        label[v] = 1 + best as u8;
                    }
                }
                (acc.into_iter().map(|a| a as f32).collect(), total, label)
            })
            .collect();
        let index = blocks.iter().enumerate().map(|(n, k)| (*k, n as u32)).collect();
        let (mut f, mut total, mut label) = (Vec::new(), Vec::new(), Vec::new());
        for (a, t, l) in per_block {
            f.push(a);
            total.push(t);
            label.push(l);
        }
        Grid { cube, threshold, materials: nm, blocks, index, f, total, label }
    }

    /// Index of block `k`, if active.
    pub fn block(&self, k: &Key) -> Option<usize> {
        self.index.get(k).map(|&n| n as usize)
    }
}
