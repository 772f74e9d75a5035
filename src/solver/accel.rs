//! The force pass: every particle's acceleration from its neighbours
//! (pressure, viscosity, walls, tension; `forces`), with the mixing's and
//! the dissolved gas's rates in the same loop, and the step limits.

use super::{Limits, Solver};
use crate::forces::tension::{Inputs, PairSum};
use crate::forces::{boundary_pair, fluid_pair, Local};
use crate::mixing::llsph_weight;
use crate::pressure::PairCache;
use crate::scene::KernelKind;
use crate::sph::hash::CHUNK;
use crate::sph::kernel::{CUBIC, PAPER, WENDLAND};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Instant;

/// What every particle's force sum reads besides the particles: the
/// tension's pair constants, the scheme's pair cache (when current) and
/// the walls' pressures.
#[derive(Clone, Copy)]
struct Pass<'a, 'b> {
    ten: Option<&'a PairSum<'b>>,
    pairs: Option<&'a PairCache>,
    wall_pressure: &'a [f64],
}

impl Solver {
    /// Acceleration of particle `i`; with `MIX`, also its LLSPH fraction
    /// rates into `dc` and weight sum into `ws`, in the same pass over the
    /// neighbours (the pair terms share the distance and kernel gradient, so
    /// mixing adds little beyond reading the neighbour's fractions); with
    /// `GAS`, the dissolved gas's rate and weight sum into `g` (Cleary eq. 8,
    /// the same LLSPH form between every pair of liquid particles).
    #[inline(always)]
    fn particle_accel<const K: u8, const MIX: bool, const GAS: bool>(
        &self,
        i: usize,
        dc: &mut [f64],
        ws: &mut f64,
        g: &mut [f64; 2],
        pass: Pass,
    ) -> Vector3<f64> {
        let fp = &self.forces;
        let me = self.local[i];
        let mut sum = fp.gravity;
        let (ten, cached) = (pass.ten, pass.pairs.map(|c| c.of(i)));
        let si = ten.map_or(0.0, |t| t.sigma(i));
        let (mut tf, mut tw) = (Vector3::zeros(), Vector3::zeros());
        let mut fluid = |j: usize, r: Vector3<f64>, f: f64| {
            let o = &self.local[j];
            let (a, ftil) = fluid_pair::<K>(fp, &me, o, &r, f);
            sum += a;
            if let Some(t) = ten {
                tf += t.fluid(&me, si, o, j, &r);
            }
            self.diffuse::<MIX, GAS>(i, j, &me, o, ftil, dc, ws, g);
        };
        // Within a DFSPH step the factors' pass has just listed the pairs
        // inside the support, with `W'(r) / r`, at these positions: the
        // loop skips the Verlet skin's pairs (a third of the lists, every
        // one of whose terms is 0) and the kernel. The sums are the same
        // bit for bit: the terms are added in the same order, and adding a
        // zero changes no sum that starts at +0 or gravity.
        if let Some((js, fs, _, _)) = cached {
            for (&j, &f) in js.iter().zip(fs) {
                let j = j as usize;
                fluid(j, fp.domain.delta(&me.x, &self.local[j].x), f);
            }
        } else {
            for &j in self.nbr.of(i) {
                let j = j as usize;
                if j == i {
                    continue;
                }
                let r = fp.domain.delta(&me.x, &self.local[j].x);
                fluid(j, r, fp.kernel.fk::<K>(r.norm()));
            }
        }
        let mut wall = |b: usize, r: Vector3<f64>, f: f64| {
            let vol = self.boundary.volume[b];
            sum += boundary_pair::<K>(fp, &me, &r, f, &self.boundary.v[b], vol, pass.wall_pressure[b]);
            if let Some(t) = ten.filter(|_| si > 0.0) {
                tw += t.wall(&r, vol);
            }
        };
        if let Some((_, _, bs, bfs)) = cached {
            for (&b, &f) in bs.iter().zip(bfs) {
                let b = b as usize;
                wall(b, fp.domain.delta(&me.x, &self.boundary.x[b]), f);
            }
        } else {
            for &b in self.bnbr.of(i) {
                let b = b as usize;
                let r = fp.domain.delta(&me.x, &self.boundary.x[b]);
                wall(b, r, fp.kernel.fk::<K>(r.norm()));
            }
        }
        match ten {
            Some(t) => sum + t.finish(tf, tw, si, me.mass),
            None => sum,
        }
    }

