//! Surface tension (liquid against air), interface tension (between the
//! polar and the non-polar group) and wetting, in two models
//! (`solver.tension_model`).
//!
//! ## `pairwise` (default): cohesion calibrated to sigma
//!
//! Every pair of particles within the support `s` attracts (and, closer
//! than about `s / 3`, repels) along the line of centres, with Akinci et
//! al. 2013's cohesion spline `C(r)`:
//!
//! ```text
//! a_i = -(V^2 / m_i) sum_j k_ij C(|r_ij|) r_ij / |r_ij|,   k_ij = sigma_ij / (V^2 S)
//! ```
//!
//! (`V` the particles' rest volume). The force is antisymmetric, so it
//! conserves momentum. In a pair-force fluid the surface tension is half the
//! work per area to pull two half-spaces apart (Kirkwood & Buff 1949;
//! Tartakovsky & Panchenko 2016 for SPH); `S` is that work for unit
//! strength, summed over the lattice the particles start on (`half_space`),
//! so `sigma_ij` *is* the tension a flat surface of such pairs has. A
//! droplet then holds Laplace's pressure jump `2 sigma / R`, checked in
//! `validate::laplace` (not a fit: `S` comes from the flat lattice alone).
//!
//! Pair coefficients, from the tensions a scene gives (`fluid.surface_tension`,
//! the fraction-weighted mixture within a particle, and `interface.tension`):
//! - same polarity group: `sigma_ij = (sigma_i + sigma_j) / 2`;
//! - across groups: `sigma_ij = (sigma_i + sigma_j - sigma_I) / 2`, so a flat
//!   interface has tension `sigma_A + sigma_B - 2 sigma_ij = sigma_I`
//!   (negative `sigma_ij` repels); with the three tensions the spreading
//!   coefficient `sigma_A - sigma_B - sigma_I` decides between an oil lens
//!   and a spreading film without further parameters;
//! - wall particles (standing for liquid of the particle's own kind) attract
//!   with `sigma_i / 2`: the work of adhesion `sigma (1 + cos theta)` of a
//!   90 degree contact angle, neutral wetting.
//!
//! The bulk of a cohesive liquid sits under a small cohesive pressure
//! (`flat_pull`, the pull of one half-space on the other per area); the
//! equation of state carries it, and it is the same at every curvature, so
//! the Laplace jump is measured above it.
//!
//! ## `paper`: Müller et al. 2003's colour field, as in Liu et al. 2011
//!
//! `c = sum_j V_j W_ij`, `n = grad c`, `kappa = -lap c / |n|`,
//! `f = sigma kappa n` where `|n| s > 0.4` (the outer particle row), and
//! for the interface the same with `c = 1` polar, `0` non-polar. At a free
//! surface the colour Laplacian is not zero even where the surface is flat
//! (the kernel is cut off by the surface), so this model pulls a flat surface
//! in and gives a droplet several times Laplace's pressure; it is kept so the
//! paper's scenes run as printed.
//!
//! Stability: the capillary wave limit `dt <= 0.25 sqrt(rho h^3 / (2 pi
//! sigma))` (Brackbill et al. 1992) joins the adaptive step.
//!
//! (docs/method.md#surface-tension)

mod akinci;
mod muller;

pub use akinci::{cohesion, PairSum, Spline};

use super::Local;
use crate::scene::{Fluid, KernelKind, TensionModel};
use crate::sph::domain::Domain;
use crate::sph::hash::{NeighborLists, CHUNK};
use crate::sph::kernel::{Kernel, CUBIC, PAPER, WENDLAND};
use akinci::half_space;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Per-scene tension constants and buffers; present only when some fluid
/// has a surface tension or the scene an interface tension.
#[derive(Debug, Clone)]
pub struct Tension {
    /// Surface tension per fluid, N/m.
    pub sigma: Vec<f64>,
    /// Interface tension between the polarity groups, N/m.
    pub interface: f64,
    pub model: TensionModel,
    /// Rest volume of every particle (all masses are `rho0 / lattice_sum`).
    volume: f64,
    /// Pair strength per unit tension, `1 / (V^2 S)`.
    per_sigma: f64,
    /// Unit-strength half-space pull per area (`flat_pull`).
    pull: f64,
    /// Per-particle mixture tension.
    sig: Vec<f64>,
    n: Vec<Vector3<f64>>,
    ni: Vec<Vector3<f64>>,
    lapc: Vec<f64>,
    lapci: Vec<f64>,
    /// The `paper` model's tension acceleration per particle, from the last
    /// `compute`.
    pub acc: Vec<Vector3<f64>>,
}

