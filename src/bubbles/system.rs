//! The bubbles of a scene coupled to its SPH liquid (Cleary et al. 2007,
//! §3.4-3.6): dissolved gas diffusing through the liquid (eq. 8),
//! nucleation sites on the solids collecting it and releasing bubbles,
//! bubbles growing from it, and the bubble step of `mod.rs` against the
//! interpolated liquid.
//!
//! Gas is counted as the volume of free gas at ambient pressure, m^3: a
//! particle holds `G dx^3`, a site what it has collected, a bubble its
//! volume. Every transfer moves an amount from one holder to another, so
//! the total (with what burst) stays constant to round-off.
//!
//! A site or a bubble drinks like an SPH particle of the same size holding
//! no gas: particle `j` near it loses `G_j (1 - exp(-w dt))` of its gas, with
//! the weight `w = 2 D dx^3 |F| / rho_j` of eq. 8 (`F = r^2 f(r) / (r^2 +
//! eta^2)`, `f = W'(r) / r`), never more than it holds.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::motion::{self, LiquidAt};
use super::{radius, uniform, Bubbles, Liquid, Params};
use crate::mixing::llsph_weight;
use crate::scene::{BubbleSettings, Scene};
use crate::sph::hash::SpatialHash;
use crate::sph::Solver;
use crate::surface::field::{split, FieldInput, Grid};

const SITE_X: u64 = 11;
const SITE_RADIUS: u64 = 12;

/// Nucleation sites: position in the liquid next to a solid, the solid's
/// outward normal and distance there, the gas collected, bubbles released.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sites {
    pub x: Vec<Vector3<f64>>,
    pub normal: Vec<Vector3<f64>>,
    pub wall: Vec<f64>,
    pub held: Vec<f64>,
    pub released: Vec<u32>,
}

/// Bubbles, sites and their settings for one scene.
pub struct System {
    pub params: Params,
    pub settings: BubbleSettings,
    pub bubbles: Bubbles,
    pub sites: Sites,
    /// Steps taken (numbers the random draws).
    pub steps: u64,
    hash: SpatialHash,
    grow_hash: SpatialHash,
    volume: f64,
    eta2: f64,
}

/// What the bubbles see of the solver's liquid.
struct View<'a> {
    s: &'a Solver,
    grid: &'a Grid,
}

/// Signed distance to the nearest solid, its outward normal (central
/// differences of the distance) and the solid's index.
fn solid_normal(s: &Solver, p: &Vector3<f64>) -> Option<(f64, Vector3<f64>, usize)> {
    if s.boundary.is_empty() {
        return None;
    }
    let (d, k) = s.boundary.nearest(p)?;
    let e = 1e-6;
    let g = Vector3::new(
        s.boundary.distance(&(p + Vector3::x() * e)) - s.boundary.distance(&(p - Vector3::x() * e)),
        s.boundary.distance(&(p + Vector3::y() * e)) - s.boundary.distance(&(p - Vector3::y() * e)),
        s.boundary.distance(&(p + Vector3::z() * e)) - s.boundary.distance(&(p - Vector3::z() * e)),
    );
    let n = g.norm();
    (n > 0.0).then(|| (d, g / n, k))
}

/// Channels sampled onto the grid: presence, momentum-like velocity sums,
/// rest density and viscosity sums.
const CHANNELS: usize = 6;

/// Sample the liquid once onto a lattice of the particle spacing (the
/// sparse, deterministic colour-field grid of `surface::field`, with the
/// particle's velocity, rest density and viscosity as extra channels): a
/// bubble then reads 8 nodes instead of searching the particles.
fn liquid_grid(s: &Solver, volume: f64) -> Grid {
    let x: Vec<[f64; 3]> = s.p.x.iter().map(|p| [p.x, p.y, p.z]).collect();
    let share: Vec<f32> = (0..s.p.len())
        .flat_map(|j| {
            let f = &s.fluids[s.p.fluid[j] as usize];
            let v = s.p.v[j];
            [1.0, v.x as f32, v.y as f32, v.z as f32, f.eos.rho0 as f32, f.mu as f32]
        })
        .collect();
    let input = FieldInput { x: &x, share: &share, materials: CHANNELS, volume };
    Grid::build(&input, s.spacing, s.kernel.s, f32::INFINITY)
}

