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
//! eta^2)`, `f = W'(r) / r`), never more than it holds. A bubble's
//! `growth_law` may instead be a sphere's boundary layer (`sphere_clearance`).

use std::time::{Duration, Instant};

use nalgebra::Vector3;
use rayon::prelude::*;

use super::lattice::{Corners, Lattice, CHANNELS, DENSITY, GAS, NONE, PRESENCE, VELOCITY, VISCOSITY};
use super::motion::{self, LiquidAt};
use super::{radius, uniform, Bubbles, Liquid, Params, Search};
use crate::scene::{BubbleSettings, GrowthLaw, Scene};
use crate::solver::Solver;

/// Steps between sortings of the bubbles into contact-cell order (they
/// move a fraction of a cell in that many steps); a sorting renumbers the
/// bubbles, so the contact lists are rebuilt after it.
const SORT_EVERY: u64 = 100;

/// How far below the lowest fixed solid a dry bubble bursts, in spacings.
const FLOOR_SPACINGS: f64 = 10.0;

/// The lowest point of the solids that do not move (`-inf` without any):
/// nothing the scene holds is below it.
fn floor_of(s: &Solver) -> f64 {
    let b = &s.boundary;
    let low = |lo: f64, x: &Vector3<f64>| lo.min(x.y);
    let y = if b.moving() {
        let fixed = b.base.iter().zip(&b.owner).filter(|(_, &o)| b.motions[o as usize].is_none());
        fixed.map(|(x, _)| x).fold(f64::INFINITY, low)
    } else {
        b.x.iter().fold(f64::INFINITY, low)
    };
    if y.is_finite() {
        y
    } else {
        f64::NEG_INFINITY
    }
}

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

/// Wall time spent in each part of the bubble step, summed over steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct BubbleTimes {
    pub grid: Duration,
    pub nucleation: Duration,
    pub growth: Duration,
    pub motion: Duration,
}

impl BubbleTimes {
    /// The whole bubble step (the liquid's list and density refreshes it
    /// may start with are the liquid's).
    pub fn total(&self) -> Duration {
        self.grid + self.nucleation + self.growth + self.motion
    }
}

/// Bubbles, sites and their settings for one scene.
pub struct System {
    pub timing: BubbleTimes,
    pub params: Params,
    pub settings: BubbleSettings,
    pub bubbles: Bubbles,
    pub sites: Sites,
    /// Steps taken (numbers the random draws).
    pub steps: u64,
    search: Search,
    /// The last lattice's storage, reused.
    spare: Vec<f64>,
    /// `2 D I dx^3` of the growth (see `grow`): divided by the rest density,
    /// the m^3 of liquid a bubble clears of gas per second.
    drink_rate: f64,
    volume: f64,
    eta2: f64,
    /// Liquid time since the bubbles' last step (with `max_step`).
    pending: f64,
}

/// What the bubbles see of the solver's liquid.
struct View<'a> {
    s: &'a Solver,
    lattice: &'a Lattice,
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

/// What a solid adds to the presence at signed distance `d` from it: the
/// mirror of the liquid's fall at a flat free surface (1/2 at the surface,
/// over a width `2 w` for a field smoothed over `w`).
fn solid_presence(d: f64, w: f64) -> f64 {
    (0.5 - d / (2.0 * w)).clamp(0.0, 1.0)
}

/// The lattice's node spacing in particle spacings: coarse enough that a
/// node sums about 8 particles (a smooth presence), fine enough to resolve
/// the kernel's reach (2 spacings).
const LATTICE_SPACINGS: f64 = 2.0;

/// Spread the liquid onto the lattice (see `lattice`): each particle
/// carries its presence share `dx^3 / c^3`, times its velocity, rest
/// density and viscosity, and its dissolved gas (m^3).
fn liquid_lattice(s: &Solver, volume: f64, spare: Vec<f64>) -> Lattice {
    let cube = LATTICE_SPACINGS * s.spacing;
    let share = volume / (cube * cube * cube);
    let vals: Vec<[f64; CHANNELS]> = (0..s.p.len())
        .into_par_iter()
        .map(|j| {
            let f = &s.fluids[s.p.fluid[j] as usize];
            let v = s.p.v[j] * share;
            let g = s.p.gas.get(j).copied().unwrap_or(0.0) * volume;
            [share, v.x, v.y, v.z, f.eos.rho0 * share, f.mu * share, g]
        })
        .collect();
    Lattice::build_in(cube, &s.p.x, &vals, spare)
}

