//! Unbounded neighbour search by spatial hashing (Teschner et al. 2003, as
//! used by Liu et al. 2011 §4.3, eq. 9).
//!
//! Cells of the support radius `s`; cell `(i, j, k) = floor(x / s)`;
//! `hash = ((i p1) xor (j p2) xor (k p3)) mod n` with `n` about twice the
//! particle count. Particles are counting-sorted into buckets (stable, so
//! the order inside a bucket is particle order); a query visits the distinct
//! buckets of the 27 cells around a point and keeps particles within `s`.
//! No bounding box exists anywhere, so fluid may spread without limit.
//!
//! For sparse sets (bubbles: far fewer than one per cell) a hash made by
//! [`SpatialHash::sparse`] has cells of twice the radius, and a query
//! visits only the 8 cells its ball can reach (the two nearest along each
//! axis) instead of 27: more candidates, but a third of the bucket lookups,
//! which are what a sparse search costs.
//!
//! DFSPH's lists use a fine hash ([`SpatialHash::fine`]): cells of half
//! the radius, buckets by rows along x, and queries that read only the
//! cells of each row their ball's chord spans, each row one stretch of
//! memory (two fifths of the 27 cells' candidates).
//!
//! Neighbour lists are stored per fixed-size chunk of particles, so they are
//! built in parallel with each chunk's buffer reused from step to step, and
//! their order depends only on the particle order, never on threads.
//!
//! This module holds the hash and its queries; `fine` the clipped row
//! queries of a fine hash, `buckets` the branch-free appending query and
//! the bucket cache it carries from one particle to the next, `lists` the
//! neighbour lists built from it.

mod buckets;
mod fine;
mod lists;
#[cfg(test)]
mod tests;

pub use buckets::NearBuckets;
use fine::fine_rows_apart;
pub use lists::NeighborLists;

use super::domain::Domain;
use nalgebra::Vector3;
use rayon::prelude::*;

const P1: i64 = 73_856_093;
const P2: i64 = 19_349_663;
const P3: i64 = 83_492_791;

/// Particles per neighbour-list chunk (the unit of parallel work).
pub const CHUNK: usize = 256;

/// Cells per search radius of a fine hash ([`SpatialHash::fine`]).
const FINE: i64 = 2;

/// Cell geometry: cubes of the search radius on open axes; on a periodic
/// axis, `n` cells that tile its length exactly (each at least the radius).
#[derive(Debug, Clone, Copy, Default)]
struct Cells {
    inv: [f64; 3],
    origin: [f64; 3],
    /// Cells along each periodic axis; 0 on open axes.
    wrap: [i64; 3],
}

impl Cells {
    fn new(s: f64, dom: &Domain) -> Cells {
        let mut c = Cells { inv: [1.0 / s; 3], origin: [0.0; 3], wrap: [0; 3] };
        if dom.periodic {
            for a in 0..3 {
                if dom.axes[a] {
                    let n = ((dom.len[a] / s).floor() as i64).max(1);
                    c.wrap[a] = n;
                    c.inv[a] = n as f64 / dom.len[a];
                    c.origin[a] = dom.min[a];
                }
            }
        }
        c
    }

    #[inline(always)]
    fn of(&self, x: &Vector3<f64>) -> [i64; 3] {
        // `as` saturates, so a particle thrown to 1e300 still gets a cell.
        let mut c = [0i64; 3];
        for a in 0..3 {
            c[a] = floor((x[a] - self.origin[a]) * self.inv[a]);
            if self.wrap[a] > 0 {
                c[a] = c[a].rem_euclid(self.wrap[a]);
            }
        }
        c
    }

    #[inline(always)]
    fn step(&self, c: i64, d: i64, a: usize) -> i64 {
        if self.wrap[a] > 0 {
            (c + d).rem_euclid(self.wrap[a])
        } else {
            c.wrapping_add(d)
        }
    }
}

/// `v.floor() as i64` (saturating, 0 for NaN), without the call to libm's
/// `floor` that the baseline x86-64 target makes of `f64::floor` (no
/// SSE4.1 rounding instruction): that call was 2.6% of a pouring frame.
#[inline(always)]
fn floor(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub((v < t as f64) as i64)
}