impl View<'_> {
    /// Trilinear read of every channel at `p`.
    fn sample(&self, p: &Vector3<f64>) -> [f64; CHANNELS] {
        let c = self.grid.cube;
        let q = [p.x / c, p.y / c, p.z / c];
        let base = q.map(|v| v.floor() as i32);
        let t = [0, 1, 2].map(|a| q[a] - base[a] as f64);
        let mut out = [0.0; CHANNELS];
        for corner in 0..8i32 {
            let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
            let w: f64 = (0..3).map(|a| if o[a] == 1 { t[a] } else { 1.0 - t[a] }).product();
            if w == 0.0 {
                continue;
            }
            let (key, l) = split([base[0] + o[0], base[1] + o[1], base[2] + o[2]]);
            if let Some(b) = self.grid.block(&key) {
                for (k, o) in out.iter_mut().enumerate() {
                    *o += w * self.grid.f[b][l * CHANNELS + k] as f64;
                }
            }
        }
        out
    }
}

impl Liquid for View<'_> {
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64) {
        let f = self.sample(p);
        let w = f[0];
        if w <= 1e-9 {
            return (LiquidAt { velocity: Vector3::zeros(), density: 0.0, viscosity: 0.0 }, 0.0);
        }
        (LiquidAt { velocity: Vector3::new(f[1], f[2], f[3]) / w, density: f[4] / w, viscosity: f[5] / w }, w)
    }
    fn solid(&self, p: &Vector3<f64>) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        let (d, n, k) = solid_normal(self.s, p)?;
        Some((d, n, self.s.boundary.velocity_of(k)))
    }
}

impl System {
    /// The scene's bubble system, `None` without `[bubbles]`.
    pub fn new(scene: &Scene, s: &Solver) -> Option<System> {
        let b = scene.bubbles.clone()?;
        let params = Params {
            gravity: Vector3::from(scene.scene.gravity),
            gas_density: b.gas_density,
            restitution: b.collision_coefficient,
            stiffness: b.collision_stiffness,
            cohesion: b.cohesion_stiffness,
            breakage: b.breakage,
            coalescence: b.coalescence,
            splitting: b.splitting,
            half_life: b.burst_half_life,
            seed: b.seed,
            ..Params::default()
        };
        let dx = s.spacing;
        // Sites stay where they were sampled, so moving solids get none.
        let nucleates: Vec<bool> = scene.solids.iter().map(|sd| sd.nucleation && sd.motion.is_none()).collect();
        let sites = sample_sites(s, b.nucleation_density, dx, b.seed, &nucleates);
        Some(System {
            params,
            settings: b,
            bubbles: Bubbles::default(),
            sites,
            steps: 0,
            hash: SpatialHash::new(1.0),
            grow_hash: SpatialHash::new(1.0),
            volume: dx * dx * dx,
            eta2: 0.01 * s.kernel.h * s.kernel.h,
        })
    }

    /// Gas (m^3 of free gas): dissolved, held by sites, in bubbles, burst.
    pub fn ledger(&self, s: &Solver) -> [f64; 4] {
        [
            s.p.gas.iter().sum::<f64>() * self.volume,
            self.sites.held.iter().sum(),
            self.bubbles.gas_total(),
            self.bubbles.burst,
        ]
    }

    /// Guarded gradient factor `|F|` of eq. 8 at distance^2 `r2`.
    fn f_abs(&self, s: &Solver, r2: f64) -> f64 {
        let r = r2.sqrt();
        -(r2 * s.kernel.f(r) / (r2 + self.eta2)).min(0.0)
    }

    /// Weight `w = 2 D dx^3 |F| / rho_j` with which a gas-free sink (a site
    /// or a bubble) at distance^2 `r2` drinks from particle `j`.
    fn sink_weight(&self, s: &Solver, r2: f64, j: usize) -> f64 {
        2.0 * self.settings.gas_diffusion * self.volume * self.f_abs(s, r2) / s.rho[j].max(1e-12)
    }

