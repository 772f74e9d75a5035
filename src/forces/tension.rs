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

use super::Local;
use crate::scene::{Fluid, KernelKind, TensionModel};
use crate::sph::domain::Domain;
use crate::sph::hash::{NeighborLists, CHUNK};
use crate::sph::kernel::{Kernel, CUBIC, PAPER, WENDLAND};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Akinci et al. 2013's cohesion spline with support `s`: attractive for
/// `r > s / 2` (and most of the inner half), repulsive near 0.
#[inline(always)]
pub fn cohesion(r: f64, s: f64) -> f64 {
    Spline::new(s).at(r)
}

/// The cohesion spline's constants for one support, worked out once (per
/// pair they were a division and two powers).
#[derive(Debug, Clone, Copy)]
pub struct Spline {
    s: f64,
    c: f64,
    inner: f64,
}

impl Spline {
    pub fn new(s: f64) -> Spline {
        Spline { s, c: 32.0 / (PI * s.powi(9)), inner: s.powi(6) / 64.0 }
    }

    #[inline(always)]
    pub fn at(&self, r: f64) -> f64 {
        let s = self.s;
        if r >= s {
            return 0.0;
        }
        let t = (s - r) * r;
        let t3 = t * t * t;
        if 2.0 * r > s {
            self.c * t3
        } else {
            self.c * (2.0 * t3 - self.inner)
        }
    }
}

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

/// The pairwise model's terms for one step, summed by the force loop:
/// particle `i` gets `(scale / m_i) (F + sigma_i / 2 W)` with
/// `F = -sum_j sigma_ij C(r) r / |r|` over its fluid neighbours and
/// `W = -sum_b (V_b / V) C(r) r / |r|` over its walls (when `sigma_i > 0`).
#[derive(Debug, Clone, Copy)]
pub struct PairSum<'a> {
    sig: &'a [f64],
    interface: f64,
    spline: Spline,
    volume: f64,
    scale: f64,
}

impl PairSum<'_> {
    /// Particle `i`'s mixture tension.
    #[inline(always)]
    pub fn sigma(&self, i: usize) -> f64 {
        self.sig[i]
    }

    /// The term of fluid neighbour `j` (`r = x_i - x_j`), 0 outside the
    /// support and at coincident points.
    #[inline(always)]
    pub fn fluid(&self, me: &Local, si: f64, o: &Local, j: usize, r: &Vector3<f64>) -> Vector3<f64> {
        let (s, rr) = (self.spline.s, r.norm());
        if rr >= s || rr < 1e-9 * s {
            return Vector3::zeros();
        }
        let sij = if o.pol == me.pol { 0.5 * (si + self.sig[j]) } else { 0.5 * (si + self.sig[j] - self.interface) };
        -r * (sij * self.spline.at(rr) / rr)
    }

    /// The term of a wall particle of volume `vol` at `r = x_i - x_b`.
    #[inline(always)]
    pub fn wall(&self, r: &Vector3<f64>, vol: f64) -> Vector3<f64> {
        let (s, rr) = (self.spline.s, r.norm());
        if rr >= s || rr < 1e-9 * s {
            return Vector3::zeros();
        }
        -r * (vol / self.volume * self.spline.at(rr) / rr)
    }

    /// The acceleration from the fluid and wall sums of particle `i`.
    #[inline(always)]
    pub fn finish(&self, fluid: Vector3<f64>, wall: Vector3<f64>, si: f64, mass: f64) -> Vector3<f64> {
        let mut sum = fluid;
        if si > 0.0 {
            sum += wall * (0.5 * si);
        }
        sum * (self.scale / mass)
    }
}

/// The colour-gradient threshold of the paper model, `|n| s`.
const PAPER_THRESHOLD: f64 = 0.4;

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
    /// inside the force loop (`Solver::particle_accel`), which already visits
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

    fn colour_field<const K: u8>(&mut self, inp: &Inputs) {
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

/// For unit pair strength and unit volumes on the cubic lattice of spacing
/// `dx` split by a plane between two rows: the work per area to separate
/// the halves, `sum_pairs int_r^s C`, and their pull per area,
/// `sum_pairs C(r) |r_z| / r`.
fn half_space(s: f64, dx: f64) -> (f64, f64) {
    // int_r^s C by Simpson's rule (C is a polynomial on each half).
    let integral = |r: f64| -> f64 {
        let n = 400;
        let hgt = (s - r) / n as f64;
        let mut sum = cohesion(r, s) + cohesion(s, s);
        for k in 1..n {
            let w = if k % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * cohesion(r + k as f64 * hgt, s);
        }
        sum * hgt / 3.0
    };
    let m = (s / dx).ceil() as i64 + 1;
    let (mut work, mut pull) = (0.0, 0.0);
    for k in 0..=m {
        // Particle above the plane at height (k + 1/2) dx; partners below.
        for a in -m..=m {
            for b in -m..=m {
                for l in 0..=m {
                    let dz = (k + l + 1) as f64 * dx;
                    let r = ((a * a + b * b) as f64 * dx * dx + dz * dz).sqrt();
                    if r < s {
                        work += integral(r);
                        pull += cohesion(r, s) * dz / r;
                    }
                }
            }
        }
    }
    (work / (dx * dx), pull / (dx * dx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cohesion_spline_shape() {
        let s = 0.02;
        // Repulsive at contact, attractive beyond, zero at the support.
        assert!(cohesion(0.001 * s, s) < 0.0);
        assert!(cohesion(0.5 * s, s) > 0.0);
        assert!(cohesion(0.75 * s, s) > 0.0);
        assert_eq!(cohesion(s, s), 0.0);
        // The two branches meet at r = s / 2.
        let e = 1e-9 * s;
        let (lo, hi) = (cohesion(0.5 * s - e, s), cohesion(0.5 * s + e, s));
        assert!((hi - lo).abs() < 1e-6 * hi, "{lo} vs {hi}");
    }

    #[test]
    fn half_space_work_matches_continuum() {
        // The lattice sum of the separation work tends to the continuum
        // integral pi / 4 int_0^s r^4 C(r) dr (per unit volume squared) as
        // the lattice refines.
        let s = 1.0;
        let n = 20000;
        let dr = s / n as f64;
        let cont: f64 =
            (0..n).map(|k| (k as f64 + 0.5) * dr).map(|r| r.powi(4) * cohesion(r, s) * dr).sum::<f64>() * PI / 4.0;
        let (w, _) = half_space(s, s / 12.0);
        let dx: f64 = s / 12.0;
        let w = w * dx.powi(6);
        assert!((w / cont - 1.0).abs() < 0.02, "lattice {w} vs continuum {cont}");
    }
}
