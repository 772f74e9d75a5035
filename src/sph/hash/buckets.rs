//! The query that appends a particle's neighbours to a list without a
//! branch per candidate, and the buckets it remembers from one query to the
//! next ([`NearBuckets`]).

use nalgebra::Vector3;

use super::fine::FINE_ROWS;
use super::{hash, row_hash, SpatialHash};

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

impl SpatialHash {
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
}
