//! The queries of a fine hash ([`SpatialHash::fine`]): for each row of
//! cells along x around the query's cell, only the run of cells the ball's
//! chord spans, each run one stretch of consecutive buckets.

use nalgebra::Vector3;

use super::{floor, row_hash, SpatialHash, FINE, P2, P3};

/// Rows of cells along y (and z) a fine query reads.
pub(super) const FINE_ROWS: usize = 2 * FINE as usize + 1;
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
pub(super) fn fine_rows_apart(n: usize) -> bool {
    let span = 2 * FINE;
    (-span..=span).all(|a| {
        (-span..=span).all(|b| {
            let o = (a.wrapping_mul(P2)).wrapping_add(b.wrapping_mul(P3)) as u64 & (n as u64 - 1);
            (a, b) == (0, 0) || o.min(n as u64 - o) >= FINE_RUN as u64
        })
    })
}

impl SpatialHash {
    /// For a fine hash: call `visit(b0, b1)` for runs of buckets that
    /// together hold, each bucket once, every point within `r` (at most
    /// the support) of `p`, in a fixed order; rows by z, then y, each
    /// clipped to the ball's chord. Without [`fine_rows_apart`] the runs
    /// are visited bucket by bucket, each once.
    #[inline(always)]
    pub(super) fn fine_runs(&self, p: &Vector3<f64>, r: f64, mut visit: impl FnMut(usize, usize)) {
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
    pub(super) fn fine_rows(&self, p: &Vector3<f64>, r: f64, mut visit: impl FnMut(usize, usize)) {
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
}