/// What the tension passes read of the solver's state.
pub struct Inputs<'a> {
    pub kernel: &'a Kernel,
    pub domain: Domain,
    pub local: &'a [Local],
    pub fluid: &'a [u8],
    /// Mass fractions (`nf` per particle) or empty.
    pub c: &'a [f64],
    pub nf: usize,
    pub nbr: &'a NeighborLists,
    pub bnbr: &'a NeighborLists,
    pub bx: &'a [Vector3<f64>],
    pub bvol: &'a [f64],
}

impl Tension {
    /// The tension of `fluids` (their `surface_tension`) and of the
    /// interface between the polarity groups (`interface`), in `model`;
    /// `None` when every tension is 0.
    pub fn new(fluids: &[Fluid], interface: f64, model: TensionModel, kernel: &Kernel, dx: f64) -> Option<Tension> {
        let sigma: Vec<f64> = fluids.iter().map(|f| f.surface_tension).collect();
        if sigma.iter().all(|&s| s == 0.0) && interface == 0.0 {
            return None;
        }
        let volume = 1.0 / kernel.lattice_sum(dx);
        let (work, pull) = half_space(kernel.s, dx);
        Some(Tension {
            sigma,
            interface,
            model,
            volume,
            per_sigma: 2.0 / (volume * volume * work),
            pull: 2.0 * pull / work,
            sig: Vec::new(),
            n: Vec::new(),
            ni: Vec::new(),
            lapc: Vec::new(),
            lapci: Vec::new(),
            acc: Vec::new(),
        })
    }

    /// The largest tension coefficient (for the capillary limit).
    pub fn sigma_max(&self) -> f64 {
        self.sigma.iter().copied().fold(self.interface, f64::max)
    }

    /// The capillary time-step limit for the smallest rest density `rho`.
    pub fn limit(&self, h: f64, rho: f64) -> f64 {
        let s = self.sigma_max();
        if s > 0.0 {
            0.25 * (rho * h * h * h / (2.0 * PI * s)).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// The cohesive pressure of the bulk of a liquid of tension `sigma`
    /// (pairwise model): the pull per area of one lattice half-space on the
    /// other.
    pub fn flat_pull(&self, sigma: f64) -> f64 {
        sigma * self.pull
    }

    /// Each particle's mixture tension, then the `paper` model's
    /// accelerations into `self.acc`. The `pairwise` model's pair sums run
    /// inside the force loop (`solver::accel`), which already visits
    /// every pair with its distance: it gets them from the returned
    /// [`PairSum`] (a separate pass cost as much as the forces themselves).
    pub fn compute(&mut self, inp: &Inputs) -> Option<PairSum<'_>> {
        let n = inp.local.len();
        let nf = inp.nf;
        self.sig.resize(n, 0.0);
        let sigma = &self.sigma;
        self.sig.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, s)| {
            *s = if nf > 0 {
                inp.c[i * nf..(i + 1) * nf].iter().zip(sigma).map(|(c, s)| c * s).sum()
            } else {
                sigma[inp.fluid[i] as usize]
            };
        });
        match self.model {
            TensionModel::Pairwise => {
                let v = self.volume;
                Some(PairSum {
                    sig: &self.sig,
                    interface: self.interface,
                    spline: Spline::new(inp.kernel.s),
                    volume: v,
                    scale: self.per_sigma * v * v,
                })
            }
            TensionModel::Paper => {
                self.acc.resize(n, Vector3::zeros());
                match inp.kernel.kind {
                    KernelKind::Cubic => self.colour_field::<CUBIC>(inp),
                    KernelKind::Wendland => self.colour_field::<WENDLAND>(inp),
                    KernelKind::Paper => self.colour_field::<PAPER>(inp),
                }
                None
            }
        }
    }
}