impl View<'_> {
    /// [`Liquid::at`] with the lattice corners of `p` already found.
    fn at_corners(&self, p: &Vector3<f64>, corners: &Corners) -> (LiquidAt, f64) {
        let (l, presence) = self.liquid(corners);
        if presence <= 0.0 {
            return (l, 0.0);
        }
        let d = self.s.boundary.nearest(p).map_or(f64::INFINITY, |n| n.0);
        (l, presence + solid_presence(d, self.lattice.cube))
    }

    /// The liquid at the point of `corners`, and its presence.
    fn liquid(&self, corners: &Corners) -> (LiquidAt, f64) {
        let f = self.lattice.sample(corners);
        let w = f[PRESENCE];
        if w <= 1e-9 {
            return (LiquidAt { velocity: Vector3::zeros(), density: 0.0, viscosity: 0.0 }, 0.0);
        }
        let v = Vector3::new(f[VELOCITY], f[VELOCITY + 1], f[VELOCITY + 2]) / w;
        (LiquidAt { velocity: v, density: f[DENSITY] / w, viscosity: f[VISCOSITY] / w }, w)
    }
}

impl Liquid for View<'_> {
    /// The presence counts solids as filled: next to a wall the liquid's
    /// own presence falls to 1/2 as at a free surface, and a bubble there
    /// is in the liquid, not in foam.
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64) {
        self.at_corners(p, &self.lattice.corners(p))
    }
    fn solid(&self, p: &Vector3<f64>, within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        if self.s.boundary.nearest(p)?.0 >= within {
            return None;
        }
        let (d, n, k) = solid_normal(self.s, p)?;
        Some((d, n, self.s.boundary.velocity_of(k)))
    }
}

impl System {
    /// Implicit contact rows solved and conjugate-gradient iterations
    /// taken, summed over the steps so far (a diagnostic for the log).
    pub fn implicit_contacts(&self) -> (u64, u64) {
        (self.search.implicit_rows, self.search.implicit_iterations)
    }

    /// The scene's bubble system, `None` without `[bubbles]`.
    pub fn new(scene: &Scene, s: &Solver) -> Option<System> {
        let b = scene.bubbles.clone()?;
        let params = Params {
            gravity: Vector3::from(scene.scene.gravity),
            // The films are of the densest carbonated liquid (of any, if
            // none starts with gas).
            film: super::film_density(b.foam_liquid_fraction, {
                let densest = |gassy: bool| {
                    let d = scene.fluids.iter().filter(|f| !gassy || f.gas_fraction > 0.0).map(|f| f.density);
                    d.fold(f64::NAN, f64::max)
                };
                let d = densest(true);
                if d.is_nan() {
                    densest(false)
                } else {
                    d
                }
            }),
            floor: floor_of(s) - FLOOR_SPACINGS * s.spacing,
            ..Params::from_settings(&b)
        };
        let dx = s.spacing;
        let nucleates: Vec<bool> = scene.solids.iter().map(|sd| sd.nucleation).collect();
        let sites = sample_sites(s, b.nucleation_density, b.nucleation_depth.unwrap_or(dx), b.seed, &nucleates);
        let eta2 = 0.01 * s.kernel.h * s.kernel.h;
        // A particle of volume dx^3 gives `w = 2 D dx^3 |F| / rho` of its gas
        // per second to a sink; a full neighbourhood holding the fraction `c`
        // gives `c dx^3 sum_j w_j`, with `dx^3 sum_j |F_j|` the integral `I`.
        let drink_rate = 2.0 * b.gas_diffusion * sink_integral(s, eta2) * dx * dx * dx;
        Some(System {
            timing: BubbleTimes::default(),
            params,
            settings: b,
            bubbles: Bubbles::default(),
            sites,
            steps: 0,
            search: Search::default(),
            spare: Vec::new(),
            volume: dx * dx * dx,
            drink_rate,
            eta2,
            pending: 0.0,
        })
    }