#[inline(always)]
fn hash(c: [i64; 3], n: usize) -> usize {
    let h = (c[0].wrapping_mul(P1)) ^ (c[1].wrapping_mul(P2)) ^ (c[2].wrapping_mul(P3));
    // `n` is a power of two, so `mod n` is a mask (also for negative h).
    (h as u64 & (n as u64 - 1)) as usize
}

/// The sparse hash's: cells along x in consecutive buckets, so the
/// neighbouring cells a run of nearby points asks for share cache lines.
#[inline(always)]
fn row_hash(c: [i64; 3], n: usize) -> usize {
    let h = c[0].wrapping_add(c[1].wrapping_mul(P2)).wrapping_add(c[2].wrapping_mul(P3));
    (h as u64 & (n as u64 - 1)) as usize
}

/// A spatial hash over a set of points, rebuilt in place.
#[derive(Debug, Default, Clone)]
pub struct SpatialHash {
    s: f64,
    cells: Cells,
    dom: Domain,
    n: usize,
    keys: Vec<u32>,
    start: Vec<u32>,
    sorted: Vec<u32>,
    /// The points' positions in bucket order: a query reads a bucket's
    /// candidates from one stretch of memory (points of other cells that
    /// share the bucket included) instead of from wherever they are.
    pos: Vec<Vector3<f64>>,
    cursor: Vec<u32>,
    /// Cells of twice the radius, 8-cell queries (see the module text).
    sparse: bool,
    /// Buckets by `row_hash` (see [`SpatialHash::rows`]).
    rows: bool,
    /// Cells of `s / FINE` queried by clipped rows (see
    /// [`SpatialHash::fine`]).
    fine: bool,
    /// For a fine hash at the current bucket count: no two rows of one
    /// query share a bucket, so their runs need no deduplication.
    rows_apart: bool,
    /// With [`SpatialHash::mark_reach`]: a bit per cell hash (modulo
    /// `reach_n`), set for every cell a query can find a point from.
    reach: Vec<u64>,
    reach_n: usize,
}

impl SpatialHash {
    pub fn new(support: f64) -> SpatialHash {
        Self::with_domain(support, Domain::default())
    }

    /// A hash over a domain that may be periodic.
    pub fn with_domain(support: f64, dom: Domain) -> SpatialHash {
        SpatialHash { s: support, cells: Cells::new(support, &dom), dom, ..Default::default() }
    }

    /// The same hash with the cells of a row along x in consecutive
    /// buckets (`row_hash`). A query then reads nine runs of three
    /// neighbouring buckets, and the next particle in Morton order mostly
    /// the same ones, instead of 27 buckets scattered through memory: each
    /// of those was a cache miss, and they were most of the lists' cost
    /// (docs/design/neighbour-lists.md). It changes the order in which points are
    /// visited, so only solvers that sort their lists use it (DFSPH), and
    /// a caller that sums over [`SpatialHash::for_each_near`] of the
    /// solver's hash sorts the points first (the order differs between
    /// WCSPH and DFSPH).
    pub fn rows(mut self) -> SpatialHash {
        self.rows = true;
        self
    }

    /// The row hash with cells of half the radius, on an open domain (a
    /// periodic one keeps its cells). A query then reads, for each of the
    /// 25 rows of cells along x around its cell whose y-z square the ball
    /// reaches, only the run of cells the ball's chord spans: about 2.5
    /// times the ball's volume in candidates, on average over where the
    /// query sits in its cell, instead of the 27 cells' 6.4 times. Each
    /// run is one stretch of consecutive buckets, so of memory. The
    /// distance test, hence the set found, is the same.
    pub fn fine(mut self) -> SpatialHash {
        self.rows = true;
        if !self.dom.periodic {
            self.fine = true;
            self.cells = Cells::new(self.s / FINE as f64, &self.dom);
        }
        self
    }

    /// A hash for sparse points on an open domain (see the module text).
    pub fn sparse(support: f64) -> SpatialHash {
        let mut h = Self::new(2.0 * support);
        h.s = support;
        h.sparse = true;
        h
    }

    /// Make it an open-domain hash of this support and kind (sparse or
    /// not), unless it is one already (its buffers are then kept).
    pub fn reshape(&mut self, support: f64, sparse: bool) {
        if self.s != support || self.sparse != sparse {
            *self = if sparse { Self::sparse(support) } else { Self::new(support) };
        }
    }

