//! What DFSPH's solves read of the walls and of the pair cache: the rate
//! of change of a particle's density, the kick its pressure gives its
//! neighbours, and the walls' impulses extrapolated from the fluid
//! (Adami et al. 2012).

use super::delta0;
use crate::pressure::pairs::PairCache;
use crate::pressure::View;
use crate::sph::hash::CHUNK;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Active walls per block of the [`WallWeights`] cache.
const WALL_BLOCK: usize = 256;

/// One block of active walls' interpolation weights.
#[derive(Debug, Clone, Default)]
struct WallBlock {
    /// Per wall of the block, where its fluid pairs start (one more entry
    /// than walls).
    start: Vec<u32>,
    /// Fluid partner, `W_bf`, and the hydrostatic term `(m_f / delta0_f) h
    /// . (x_b - x_f)` (the density solve's only), of the pairs within the
    /// support.
    f: Vec<u32>,
    w: Vec<f64>,
    h: Vec<f64>,
    /// Per wall, `sum_f W_bf`.
    sum: Vec<f64>,
}

/// The weights with which the walls take their impulses from the fluid
/// (`View::walls`), worked out once a solve: positions do not change
/// during it, and every round of the solve extrapolates the walls again.
/// Working out each pair's kernel and hydrostatic term every round was 5%
/// of the samples of a settled frame of the full ale (where the glass is
/// wetted all over); a round now reads them. The skin's pairs (weight 0) are left
/// out, which changes no sum: they only ever added zeros.
#[derive(Debug, Clone, Default)]
pub(super) struct WallWeights {
    blocks: Vec<WallBlock>,
    /// Built with the hydrostatic term (the density solve).
    hydro: bool,
}

