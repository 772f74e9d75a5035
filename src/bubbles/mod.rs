//! Bubbles and foam (Cleary et al. 2007): discrete gas spheres carried by
//! the liquid (one-way coupled), colliding, gathering into foam above the
//! free surface, coalescing, splitting and bursting.
//!
//! `motion` is the drag and buoyancy law and its exact integrator,
//! `contact` the spring-dashpot contacts and foam cohesion. This module
//! holds the bubbles (structure of arrays) and one step of all of it against
//! any [`Liquid`] (its phases in `step`), so the physics is tested against
//! known answers without an SPH run. Each bubble's gas is its volume at ambient pressure (m^3), the
//! quantity conserved: the radius follows from it.
//!
//! Random choices (coalescence, splitting, bursting) come from a counter
//! generator keyed by (seed, bubble id, step, purpose), so a run is the same
//! whatever the thread count and whatever else happened.

pub mod contact;
pub mod implicit;
pub mod lattice;
pub mod motion;
pub mod pairs;
mod step;
pub mod system;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::geometry::uniform;
use crate::sph::hash::SpatialHash;
use motion::LiquidAt;
use pairs::Pairs;

/// What the bubbles see of the liquid and the solids.
pub trait Liquid: Sync {
    /// Liquid at `p`: velocity, density, viscosity, and its presence (1 in
    /// the liquid, 0 in the air above it).
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64);
    /// Signed distance to the nearest solid (negative inside), the outward
    /// normal there and the solid's velocity; may be `None` when no solid is
    /// nearer than `within` (and is without solids).
    fn solid(&self, p: &Vector3<f64>, within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)>;
}

/// Bubble and foam settings (SI; Cleary Table 1 gives the ranges).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub gravity: Vector3<f64>,
    /// Density of the gas (CO2 at 1 atm: 1.8 kg/m^3).
    pub gas_density: f64,
    /// Density and viscosity of the air above the liquid.
    pub air_density: f64,
    pub air_viscosity: f64,
    /// Collision coefficient: the restitution of a contact (0 to 1).
    pub restitution: f64,
    /// Collision spring stiffness (N/m).
    pub stiffness: f64,
    /// Cohesion spring stiffness between dry bubbles (N/m); 0: none.
    pub cohesion: f64,
    /// Largest cohesive tension (N) before a bond breaks.
    pub breakage: f64,
    /// Coalescence probability per second of a touching pair.
    pub coalescence: f64,
    /// Splitting probability per second of a bubble.
    pub splitting: f64,
    /// Bursting half-life of dry bubbles (s); 0: they never burst.
    pub half_life: f64,
    /// Presence below which a bubble counts as dry foam.
    pub dry_below: f64,
    /// Liquid a bubble out of the liquid carries in its films and Plateau
    /// borders, kg per m^3 of gas (`phi / (1 - phi)` times the liquid's
    /// density for a foam of liquid fraction `phi`), scaled by `1 -
    /// presence`: the mass and weight of foam are its liquid's.
    pub film: f64,
    /// Dry bubbles below this height have fallen out of the scene (over a
    /// glass's rim, off a splash) and burst; `-inf`: never.
    pub floor: f64,
    /// Relative residual of the implicit contacts' solve.
    pub tolerance: f64,
    pub seed: u64,
}

impl Params {
    /// The parameters a `[bubbles]` table sets, the rest at their defaults:
    /// standard gravity, films of water's density, no floor.
    pub fn from_settings(b: &crate::scene::BubbleSettings) -> Self {
        Params {
            gravity: Vector3::new(0.0, -9.81, 0.0),
            gas_density: b.gas_density,
            air_density: 1.2,
            air_viscosity: 1.8e-5,
            restitution: b.collision_coefficient,
            stiffness: b.collision_stiffness,
            cohesion: b.cohesion_stiffness,
            breakage: b.breakage,
            coalescence: b.coalescence,
            splitting: b.splitting,
            half_life: b.burst_half_life,
            dry_below: 0.5,
            film: film_density(b.foam_liquid_fraction, 1000.0),
            floor: f64::NEG_INFINITY,
            tolerance: b.contact_tolerance.unwrap_or(implicit::TOLERANCE),
            seed: b.seed,
        }
    }
}

