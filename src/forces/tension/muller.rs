//! The `paper` tension model: Müller et al. 2003's colour field, as Liu et
//! al. 2011 use it (docs/method.md#surface-tension).
//!
//! `c = sum_j V_j W_ij`, `n = grad c`, `kappa = -lap c / |n|`,
//! `f = sigma kappa n` where `|n| s > 0.4` (the outer particle row), and for
//! the interface the same with `c = 1` polar, `0` non-polar.

use super::{Inputs, Tension};
use crate::sph::hash::CHUNK;
use nalgebra::Vector3;
use rayon::prelude::*;

/// The colour-gradient threshold of the paper model, `|n| s`.
const PAPER_THRESHOLD: f64 = 0.4;

impl Tension {
    pub(super) fn colour_field<const K: u8>(&mut self, inp: &Inputs) {
        let n = inp.local.len();
        self.n.resize(n, Vector3::zeros());
        self.ni.resize(n, Vector3::zeros());
        self.lapc.resize(n, 0.0);
        self.lapci.resize(n, 0.0);
        let (k, dom, loc, v) = (inp.kernel, inp.domain, inp.local, self.volume);
        self.n
            .par_iter_mut()
            .zip(self.ni.par_iter_mut())
            .zip(self.lapc.par_iter_mut().zip(self.lapci.par_iter_mut()))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, ((n, ni), (lap, lapi)))| {
                let me = &loc[i];
                let (mut g, mut gi, mut l, mut li) = (Vector3::zeros(), Vector3::zeros(), 0.0, 0.0);
                for &j in inp.nbr.of(i) {
                    let j = j as usize;
                    let r = dom.delta(&me.x, &loc[j].x);
                    let r2 = r.norm_squared();
                    let lw = k.lap::<K>(r2);
                    l += lw;
                    if j != i {
                        let gw = r * k.fwk::<K>(r2);
                        g += gw;
                        if loc[j].pol != me.pol {
                            // (c_j - c_i) with c = 1 polar, 0 non-polar.
                            let d = if me.pol > 0 { -1.0 } else { 1.0 };
                            gi += gw * d;
                            li += lw * d;
                        }
                    }
                }
                // Walls count as liquid, so they make no free-surface normal.
                for &b in inp.bnbr.of(i) {
                    let b = b as usize;
                    let r = dom.delta(&me.x, &inp.bx[b]);
                    let r2 = r.norm_squared();
                    let vb = inp.bvol[b] / v;
                    g += r * (k.fwk::<K>(r2) * vb);
                    l += vb * k.lap::<K>(r2);
                }
                *n = g * v;
                *ni = gi * v;
                *lap = l * v;
                *lapi = li * v;
            });
        let thr = PAPER_THRESHOLD / k.s;
        let (nn, nni, lapc, lapci, sig, sig_i) =
            (&self.n, &self.ni, &self.lapc, &self.lapci, &self.sig, self.interface);
        self.acc.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, a)| {
            let mut acc = Vector3::zeros();
            let m = nn[i].norm();
            if sig[i] > 0.0 && m > thr {
                acc -= nn[i] * (sig[i] * lapc[i] / m);
            }
            let m = nni[i].norm();
            if sig_i > 0.0 && m > thr {
                acc -= nni[i] * (sig_i * lapci[i] / m);
            }
            *a = acc * loc[i].inv_rho;
        });
    }
}