impl View<'_> {
    /// `grad W_ij` of the pair with factor `f` (as [`PairCache`] keeps it),
    /// for `xi` the position of particle `i`.
    #[inline(always)]
    pub(super) fn fluid_grad(&self, xi: &Vector3<f64>, j: usize, f: f64) -> Vector3<f64> {
        self.domain.delta(xi, &self.x[j]) * f
    }

    /// `V_b grad W_ib` of the wall pair with factor `f`.
    #[inline(always)]
    pub(super) fn wall_grad(&self, xi: &Vector3<f64>, b: usize, f: f64) -> Vector3<f64> {
        self.domain.delta(xi, &self.boundary.x[b]) * f * self.boundary.volume[b]
    }

    /// `D delta_i / Dt` for velocities `v`.
    #[inline(always)]
    pub(super) fn rate(&self, grads: &PairCache, v: &[Vector3<f64>], i: usize) -> f64 {
        let (vi, xi) = (v[i], self.x[i]);
        let (js, gs, bs, bgs) = grads.of(i);
        let mut r = 0.0;
        for (&j, &f) in js.iter().zip(gs) {
            let j = j as usize;
            r += (vi - v[j]).dot(&self.fluid_grad(&xi, j, f));
        }
        let mut rb = 0.0;
        for (&b, &f) in bs.iter().zip(bgs) {
            let b = b as usize;
            rb += (vi - self.boundary.v[b]).dot(&self.wall_grad(&xi, b, f));
        }
        r + delta0(&self.local[i]) * rb
    }

    /// `v_i -= (1 / m_i) [sum_j (k_i + k_j) grad W_ij + delta0_i sum_b V_b (k_i + k_b) grad W_ib]`
    /// for impulses `k` of the particles and `kb` of the active walls (`k_b`
    /// only on the `active` particles). `by_wall` (one entry per boundary
    /// particle, 0 off the active walls) receives the wall impulses by
    /// boundary index. With `old` (the walls' earlier impulses and the
    /// particles that felt them), `kb` are the walls' new impulses and
    /// each particle trades what it felt for what it feels now (the
    /// Chebyshev solve, whose impulses fall as well as rise); `by_wall_old`
    /// receives the earlier ones.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn kick(
        &self,
        grads: &PairCache,
        kap: &[f64],
        kb: &[f64],
        old: Option<(&[f64], &[bool])>,
        active: &[bool],
        by_wall: &mut [f64],
        by_wall_old: &mut [f64],
        v: &mut [Vector3<f64>],
    ) {
        for (&b, &w) in self.bactive.iter().zip(kb) {
            by_wall[b as usize] = w;
        }
        if let Some((kb_old, _)) = old {
            for (&b, &w) in self.bactive.iter().zip(kb_old) {
                by_wall_old[b as usize] = w;
            }
        }
        let (by_wall, by_wall_old) = (&*by_wall, &*by_wall_old);
        v.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, vi)| {
            let (ki, xi) = (kap[i], self.x[i]);
            let (js, gs, bs, bgs) = grads.of(i);
            let mut a = Vector3::zeros();
            for (&j, &f) in js.iter().zip(gs) {
                let j = j as usize;
                a += self.fluid_grad(&xi, j, f) * (ki + kap[j]);
            }
            let mut ab = Vector3::zeros();
            let on = if active[i] { 1.0 } else { 0.0 };
            let off = old.map_or(0.0, |(_, felt)| if felt[i] { 1.0 } else { 0.0 });
            // The earlier walls are read only where a particle felt them
            // (never in the plain solve, whose hot loop stays as it was).
            for (&b, &f) in bs.iter().zip(bgs) {
                let b = b as usize;
                let g = self.wall_grad(&xi, b, f);
                ab += g * if off == 0.0 { ki + on * by_wall[b] } else { ki + on * by_wall[b] - off * by_wall_old[b] };
            }
            a += ab * delta0(&self.local[i]);
            *vi -= a / self.local[i].mass;
        });
    }

    /// The walls' weights for a solve with hydrostatic term `hydro` (`g
    /// dt`, or none), into `cache`.
    pub(super) fn wall_weights<const K: u8>(&self, hydro: Option<Vector3<f64>>, dt: f64, cache: &mut WallWeights) {
        let (k, dom, moving) = (self.kernel, &self.domain, self.boundary.moving());
        cache.hydro = hydro.is_some();
        cache.blocks.resize_with(self.bactive.len().div_ceil(WALL_BLOCK), WallBlock::default);
        cache.blocks.par_iter_mut().zip(self.bactive.par_chunks(WALL_BLOCK)).for_each(|(blk, walls)| {
            blk.start.clear();
            blk.f.clear();
            blk.w.clear();
            blk.h.clear();
            blk.sum.clear();
            for &b in walls {
                let b = b as usize;
                blk.start.push(blk.f.len() as u32);
                // A wall accelerating at a_b pushes like gravity g - a_b.
                let h = hydro.map(|h| if moving { h - self.boundary.accel(b) * dt } else { h });
                let mut w = 0.0;
                for &f in &self.brev[self.bcount[b] as usize..self.bcount[b + 1] as usize] {
                    let d = dom.delta(&self.boundary.x[b], &self.x[f as usize]);
                    let wf = k.w2k::<K>(d.norm_squared());
                    w += wf;
                    if wf == 0.0 {
                        continue;
                    }
                    blk.f.push(f);
                    blk.w.push(wf);
                    if let Some(h) = h {
                        let l = &self.local[f as usize];
                        blk.h.push(l.mass / delta0(l) * h.dot(&d));
                    }
                }
                blk.sum.push(w);
            }
            blk.start.push(blk.f.len() as u32);
        });
    }

    /// The walls' impulses extrapolated from the fluid's `total`:
    /// `k_b = (sum_f k_f W_bf + sum_f (m_f / delta0_f) h . (x_b - x_f) W_bf) / sum_f W_bf`,
    /// at least 0, with `h` the hydrostatic term (`g dt`) or none, as the
    /// solve's weights `cache` were built.
    pub(super) fn walls(&self, total: &[f64], cache: &WallWeights, out: &mut [f64]) {
        let hydro = cache.hydro;
        out.par_chunks_mut(WALL_BLOCK).zip(cache.blocks.par_iter()).for_each(|(out, blk)| {
            for (q, o) in out.iter_mut().enumerate() {
                let (a, b) = (blk.start[q] as usize, blk.start[q + 1] as usize);
                let (fs, ws) = (&blk.f[a..b], &blk.w[a..b]);
                let mut kw = 0.0;
                if hydro {
                    for ((&f, &wf), &h) in fs.iter().zip(ws).zip(&blk.h[a..b]) {
                        kw += (total[f as usize] + h) * wf;
                    }
                } else {
                    // `+ 0.0` as the sum without the hydrostatic term always had.
                    for (&f, &wf) in fs.iter().zip(ws) {
                        kw += (total[f as usize] + 0.0) * wf;
                    }
                }
                let w = blk.sum[q];
                *o = if w > 0.0 { (kw / w).max(0.0) } else { 0.0 };
            }
        });
    }
}