    /// The presence a bubble at `p` sees (liquid, with solids counted as
    /// filled; 1/2 and above is wet): for diagnostics and tests, it builds
    /// the lattice.
    pub fn presence_at(&self, s: &Solver, p: &Vector3<f64>) -> f64 {
        let lattice = liquid_lattice(s, self.volume, Vec::new());
        View { s, lattice: &lattice }.at(p).1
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

    /// Follow a liquid step of `dt`: step the bubbles with it, or with
    /// `max_step` set, once the next liquid step of about this one's length
    /// would take them past it.
    pub fn follow(&mut self, s: &mut Solver, dt: f64) {
        let Some(max) = self.settings.max_step else {
            return self.step(s, dt);
        };
        self.pending += dt;
        if self.pending + dt > max {
            self.catch_up(s);
        }
    }

    /// Step the bubbles over the liquid time since their last step (at a
    /// frame's end, so every frame's bubbles are at its time, and a resumed
    /// run steps them as an uninterrupted one).
    pub fn catch_up(&mut self, s: &mut Solver) {
        let dt = std::mem::take(&mut self.pending);
        if dt > 0.0 {
            self.step(s, dt);
        }
    }

    /// One step of `dt` after the solver's (which diffuses the gas, eq. 8, in
    /// its force loop): nucleation, growth,
    /// then the bubbles' own step.
    pub fn step(&mut self, s: &mut Solver, dt: f64) {
        if dt <= 0.0 || s.p.is_empty() {
            return;
        }
        s.update_lists();
        if s.rho.len() < s.p.len() {
            s.compute_density();
        }
        let t1 = Instant::now();
        self.nucleate(s, dt);
        let t2 = Instant::now();
        self.timing.nucleation += t2 - t1;
        if self.bubbles.is_empty() {
            self.steps += 1;
            return;
        }
        if self.steps.is_multiple_of(SORT_EVERY) {
            // The contact hash's cells (twice the reach): a bubble's
            // neighbours then sit next to it in memory.
            if self.bubbles.sort_by_cell(2.0 * self.bubbles.contact_reach(&self.params).0) {
                self.search.pairs.clear();
            }
        }
        let lattice = liquid_lattice(s, self.volume, std::mem::take(&mut self.spare));
        let view = View { s, lattice: &lattice };
        // Each bubble's lattice corners, found once for the liquid it sees
        // and for its growth.
        let corners: Vec<Corners> = self.bubbles.x.par_iter().map(|x| lattice.corners(x)).collect();
        let at: Vec<(LiquidAt, f64)> =
            self.bubbles.x.par_iter().zip(&corners).map(|(x, c)| view.at_corners(x, c)).collect();
        let t3 = Instant::now();
        self.timing.grid += t3 - t2;
        if self.settings.growth {
            self.grow(s, &lattice, &at, &corners, dt);
        }
        let t4 = Instant::now();
        self.timing.growth += t4 - t3;
        let view = View { s, lattice: &lattice };
        self.bubbles.step_in(&at, &view, &self.params, dt, self.steps, &mut self.search);
        self.timing.motion += t4.elapsed();
        self.spare = lattice.values;
        self.steps += 1;
    }

    /// Nucleation: each site the liquid covers collects gas from the
    /// particles near it, and releases a bubble of a drawn radius whenever it
    /// holds enough.
    fn nucleate(&mut self, s: &mut Solver, dt: f64) {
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
    fn grow(&mut self, s: &mut Solver, lattice: &Lattice, at: &[(LiquidAt, f64)], corners: &[Corners], dt: f64) {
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

/// `|F| = -min(r^2 f(r) / (r^2 + eta^2), 0)` of eq. 8 at distance^2 `r2`.
fn guarded_f(s: &Solver, eta2: f64, r2: f64) -> f64 {
    -(r2 * s.kernel.f(r2.sqrt()) / (r2 + eta2)).min(0.0)
}

/// `I = integral of |F(r)| d^3 r` over the kernel's support (eq. 8's
/// guarded gradient factor), by the midpoint rule on 4096 shells.
fn sink_integral(s: &Solver, eta2: f64) -> f64 {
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
fn sample_sites(s: &Solver, density: f64, depth: f64, seed: u64, nucleates: &[bool]) -> Sites {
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
