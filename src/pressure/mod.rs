//! Pressure schemes: how a step turns the particles' density into
//! pressure, and pressure into motion (docs/method.md#wcsph,
//! docs/method.md#dfsph).
//!
//! Every scheme is one [`PressureScheme`], chosen per scene by
//! `solver.method` in [`for_method`]:
//! - [`wcsph::Wcsph`], weakly compressible SPH (Becker & Teschner 2007):
//!   `p = B ((rho / rho0)^gamma - 1)` from the density sum, walls at the
//!   pressure Adami et al. (2012) extrapolate, and the pressure force in the
//!   force pass;
//! - [`dfsph::Dfsph`], divergence-free SPH (Bender & Koschier 2015, 2017):
//!   two implicit solves a step, the divergence of the velocities before the
//!   force pass and the density after it.
//!
//! The solver calls a scheme at fixed points of its step
//! (`solver::step`), and never asks which scheme it holds:
//!
//! ```text
//! density      sums (and a scheme's own per-pair work) at the positions
//! state        each particle's rho, p, c from its sums; the force pass's p
//! walls        the walls' pressures for the force pass
//! before       after the density, before the force pass (may change v)
//! forces       the solver's force pass (pairs from `pairs` if fresh)
//! limits       signal speed and any limit of the scheme's own
//! correct      v* = v + dt a in, corrected v out; the reported pressure
//! x += dt v
//! ```

pub mod dfsph;
mod pairs;
pub mod wcsph;

pub use pairs::{PairCache, PairsOf};

use crate::forces::Local;
use crate::scene::{Method, Solver as SolverSettings};
use crate::sph::boundary::Boundary;
use crate::sph::domain::Domain;
use crate::sph::eos::Eos;
use crate::sph::hash::NeighborLists;
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;

/// What a scheme's passes read: positions, packed particle values, lists,
/// walls.
pub struct View<'a> {
    pub kernel: &'a Kernel,
    pub domain: Domain,
    pub x: &'a [Vector3<f64>],
    /// The force pass's per-particle values. Before `density`, only the
    /// masses and rest densities are current, and only for a scheme whose
    /// [`PressureScheme::reads_rest_state`] is true.
    pub local: &'a [Local],
    /// Each particle's fluid, and each fluid's particle mass.
    pub fluid: &'a [u8],
    pub fluid_mass: &'a [f64],
    pub nbr: &'a NeighborLists,
    pub bnbr: &'a NeighborLists,
    /// Boundary particles with fluid in reach, and their fluid neighbours
    /// (CSR by boundary index).
    pub bactive: &'a [u32],
    pub bcount: &'a [u32],
    pub brev: &'a [u32],
    /// The boundary particles (positions, velocities, volumes, and the
    /// acceleration of moving walls).
    pub boundary: &'a Boundary,
}

/// One particle's state from its density sums.
#[derive(Debug, Clone, Copy)]
pub struct State {
    /// The pressure the cache reports and the sound speed the artificial
    /// viscosity reads.
    pub pressure: f64,
    pub sound: f64,
    /// The pressure the force pass applies (0 where the scheme applies its
    /// pressure itself).
    pub force: f64,
}

/// What the step says of itself before the force pass: the Courant number,
/// a fixed step if any, and gravity.
#[derive(Debug, Clone, Copy)]
pub struct StepHint {
    pub cfl: f64,
    pub fixed_dt: Option<f64>,
    pub gravity: Vector3<f64>,
}

/// Iterations of an implicit scheme's solves, summed over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub density: u64,
    pub divergence: u64,
    /// Solves that stopped at `max_iterations` above their tolerance.
    pub capped: u64,
    /// Chebyshev density solves that diverged and finished as plain Jacobi.
    pub fallbacks: u64,
}

impl Counts {
    /// The counts since `before`.
    pub fn since(&self, before: &Counts) -> Counts {
        Counts {
            density: self.density - before.density,
            divergence: self.divergence - before.divergence,
            capped: self.capped - before.capped,
            fallbacks: self.fallbacks - before.fallbacks,
        }
    }
}

