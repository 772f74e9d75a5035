//! The gas's side of the coupling: nucleation sites sampled on the solids
//! collecting dissolved gas and releasing bubbles, bubbles growing from the
//! gas around them (eq. 8's weight, or a sphere's boundary layer), and what
//! each takes from the particles near it (docs/method.md#nucleation,
//! docs/method.md#bubble-growth).

use nalgebra::Vector3;
use rayon::prelude::*;

use super::super::lattice::{Corners, Lattice, CHANNELS, GAS, NONE, PRESENCE};
use super::super::motion::{self, LiquidAt};
use super::super::{radius, uniform};
use super::liquid::{solid_normal, solid_presence};
use super::System;
use crate::scene::GrowthLaw;
use crate::solver::Solver;

const SITE_X: u64 = 11;
const SITE_RADIUS: u64 = 12;

/// Nucleation sites: position in the liquid next to a solid, the solid's
/// outward normal and distance there, the gas collected, bubbles released.
/// A site rides with its solid: `x` is `base` plus the solid's offset now
/// (solids translate, so the normal and distance stay).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sites {
    pub x: Vec<Vector3<f64>>,
    pub normal: Vec<Vector3<f64>>,
    pub wall: Vec<f64>,
    pub held: Vec<f64>,
    pub released: Vec<u32>,
    /// The solid each site is on, and where the site is at offset zero.
    pub owner: Vec<u32>,
    pub base: Vec<Vector3<f64>>,
}

/// The m^3 of liquid per second a sphere of radius `r` moving at `slip`
/// through the liquid clears of a gas of molecular diffusivity `dm` (a
/// gas-free surface): `pi d Sh dm` (the flux `Sh dm c / d` over the area
/// `pi d^2`), with the Sherwood number of Ranz and Marshall (1952),
/// `Sh = 2 + 0.6 Re^1/2 Sc^1/3`. At rest `Sh = 2`, so `dV/dt = 4 pi r dm c`:
/// the quasi-steady diffusion to a sphere of Epstein and Plesset (1950).
pub fn sphere_clearance(r: f64, slip: f64, l: &LiquidAt, dm: f64) -> f64 {
    let d = 2.0 * r;
    let re = d * slip * l.density / l.viscosity;
    let sc = l.viscosity / (l.density * dm);
    let sh = 2.0 + 0.6 * re.sqrt() * sc.cbrt();
    std::f64::consts::PI * d * sh * dm
}

/// `|F| = -min(r^2 f(r) / (r^2 + eta^2), 0)` of eq. 8 at distance^2 `r2`.
fn guarded_f(s: &Solver, eta2: f64, r2: f64) -> f64 {
    -(r2 * s.kernel.f(r2.sqrt()) / (r2 + eta2)).min(0.0)
}

/// `I = integral of |F(r)| d^3 r` over the kernel's support (eq. 8's
/// guarded gradient factor), by the midpoint rule on 4096 shells.
pub(super) fn sink_integral(s: &Solver, eta2: f64) -> f64 {
    let n = 4096;
    let dr = s.kernel.s / n as f64;
    (0..n)
        .map(|k| {
            let r = (k as f64 + 0.5) * dr;
            let r2 = r * r;
            4.0 * std::f64::consts::PI * r2 * guarded_f(s, eta2, r2) * dr
        })
        .sum()
}