    /// Diffuse the dissolved gas over `dt` (eq. 8), in as many sub-steps as
    /// its stability bound needs.
    fn diffuse(&self, s: &mut Solver, dt: f64) {
        let d = self.settings.gas_diffusion;
        let n = s.p.len();
        if d <= 0.0 || n == 0 {
            return;
        }
        // Pair weights once for the step (positions are fixed within it).
        let rows: Vec<Vec<(u32, f64)>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut row = Vec::new();
                let mi_rho = 1.0 / s.rho[i].max(1e-12);
                s.for_each_neighbour(i, |j, r| {
                    if j == i {
                        return;
                    }
                    let r2 = r.norm_squared();
                    let fij = -self.f_abs(s, r2);
                    let mj = s.fluids[s.p.fluid[j] as usize].mass;
                    let w = llsph_weight(mj, mi_rho, 1.0 / s.rho[j].max(1e-12), d, d, fij);
                    row.push((j as u32, w));
                });
                row
            })
            .collect();
        let wmax = rows.iter().map(|r| r.iter().map(|e| e.1).sum::<f64>()).fold(0.0, f64::max);
        let sub = if wmax > 0.0 { (dt * wmax).ceil().max(1.0) as usize } else { 1 };
        let h = dt / sub as f64;
        for _ in 0..sub {
            let g = &s.p.gas;
            let next: Vec<f64> = (0..n)
                .into_par_iter()
                .map(|i| g[i] + h * rows[i].iter().map(|&(j, w)| w * (g[j as usize] - g[i])).sum::<f64>())
                .collect();
            s.p.gas = next;
        }
    }

    /// Move gas from the particles near `p` into a sink; returns the amount.
    fn drink(&self, s: &Solver, gas: &mut [f64], p: &Vector3<f64>, dt: f64) -> f64 {
        let mut got = 0.0;
        s.for_each_near_point(p, |j, r2| {
            let w = self.sink_weight(s, r2, j);
            let take = gas[j] * (1.0 - (-w * dt).exp());
            gas[j] -= take;
            got += take * self.volume;
        });
        got
    }

    /// One step of `dt` after the solver's: diffusion, nucleation, growth,
    /// then the bubbles' own step.
    pub fn step(&mut self, s: &mut Solver, dt: f64) {
        if dt <= 0.0 || s.p.is_empty() {
            return;
        }
        s.update_lists();
        if s.rho.len() < s.p.len() {
            s.compute_density();
        }
        self.diffuse(s, dt);
        let mut gas = std::mem::take(&mut s.p.gas);
        // Nucleation: each site collects, and releases a bubble of a drawn
        // radius whenever it holds enough.
        let (rmin, rmax) = (self.settings.nucleation_radius[0], self.settings.nucleation_radius[1]);
        let grid = liquid_grid(s, self.volume);
        let view = View { s, grid: &grid };
        for k in 0..self.sites.x.len() {
            // Only a site the liquid covers collects (and releases into it).
            if view.at(&self.sites.x[k]).1 < self.params.dry_below {
                continue;
            }
            let got = self.drink(s, &mut gas, &self.sites.x[k].clone(), dt);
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
                let at = self.sites.x[k] + self.sites.normal[k] * (r - self.sites.wall[k]);
                self.bubbles.push(at, Vector3::zeros(), need);
            }
        }
        s.p.gas = gas;
        if self.settings.growth {
            self.grow(s, dt);
        }
        let view = View { s, grid: &grid };
        self.bubbles.step(&view, &self.params, dt, self.steps, &mut self.hash);
        self.steps += 1;
    }

    /// Growth: wet bubbles drink like sites, in parallel and without
    /// depending on the order: each particle gives up `G (1 - exp(-W dt))`
    /// with `W` the sum of the weights of the bubbles near it, shared among
    /// them by weight, so it never gives more than it holds.
    fn grow(&mut self, s: &mut Solver, dt: f64) {
        let wet: Vec<usize> = (0..self.bubbles.len()).filter(|&i| !self.bubbles.dry[i]).collect();
        if wet.is_empty() {
            return;
        }
        let bx: Vec<Vector3<f64>> = wet.iter().map(|&i| self.bubbles.x[i]).collect();
        if self.grow_hash.support() != s.kernel.s {
            self.grow_hash = SpatialHash::new(s.kernel.s);
        }
        self.grow_hash.build(&bx);
        let weight = |r2: f64, j: usize| self.sink_weight(s, r2, j);
        let hash = &self.grow_hash;
        let s2 = s.kernel.s * s.kernel.s;
        // Per particle: the bubbles near it with their weights, and what it
        // gives; then each gift is shared by weight, in particle order.
        let rows: Vec<(Vec<(u32, f64)>, f64)> = (0..s.p.len())
            .into_par_iter()
            .map(|j| {
                let mut near = Vec::new();
                let mut w = 0.0;
                hash.for_each_near(&bx, &s.p.x[j], |b, r2| {
                    if r2 < s2 {
                        let wb = weight(r2, j);
                        w += wb;
                        near.push((b as u32, wb));
                    }
                });
                let take = if w > 0.0 { s.p.gas[j] * (1.0 - (-w * dt).exp()) } else { 0.0 };
                (near, take)
            })
            .collect();
        let mut got = vec![0.0; bx.len()];
        for (j, (near, take)) in rows.iter().enumerate() {
            if *take > 0.0 {
                let w: f64 = near.iter().map(|e| e.1).sum();
                for &(b, wb) in near {
                    got[b as usize] += take * wb / w * self.volume;
                }
                s.p.gas[j] -= take;
            }
        }
        for (&i, g) in wet.iter().zip(got) {
            self.bubbles.gas[i] += g;
        }
    }

    /// The bubble state for a resume file.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = Vec::new();
        let f = |b: &mut Vec<u8>, v: f64| b.extend_from_slice(&v.to_le_bytes());
        b.extend_from_slice(&self.steps.to_le_bytes());
        b.extend_from_slice(&self.bubbles.next_id.to_le_bytes());
        f(&mut b, self.bubbles.burst);
        for c in [self.bubbles.bursts, self.bubbles.merges, self.bubbles.splits] {
            b.extend_from_slice(&c.to_le_bytes());
        }
        b.extend_from_slice(&(self.bubbles.len() as u64).to_le_bytes());
        for i in 0..self.bubbles.len() {
            for c in self.bubbles.x[i].iter().chain(self.bubbles.v[i].iter()) {
                f(&mut b, *c);
            }
            f(&mut b, self.bubbles.gas[i]);
            f(&mut b, self.bubbles.age[i]);
            b.extend_from_slice(&self.bubbles.id[i].to_le_bytes());
            b.push(self.bubbles.dry[i] as u8);
        }
        b.extend_from_slice(&(self.sites.x.len() as u64).to_le_bytes());
        for k in 0..self.sites.x.len() {
            f(&mut b, self.sites.held[k]);
            b.extend_from_slice(&self.sites.released[k].to_le_bytes());
        }
        b
    }

    /// Restore what `encode` wrote; `None` if it does not fit this scene.
    pub fn decode(&mut self, bytes: &[u8]) -> Option<()> {
        let mut r = Reader { b: bytes, at: 0 };
        self.steps = r.u64()?;
        let mut bb = Bubbles { next_id: r.u32()?, burst: r.f64()?, ..Default::default() };
        bb.bursts = r.u64()?;
        bb.merges = r.u64()?;
        bb.splits = r.u64()?;
        let n = r.u64()? as usize;
        for _ in 0..n {
            let x = Vector3::new(r.f64()?, r.f64()?, r.f64()?);
            let v = Vector3::new(r.f64()?, r.f64()?, r.f64()?);
            bb.x.push(x);
            bb.v.push(v);
            bb.gas.push(r.f64()?);
            bb.age.push(r.f64()?);
            bb.id.push(r.u32()?);
            bb.dry.push(r.u8()? != 0);
        }
        let ns = r.u64()? as usize;
        if ns != self.sites.x.len() {
            return None;
        }
        for k in 0..ns {
            self.sites.held[k] = r.f64()?;
            self.sites.released[k] = r.u32()?;
        }
        if r.at != bytes.len() {
            return None;
        }
        self.bubbles = bb;
        Some(())
    }

    /// Bubble radii, for caches.
    pub fn radii(&self) -> Vec<f64> {
        self.bubbles.gas.iter().map(|&g| radius(g)).collect()
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let s = self.b.get(self.at..self.at + N)?;
        self.at += N;
        s.try_into().ok()
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|b| b[0])
    }
    fn u32(&mut self) -> Option<u32> {
        self.take::<4>().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take::<8>().map(u64::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.take::<8>().map(f64::from_le_bytes)
    }
}

