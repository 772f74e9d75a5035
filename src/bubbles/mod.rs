//! Bubbles and foam (Cleary et al. 2007): discrete gas spheres carried by
//! the liquid (one-way coupled), colliding, gathering into foam above the
//! free surface, coalescing, splitting and bursting.
//!
//! `motion` is the drag and buoyancy law and its exact integrator,
//! `contact` the spring-dashpot contacts and foam cohesion. This module
//! holds the bubbles (structure of arrays) and one step of all of it against
//! any [`Liquid`], so the physics is tested against known answers without an
//! SPH run. Each bubble's gas is its volume at ambient pressure (m^3), the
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
pub mod system;

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::sph::hash::SpatialHash;
use implicit::{Coupling, Row};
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

impl Default for Params {
    fn default() -> Self {
        Params {
            gravity: Vector3::new(0.0, -9.81, 0.0),
            gas_density: 1.8,
            air_density: 1.2,
            air_viscosity: 1.8e-5,
            restitution: 0.25,
            stiffness: 0.01,
            cohesion: 0.01,
            breakage: 1e-6,
            coalescence: 0.0,
            splitting: 0.0,
            half_life: 0.0,
            dry_below: 0.5,
            film: film_density(crate::scene::DEFAULT_FOAM_LIQUID, 1000.0),
            floor: f64::NEG_INFINITY,
            tolerance: implicit::TOLERANCE,
            seed: 1,
        }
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

/// A uniform number in [0, 1) from a counter (SplitMix64 finaliser).
pub fn uniform(seed: u64, id: u32, step: u64, purpose: u64) -> f64 {
    let mut z = seed
        ^ (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ step.wrapping_mul(0xD1B5_4A32_D192_ED03)
        ^ purpose.wrapping_mul(0x94D0_49BB_1331_11EB);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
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

    /// [`Bubbles::step`] with the liquid at each bubble (`Liquid::at`)
    /// already known. The contact springs are explicit where the step
    /// resolves them; every pair with a bubble whose springs ring faster
    /// than [`contact::CONTACT_STEP`] radians a step is integrated by
    /// backward Euler ([`implicit`]), so any liquid step is stable.
    pub fn step_in(
        &mut self,
        at: &[(LiquidAt, f64)],
        liquid: &impl Liquid,
        p: &Params,
        dt: f64,
        step: u64,
        search: &mut Search,
    ) {
        let n = self.len();
        if n == 0 {
            return;
        }
        // Wet or dry, and the medium each bubble moves in.
        let media: Vec<(LiquidAt, f64)> = at
            .par_iter()
            .map(|&(l, presence)| {
                let a = presence.clamp(0.0, 1.0);
                let medium = LiquidAt {
                    velocity: l.velocity * a,
                    density: a * l.density + (1.0 - a) * p.air_density,
                    viscosity: a * l.viscosity + (1.0 - a) * p.air_viscosity,
                };
                (medium, a)
            })
            .collect();
        for (d, m) in self.dry.iter_mut().zip(&media) {
            *d = m.1 < p.dry_below;
        }
        let r: Vec<f64> = self.gas.par_iter().map(|&g| radius(g)).collect();
        // A bubble's own density: its gas, and out of the liquid its films.
        let body: Vec<f64> = media.par_iter().map(|m| p.gas_density + (1.0 - m.1) * p.film).collect();
        let mass: Vec<f64> =
            (0..n).into_par_iter().map(|i| motion::effective_mass(r[i], body[i], media[i].0.density)).collect();
        let bond = bond_length(p);
        let (reach, r_cut) = self.contact_reach(p);
        let rmax = r.iter().cloned().fold(0.0, f64::max);
        let big = |i: usize| r[i] > r_cut;
        search.update(&self.x, &r, bond, reach, |r| self.sparse(r), (0..n).into_par_iter().any(big));
        let (hash, pairs) = (&search.hash, &search.pairs);
        let reach2 = reach * reach;
        let (x, v, dry) = (&self.x, &self.v, &self.dry);
        // Each bubble takes the pairs within the reach from its list, in
        // ascending index; one above `r_cut` searches its own larger ball
        // and hands the pair's share to a partner below `r_cut` that is out
        // of that partner's reach.
        let partners = |i: usize, visit: &mut dyn FnMut(usize, f64)| {
            if big(i) {
                hash.for_each_in_ball(&x[i], r[i] + rmax + bond, &mut *visit);
            } else {
                for &j in pairs.of(i) {
                    let d2 = (x[i] - x[j as usize]).norm_squared();
                    if d2 < reach2 {
                        visit(j as usize, d2);
                    }
                }
            }
        };
        let cohesion = |i: usize, j: Option<usize>| {
            (dry[i] && j.is_none_or(|j| dry[j]) && p.cohesion > 0.0).then_some((p.cohesion, p.breakage))
        };
        let solids: Vec<Option<SolidAt>> =
            (0..n).into_par_iter().map(|i| liquid.solid(&x[i], r[i] + if dry[i] { bond } else { 0.0 })).collect();
        // The stiffness of the pair `(i, j)` at distance `d` now, and of
        // `i`'s contact with a solid (zero without one).
        let pair_k =
            |i: usize, j: usize, d: f64| contact::stiffness(r[i] + r[j] - d, p.stiffness, cohesion(i, Some(j)));
        let solid_k = |i: usize| {
            solids[i].map_or(0.0, |(dist, _, _)| contact::stiffness(r[i] - dist, p.stiffness, cohesion(i, None)))
        };
        // The stiffness of big bubble `i`'s contacts; it notes the share of
        // each it hands to a partner.
        let big_stiffness = |i: usize, handed: &mut Vec<(u32, f64)>| {
            let mut k = 0.0;
            partners(i, &mut |j, d2| {
                if j == i || d2 == 0.0 {
                    return;
                }
                let d = d2.sqrt();
                let kij = pair_k(i, j, d);
                k += kij;
                if !big(j) && d >= reach && kij > 0.0 {
                    handed.push((j as u32, kij));
                }
            });
            k + solid_k(i)
        };
        // Whether small bubble `i`'s contacts, with `extra` handed to it,
        // are too stiff for the step: their sum, stopped once past the
        // limit. Its terms are not negative and a rounded sum of such never
        // falls, so the answer is the whole sum's; at a long step one
        // spring is past it, and a foam bubble reads one or two of its
        // partners instead of all.
        let unresolved = |i: usize, extra: f64| {
            let mut k = 0.0;
            for &j in pairs.of(i) {
                let j = j as usize;
                let d2 = (x[i] - x[j]).norm_squared();
                if d2 >= reach2 || j == i || d2 == 0.0 {
                    continue;
                }
                let kij = pair_k(i, j, d2.sqrt());
                if kij > 0.0 {
                    k += kij;
                    if !contact::resolves(mass[i], k + extra, dt) {
                        return true;
                    }
                }
            }
            !contact::resolves(mass[i], k + solid_k(i) + extra, dt)
        };
        // The bubbles whose springs ring faster than the step resolves: the
        // big bubbles (1%) counted first, then each small one whose list
        // could hold enough springs (a bound from its length, so most
        // bubbles at a short step skip the count).
        let stiff: Vec<bool> = {
            let bigs: Vec<usize> = (0..n).into_par_iter().filter(|&i| big(i)).collect();
            let big_k: Vec<(f64, Vec<(u32, f64)>)> = bigs
                .par_iter()
                .map(|&i| {
                    let mut handed = Vec::new();
                    (big_stiffness(i, &mut handed), handed)
                })
                .collect();
            let mut own = vec![0.0; n];
            let mut extra = vec![0.0; n];
            for (&i, (k, handed)) in bigs.iter().zip(&big_k) {
                own[i] = *k;
                for &(j, kj) in handed {
                    extra[j as usize] += kj;
                }
            }
            let spring = p.stiffness.max(p.cohesion);
            (0..n)
                .into_par_iter()
                .map(|i| {
                    if big(i) {
                        return !contact::resolves(mass[i], own[i], dt);
                    }
                    let bound = (pairs.of(i).len() + 1) as f64 * spring + extra[i];
                    !contact::resolves(mass[i], bound, dt) && unresolved(i, extra[i])
                })
                .collect()
        };
        // The damping ratio, worked out once per step.
        let zeta = contact::damping_ratio(p.restitution);
        // Each pair with a stiff bubble is implicit: its spring at the
        // current positions joins the force, its linearised spring and
        // dashpot the coupling; every other pair is explicit as a whole.
        // Each bubble's force, and its implicit couplings, handed shares
        // and solid contact only where it has any (boxed: most bubbles have
        // none, and a full `Contacts` per bubble was 160 bytes of fresh
        // memory each step).
        let results: Vec<(Vector3<f64>, Option<Box<Contacts>>)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut out = Contacts::default();
                partners(i, &mut |j, d2| {
                    if j == i || d2 == 0.0 {
                        return;
                    }
                    let d = d2.sqrt();
                    let nrm = (x[i] - x[j]) / d;
                    let overlap = r[i] + r[j] - d;
                    let m_red = mass[i] * mass[j] / (mass[i] + mass[j]);
                    let c = contact::dashpot(p.stiffness, m_red, zeta);
                    let coh = cohesion(i, Some(j));
                    let handed = big(i) && !big(j) && d >= reach;
                    if stiff[i] || stiff[j] {
                        let k = contact::stiffness(overlap, p.stiffness, coh);
                        if k > 0.0 {
                            let fij = nrm * (k * overlap);
                            let w = contact::implicit_weight(overlap, k, c, dt);
                            out.f += fij;
                            out.couplings.push(Coupling { j: j as u32, n: nrm, w });
                            if handed {
                                out.handed.push((j as u32, -fij));
                                out.handed_couplings.push((j as u32, Coupling { j: i as u32, n: -nrm, w }));
                            }
                        }
                        return;
                    }
                    let closing = -(v[i] - v[j]).dot(&nrm);
                    let fij = nrm * contact::normal_force(overlap, closing, p.stiffness, c, coh);
                    out.f += fij;
                    if handed {
                        out.handed.push((j as u32, -fij));
                    }
                });
                if let Some((dist, nrm, vs)) = solids[i] {
                    let overlap = r[i] - dist;
                    let c = contact::dashpot(p.stiffness, mass[i], zeta);
                    let coh = cohesion(i, None);
                    if stiff[i] {
                        let k = contact::stiffness(overlap, p.stiffness, coh);
                        if k > 0.0 {
                            out.f += nrm * (k * overlap);
                            out.solid = Some((nrm, contact::implicit_weight(overlap, k, c, dt), vs));
                        }
                    } else {
                        let closing = -(v[i] - vs).dot(&nrm);
                        out.f += nrm * contact::normal_force(overlap, closing, p.stiffness, c, coh);
                    }
                }
                out.f += motion::buoyancy(r[i], p.gravity, body[i], media[i].0.density);
                let f = out.f;
                let any = !(out.couplings.is_empty()
                    && out.handed.is_empty()
                    && out.handed_couplings.is_empty()
                    && out.solid.is_none());
                (f, any.then(|| Box::new(out)))
            })
            .collect();
        let mut forces: Vec<Vector3<f64>> = results.iter().map(|e| e.0).collect();
        let mut contacts: Vec<Option<Box<Contacts>>> = results.into_iter().map(|e| e.1).collect();
        // What big bubbles hand to their partners, in bubble order, after
        // every bubble's own couplings.
        for i in 0..n {
            let Some(c) = contacts[i].as_mut() else { continue };
            let (forces_handed, couplings_handed) =
                (std::mem::take(&mut c.handed), std::mem::take(&mut c.handed_couplings));
            for (j, fj) in forces_handed {
                forces[j as usize] += fj;
            }
            for (j, cp) in couplings_handed {
                contacts[j as usize].get_or_insert_with(Default::default).couplings.push(cp);
            }
        }
        let implicit =
            |c: &Option<Box<Contacts>>| c.as_deref().is_some_and(|c| !c.couplings.is_empty() || c.solid.is_some());
        // The implicit rows, numbered in bubble order.
        let set: Vec<usize> = (0..n).filter(|&i| implicit(&contacts[i])).collect();
        let mut row_of = vec![u32::MAX; n];
        for (k, &i) in set.iter().enumerate() {
            row_of[i] = k as u32;
        }
        // Each row takes its bubble's couplings, renumbered to rows.
        let own: Vec<Box<Contacts>> =
            set.iter().map(|&i| contacts[i].take().expect("a bubble of the set has contacts")).collect();
        let rows: Vec<Row> = set
            .par_iter()
            .zip(own.into_par_iter())
            .map(|(&i, own)| {
                let medium = &media[i].0;
                let (mt, beta) = implicit::drag_mass(&v[i], r[i], mass[i], medium, dt);
                let mut diagonal = Matrix3::identity() * (mt + beta * dt);
                let mut rhs = v[i] * mt + (forces[i] + medium.velocity * beta) * dt;
                let Contacts { mut couplings, solid, .. } = *own;
                for c in &mut couplings {
                    diagonal += c.n * c.n.transpose() * c.w;
                    c.j = row_of[c.j as usize];
                }
                if let Some((nrm, w, vs)) = solid {
                    diagonal += nrm * nrm.transpose() * w;
                    rhs += nrm * (w * nrm.dot(&vs));
                }
                Row { diagonal, rhs, couplings }
            })
            .collect();
        let mut implicit_v: Vec<Vector3<f64>> = set.iter().map(|&i| v[i]).collect();
        search.implicit_iterations += implicit::solve(&rows, &mut implicit_v, p.tolerance) as u64;
        search.implicit_rows += set.len() as u64;
        // The new velocities, and the displacements: exact over the step
        // where the drag relaxes a bubble alone, its new velocity's where
        // the contacts are implicit (backward Euler).
        let moved: Vec<Vector3<f64>> = self
            .v
            .par_iter_mut()
            .enumerate()
            .map(|(i, vi)| {
                let mean;
                (*vi, mean) = match row_of[i] {
                    u32::MAX => motion::relax_path(*vi, r[i], mass[i], forces[i], &media[i].0, dt),
                    k => (implicit_v[k as usize], implicit_v[k as usize]),
                };
                mean * dt
            })
            .collect();
        // Contacts with solids are the soft spring above, but a centre that
        // ends inside a solid is put back on its surface with its inward
        // speed removed: the paper's spring (0.01 N/m) cannot hold a bubble
        // against the drag of a pour, and no bubble may pass through glass.
        self.x.par_iter_mut().zip(self.v.par_iter_mut()).zip(&moved).for_each(|((xi, vi), dx)| {
            *xi += dx;
            if let Some((d, nrm, vs)) = liquid.solid(xi, 0.0).filter(|s| s.0 < 0.0) {
                *xi -= nrm * d;
                let vn = (*vi - vs).dot(&nrm);
                if vn < 0.0 {
                    *vi -= nrm * vn;
                }
            }
        });
        self.age.iter_mut().for_each(|a| *a += dt);
        self.rules(p, dt, step, search, (&r, rmax, r_cut, reach));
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

/// A pair force a big bubble hands to a small partner out of its reach.
type Handed = (u32, Vector3<f64>);

/// What [`Liquid::solid`] returns: distance, normal, the solid's velocity.
type SolidAt = (f64, Vector3<f64>, Vector3<f64>);

/// One bubble's contacts in a step: the force at the current positions,
/// the implicit couplings (partner by bubble index), what a big bubble
/// hands to small partners out of their reach, and an implicit contact
/// with a solid (normal, weight, the solid's velocity).
#[derive(Default)]
struct Contacts {
    f: Vector3<f64>,
    couplings: Vec<Coupling>,
    handed: Vec<Handed>,
    handed_couplings: Vec<(u32, Coupling)>,
    solid: Option<(Vector3<f64>, f64, Vector3<f64>)>,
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
