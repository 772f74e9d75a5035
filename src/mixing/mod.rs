//! Miscible mixing by the LLSPH diffusion of mass fractions (Liu et al.
//! 2011, §4.1 eqs. 4-8, the heat-conduction form of Cleary & Monaghan 1999).
//!
//! Every particle carries the mass fractions `C_k` of the fluids of its
//! polarity (summing to 1; 0 for fluids of the other polarity, which never
//! mix with it). For the fluids of one polarity group but the last,
//!
//! ```text
//! dC_i/dt = sum_j m_j / (rho_i rho_j) * (4 D_i D_j / (D_i + D_j)) * (C_i - C_j) * F_ij,
//! F_ij = r_ij . grad W_ij / (r_ij^2 + eta^2),   eta^2 = 0.01 h^2,
//! ```
//!
//! over neighbours `j` of the same polarity; the last fraction of the group
//! is 1 minus the others. `D` is the paper's coefficient in kg m^-1 s^-1
//! (`rho dC/dt = D lap C`), so the diffusivity is `D / rho`; a particle's
//! `D` is the fraction-weighted mixture of its fluids'. The pair term is
//! antisymmetric, so `sum_i m_i C_i` is conserved to round-off.
//!
//! Time step: the update is `C_i += dt sum_j w_ij (C_j - C_i)` with
//! `w_ij >= 0`; for `dt <= 1 / max_i sum_j w_ij` each new fraction is a
//! convex combination of old ones, so `0 <= C <= 1` holds exactly and the
//! explicit scheme cannot blow up. That bound, computed from the particles
//! every step, is the diffusion limit of the adaptive step.

use crate::scene::Scene;
use crate::sph::domain::Domain;
use crate::sph::hash::{NeighborLists, CHUNK};
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Per-scene mixing constants, present only when some polarity group has
/// two fluids and a non-zero diffusion coefficient (otherwise mixing costs
/// nothing: no fractions are stored or evolved).
#[derive(Debug, Clone)]
pub struct Mixing {
    /// Number of fluids (the stride of the fraction arrays).
    pub nf: usize,
    pub diffusion: Vec<f64>,
    pub polarity: Vec<i8>,
    /// Whether fraction `k` is evolved (all but the last of each group).
    pub evolve: Vec<bool>,
    /// For each fluid, the last fluid of its polarity group.
    pub last_of_group: Vec<usize>,
    /// The evolved fraction indices.
    pub evolved: Vec<usize>,
    /// Buffers reused every step.
    pub dcdt: Vec<f64>,
    pub wsum: Vec<f64>,
    /// Per-particle diffusion coefficient and polarity, gathered once a step.
    pub d: Vec<f64>,
    pub pol: Vec<i8>,
}

impl Mixing {
    pub fn new(scene: &Scene) -> Option<Mixing> {
        let nf = scene.fluids.len();
        let polarity: Vec<i8> = scene.fluids.iter().map(|f| f.polarity).collect();
        let diffusion: Vec<f64> = scene.fluids.iter().map(|f| f.diffusion).collect();
        let mut evolve = vec![false; nf];
        let mut last_of_group = vec![0; nf];
        let mut active = false;
        for pol in [1i8, -1] {
            let group: Vec<usize> = (0..nf).filter(|&k| polarity[k] == pol).collect();
            if let Some(&last) = group.last() {
                for &k in &group {
                    last_of_group[k] = last;
                    evolve[k] = k != last;
                }
                if group.len() >= 2 && group.iter().any(|&k| diffusion[k] > 0.0) {
                    active = true;
                }
            }
        }
        let evolved = (0..nf).filter(|&k| evolve[k]).collect();
        active.then_some(Mixing {
            nf,
            diffusion,
            polarity,
            evolve,
            last_of_group,
            evolved,
            dcdt: Vec::new(),
            wsum: Vec::new(),
            d: Vec::new(),
            pol: Vec::new(),
        })
    }

    /// Initial fractions: 1 for the particle's own fluid.
    pub fn initial(&self, fluid: &[u8]) -> Vec<f64> {
        let mut c = vec![0.0; fluid.len() * self.nf];
        for (i, &f) in fluid.iter().enumerate() {
            c[i * self.nf + f as usize] = 1.0;
        }
        c
    }