/// A pressure scheme, called by the solver at the points of its step that
/// the module doc lists. Only `density` and `state` are required of every
/// scheme; the others default to an explicit scheme that does nothing
/// there.
pub trait PressureScheme: Send + Sync + std::fmt::Debug {
    /// The scheme's name in `solver.method`.
    fn name(&self) -> &'static str;

    /// The initial fluid is compressed to hydrostatic equilibrium (an
    /// explicit scheme's density carries the weight above it); an
    /// incompressible one starts from the uncompressed lattice.
    fn starts_compressed(&self) -> bool {
        true
    }

    /// The lists are refreshed in part and kept in ascending index (a
    /// scheme whose long steps move particles past the drift limit every
    /// step; `solver::lists`).
    fn refreshes_lists_in_part(&self) -> bool {
        false
    }

    /// `view.local` must hold the masses and rest densities before
    /// `density`.
    fn reads_rest_state(&self) -> bool {
        false
    }

    /// A frame starts (a resumed run starts a frame from its saved state, so
    /// a scheme keeps nothing across frames that it cannot rebuild).
    fn begin_frame(&mut self) {}

    /// Density sums at the current positions: `rho_i = m_i sum_j W_ij` over
    /// the fluid list (itself included) and `bsum_i = sum_b V_b W_ib`.
    fn density(&mut self, view: &View, rho: &mut [f64], bsum: &mut [f64]);

    /// Particle `i`'s density (from its sums, in place), pressure and
    /// sound speed, for equation of state `eos` and mass `mass`.
    fn state(&self, i: usize, rho: &mut f64, bsum: f64, eos: &Eos, mass: f64) -> State;

    /// The walls' pressures for the force pass, from the fluid's (`pressure`
    /// and `rho` by particle), one per boundary particle.
    fn walls(&mut self, _view: &View, _pressure: &[f64], _rho: &[f64], _gravity: &Vector3<f64>) {}

    /// The walls' pressures of the last `walls`, by boundary index (empty
    /// where the scheme gives the walls none).
    fn wall_pressure(&self) -> &[f64] {
        &[]
    }

    /// After the density, before the force pass: may correct the velocities
    /// `v`. Returns whether it did (the force pass then reads them).
    fn before_forces(&mut self, _view: &View, _v: &mut [Vector3<f64>], _hint: &StepHint) -> bool {
        false
    }

    /// The pairs within the support at the current positions, if the scheme
    /// worked them out in `density` (the force pass then skips the skin).
    fn pairs(&self) -> Option<&PairCache> {
        None
    }

    /// The speed a signal crosses the particles at, from the top flow speed
    /// and the top sound speed (the Courant limit's).
    fn signal_speed(&self, vmax: f64, cmax: f64) -> f64 {
        cmax + vmax
    }

    /// A step limit of the scheme's own (infinite: none).
    fn step_limit(&self, _h: f64, _gravity: &Vector3<f64>) -> f64 {
        f64::INFINITY
    }

    /// The predicted velocities `v* = v + dt a` in `v`, corrected in place
    /// for a step of `dt`; `pressure` gets the pressure the cache reports.
    fn correct(
        &mut self,
        _view: &View,
        _v: &mut [Vector3<f64>],
        _dt: f64,
        _gravity: Vector3<f64>,
        _pressure: &mut [f64],
    ) {
    }

    /// Particles removed (`keep` false; emitted particles not yet seen by
    /// the scheme may follow at the end).
    fn retain(&mut self, _keep: &[bool]) {}

    /// An implicit scheme's solver iterations so far; `None` for an
    /// explicit one.
    fn counts(&self) -> Option<Counts> {
        None
    }
}

/// The scheme `solver.method` names, for a kernel `kernel` and a top speed
/// of sound `c_max`. A new scheme is a file in this folder and one line
/// here.
pub fn for_method(settings: &SolverSettings, kernel: &Kernel, c_max: f64) -> Box<dyn PressureScheme> {
    match settings.method {
        Method::Wcsph => Box::new(wcsph::Wcsph::default()),
        Method::Dfsph => Box::new(dfsph::Dfsph::for_scene(settings, kernel, c_max)),
    }
}
