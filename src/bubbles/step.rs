//! One bubble step's phases, in order: the medium each bubble moves in
//! (wet or dry), the contact search, the bubbles too stiff for explicit
//! springs, the contact forces, the shares big bubbles hand to their
//! partners, the implicit solve of the stiff contacts, and the motion.
//! Coalescence, splitting and bursting follow ([`Bubbles::step_in`]).

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::implicit::{self, Coupling, Row};
use super::motion::{self, LiquidAt};
use super::pairs::Pairs;
use super::{bond_length, contact, radius, Bubbles, Liquid, Params, Search};
use crate::sph::hash::SpatialHash;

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

/// Each bubble's force and, where it has any, its contacts (boxed: most
/// bubbles have none, and a full `Contacts` per bubble was 160 bytes of
/// fresh memory each step).
type Forces = (Vec<Vector3<f64>>, Vec<Option<Box<Contacts>>>);

/// The bubbles of a step before they move, with what their contacts need:
/// radii, masses, solids near each, the contact lists and hash, the bond
/// length, the reach and the radius `r_cut` above which a bubble is big.
struct Near<'a> {
    p: &'a Params,
    dt: f64,
    x: &'a [Vector3<f64>],
    v: &'a [Vector3<f64>],
    dry: &'a [bool],
    r: &'a [f64],
    mass: &'a [f64],
    solids: &'a [Option<SolidAt>],
    hash: &'a SpatialHash,
    pairs: &'a Pairs,
    bond: f64,
    reach: f64,
    reach2: f64,
    rmax: f64,
    r_cut: f64,
}

/// Wet or dry, and the medium each bubble moves in, with the presence.
fn media(at: &[(LiquidAt, f64)], p: &Params) -> Vec<(LiquidAt, f64)> {
    at.par_iter()
        .map(|&(l, presence)| {
            let a = presence.clamp(0.0, 1.0);
            let medium = LiquidAt {
                velocity: l.velocity * a,
                density: a * l.density + (1.0 - a) * p.air_density,
                viscosity: a * l.viscosity + (1.0 - a) * p.air_viscosity,
            };
            (medium, a)
        })
        .collect()
}

impl Bubbles {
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
        let media = media(at, p);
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
        search.update(&self.x, &r, bond, reach, |r| self.sparse(r), (0..n).into_par_iter().any(|i| r[i] > r_cut));
        let (x, dry) = (&self.x, &self.dry);
        let solids: Vec<Option<SolidAt>> =
            (0..n).into_par_iter().map(|i| liquid.solid(&x[i], r[i] + if dry[i] { bond } else { 0.0 })).collect();
        let near = Near {
            p,
            dt,
            x,
            v: &self.v,
            dry,
            r: &r,
            mass: &mass,
            solids: &solids,
            hash: &search.hash,
            pairs: &search.pairs,
            bond,
            reach,
            reach2: reach * reach,
            rmax,
            r_cut,
        };
        let stiff = near.stiff();
        let (mut forces, mut contacts) = near.forces(&stiff, &body, &media);
        hand_over(&mut forces, &mut contacts);
        let (row_of, implicit_v) = self.solve_implicit(contacts, &forces, (&r, &mass, &media), dt, p, search);
        let moved = self.relax(&row_of, &implicit_v, &forces, (&r, &mass, &media), dt);
        self.displace(&moved, liquid);
        self.age.iter_mut().for_each(|a| *a += dt);
        self.rules(p, dt, step, search, (&r, rmax, r_cut, reach));
    }

    /// The implicit rows, numbered in bubble order, each with its bubble's
    /// drag and couplings, solved for their velocities. Returns each
    /// bubble's row (`u32::MAX` for none) and the rows' new velocities.
    fn solve_implicit(
        &self,
        mut contacts: Vec<Option<Box<Contacts>>>,
        forces: &[Vector3<f64>],
        (r, mass, media): (&[f64], &[f64], &[(LiquidAt, f64)]),
        dt: f64,
        p: &Params,
        search: &mut Search,
    ) -> (Vec<u32>, Vec<Vector3<f64>>) {
        let (n, v) = (self.len(), &self.v);
        let implicit =
            |c: &Option<Box<Contacts>>| c.as_deref().is_some_and(|c| !c.couplings.is_empty() || c.solid.is_some());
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
        (row_of, implicit_v)
    }

    /// The new velocities, and the displacements: exact over the step
    /// where the drag relaxes a bubble alone, its new velocity's where
    /// the contacts are implicit (backward Euler).
    fn relax(
        &mut self,
        row_of: &[u32],
        implicit_v: &[Vector3<f64>],
        forces: &[Vector3<f64>],
        (r, mass, media): (&[f64], &[f64], &[(LiquidAt, f64)]),
        dt: f64,
    ) -> Vec<Vector3<f64>> {
        self.v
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
            .collect()
    }

    /// Move the bubbles by `moved`. Contacts with solids are the soft
    /// spring of the forces, but a centre that ends inside a solid is put
    /// back on its surface with its inward speed removed: the paper's
    /// spring (0.01 N/m) cannot hold a bubble against the drag of a pour,
    /// and no bubble may pass through glass.
    fn displace(&mut self, moved: &[Vector3<f64>], liquid: &impl Liquid) {
        self.x.par_iter_mut().zip(self.v.par_iter_mut()).zip(moved).for_each(|((xi, vi), dx)| {
            *xi += dx;
            if let Some((d, nrm, vs)) = liquid.solid(xi, 0.0).filter(|s| s.0 < 0.0) {
                *xi -= nrm * d;
                let vn = (*vi - vs).dot(&nrm);
                if vn < 0.0 {
                    *vi -= nrm * vn;
                }
            }
        });
    }
}