    /// The particle's diffusion coefficient: the fraction-weighted mixture.
    #[inline(always)]
    fn d_of(&self, c: &[f64]) -> f64 {
        c.iter().zip(&self.diffusion).map(|(c, d)| c * d).sum()
    }

    /// `llsph_diffusion`: fraction rates `dcdt` and the weight sums `wsum`
    /// of every particle from its fluid neighbour list. Returns the
    /// diffusion limit `1 / max_i wsum_i` (infinite when nothing diffuses).
    #[allow(clippy::too_many_arguments)]
    pub fn llsph_diffusion<const K: u8>(
        &mut self,
        kernel: &Kernel,
        dom: &Domain,
        nbr: &NeighborLists,
        x: &[Vector3<f64>],
        rho: &[f64],
        mass: impl Fn(usize) -> f64 + Sync,
        fluid: &[u8],
        c: &[f64],
    ) -> f64 {
        let nf = self.nf;
        let n = x.len();
        self.dcdt.resize(n * nf, 0.0);
        self.wsum.resize(n, 0.0);
        let eta2 = 0.01 * kernel.h * kernel.h;
        self.d.resize(n, 0.0);
        self.pol.resize(n, 0);
        let (mut d, mut pol) = (std::mem::take(&mut self.d), std::mem::take(&mut self.pol));
        {
            let this = &*self;
            d.par_iter_mut().zip(pol.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(|(i, (d, p))| {
                *d = this.d_of(&c[i * nf..(i + 1) * nf]);
                *p = this.polarity[fluid[i] as usize];
            });
        }
        let mut dcdt = std::mem::take(&mut self.dcdt);
        let mut wsum = std::mem::take(&mut self.wsum);
        let (dd, pp, ev) = (&d, &pol, &self.evolved);
        dcdt.par_chunks_mut(nf).zip(wsum.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(|(i, (out, ws))| {
            out.iter_mut().for_each(|v| *v = 0.0);
            *ws = 0.0;
            let ci = &c[i * nf..(i + 1) * nf];
            let (di, pi) = (dd[i], pp[i]);
            let inv_rho_i = 1.0 / rho[i];
            for &j in nbr.of(i) {
                let j = j as usize;
                let dj = dd[j];
                if j == i || pp[j] != pi || di + dj <= 0.0 {
                    continue;
                }
                let r = dom.delta(&x[i], &x[j]);
                let r2 = r.norm_squared();
                let f = kernel.fk::<K>(r2.sqrt()) * r2 / (r2 + eta2);
                // w_ij >= 0: f is negative inside the support.
                let w = -mass(j) * inv_rho_i / rho[j] * (4.0 * di * dj / (di + dj)) * f;
                *ws += w;
                let cj = &c[j * nf..(j + 1) * nf];
                for &k in ev {
                    out[k] += w * (cj[k] - ci[k]);
                }
            }
        });
        self.d = d;
        self.pol = pol;
        let wmax = wsum.par_iter().copied().reduce(|| 0.0, f64::max);
        self.dcdt = dcdt;
        self.wsum = wsum;
        if wmax > 0.0 {
            1.0 / wmax
        } else {
            f64::INFINITY
        }
    }

    /// `C += dt dC/dt` for the evolved fractions; the last of each group is
    /// 1 minus the others (0 for particles of the other polarity).
    pub fn integrate(&self, dt: f64, fluid: &[u8], c: &mut [f64]) {
        let nf = self.nf;
        let dcdt = &self.dcdt;
        c.par_chunks_mut(nf).zip(dcdt.par_chunks(nf)).zip(fluid.par_iter()).with_min_len(CHUNK).for_each(
            |((ci, di), &f)| {
                let pol = self.polarity[f as usize];
                let last = self.last_of_group[f as usize];
                let mut others = 0.0;
                for k in 0..nf {
                    if self.polarity[k] == pol && self.evolve[k] {
                        ci[k] += dt * di[k];
                        others += ci[k];
                    }
                }
                ci[last] = 1.0 - others;
            },
        );
    }
}
