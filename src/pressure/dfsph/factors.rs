//! DFSPH's factors pass: the diagonal `alpha_i` of both solves, which
//! particles have a full neighbourhood, and the pair cache, with the
//! density sums in the same pass over the lists.

use super::{delta0, grad, Dfsph};
use crate::pressure::pairs::BLOCK;
use crate::pressure::View;
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;
use rayon::prelude::*;

impl Dfsph {
    /// The factors `alpha_i` and which particles have a full neighbourhood,
    /// at the current positions, with the density sums in the same pass
    /// over the lists: `rho_i = m_i sum_j W_ij` over the fluid list (itself
    /// included) and `bsum_i = sum_b V_b W_ib` (as `Solver::density_sums`,
    /// term for term in the same order, so the same bits). One pass reads
    /// each neighbour's position once for both: the separate density pass
    /// was 5% of a pouring frame. `view.local` needs only the masses and
    /// rest densities.
    pub(super) fn factors<const K: u8>(&mut self, view: &View, rho: &mut [f64], bsum: &mut [f64]) {
        let n = view.x.len();
        self.alpha.resize(n, 0.0);
        self.full.resize(n, false);
        let (k, dom) = (view.kernel, &view.domain);
        // A full neighbourhood: 60% of the lattice neighbours in reach.
        let lattice = (4.0 / 3.0) * std::f64::consts::PI * k.s.powi(3);
        let spacing3 = view.local.first().map_or(1.0, |l| l.mass / l.rho0);
        let need = (0.6 * (lattice / spacing3 - 1.0)).max(1.0) as u32;
        let s2 = k.s * k.s;
        let lattice_g2 = lattice_gradients::<K>(k, spacing3.cbrt());
        let blocks = self.grads.blocks_for(n);
        self.alpha
            .par_chunks_mut(BLOCK)
            .zip(self.full.par_chunks_mut(BLOCK))
            .zip(blocks.par_iter_mut())
            .zip(rho.par_chunks_mut(BLOCK).zip(bsum.par_chunks_mut(BLOCK)))
            .enumerate()
            .for_each(|(c, (((alpha, full), blk), (rho, bsum)))| {
                blk.clear();
                let rows = alpha.iter_mut().zip(full.iter_mut()).zip(rho.iter_mut().zip(bsum.iter_mut()));
                for (q, ((alpha, full), (rho, bsum))) in rows.enumerate() {
                    let i = c * BLOCK + q;
                    blk.next_particle();
                    let xi = view.x[i];
                    let (mut g, mut sq, mut count) = (Vector3::zeros(), 0.0, 0u32);
                    let mut w = 0.0;
                    for &j in view.nbr.of(i) {
                        let j = j as usize;
                        let d = dom.delta(&xi, &view.x[j]);
                        let r2 = d.norm_squared();
                        w += k.w2k::<K>(r2);
                        if j == i || r2 >= s2 {
                            continue;
                        }
                        let f = k.fk::<K>(d.norm());
                        let gr = d * f;
                        g += gr;
                        sq += gr.norm_squared() / view.local[j].mass;
                        count += 1;
                        blk.push_fluid(j as u32, f);
                    }
                    *rho = view.local[i].mass * w;
                    let (mut gb, mut wb) = (Vector3::zeros(), 0.0);
                    for &b in view.bnbr.of(i) {
                        let b = b as usize;
                        let d = dom.delta(&xi, &view.boundary.x[b]);
                        let r2 = d.norm_squared();
                        wb += view.boundary.volume[b] * k.w2k::<K>(r2);
                        if r2 >= s2 {
                            continue;
                        }
                        let f = k.fk::<K>(d.norm());
                        let gr = d * f * view.boundary.volume[b];
                        gb += gr;
                        count += 1;
                        blk.push_wall(b as u32, f);
                    }
                    *bsum = wb;
                    let me = &view.local[i];
                    g += gb * delta0(me);
                    let den = (g.norm_squared() / me.mass + sq).max(0.5 * lattice_g2 / me.mass);
                    *alpha = if den > 0.0 { 1.0 / den } else { 0.0 };
                    *full = count >= need;
                }
                blk.next_particle();
            });
    }
}

/// `sum |grad W|^2` over a full cubic lattice of spacing `dx`: twice the
/// floor of the solves' diagonal (times `m`). A particle that was driven
/// into a wall sits among boundary particles whose gradients cancel;
/// without the floor its factor is huge and one step's pressure throws it
/// (and its neighbours) out at tens of m/s.
fn lattice_gradients<const K: u8>(k: &Kernel, dx: f64) -> f64 {
    let reach = (k.s / dx).ceil() as i64;
    let mut lattice_g2 = 0.0;
    for a in -reach..=reach {
        for b in -reach..=reach {
            for c in -reach..=reach {
                let d = Vector3::new(a as f64, b as f64, c as f64) * dx;
                lattice_g2 += grad::<K>(k, d).norm_squared();
            }
        }
    }
    lattice_g2
}
