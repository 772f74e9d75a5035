//! What the stages read of a solver and give it back: its state at a frame
//! boundary (a snapshot, which a state file holds and a resumed run
//! restores bit for bit), the particles and their fields for a frame's
//! cache, and where the time went.

use super::{FluidParams, PhaseTimes, Solver};
use crate::sph::emitter::Emitter;
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;
use nalgebra::Vector3;

/// A solver's state at a frame boundary: with the scene, all a run needs
/// to continue as if it had not stopped.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    pub time: f64,
    pub step: u64,
    pub last_dt: f64,
    /// Particles removed by leaving the bounds, in total.
    pub removed: u64,
    pub particles: Particles,
}

/// Work counts and wall time of the run so far.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    pub timing: PhaseTimes,
    /// Neighbour-list builds, whole and in part.
    pub rebuilds: u64,
    pub partial_rebuilds: u64,
}

impl Solver {
    /// The state to save at a frame boundary.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            time: self.time,
            step: self.step,
            last_dt: self.last_dt,
            removed: self.removed,
            particles: self.p.clone(),
        }
    }

    /// Continue from `s`, a snapshot of a solver built from the same scene.
    /// An error says what in it does not fit (a broken run, another
    /// scene's fluids, mixing or bubble settings); the solver is then as it
    /// was.
    pub fn restore(&mut self, s: Snapshot) -> Result<(), String> {
        let p = &s.particles;
        let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
        if let Some(i) = p.x.iter().zip(&p.v).position(|(x, v)| !(finite(x) && finite(v))) {
            return Err(format!("a broken run: particle id {} has a non-finite position or velocity", p.id[i]));
        }
        if !(s.time.is_finite() && p.fluid.iter().all(|&f| (f as usize) < self.fluids.len())) {
            return Err("a different scene (bad time or fluid index)".into());
        }
        if p.nf != self.p.nf || p.c.len() != p.x.len() * p.nf {
            return Err("a scene with other mixing settings".into());
        }
        let want_gas = if self.gas_fraction.is_some() { p.x.len() } else { 0 };
        if p.gas.len() != want_gas {
            return Err("a scene with other bubble settings".into());
        }
        (self.time, self.step, self.last_dt, self.removed) = (s.time, s.step, s.last_dt, s.removed);
        self.p = s.particles;
        self.lists_valid = false;
        self.resume_emitters();
        Ok(())
    }

    /// Begin a frame: the particles are reordered along a Morton curve (at
    /// frame boundaries only, so a resumed run continues bit for bit).
    pub fn begin_frame(&mut self) {
        self.reorder();
    }

    /// The simulated time, the steps so far, the last step's length and
    /// the particles removed so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn steps(&self) -> u64 {
        self.step
    }

    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }

    pub fn removed(&self) -> u64 {
        self.removed
    }

    /// The particle spacing `solver.spacing`.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// The fluids' constants, in the scene's order.
    pub fn fluids(&self) -> &[FluidParams] {
        &self.fluids
    }

    /// The particles' density and pressure at their current positions,
    /// for a frame's cache (worked out again here).
    pub fn density_and_pressure(&mut self) -> (&[f64], &[f64]) {
        let n = self.p.len();
        if n > 0 {
            self.compute_density();
        }
        (&self.rho[..n], &self.pressure[..n])
    }

    /// The emitters, in the scene's order.
    pub fn emitters(&self) -> &[Emitter] {
        &self.emitters
    }

    /// How many boundary particles stand for the solids.
    pub fn boundary_particles(&self) -> usize {
        self.boundary.len()
    }

    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// The capillary wave limit of the tension at rest density and the
    /// largest tension coefficient, when the scene has tension.
    pub fn capillary_limit(&self) -> Option<(f64, f64)> {
        let rho = self.fluids.iter().map(|f| f.eos.rho0).fold(f64::INFINITY, f64::min);
        self.tension.as_ref().map(|t| (t.limit(self.kernel.h, rho), t.sigma_max()))
    }

    pub fn stats(&self) -> Stats {
        Stats { timing: self.timing.clone(), rebuilds: self.rebuilds, partial_rebuilds: self.partial_rebuilds }
    }
}