/// Sites at `density` per m^3 of the wall region, the layer `depth` deep
/// along every solid: uniform draws in the solids' bounding box grown by
/// the depth, kept where the distance to a solid is in (0, depth]. A site
/// drawn deeper than one spacing is moved along the wall's normal into the
/// layer one spacing deep, at the same fraction of it (distance
/// `d dx / depth`), and kept if it lands there: a site sits on the wall and
/// drinks from the liquid touching it, whatever the region's depth.
pub(super) fn sample_sites(s: &Solver, density: f64, depth: f64, seed: u64, nucleates: &[bool]) -> Sites {
    let mut sites = Sites::default();
    if density <= 0.0 || s.boundary.is_empty() {
        return sites;
    }
    let dx = s.spacing;
    // The solids' own bounds, where they stand now: their particles lie
    // inside, half a spacing or more from the surface, so a box around
    // those would cut the outer part of the region.
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for (k, shape) in s.boundary.shapes.iter().enumerate() {
        let (a, b) = shape.bounds();
        let o = s.boundary.offset_of(k);
        lo = lo.inf(&(a + o));
        hi = hi.sup(&(b + o));
    }
    let grow = depth.max(dx);
    lo -= Vector3::repeat(grow);
    hi += Vector3::repeat(grow);
    let ext = hi - lo;
    let count = (density * ext.x * ext.y * ext.z).round() as u64;
    let nucleating =
        |p: &Vector3<f64>| solid_normal(s, p).filter(|&(d, _, k)| d > 0.0 && nucleates.get(k).copied().unwrap_or(true));
    for k in 0..count {
        let u = |a: u64| uniform(seed, (k & 0xffff_ffff) as u32, k >> 32, SITE_X + 16 * a);
        let mut p = lo + Vector3::new(u(0) * ext.x, u(1) * ext.y, u(2) * ext.z);
        let Some(mut found) = nucleating(&p) else { continue };
        if found.0 > depth {
            continue;
        }
        if depth > dx {
            p -= found.1 * (found.0 * (1.0 - dx / depth));
            let Some(moved) = nucleating(&p) else { continue };
            found = moved;
        }
        let (d, n, owner) = found;
        if d <= dx {
            sites.x.push(p);
            sites.normal.push(n);
            sites.wall.push(d);
            sites.held.push(0.0);
            sites.released.push(0);
            sites.owner.push(owner as u32);
            sites.base.push(p - s.boundary.offset_of(owner));
        }
    }
    sites
}

impl System {
    /// Guarded gradient factor `|F|` of eq. 8 at distance^2 `r2`.
    fn f_abs(&self, s: &Solver, r2: f64) -> f64 {
        guarded_f(s, self.eta2, r2)
    }

    /// Weight `w = 2 D dx^3 |F| / rho_j` with which a gas-free sink (a site
    /// or a bubble) at distance^2 `r2` drinks from particle `j`.
    fn sink_weight(&self, s: &Solver, r2: f64, j: usize) -> f64 {
        2.0 * self.settings.gas_diffusion * self.volume * self.f_abs(s, r2) / s.rho[j].max(1e-12)
    }

    /// Move gas from the particles near `p` into a sink; returns the amount.
    /// `near` holds the particles around the sink and their distances^2.
    fn drink(&self, s: &Solver, gas: &mut [f64], near: &[(u32, f64)], dt: f64) -> f64 {
        let mut got = 0.0;
        for &(j, r2) in near {
            let j = j as usize;
            let w = self.sink_weight(s, r2, j);
            let take = gas[j] * (1.0 - (-w * dt).exp());
            gas[j] -= take;
            got += take * self.volume;
        }
        got
    }

    /// Nucleation: each site the liquid covers collects gas from the
    /// particles near it, and releases a bubble of a drawn radius whenever it
    /// holds enough.
    pub(super) fn nucleate(&mut self, s: &mut Solver, dt: f64) {
        if self.sites.x.is_empty() {
            return;
        }
        if s.boundary.moving() {
            let (sites, offset) = (&mut self.sites, &s.boundary.offset);
            for (x, (b, &o)) in sites.x.iter_mut().zip(sites.base.iter().zip(&sites.owner)) {
                *x = b + offset[o as usize];
            }
        }
        let (rmin, rmax) = (self.settings.nucleation_radius[0], self.settings.nucleation_radius[1]);
        // The SPH presence at each site (the wall counted as filled) and
        // the particles around the ones the liquid covers, in parallel; the
        // drinking itself in site order, as neighbouring sites share
        // particles.
        let near: Vec<Option<Vec<(u32, f64)>>> = self
            .sites
            .x
            .par_iter()
            .zip(&self.sites.wall)
            .map(|(at, &wall)| {
                let mut list = Vec::new();
                s.for_each_near_point(at, |j, r2| list.push((j as u32, r2)));
                // In index order, whatever order the solver's hash visits
                // (DFSPH's and WCSPH's differ), so the sums are the same.
                list.sort_unstable_by_key(|e| e.0);
                let presence =
                    list.iter().fold(solid_presence(wall, s.kernel.s), |p, &(_, r2)| p + self.volume * s.kernel.w2(r2));
                (presence >= self.params.dry_below).then_some(list)
            })
            .collect();
        let mut gas = std::mem::take(&mut s.p.gas);
        for (k, near) in near.iter().enumerate() {
            let Some(near) = near else { continue };
            let at = self.sites.x[k];
            let got = self.drink(s, &mut gas, near, dt);
            self.sites.held[k] += got;
            loop {
                let u = uniform(self.settings.seed, k as u32, self.sites.released[k] as u64, SITE_RADIUS);
                let r = rmin + (rmax - rmin) * u;
                let need = motion::volume(r);
                if self.sites.held[k] < need {
                    break;
                }
                self.sites.held[k] -= need;
                self.sites.released[k] += 1;
                let x = at + self.sites.normal[k] * (r - self.sites.wall[k]);
                self.bubbles.push(x, Vector3::zeros(), need);
            }
        }
        s.p.gas = gas;
    }

