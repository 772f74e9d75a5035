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
//!
//! The dissolved gas diffuses by the same pair weight between every pair
//! of liquid particles (Cleary et al. 2007, eq. 8), summed in the force
//! pass beside the fractions (`solver::accel`; docs/method.md#mixing,
//! docs/method.md#dissolved-gas).

use crate::scene::Fluid;
use crate::sph::hash::CHUNK;
use rayon::prelude::*;

/// `llsph_diffusion`'s pair weight `w_ij = m_j / (rho_i rho_j) D_ij |F_ij|`
/// with `D_ij = 4 D_i D_j / (D_i + D_j)` and the guarded gradient factor
/// `F_ij = r^2 f / (r^2 + eta^2)` (`f = W'(r) / r`, negative in the support):
/// the fraction rate of `i` is `sum_j w_ij (C_j - C_i)`. The solver evaluates
/// it inside its force loop, which already has `F_ij` for Morris viscosity,
/// so mixing costs little more than reading the neighbour's fractions.
#[inline(always)]
pub fn llsph_weight(m_j: f64, inv_rho_i: f64, inv_rho_j: f64, d_i: f64, d_j: f64, f_ij: f64) -> f64 {
    // Equal coefficients (the common case) need no division.
    let d_ij = if d_i == d_j { 2.0 * d_i } else { 4.0 * d_i * d_j / (d_i + d_j) };
    -m_j * inv_rho_i * inv_rho_j * d_ij * f_ij
}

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
}

impl Mixing {
    /// The mixing of `fluids` (the scene's `[[fluid]]`), or `None` when no
    /// polarity group holds two fluids of which one diffuses.
    pub fn new(fluids: &[Fluid]) -> Option<Mixing> {
        let nf = fluids.len();
        let polarity: Vec<i8> = fluids.iter().map(|f| f.polarity).collect();
        let diffusion: Vec<f64> = fluids.iter().map(|f| f.diffusion).collect();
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
    pub fn d_of(&self, c: &[f64]) -> f64 {
        c.iter().zip(&self.diffusion).map(|(c, d)| c * d).sum()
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
