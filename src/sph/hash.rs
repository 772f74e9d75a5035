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
/// Rows of cells along y (and z) a fine query reads.
const FINE_ROWS: usize = 2 * FINE as usize + 1;
/// The most cells one row's run of a fine query spans: the `2 FINE + 1`
/// its ball can reach, and one more each side for rounding.
const FINE_RUN: usize = 2 * FINE as usize + 3;

/// Whether, with `n` buckets, the runs of two rows of one fine query never
/// share a bucket. Row `(y + a, z + b)` starts `a P2 + b P3` buckets
/// (modulo `n`) after row `(y, z)` whatever the cell, and each run lies
/// within `FINE_RUN` buckets of its row's start at the query's own x, so
/// the starts of every two rows must be at least that far apart (both
/// ways round). Holds at every power of two from 2^9 to 2^26
/// (`fine_rows_are_apart_at_usual_sizes`); a smaller hash fails it and
/// then deduplicates its buckets.
fn fine_rows_apart(n: usize) -> bool {
    let span = 2 * FINE;
    (-span..=span).all(|a| {
        (-span..=span).all(|b| {
            let o = (a.wrapping_mul(P2)).wrapping_add(b.wrapping_mul(P3)) as u64 & (n as u64 - 1);
            (a, b) == (0, 0) || o.min(n as u64 - o) >= FINE_RUN as u64
        })
    })
}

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

    /// Append to `out` every point within the support of `p`, in the order
    /// of [`SpatialHash::for_each_near`]; `near` remembers the buckets of
    /// the last query's cell, which the next query (particles in Morton
    /// order share cells) usually reuses. Written without a branch per
    /// candidate: each is stored and the length advanced by whether it is
    /// in reach, since a test that goes either way at random (most
    /// candidates of the 27 cells are out of reach) costs more in
    /// mispredictions than the distance itself.
    #[inline]
    pub fn append_near(&self, p: &Vector3<f64>, near: &mut NearBuckets, out: &mut Vec<u32>) {
        let s2 = self.s * self.s;
        let mut scan_run = |b0: usize, b1: usize| {
            let range = self.start[b0] as usize..self.start[b1] as usize;
            let k = out.len();
            out.resize(k + range.len(), 0);
            let kept = self.keep_near(p, s2, range, &mut out[k..]);
            out.truncate(k + kept);
        };
        if self.sparse || self.n == 0 {
            return self.buckets_near(p, |b| scan_run(b, b + 1));
        }
        let c = self.cells.of(p);
        if self.reach_n > 0 {
            let b = if self.rows { row_hash(c, self.reach_n) } else { hash(c, self.reach_n) };
            if self.reach[b / 64] >> (b % 64) & 1 == 0 {
                return;
            }
        }
        if self.fine && !self.rows_apart {
            return self.fine_runs(p, self.s, scan_run);
        }
        if self.fine {
            // The runs' points first, so `out` grows once for them all: at
            // most two runs a row (one split at the end of the buckets).
            let mut runs = [(0usize, 0usize); 2 * FINE_ROWS * FINE_ROWS];
            let (mut nruns, mut total) = (0, 0);
            self.fine_rows(p, self.s, |b0, b1| {
                let run = (self.start[b0] as usize, self.start[b1] as usize);
                runs[nruns] = run;
                nruns += 1;
                total += run.1 - run.0;
            });
            let mut k = out.len();
            out.resize(k + total, 0);
            for &(a, b) in &runs[..nruns] {
                k += self.keep_near(p, s2, a..b, &mut out[k..]);
            }
            out.truncate(k);
            return;
        }
        if near.cell != Some(c) || near.n != self.n || near.rows != self.rows {
            near.len = self.cell_buckets(c, &mut near.buckets);
            (near.cell, near.n, near.rows) = (Some(c), self.n, self.rows);
        }
        near.buckets[..near.len].iter().for_each(|&b| scan_run(b, b + 1));
    }

    /// Write to the front of `out` the points of `range` (in bucket order)
    /// closer to `p` than `sqrt(s2)`; returns how many. Written without a
    /// branch per candidate (see [`SpatialHash::append_near`]): each is
    /// stored and the count advanced by whether it is in reach.
    #[inline(always)]
    fn keep_near(&self, p: &Vector3<f64>, s2: f64, range: std::ops::Range<usize>, out: &mut [u32]) -> usize {
        let mut k = 0;
        for (&j, q) in self.sorted[range.clone()].iter().zip(&self.pos[range]) {
            out[k] = j;
            k += (self.dom.delta(p, q).norm_squared() < s2) as usize;
        }
        k
    }

    /// For a fine hash: call `visit(b0, b1)` for runs of buckets that
    /// together hold, each bucket once, every point within `r` (at most
    /// the support) of `p`, in a fixed order; rows by z, then y, each
    /// clipped to the ball's chord. Without [`fine_rows_apart`] the runs
    /// are visited bucket by bucket, each once.
    #[inline(always)]
    fn fine_runs(&self, p: &Vector3<f64>, r: f64, mut visit: impl FnMut(usize, usize)) {
        if self.n == 0 {
            return;
        }
        if self.rows_apart {
            return self.fine_rows(p, r, visit);
        }
        let mut seen = [0usize; FINE_ROWS * FINE_ROWS * FINE_RUN];
        let mut nseen = 0;
        self.fine_rows(p, r, |b0, b1| {
            for b in b0..b1 {
                if !seen[..nseen].contains(&b) {
                    seen[nseen] = b;
                    nseen += 1;
                    visit(b, b + 1);
                }
            }
        });
    }

    /// The runs of [`SpatialHash::fine_runs`], which may share buckets.
    ///
    /// In cell units (`u = p / cell`, the query's cell `c = floor(u)`), a
    /// row `(c_y + a, c_z + b)` is `g_y(a)` and `g_z(b)` away from `p` (0
    /// for its own row, else to the row's nearer face); a point of it within
    /// `r` has `|u_x - q_x| < sqrt(r^2 - g_y^2 - g_z^2)`, so its cell lies
    /// between the floors of `u_x` minus and plus that chord. `r` gets a
    /// margin for rounding, which only adds candidates the exact distance
    /// test removes.
    #[inline(always)]
    fn fine_rows(&self, p: &Vector3<f64>, r: f64, mut visit: impl FnMut(usize, usize)) {
        let inv = self.cells.inv[0];
        let u = [p.x * inv, p.y * inv, p.z * inv];
        let c = self.cells.of(p);
        let big = u.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let rr = r * inv * (1.0 + 1e-9) + 1e-9 * big;
        let rr2 = rr * rr;
        let gap = |a: usize| -> [f64; FINE_ROWS] {
            std::array::from_fn(|k| {
                let d = k as i64 - FINE;
                let g = match d.signum() {
                    1 => c[a].wrapping_add(d) as f64 - u[a],
                    -1 => u[a] - c[a].wrapping_add(d + 1) as f64,
                    _ => 0.0,
                };
                let g = g.max(0.0);
                g * g
            })
        };
        let (gy, gz) = (gap(1), gap(2));
        let n = self.n;
        let (xlo, xhi) = (c[0].saturating_sub(FINE + 1), c[0].saturating_add(FINE + 1));
        for (kz, gz2) in gz.iter().enumerate() {
            let cz = c[2].wrapping_add(kz as i64 - FINE);
            for (ky, gy2) in gy.iter().enumerate() {
                let left = rr2 - gz2 - gy2;
                if left <= 0.0 {
                    continue;
                }
                let chord = left.sqrt();
                let lo = floor(u[0] - chord).max(xlo);
                let hi = floor(u[0] + chord).min(xhi);
                if hi < lo {
                    continue;
                }
                let len = (hi - lo) as usize + 1;
                let b0 = row_hash([lo, c[1].wrapping_add(ky as i64 - FINE), cz], n);
                if b0 + len <= n {
                    visit(b0, b0 + len);
                } else {
                    visit(b0, n);
                    visit(0, b0 + len - n);
                }
            }
        }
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

/// The buckets of the last cell [`SpatialHash::append_near`] was asked
/// about, for the next query (with the bucket count and kind they were
/// worked out for, so a rebuilt or another hash works them out again).
#[derive(Debug, Clone, Default)]
pub struct NearBuckets {
    cell: Option<[i64; 3]>,
    n: usize,
    rows: bool,
    buckets: [usize; 27],
    len: usize,
}

/// Per-particle neighbour lists, stored by chunk.
#[derive(Debug, Default, Clone)]
pub struct NeighborLists {
    chunks: Vec<ChunkList>,
    /// Each list in ascending index (else in the hash's visiting order): a
    /// list then holds the same pairs in the same order whenever it was
    /// made (pairs in the skin add exact zeros), so results do not depend
    /// on which lists a partial refresh remade.
    sorted: bool,
}

#[derive(Debug, Default, Clone)]
struct ChunkList {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl NeighborLists {
    /// Empty lists, kept in ascending index if `sorted`.
    pub fn new(sorted: bool) -> NeighborLists {
        NeighborLists { sorted, ..Default::default() }
    }

    /// Neighbours (indices into the searched set) of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let c = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        &c.items[c.offsets[k] as usize..c.offsets[k + 1] as usize]
    }

    /// Fill the lists: for each query point `q[i]`, the points of `hash`
    /// within its search radius, in a fixed order.
    pub fn build(&mut self, hash: &SpatialHash, q: &[Vector3<f64>]) {
        self.rebuild(hash, q, None);
    }

    /// Fill the lists of the chunks of [`CHUNK`] query points that `redo`
    /// marks (all with `None`); the others keep theirs.
    pub fn rebuild(&mut self, hash: &SpatialHash, q: &[Vector3<f64>], redo: Option<&[bool]>) {
        let nchunks = q.len().div_ceil(CHUNK);
        let sorted = self.sorted;
        self.chunks.resize_with(nchunks, ChunkList::default);
        self.chunks.par_iter_mut().enumerate().for_each(|(ci, chunk)| {
            if redo.is_some_and(|r| !r[ci]) {
                return;
            }
            chunk.offsets.clear();
            chunk.items.clear();
            chunk.offsets.push(0);
            let end = ((ci + 1) * CHUNK).min(q.len());
            let mut near = NearBuckets::default();
            for p in &q[ci * CHUNK..end] {
                let from = chunk.items.len();
                hash.append_near(p, &mut near, &mut chunk.items);
                if sorted {
                    chunk.items[from..].sort_unstable();
                }
                chunk.offsets.push(chunk.items.len() as u32);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn periodic_matches_brute_force_minimum_image() {
        let mut seed = 3;
        let dom = Domain::new(Some(&crate::scene::Periodic {
            min: [0.0, 0.0, 0.0],
            max: [0.2, 0.5, 0.17],
            axes: [true, false, true],
        }));
        let x: Vec<Vector3<f64>> = (0..1500)
            .map(|_| Vector3::new(lcg(&mut seed) * 0.2, lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.17))
            .collect();
        let s = 0.05;
        for mut h in [SpatialHash::with_domain(s, dom), SpatialHash::with_domain(s, dom).rows()] {
            h.build(&x);
            let mut nl = NeighborLists::new(true);
            nl.build(&h, &x);
            for i in 0..x.len() {
                let got: Vec<u32> = nl.of(i).to_vec();
                let want: Vec<u32> = (0..x.len())
                    .filter(|&j| dom.delta(&x[i], &x[j]).norm_squared() < s * s)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(got, want, "particle {i}");
            }
        }
    }

    #[test]
    fn balls_larger_than_the_support_match_brute_force() {
        let mut seed = 5;
        let x: Vec<Vector3<f64>> =
            (0..3000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
        for mut h in [SpatialHash::sparse(0.02), SpatialHash::new(0.02), SpatialHash::new(0.02).fine()] {
            h.build(&x);
            for (i, p) in x.iter().enumerate().step_by(7) {
                let radius = 0.013 * (1 + i % 6) as f64;
                let mut got = Vec::new();
                h.for_each_in_ball(p, radius, |j, _| got.push(j));
                got.sort();
                let want: Vec<usize> = (0..x.len()).filter(|&j| (p - x[j]).norm_squared() < radius * radius).collect();
                assert_eq!(got, want, "point {i}");
            }
        }
    }

    #[test]
    fn append_near_visits_as_for_each_near() {
        // Same points in the same order, for the dense, sparse and periodic
        // hashes, with the bucket cache carried from point to point.
        let mut seed = 13;
        let x: Vec<Vector3<f64>> = (0..4000)
            .map(|_| Vector3::new(lcg(&mut seed) * 0.3, lcg(&mut seed) * 0.2, lcg(&mut seed) * 0.17))
            .collect();
        let dom = Domain::new(Some(&crate::scene::Periodic {
            min: [0.0, 0.0, 0.0],
            max: [0.3, 0.2, 0.17],
            axes: [true, false, true],
        }));
        let s = 0.03;
        let hashes = [
            SpatialHash::new(s),
            SpatialHash::sparse(s),
            SpatialHash::with_domain(s, dom),
            SpatialHash::new(s).rows(),
            SpatialHash::with_domain(s, dom).rows(),
            SpatialHash::new(s).fine(),
            SpatialHash::with_domain(s, dom).fine(),
        ];
        // One cache carried across all of them too: each hash's own buckets.
        let mut near = NearBuckets::default();
        for mut h in hashes {
            h.build(&x);
            for p in &x {
                let mut want = Vec::new();
                h.for_each_near(p, |j, _| want.push(j as u32));
                let mut got = vec![7];
                h.append_near(p, &mut near, &mut got);
                assert_eq!(got[0], 7);
                assert_eq!(got[1..], want[..]);
            }
        }
    }

    #[test]
    fn marked_reach_keeps_every_pair() {
        // Small clumps of points (so the marks must reach a cell along
        // every axis, across the periodic edges too) queried from a cloud
        // around and far from them: with the reach marked, every query
        // lists what it did without (dense, periodic, by rows), and most of
        // the cloud finds nothing.
        let mut seed = 29;
        let s = 0.01;
        let mut r = |scale: f64| (lcg(&mut seed) - 0.5) * scale;
        let centres: Vec<Vector3<f64>> = (0..12)
            .map(|k| Vector3::new(0.15 + r(0.32), 0.1 + r(0.2), 0.085 + r(0.18)) + Vector3::repeat(k as f64 * 1e-4))
            .collect();
        let wall: Vec<Vector3<f64>> =
            (0..600).map(|k| centres[k % 12] + Vector3::new(r(0.004), r(0.004), r(0.004))).collect();
        let cloud: Vec<Vector3<f64>> = (0..6000)
            .map(|k| {
                if k % 4 == 0 {
                    centres[k % 12] + Vector3::new(r(5.0 * s), r(5.0 * s), r(5.0 * s))
                } else {
                    Vector3::new(0.15 + r(0.3), 0.1 + r(0.2), 0.085 + r(0.17))
                }
            })
            .collect();
        let dom = Domain::new(Some(&crate::scene::Periodic {
            min: [0.0, 0.0, 0.0],
            max: [0.3, 0.2, 0.17],
            axes: [true, false, true],
        }));
        for h0 in [
            SpatialHash::new(s),
            SpatialHash::with_domain(s, dom),
            SpatialHash::new(s).rows(),
            SpatialHash::new(s).fine(),
        ] {
            let mut plain = h0.clone();
            plain.build(&wall);
            let mut marked = h0;
            marked.build(&wall);
            marked.mark_reach();
            let (mut a, mut b) = (NeighborLists::new(true), NeighborLists::new(true));
            a.build(&plain, &cloud);
            b.build(&marked, &cloud);
            let empty = (0..cloud.len()).filter(|&i| a.of(i).is_empty()).count();
            let found: usize = (0..cloud.len()).map(|i| a.of(i).len()).sum();
            assert!(
                empty > cloud.len() / 2 && found > 1000,
                "the case is exercised: {empty} find nothing, {found} pairs"
            );
            for i in 0..cloud.len() {
                assert_eq!(a.of(i), b.of(i), "query {i}");
            }
            // A rebuild clears the marks.
            marked.build(&cloud);
            let (mut c, mut d) = (NeighborLists::new(true), NeighborLists::new(true));
            plain.build(&cloud);
            c.build(&plain, &wall);
            d.build(&marked, &wall);
            assert!((0..wall.len()).all(|i| c.of(i) == d.of(i)));
        }
    }

    #[test]
    fn sparse_matches_brute_force() {
        let mut seed = 11;
        let mut x: Vec<Vector3<f64>> =
            (0..3000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
        x.push(Vector3::new(-1e6, 3e7, 42.0));
        let s = 0.04;
        let mut h = SpatialHash::sparse(s);
        h.build(&x);
        for (i, p) in x.iter().enumerate() {
            let mut got = Vec::new();
            h.for_each_near(p, |j, _| got.push(j));
            got.sort();
            let want: Vec<usize> = (0..x.len()).filter(|&j| (p - x[j]).norm_squared() < s * s).collect();
            assert_eq!(got, want, "point {i}");
        }
    }

    #[test]
    fn matches_brute_force_including_far_and_negative() {
        let mut seed = 7;
        let mut x: Vec<Vector3<f64>> =
            (0..2000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
        x.push(Vector3::new(1e6, -3e7, 42.0));
        x.push(Vector3::new(1e6, -3e7, 42.0)); // coincident
        x.push(Vector3::new(1e300, 0.0, 0.0)); // saturating cell
        let s = 0.05;
        for mut h in [SpatialHash::new(s), SpatialHash::new(s).rows(), SpatialHash::new(s).fine()] {
            h.build(&x);
            let mut nl = NeighborLists::new(true);
            nl.build(&h, &x);
            for i in 0..x.len() {
                let got: Vec<u32> = nl.of(i).to_vec();
                let want: Vec<u32> =
                    (0..x.len()).filter(|&j| (x[i] - x[j]).norm_squared() < s * s).map(|j| j as u32).collect();
                assert_eq!(got, want, "particle {i}");
            }
        }
    }

    #[test]
    fn fine_rows_are_apart_at_usual_sizes() {
        assert!((9..=26).all(|e| fine_rows_apart(1 << e)));
        assert!(!fine_rows_apart(1 << 8), "the small sizes exercise the deduplicating path");
    }

    #[test]
    fn fine_hashes_match_brute_force_with_and_without_apart_rows() {
        // Clustered points (many to a cell) at sizes whose rows share
        // buckets (64 to 256 buckets) and whose rows do not: every query,
        // of the support and of smaller balls, finds each point within
        // reach once.
        let mut seed = 3;
        let s = 0.02;
        for count in [12, 60, 120, 400, 3000] {
            let x: Vec<Vector3<f64>> = (0..count)
                .map(|_| Vector3::new(lcg(&mut seed) * 0.08, lcg(&mut seed) * 0.05 - 1.0, lcg(&mut seed) * 0.06))
                .collect();
            let mut h = SpatialHash::new(s).fine();
            h.build(&x);
            assert_eq!(h.rows_apart, count >= 256, "{count} points");
            let mut nl = NeighborLists::new(true);
            nl.build(&h, &x);
            for (i, p) in x.iter().enumerate() {
                let within =
                    |r: f64| -> Vec<usize> { (0..count).filter(|&j| (p - x[j]).norm_squared() < r * r).collect() };
                let listed: Vec<usize> = nl.of(i).iter().map(|&j| j as usize).collect();
                assert_eq!(listed, within(s), "{count} points, point {i}");
                let mut near = Vec::new();
                h.for_each_near(p, |j, _| near.push(j));
                near.sort_unstable();
                assert_eq!(near, within(s), "{count} points, point {i}");
                let r = s * (0.3 + 0.7 * lcg(&mut seed));
                let mut ball = Vec::new();
                h.for_each_in_ball(p, r, |j, _| ball.push(j));
                ball.sort_unstable();
                assert_eq!(ball, within(r), "{count} points, point {i}, radius {r}");
            }
        }
    }

    #[test]
    fn floor_is_the_saturating_cast_of_floor() {
        let mut seed = 17;
        let mut cases = vec![0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e300, -1e300, f64::NAN, f64::INFINITY, -f64::INFINITY];
        cases.extend([9.3e18, -9.3e18, 2f64.powi(53) + 2.0, -(2f64.powi(53)) - 2.0, -1e-300, 4503599627370495.5]);
        cases.extend((0..1000).map(|_| (lcg(&mut seed) - 0.5) * 1e4));
        for v in cases {
            assert_eq!(floor(v), v.floor() as i64, "{v}");
        }
    }
}