impl Default for Params {
    /// The scene's `[bubbles]` defaults (`scene::BubbleSettings`, where
    /// each is defined once).
    fn default() -> Self {
        Params::from_settings(&crate::scene::BubbleSettings::default())
    }
}

/// [`Params::film`] for foam of liquid fraction `phi` of a liquid of
/// density `rho`.
pub fn film_density(phi: f64, rho: f64) -> f64 {
    phi / (1.0 - phi) * rho
}

/// The bubbles' neighbour search, kept from step to step.
#[derive(Debug, Default, Clone)]
pub struct Search {
    /// A hash of the current positions, for what the lists do not reach:
    /// bubbles above `r_cut`, insertions, coalescence.
    hash: SpatialHash,
    /// The contact lists.
    pub pairs: Pairs,
    /// Implicit contact rows solved and iterations taken so far (a
    /// diagnostic).
    pub implicit_rows: u64,
    pub implicit_iterations: u64,
}

impl Search {
    /// The contact reach of the last step.
    pub fn reach(&self) -> f64 {
        self.pairs.reach()
    }

    /// Bring the contact lists up to the positions `x` for this `reach`
    /// (rebuilt, or the drifted and added bubbles listed again), and make
    /// the hash of the current positions when they need it or `hash` asks
    /// for it. `sparse(support)` picks a hash's kind for that support.
    fn update(
        &mut self,
        x: &[Vector3<f64>],
        r: &[f64],
        gap: f64,
        reach: f64,
        sparse: impl Fn(f64) -> bool,
        hash: bool,
    ) {
        if self.pairs.stale(x, r, reach) {
            self.pairs.build(x, r, gap, reach, sparse(reach * (1.0 + pairs::SKIN)));
        }
        let pending = self.pairs.pending(x);
        if pending || hash {
            self.hash.reshape(reach, sparse(reach));
            self.hash.build(x);
        }
        if pending {
            self.pairs.refresh(x, r, &self.hash);
        }
    }
}

/// The bubbles, structure of arrays in a fixed order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bubbles {
    pub x: Vec<Vector3<f64>>,
    pub v: Vec<Vector3<f64>>,
    /// Gas volume at ambient pressure (m^3).
    pub gas: Vec<f64>,
    pub dry: Vec<bool>,
    pub id: Vec<u32>,
    pub age: Vec<f64>,
    pub next_id: u32,
    /// Gas released to the air by bursting so far (m^3).
    pub burst: f64,
    /// Counts of events so far.
    pub bursts: u64,
    pub merges: u64,
    pub splits: u64,
}

/// Radius of a bubble of gas volume `g`.
pub fn radius(g: f64) -> f64 {
    (3.0 * g / (4.0 * std::f64::consts::PI)).cbrt()
}

const BURST: u64 = 1;
const MERGE: u64 = 2;
const SPLIT: u64 = 3;
const SPLIT_DIR: u64 = 4;