/// Sites at `density` per m^3 in the liquid-side layer, one spacing deep,
/// along every solid: uniform draws in the solids' bounding box grown by a
/// spacing, kept where the distance to a solid is in (0, dx].
fn sample_sites(s: &Solver, density: f64, dx: f64, seed: u64, nucleates: &[bool]) -> Sites {
    let mut sites = Sites::default();
    if density <= 0.0 || s.boundary.is_empty() {
        return sites;
    }
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for x in &s.boundary.x {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    lo -= Vector3::repeat(dx);
    hi += Vector3::repeat(dx);
    let ext = hi - lo;
    let count = (density * ext.x * ext.y * ext.z).round() as u64;
    for k in 0..count {
        let u = |a: u64| uniform(seed, (k & 0xffff_ffff) as u32, k >> 32, SITE_X + 16 * a);
        let p = lo + Vector3::new(u(0) * ext.x, u(1) * ext.y, u(2) * ext.z);
        let found = solid_normal(s, &p).filter(|&(_, _, k)| nucleates.get(k).copied().unwrap_or(true));
        if let Some((d, n, _)) = found {
            if d > 0.0 && d <= dx {
                sites.x.push(p);
                sites.normal.push(n);
                sites.wall.push(d);
                sites.held.push(0.0);
                sites.released.push(0);
            }
        }
    }
    sites
}