    /// One pair's LLSPH terms, in the force loop: with `GAS`, the dissolved
    /// gas's rate and weight sum into `g` (Cleary eq. 8, between every pair
    /// of liquid particles); with `MIX`, the fractions' rates into `dc` and
    /// the weight sum into `ws` (within a polarity group, `crate::mixing`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn diffuse<const MIX: bool, const GAS: bool>(
        &self,
        i: usize,
        j: usize,
        me: &Local,
        o: &Local,
        ftil: f64,
        dc: &mut [f64],
        ws: &mut f64,
        g: &mut [f64; 2],
    ) {
        if GAS {
            let d = self.gas_diffusion;
            let w = llsph_weight(o.mass, me.inv_rho, o.inv_rho, d, d, ftil);
            g[0] += w * (self.p.gas[j] - self.p.gas[i]);
            g[1] += w;
        }
        if MIX && o.pol == me.pol && me.d + o.d > 0.0 {
            let w = llsph_weight(o.mass, me.inv_rho, o.inv_rho, me.d, o.d, ftil);
            *ws += w;
            if let Some(m) = &self.mix {
                let nf = self.p.nf;
                let (ci, cj) = (&self.p.c[i * nf..(i + 1) * nf], &self.p.c[j * nf..(j + 1) * nf]);
                for &k in &m.evolved {
                    dc[k] += w * (cj[k] - ci[k]);
                }
            }
        }
    }

    fn accelerations<const K: u8>(
        &self,
        acc: &mut [Vector3<f64>],
        mix: (&mut [f64], &mut [f64]),
        gas: (&mut [f64], &mut [f64]),
        pass: Pass,
    ) {
        match (self.mix.is_some(), self.gas_diffusion > 0.0) {
            (false, false) => self.accel_pass::<K, false, false>(acc, mix, gas, pass),
            (false, true) => self.accel_pass::<K, false, true>(acc, mix, gas, pass),
            (true, false) => self.accel_pass::<K, true, false>(acc, mix, gas, pass),
            (true, true) => self.accel_pass::<K, true, true>(acc, mix, gas, pass),
        }
    }

    /// `particle_accel` for every particle, by chunks of `CHUNK` particles:
    /// a chunk writes its own slices of the outputs, the fractions' rates
    /// and weight sums with `MIX` and the gas's with `GAS` (those arrays are
    /// empty when off, and the chunk gets empty slices).
    fn accel_pass<const K: u8, const MIX: bool, const GAS: bool>(
        &self,
        acc: &mut [Vector3<f64>],
        (dcdt, wsum): (&mut [f64], &mut [f64]),
        (dgdt, gsum): (&mut [f64], &mut [f64]),
        pass: Pass,
    ) {
        let nf = self.mix.as_ref().map_or(1, |m| m.nf);
        let count = acc.len().div_ceil(CHUNK);
        fn chunks(v: &mut [f64], per: usize, on: bool, count: usize) -> Vec<&mut [f64]> {
            if on {
                v.chunks_mut(CHUNK * per).collect()
            } else {
                (0..count).map(|_| &mut [][..]).collect()
            }
        }
        let (dc, ws) = (chunks(dcdt, nf, MIX, count), chunks(wsum, 1, MIX, count));
        let (dg, gs) = (chunks(dgdt, 1, GAS, count), chunks(gsum, 1, GAS, count));
        acc.par_chunks_mut(CHUNK).zip(dc).zip(ws).zip(dg.into_par_iter().zip(gs)).enumerate().for_each(
            |(c, (((acc, dc), ws), (dg, gs)))| {
                for (k, a) in acc.iter_mut().enumerate() {
                    let (mut w, mut g) = (0.0, [0.0; 2]);
                    let d: &mut [f64] = if MIX { &mut dc[k * nf..(k + 1) * nf] } else { &mut [] };
                    d.fill(0.0);
                    *a = self.particle_accel::<K, MIX, GAS>(c * CHUNK + k, d, &mut w, &mut g, pass);
                    if MIX {
                        ws[k] = w;
                    }
                    if GAS {
                        (dg[k], gs[k]) = (g[0], g[1]);
                    }
                }
            },
        );
    }

    /// Accelerations from the current density; returns the step limits.
    pub fn compute_forces(&mut self) -> Limits {
        let n = self.p.len();
        self.acc.resize(n, Vector3::zeros());
        let mut acc = std::mem::take(&mut self.acc);
        let (mut dcdt, mut wsum) = match self.mix.as_mut() {
            Some(m) => {
                m.dcdt.resize(n * m.nf, 0.0);
                m.wsum.resize(n, 0.0);
                (std::mem::take(&mut m.dcdt), std::mem::take(&mut m.wsum))
            }
            None => (Vec::new(), Vec::new()),
        };
        let gas_n = if self.gas_diffusion > 0.0 { n } else { 0 };
        let mut dgdt = std::mem::take(&mut self.dgdt);
        let mut gsum = vec![0.0; gas_n];
        dgdt.resize(gas_n, 0.0);
        // Tension first: the `paper` model's own passes, or the pairwise
        // model's constants for the force loop below.
        let t1 = Instant::now();
        let mut tension = self.tension.take();
        let pairs = tension.as_mut().and_then(|t| t.compute(&self.tension_inputs()));
        self.timing.tension += t1.elapsed();
        let this = &*self;
        let t0 = Instant::now();
        let (mix, gas) = ((&mut dcdt[..], &mut wsum[..]), (&mut dgdt[..], &mut gsum[..]));
        let wall_pressure = match self.scheme.wall_pressure() {
            w if w.len() == self.boundary.len() => w,
            _ => &self.no_wall_pressure,
        };
        let cache = if self.pairs_fresh { self.scheme.pairs() } else { None };
        let pass = Pass { ten: pairs.as_ref(), pairs: cache, wall_pressure };
        match self.kernel.kind {
            KernelKind::Cubic => this.accelerations::<CUBIC>(&mut acc, mix, gas, pass),
            KernelKind::Wendland => this.accelerations::<WENDLAND>(&mut acc, mix, gas, pass),
            KernelKind::Paper => this.accelerations::<PAPER>(&mut acc, mix, gas, pass),
        }
        let paper = pairs.is_none();
        self.pairs_fresh = false;
        self.dgdt = dgdt;
        // The gas's positivity bound, like the mixing's below.
        let gmax = gsum.par_iter().copied().reduce(|| 0.0, f64::max);
        self.timing.forces += t0.elapsed();
        let mut capillary = f64::INFINITY;
        if let Some(t) = tension {
            if paper {
                acc.par_iter_mut().zip(t.acc.par_iter()).for_each(|(a, t)| *a += t);
            }
            let rho_min = self.fluids.iter().map(|f| f.eos.rho0).fold(f64::INFINITY, f64::min);
            capillary = t.limit(self.kernel.h, rho_min);
            self.tension = Some(t);
        }
        self.acc = acc;
        // The LLSPH positivity bound from the weight sums (see `mixing`).
        let diffusion = match self.mix.as_mut() {
            Some(m) => {
                let wmax = wsum.par_iter().copied().reduce(|| 0.0, f64::max);
                m.dcdt = dcdt;
                m.wsum = wsum;
                if wmax > 0.0 {
                    1.0 / wmax
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        };
        let diffusion = if gmax > 0.0 { diffusion.min(1.0 / gmax) } else { diffusion };
        let mut limits = self.limits(diffusion);
        limits.capillary = capillary;
        limits
    }

    /// The step limits after a force pass, for the diffusion bound
    /// `diffusion`: the signal speed is the scheme's, the viscosity the
    /// larger of the liquids' and the artificial viscosity's.
    fn limits(&self, diffusion: f64) -> Limits {
        // Maxima are exact whatever the reduction order.
        let vmax = self.p.v.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max);
        let amax = self.acc.par_iter().map(|a| a.norm()).reduce(|| 0.0, f64::max);
        let cmax = self.sound.par_iter().copied().reduce(|| 0.0, f64::max);
        let h = self.kernel.h;
        // Monaghan's viscosity acts as nu = alpha h c / 10 (in 3-D).
        let nu_art = self.forces.alpha * h * cmax / 10.0;
        let nu = self.fluids.iter().map(|f| f.mu / f.eos.rho0).fold(nu_art, f64::max);
        let signal = self.scheme.signal_speed(vmax, cmax);
        let mut limits = Limits::new(self.settings.cfl, h, signal, amax, nu, diffusion);
        limits.force = limits.force.min(self.scheme.step_limit(h, &self.forces.gravity));
        limits
    }

    /// What the tension passes read (after `compute_density`).
    pub fn tension_inputs(&self) -> Inputs<'_> {
        Inputs {
            kernel: &self.kernel,
            domain: self.forces.domain,
            local: &self.local,
            fluid: &self.p.fluid,
            c: &self.p.c,
            nf: self.p.nf,
            nbr: &self.nbr,
            bnbr: &self.bnbr,
            bx: &self.boundary.x,
            bvol: &self.boundary.volume,
        }
    }
}