impl Bubbles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Add a bubble of gas volume `gas` at rest.
    pub fn push(&mut self, x: Vector3<f64>, v: Vector3<f64>, gas: f64) {
        self.x.push(x);
        self.v.push(v);
        self.gas.push(gas);
        self.dry.push(false);
        self.id.push(self.next_id);
        self.age.push(0.0);
        self.next_id += 1;
    }

    /// Gas in the bubbles (m^3), summed in order.
    pub fn gas_total(&self) -> f64 {
        self.gas.iter().sum()
    }

    /// The contact search radius of the hash: twice the radius `r_cut`
    /// that all but the largest 1% of bubbles stay below, plus how far a dry
    /// bond stretches (bubbles above `r_cut` search further themselves, see
    /// `step_in`). A function of the state alone (so a resumed run visits
    /// pairs in the same order), rounded up to a quarter power of two so the
    /// hash is remade only when bubbles grow a lot. Returns it with `r_cut`.
    pub fn contact_reach(&self, p: &Params) -> (f64, f64) {
        let mut g = self.gas.clone();
        let k = (g.len() * 99 / 100).min(g.len().saturating_sub(1));
        let r_cut = if g.is_empty() { 0.0 } else { radius(*g.select_nth_unstable_by(k, f64::total_cmp).1) };
        let reach = 2.0 * r_cut + bond_length(p);
        let reach = 2f64.powf((reach.max(1e-9).log2() * 4.0).ceil() / 4.0);
        (reach, (reach - bond_length(p)) / 2.0)
    }

    /// Whether the bubbles are sparse enough, at their mean density over
    /// their bounding box, for the 8-cell hash: its box of 4 reaches a side
    /// holds `64 x` candidates for `x` bubbles per reach^3 against the
    /// 27-cell hash's `27 x`, and saves 19 bucket lookups, each worth about
    /// 8 candidate checks (measured), so it wins below `x = 4`.
    fn sparse(&self, reach: f64) -> bool {
        let (lo, hi) = self
            .x
            .par_iter()
            .fold(
                || (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
                |(lo, hi), x| (lo.inf(x), hi.sup(x)),
            )
            .reduce(
                || (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)),
                |a, b| (a.0.inf(&b.0), a.1.sup(&b.1)),
            );
        let ext = (hi - lo).add_scalar(reach);
        let per_reach3 = self.len() as f64 * reach.powi(3) / (ext.x * ext.y * ext.z);
        per_reach3 < 4.0
    }

    /// Put the bubbles in the order of the cells of size `cell` they are in
    /// (z, then y, then x; bubbles of one cell keep their order), so that
    /// neighbours sit together in memory and every search touches few
    /// cache lines. The order depends only on the state. Returns whether
    /// the order changed.
    pub fn sort_by_cell(&mut self, cell: f64) -> bool {
        let inv = 1.0 / cell;
        let key = |p: &Vector3<f64>| [p.z, p.y, p.x].map(|v| (v * inv).floor() as i64);
        let mut order: Vec<([i64; 3], u32)> = self.x.par_iter().enumerate().map(|(i, p)| (key(p), i as u32)).collect();
        if order.windows(2).all(|w| w[0] <= w[1]) {
            return false;
        }
        order.par_sort_unstable();
        let perm: Vec<usize> = order.iter().map(|o| o.1 as usize).collect();
        fn apply<T: Clone + Send + Sync>(v: &mut Vec<T>, perm: &[usize]) {
            *v = perm.par_iter().map(|&i| v[i].clone()).collect();
        }
        apply(&mut self.x, &perm);
        apply(&mut self.v, &perm);
        apply(&mut self.gas, &perm);
        apply(&mut self.dry, &perm);
        apply(&mut self.id, &perm);
        apply(&mut self.age, &perm);
        true
    }

    /// One step of length `dt`: wet or dry, contacts, buoyancy and drag,
    /// motion, then coalescence, splitting and bursting. `step` numbers the
    /// step for the random draws.
    pub fn step(&mut self, liquid: &impl Liquid, p: &Params, dt: f64, step: u64, search: &mut Search) {
        let at: Vec<(LiquidAt, f64)> = self.x.par_iter().map(|x| liquid.at(x)).collect();
        self.step_in(&at, liquid, p, dt, step, search);
    }

    /// The touching pairs `(i, j > i)` after the motion, listed under `i`
    /// in ascending `j`: two bubbles below `r_cut` touch within the reach,
    /// so the lists hold them; a pair with one above is found by that
    /// bubble's ball search.
    fn touching(&self, search: &mut Search, radii: (&[f64], f64, f64, f64), gap: f64) -> Vec<Vec<u32>> {
        let (r, rmax, r_cut, reach) = radii;
        let x = &self.x;
        let big: Vec<usize> = (0..x.len()).filter(|&i| r[i] > r_cut).collect();
        search.update(x, r, gap, reach, |r| self.sparse(r), !big.is_empty());
        let pairs = &search.pairs;
        let mut touching: Vec<Vec<u32>> = (0..x.len())
            .into_par_iter()
            .map(|i| {
                let i_touches = |&&j: &&u32| j as usize > i && (x[i] - x[j as usize]).norm() < r[i] + r[j as usize];
                pairs.of(i).iter().filter(i_touches).copied().collect()
            })
            .collect();
        if !big.is_empty() {
            let hash = &search.hash;
            for &b in &big {
                hash.for_each_in_ball(&x[b], r[b] + rmax, |j, d2| {
                    if j != b && d2.sqrt() < r[b] + r[j] {
                        let (lo, hi) = (b.min(j), b.max(j) as u32);
                        if let Err(at) = touching[lo].binary_search(&hi) {
                            touching[lo].insert(at, hi);
                        }
                    }
                });
            }
        }
        touching
    }

    /// Coalescence, splitting and bursting, in bubble order (sequential,
    /// so the outcome does not depend on the thread count). `radii` are the
    /// step's radii, their largest, the hash's `r_cut` and the reach
    /// (motion changes no bubble's gas).
    fn rules(&mut self, p: &Params, dt: f64, step: u64, search: &mut Search, radii: (&[f64], f64, f64, f64)) {
        let n = self.len();
        let mut alive = vec![true; n];
        if p.coalescence > 0.0 {
            let prob = 1.0 - (-p.coalescence * dt).exp();
            let touching = self.touching(search, radii, bond_length(p));
            for i in 0..n {
                if !alive[i] {
                    continue;
                }
                // Every touching pair draws on its own (a film between two
                // bubbles ruptures at the rate, however many films a bubble
                // has); `i` merges with the first pair that does, at most
                // once a step.
                let id = &self.id;
                let merges =
                    |&j: &usize| alive[j] && uniform(p.seed, id[i] ^ id[j].rotate_left(16), step, MERGE) < prob;
                let partner = touching[i].iter().map(|&j| j as usize).find(merges);
                if let Some(j) = partner {
                    let (gi, gj) = (self.gas[i], self.gas[j]);
                    let g = gi + gj;
                    let (wi, wj) = (gi / g, gj / g);
                    self.x[i] = self.x[i] * wi + self.x[j] * wj;
                    self.v[i] = self.v[i] * wi + self.v[j] * wj;
                    self.gas[i] = g;
                    self.gas[j] = 0.0;
                    alive[j] = false;
                    search.pairs.mark_moved(i);
                    self.merges += 1;
                }
            }
        }
        if p.half_life > 0.0 || p.floor > f64::NEG_INFINITY {
            let prob = if p.half_life > 0.0 { 1.0 - 0.5f64.powf(dt / p.half_life) } else { 0.0 };
            for (i, a) in alive.iter_mut().enumerate() {
                let fallen = self.x[i].y < p.floor;
                if *a && self.dry[i] && (fallen || uniform(p.seed, self.id[i], step, BURST) < prob) {
                    self.burst += self.gas[i];
                    self.gas[i] = 0.0;
                    *a = false;
                    self.bursts += 1;
                }
            }
        }
        let mut born: Vec<(Vector3<f64>, Vector3<f64>, f64, bool)> = Vec::new();
        if p.splitting > 0.0 {
            let prob = 1.0 - (-p.splitting * dt).exp();
            for (i, _) in alive.iter().enumerate().filter(|(_, a)| **a) {
                if uniform(p.seed, self.id[i], step, SPLIT) < prob {
                    let half = 0.5 * self.gas[i];
                    let rest = self.gas[i] - half;
                    // A random direction (uniform on the sphere).
                    let z = 2.0 * uniform(p.seed, self.id[i], step, SPLIT_DIR) - 1.0;
                    let phi = 2.0 * std::f64::consts::PI * uniform(p.seed, self.id[i], step, SPLIT_DIR + 1);
                    let s = (1.0 - z * z).sqrt();
                    let dir = Vector3::new(s * phi.cos(), z, s * phi.sin());
                    let off = dir * (0.5 * radius(half));
                    self.gas[i] = half;
                    let xi = self.x[i];
                    self.x[i] = xi - off;
                    search.pairs.mark_moved(i);
                    born.push((xi + off, self.v[i], rest, self.dry[i]));
                    self.splits += 1;
                }
            }
        }
        if alive.iter().any(|a| !a) {
            search.pairs.retain(&alive);
            keep_vec(&mut self.x, &alive);
            keep_vec(&mut self.v, &alive);
            keep_vec(&mut self.gas, &alive);
            keep_vec(&mut self.dry, &alive);
            keep_vec(&mut self.id, &alive);
            keep_vec(&mut self.age, &alive);
        }
        for (x, v, g, d) in born {
            self.push(x, v, g);
            *self.dry.last_mut().expect("just pushed") = d;
        }
    }
}

/// How far a dry bond stretches before it breaks.
fn bond_length(p: &Params) -> f64 {
    if p.cohesion > 0.0 {
        p.breakage / p.cohesion
    } else {
        0.0
    }
}

fn keep_vec<T>(v: &mut Vec<T>, alive: &[bool]) {
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        alive[k - 1]
    });
}