    /// Make it an open-domain fine hash of this support (see
    /// [`SpatialHash::fine`]), unless it is one already (its buffers are
    /// then kept).
    pub fn reshape_fine(&mut self, support: f64) {
        if self.s != support || !self.fine {
            *self = Self::new(support).fine();
        }
    }

    /// Whether it is a fine hash ([`SpatialHash::fine`]).
    pub fn is_fine(&self) -> bool {
        self.fine
    }

    /// Whether it was made by [`SpatialHash::sparse`].
    pub fn is_sparse(&self) -> bool {
        self.sparse
    }

    /// The support radius the hash was made for.
    pub fn support(&self) -> f64 {
        self.s
    }

    /// Bucket the points; reuses every buffer.
    pub fn build(&mut self, x: &[Vector3<f64>]) {
        let n = (2 * x.len()).max(64).next_power_of_two();
        self.n = n;
        self.rows_apart = self.fine && fine_rows_apart(n);
        self.reach.clear();
        self.reach_n = 0;
        let cells = self.cells;
        let f = if self.sparse || self.rows { row_hash } else { hash };
        self.keys.resize(x.len(), 0);
        self.keys.par_iter_mut().zip(x.par_iter()).for_each(|(k, p)| *k = f(cells.of(p), n) as u32);
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &k in &self.keys {
            self.start[k as usize + 1] += 1;
        }
        for b in 0..n {
            self.start[b + 1] += self.start[b];
        }
        self.sorted.resize(x.len(), 0);
        self.pos.resize(x.len(), Vector3::zeros());
        // Stable placement: a running cursor per bucket.
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..n]);
        for (i, &k) in self.keys.iter().enumerate() {
            let c = &mut self.cursor[k as usize];
            self.sorted[*c as usize] = i as u32;
            self.pos[*c as usize] = x[i];
            *c += 1;
        }
    }

    /// After `build`: mark the cells a query can find a point from (those
    /// within one cell of a point, `FINE` cells for a fine hash), so
    /// [`SpatialHash::append_near`] from any other cell returns at once.
    /// The marks are bits by the cell's hash modulo 16 bits a point: a collision only lets a query run that
    /// finds nothing, so the lists are the same. Written for the walls:
    /// every liquid particle queries the glass's hash, most of them far
    /// from it, and those 27 empty buckets a particle were a fifth of a
    /// full rebuild of the ale's lists (87 of 440 ms,
    /// docs/design/neighbour-lists.md).
    /// Not for sparse hashes.
    pub fn mark_reach(&mut self) {
        if self.sparse || self.pos.is_empty() {
            return;
        }
        let n = (16 * self.pos.len()).next_power_of_two().max(64);
        let f = if self.rows { row_hash } else { hash };
        let mut bits = vec![0u64; n / 64];
        let k = if self.fine { FINE } else { 1 };
        for p in &self.pos {
            self.neighbour_cells(self.cells.of(p), k, |c| {
                let b = f(c, n);
                bits[b / 64] |= 1 << (b % 64);
            });
        }
        self.reach = bits;
        self.reach_n = n;
    }

    /// Call `visit(j, r2)` for the points of bucket `b` closer to `p` than
    /// `sqrt(r2max)` (distances through the domain's periodic axes, if any).
    #[inline(always)]
    fn scan(&self, b: usize, p: &Vector3<f64>, r2max: f64, visit: &mut impl FnMut(usize, f64)) {
        self.scan_run(b, b + 1, p, r2max, visit);
    }

    /// [`SpatialHash::scan`] over the buckets `b0..b1`.
    #[inline(always)]
    fn scan_run(&self, b0: usize, b1: usize, p: &Vector3<f64>, r2max: f64, visit: &mut impl FnMut(usize, f64)) {
        let range = self.start[b0] as usize..self.start[b1] as usize;
        for (&j, q) in self.sorted[range.clone()].iter().zip(&self.pos[range]) {
            let r2 = self.dom.delta(p, q).norm_squared();
            if r2 < r2max {
                visit(j as usize, r2);
            }
        }
    }

    /// Call `visit(j, r2)` for every point `j` within `radius` of `p`, which
    /// may exceed the support (every cell the ball's box touches is visited;
    /// open domains only), in a fixed order.
    pub fn for_each_in_ball(&self, p: &Vector3<f64>, radius: f64, mut visit: impl FnMut(usize, f64)) {
        if self.n == 0 {
            return;
        }
        if self.fine && radius <= self.s {
            let r2max = radius * radius;
            return self.fine_runs(p, radius, |b0, b1| self.scan_run(b0, b1, p, r2max, &mut visit));
        }
        let lo = self.cells.of(&(p - Vector3::repeat(radius)));
        let hi = self.cells.of(&(p + Vector3::repeat(radius)));
        let f = if self.sparse || self.rows { row_hash } else { hash };
        let r2max = radius * radius;
        let mut seen: Vec<usize> = Vec::new();
        for cx in lo[0]..=hi[0] {
            for cy in lo[1]..=hi[1] {
                for cz in lo[2]..=hi[2] {
                    let b = f([cx, cy, cz], self.n);
                    if seen.contains(&b) {
                        continue;
                    }
                    seen.push(b);
                    self.scan(b, p, r2max, &mut visit);
                }
            }
        }
    }

    /// Call `visit(j, r2)` for every point `j` within the support of `p`,
    /// in a fixed order.
    #[inline]
    pub fn for_each_near(&self, p: &Vector3<f64>, mut visit: impl FnMut(usize, f64)) {
        let s2 = self.s * self.s;
        if self.fine {
            return self.fine_runs(p, self.s, |b0, b1| self.scan_run(b0, b1, p, s2, &mut visit));
        }
        self.buckets_near(p, |b| self.scan(b, p, s2, &mut visit));
    }
    /// The distinct buckets of the 27 cells around cell `c` (not sparse),
    /// in the fixed order of every query; returns how many.
    #[inline(always)]
    fn cell_buckets(&self, c: [i64; 3], out: &mut [usize; 27]) -> usize {
        let f = if self.rows { row_hash } else { hash };
        let mut nseen = 0;
        self.neighbour_cells(c, 1, |c| {
            let b = f(c, self.n);
            if !out[..nseen].contains(&b) {
                out[nseen] = b;
                nseen += 1;
            }
        });
        nseen
    }

    /// The cells within `k` cells of cell `c` (the 27 around it for `k =
    /// 1`; itself included, across periodic edges), in a fixed order: by
    /// rows, x innermost (consecutive buckets of `row_hash`).
    #[inline(always)]
    fn neighbour_cells(&self, c: [i64; 3], k: i64, mut visit: impl FnMut([i64; 3])) {
        let cl = &self.cells;
        for o1 in -k..=k {
            for dy in -k..=k {
                for o3 in -k..=k {
                    let (dx, dz) = if self.rows { (o3, o1) } else { (o1, o3) };
                    visit([cl.step(c[0], dx, 0), cl.step(c[1], dy, 1), cl.step(c[2], dz, 2)]);
                }
            }
        }
    }

    /// Call `visit(b)` for each distinct bucket a query at `p` reads, in a
    /// fixed order.
    #[inline(always)]
    fn buckets_near(&self, p: &Vector3<f64>, mut visit: impl FnMut(usize)) {
        if self.n == 0 {
            return;
        }
        let cl = &self.cells;
        let c = cl.of(p);
        if self.sparse {
            // The two cells along each axis nearest to `p`.
            let lo = [0, 1, 2].map(|a| {
                let f = p[a] * cl.inv[a] - c[a] as f64;
                c[a] - (f < 0.5) as i64
            });
            let mut seen = [usize::MAX; 8];
            let mut nseen = 0;
            for dx in 0..2 {
                for dy in 0..2 {
                    for dz in 0..2 {
                        let b =
                            row_hash([lo[0].wrapping_add(dx), lo[1].wrapping_add(dy), lo[2].wrapping_add(dz)], self.n);
                        if seen[..nseen].contains(&b) {
                            continue;
                        }
                        seen[nseen] = b;
                        nseen += 1;
                        visit(b);
                    }
                }
            }
            return;
        }
        let mut buckets = [usize::MAX; 27];
        let len = self.cell_buckets(c, &mut buckets);
        buckets[..len].iter().for_each(|&b| visit(b));
    }
}
