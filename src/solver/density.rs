//! The density pass: lists, density sums, each particle's state from its
//! pressure scheme, and the packed values the force pass reads.

use super::{view, FluidParams, Solver};
use crate::forces::Local;
use crate::sph::eos::Eos;
use crate::sph::hash::CHUNK;
use rayon::prelude::*;
use std::time::Instant;

/// A mixed particle's equation of state and viscosity: rest density,
/// stiffness, speed of sound and viscosity weighted by its mass fractions
/// (the mixture model; the Tait exponent is its own fluid's, and `check`
/// requires one EOS kind and exponent per polarity group).
#[inline]
fn mixture(fluids: &[FluidParams], c: &[f64], own: &FluidParams) -> (Eos, f64) {
    let mut e = own.eos;
    let (mut rho0, mut k, mut c0, mut mu) = (0.0, 0.0, 0.0, 0.0);
    for (ck, f) in c.iter().zip(fluids) {
        rho0 += ck * f.eos.rho0;
        k += ck * f.eos.stiffness;
        c0 += ck * f.eos.c0;
        mu += ck * f.mu;
    }
    e.rho0 = rho0;
    e.stiffness = k;
    e.c0 = c0;
    (e, mu)
}

impl Solver {
    /// Neighbour lists, density, pressure and sound speed at the current
    /// positions, from the pressure scheme; also packs the per-particle
    /// values the force loop reads, and the walls' pressures.
    pub fn compute_density(&mut self) {
        let n = self.p.len();
        self.update_lists();
        let t1 = Instant::now();
        self.rho.resize(n, 0.0);
        self.bsum.resize(n, 0.0);
        self.local.resize(n, Local::default());
        if self.scheme.reads_rest_state() {
            self.rest_state();
        }
        // Out of `self` while the view borrows it.
        let (mut rho, mut bsum) = (std::mem::take(&mut self.rho), std::mem::take(&mut self.bsum));
        self.scheme.density(&view!(self), &mut rho, &mut bsum);
        (self.rho, self.bsum) = (rho, bsum);
        self.particle_states();
        let t2 = Instant::now();
        self.timing.density += t2 - t1;
        self.scheme.walls(&view!(self), &self.pressure, &self.rho, &self.forces.gravity);
        self.timing.boundary_pressure += t2.elapsed();
    }

    /// The masses and rest densities in `local`, which a scheme's density
    /// pass may read (set again, the same, by `particle_states`).
    fn rest_state(&mut self) {
        let (fl, fluids, mix, cfr) = (&self.p.fluid, &self.fluids, self.mix.as_ref(), &self.p.c);
        self.local.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, loc)| {
            let f = &fluids[fl[i] as usize];
            loc.mass = f.mass;
            loc.rho0 = match mix {
                Some(m) => mixture(fluids, &cfr[i * m.nf..(i + 1) * m.nf], f).0.rho0,
                None => f.eos.rho0,
            };
        });
    }

    /// Each particle's density, pressure and sound speed from its sums (the
    /// scheme's `state`, with the mixture's equation of state), packed with
    /// the rest of what the force pass reads.
    fn particle_states(&mut self) {
        let n = self.p.len();
        let (x, fl, fluids) = (&self.p.x, &self.p.fluid, &self.fluids);
        self.pressure.resize(n, 0.0);
        self.sound.resize(n, 0.0);
        let (v, bsum, mix, cfr) = (&self.p.v, &self.bsum, self.mix.as_ref(), &self.p.c);
        let scheme = &*self.scheme;
        self.rho
            .par_iter_mut()
            .zip(self.pressure.par_iter_mut())
            .zip(self.sound.par_iter_mut())
            .zip(self.local.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (((rho, p), c), loc))| {
                let f = &fluids[fl[i] as usize];
                let (eos, mu) = match mix {
                    Some(m) => mixture(fluids, &cfr[i * m.nf..(i + 1) * m.nf], f),
                    None => (f.eos, f.mu),
                };
                let st = scheme.state(i, rho, bsum[i], &eos, f.mass);
                (*p, *c) = (st.pressure, st.sound);
                let pf = st.force;
                *loc = Local {
                    x: x[i],
                    v: v[i],
                    rho: *rho,
                    p: pf,
                    p_rho2: pf / (*rho * *rho),
                    inv_rho: 1.0 / *rho,
                    c: *c,
                    mass: f.mass,
                    mu,
                    rho0: eos.rho0,
                    d: mix.map_or(0.0, |m| m.d_of(&cfr[i * m.nf..(i + 1) * m.nf])),
                    pol: f.polarity,
                };
            });
    }
}