    /// Growth through the lattice. A wet bubble drinks at the rate `k c`
    /// (m^3 of gas per second) with `c` the dissolved gas fraction around
    /// it and `k` the liquid volume per second its growth law clears, times
    /// the liquid presence: like a site, `2 D I dx^3 / rho_0` with `I` the
    /// integral of eq. 8's `|F|` over the kernel's support (what a gas-free
    /// sink gathers from a full neighbourhood of particles holding `c`), or
    /// a sphere's boundary layer (`sphere_clearance`). The bubbles' demands
    /// `k` are spread onto the nodes by their trilinear weights; node `n`,
    /// holding the gas `G_n` of the liquid volume `V_n` shared onto it,
    /// gives up `G_n (1 - exp(-D_n dt / V_n))` to its
    /// bubbles by demand, and each particle loses that same fraction of its
    /// share in the node. Every particle therefore gives at most what it
    /// holds, and what the particles give is what the bubbles get, whatever
    /// the order or thread count.
    pub(super) fn grow(
        &mut self,
        s: &mut Solver,
        lattice: &Lattice,
        at: &[(LiquidAt, f64)],
        corners: &[Corners],
        dt: f64,
    ) {
        let wet: Vec<usize> = (0..self.bubbles.len()).filter(|&i| !self.bubbles.dry[i]).collect();
        if wet.is_empty() {
            return;
        }
        let demand: Vec<f64> = wet
            .par_iter()
            .map(|&i| {
                let (l, presence) = at[i];
                if presence <= 0.0 {
                    return 0.0;
                }
                let clears = match self.settings.growth_law {
                    GrowthLaw::Particle => self.drink_rate / l.density,
                    GrowthLaw::Sphere => {
                        let slip = (self.bubbles.v[i] - l.velocity).norm();
                        sphere_clearance(radius(self.bubbles.gas[i]), slip, &l, self.settings.gas_diffusivity)
                    }
                };
                clears * presence.min(1.0)
            })
            .collect();
        let mut node_demand = vec![0.0; lattice.nodes()];
        for (&i, k) in wet.iter().zip(&demand) {
            for &(n, w) in &corners[i] {
                if n != NONE {
                    node_demand[n as usize] += k * w;
                }
            }
        }
        let cube3 = lattice.cube.powi(3);
        // The fraction each node gives up, and the gas it gives.
        let (fraction, given): (Vec<f64>, Vec<f64>) = node_demand
            .par_iter()
            .enumerate()
            .map(|(n, &d)| {
                let v = lattice.values[n * CHANNELS..(n + 1) * CHANNELS].as_ref();
                let volume = v[PRESENCE] * cube3;
                if d <= 0.0 || volume <= 0.0 {
                    return (0.0, 0.0);
                }
                let a = 1.0 - (-d * dt / volume).exp();
                (a, a * v[GAS] / d)
            })
            .unzip();
        let got: Vec<f64> = wet
            .par_iter()
            .zip(&demand)
            .map(|(&i, k)| if *k > 0.0 { k * Lattice::read(&given, &corners[i]) } else { 0.0 })
            .collect();
        for (&i, g) in wet.iter().zip(got) {
            self.bubbles.gas[i] += g;
        }
        s.p.gas.par_iter_mut().zip(s.p.x.par_iter()).for_each(|(g, x)| {
            let a = Lattice::read(&fraction, &lattice.corners(x));
            *g -= *g * a;
        });
    }
}