/// What big bubbles hand to their partners, in bubble order, after every
/// bubble's own couplings.
fn hand_over(forces: &mut [Vector3<f64>], contacts: &mut [Option<Box<Contacts>>]) {
    for i in 0..contacts.len() {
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
}

impl Near<'_> {
    /// Whether bubble `i` is above `r_cut`.
    fn big(&self, i: usize) -> bool {
        self.r[i] > self.r_cut
    }

    /// Each bubble takes the pairs within the reach from its list, in
    /// ascending index; one above `r_cut` searches its own larger ball
    /// and hands the pair's share to a partner below `r_cut` that is out
    /// of that partner's reach.
    fn partners(&self, i: usize, visit: &mut dyn FnMut(usize, f64)) {
        let x = self.x;
        if self.big(i) {
            self.hash.for_each_in_ball(&x[i], self.r[i] + self.rmax + self.bond, &mut *visit);
        } else {
            for &j in self.pairs.of(i) {
                let d2 = (x[i] - x[j as usize]).norm_squared();
                if d2 < self.reach2 {
                    visit(j as usize, d2);
                }
            }
        }
    }

    /// The cohesion of dry bubble `i` with dry `j` (or a solid, `None`).
    fn cohesion(&self, i: usize, j: Option<usize>) -> Option<(f64, f64)> {
        let (p, dry) = (self.p, self.dry);
        (dry[i] && j.is_none_or(|j| dry[j]) && p.cohesion > 0.0).then_some((p.cohesion, p.breakage))
    }

    /// The stiffness of the pair `(i, j)` at distance `d` now.
    fn pair_k(&self, i: usize, j: usize, d: f64) -> f64 {
        contact::stiffness(self.r[i] + self.r[j] - d, self.p.stiffness, self.cohesion(i, Some(j)))
    }

    /// The stiffness of `i`'s contact with a solid (zero without one).
    fn solid_k(&self, i: usize) -> f64 {
        self.solids[i]
            .map_or(0.0, |(dist, _, _)| contact::stiffness(self.r[i] - dist, self.p.stiffness, self.cohesion(i, None)))
    }

    /// The stiffness of big bubble `i`'s contacts; it notes the share of
    /// each it hands to a partner.
    fn big_stiffness(&self, i: usize, handed: &mut Vec<(u32, f64)>) -> f64 {
        let mut k = 0.0;
        self.partners(i, &mut |j, d2| {
            if j == i || d2 == 0.0 {
                return;
            }
            let d = d2.sqrt();
            let kij = self.pair_k(i, j, d);
            k += kij;
            if !self.big(j) && d >= self.reach && kij > 0.0 {
                handed.push((j as u32, kij));
            }
        });
        k + self.solid_k(i)
    }

    /// Whether small bubble `i`'s contacts, with `extra` handed to it,
    /// are too stiff for the step: their sum, stopped once past the
    /// limit. Its terms are not negative and a rounded sum of such never
    /// falls, so the answer is the whole sum's; at a long step one
    /// spring is past it, and a foam bubble reads one or two of its
    /// partners instead of all.
    fn unresolved(&self, i: usize, extra: f64) -> bool {
        let (x, mass, dt) = (self.x, self.mass, self.dt);
        let mut k = 0.0;
        for &j in self.pairs.of(i) {
            let j = j as usize;
            let d2 = (x[i] - x[j]).norm_squared();
            if d2 >= self.reach2 || j == i || d2 == 0.0 {
                continue;
            }
            let kij = self.pair_k(i, j, d2.sqrt());
            if kij > 0.0 {
                k += kij;
                if !contact::resolves(mass[i], k + extra, dt) {
                    return true;
                }
            }
        }
        !contact::resolves(mass[i], k + self.solid_k(i) + extra, dt)
    }

    /// The bubbles whose springs ring faster than the step resolves: the
    /// big bubbles (1%) counted first, then each small one whose list
    /// could hold enough springs (a bound from its length, so most
    /// bubbles at a short step skip the count).
    fn stiff(&self) -> Vec<bool> {
        let (n, mass, dt) = (self.x.len(), self.mass, self.dt);
        let bigs: Vec<usize> = (0..n).into_par_iter().filter(|&i| self.big(i)).collect();
        let big_k: Vec<(f64, Vec<(u32, f64)>)> = bigs
            .par_iter()
            .map(|&i| {
                let mut handed = Vec::new();
                (self.big_stiffness(i, &mut handed), handed)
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
        let spring = self.p.stiffness.max(self.p.cohesion);
        (0..n)
            .into_par_iter()
            .map(|i| {
                if self.big(i) {
                    return !contact::resolves(mass[i], own[i], dt);
                }
                let bound = (self.pairs.of(i).len() + 1) as f64 * spring + extra[i];
                !contact::resolves(mass[i], bound, dt) && self.unresolved(i, extra[i])
            })
            .collect()
    }

    /// Each pair with a stiff bubble is implicit: its spring at the
    /// current positions joins the force, its linearised spring and
    /// dashpot the coupling; every other pair is explicit as a whole.
    /// Each bubble's force, with its buoyancy, and its implicit couplings,
    /// handed shares and solid contact only where it has any.
    fn forces(&self, stiff: &[bool], body: &[f64], media: &[(LiquidAt, f64)]) -> Forces {
        // The damping ratio, worked out once per step.
        let zeta = contact::damping_ratio(self.p.restitution);
        let results: Vec<(Vector3<f64>, Option<Box<Contacts>>)> = (0..self.x.len())
            .into_par_iter()
            .map(|i| {
                let mut out = Contacts::default();
                self.pair_contacts(i, stiff, zeta, &mut out);
                self.solid_contact(i, stiff[i], zeta, &mut out);
                out.f += motion::buoyancy(self.r[i], self.p.gravity, body[i], media[i].0.density);
                let f = out.f;
                let any = !(out.couplings.is_empty()
                    && out.handed.is_empty()
                    && out.handed_couplings.is_empty()
                    && out.solid.is_none());
                (f, any.then(|| Box::new(out)))
            })
            .collect();
        let forces: Vec<Vector3<f64>> = results.iter().map(|e| e.0).collect();
        let contacts: Vec<Option<Box<Contacts>>> = results.into_iter().map(|e| e.1).collect();
        (forces, contacts)
    }

    /// Bubble `i`'s contacts with its partners into `out`.
    fn pair_contacts(&self, i: usize, stiff: &[bool], zeta: f64, out: &mut Contacts) {
        let (p, x, v, r, mass, dt) = (self.p, self.x, self.v, self.r, self.mass, self.dt);
        self.partners(i, &mut |j, d2| {
            if j == i || d2 == 0.0 {
                return;
            }
            let d = d2.sqrt();
            let nrm = (x[i] - x[j]) / d;
            let overlap = r[i] + r[j] - d;
            let m_red = mass[i] * mass[j] / (mass[i] + mass[j]);
            let c = contact::dashpot(p.stiffness, m_red, zeta);
            let coh = self.cohesion(i, Some(j));
            let handed = self.big(i) && !self.big(j) && d >= self.reach;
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
    }

    /// Bubble `i`'s contact with a solid, if any, into `out`: implicit
    /// where the bubble is `stiff`.
    fn solid_contact(&self, i: usize, stiff: bool, zeta: f64, out: &mut Contacts) {
        let Some((dist, nrm, vs)) = self.solids[i] else { return };
        let (p, mass, dt) = (self.p, self.mass, self.dt);
        let overlap = self.r[i] - dist;
        let c = contact::dashpot(p.stiffness, mass[i], zeta);
        let coh = self.cohesion(i, None);
        if stiff {
            let k = contact::stiffness(overlap, p.stiffness, coh);
            if k > 0.0 {
                out.f += nrm * (k * overlap);
                out.solid = Some((nrm, contact::implicit_weight(overlap, k, c, dt), vs));
            }
        } else {
            let closing = -(self.v[i] - vs).dot(&nrm);
            out.f += nrm * contact::normal_force(overlap, closing, p.stiffness, c, coh);
        }
    }
}
