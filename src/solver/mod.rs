//! The solver: owns the particles, their buffers and the scene's physics
//! (a pressure scheme, the force terms, mixing, tension, emitters), and
//! advances them to exact frame times with an adaptive (or fixed,
//! automatically sub-stepped) time step.
//!
//! One step (symplectic Euler; docs/method.md#time-step):
//! 1. neighbour lists by spatial hashing (fluid-fluid, fluid-boundary;
//!    `lists`);
//! 2. density sums and each particle's state from the pressure scheme
//!    (`density`, `crate::pressure`);
//! 3. the scheme's work before the forces (DFSPH's divergence solve);
//! 4. accelerations (`accel`, `crate::forces`) and the step limits
//!    `dt <= cfl h / signal`, `0.25 sqrt(h / a_max)`, `0.125 h^2 / nu`;
//! 5. `v += dt a`, the scheme's correction (DFSPH's density solve),
//!    `x += dt v`; particles outside `bounds` are removed (`step`).
//!
//! Particles are reordered along a Morton curve only at frame boundaries,
//! so a run resumed from a frame's state continues bit for bit.

mod accel;
mod density;
mod lists;
mod setup;
mod state;
mod step;

pub use lists::SKIN;
pub use setup::{expected_speed, fluid_params, sample_fluid};
pub use state::{Snapshot, Stats};
pub use step::{FrameReport, Limits, StepSettings};

use crate::forces::tension::Tension;
use crate::forces::{ForceParams, Local};
use crate::mixing::Mixing;
use crate::pressure::PressureScheme;
use crate::scene::{self, Scene};
use crate::sph::boundary::Boundary;
use crate::sph::emitter::Emitter;
use crate::sph::eos::Eos;
use crate::sph::hash::{NeighborLists, SpatialHash, CHUNK};
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Duration;

/// The pressure scheme's view of the solver's particles, lists and walls,
/// borrowing the fields one by one (so `self.scheme` stays free to borrow
/// mutably beside it).
macro_rules! view {
    ($s:ident) => {
        crate::pressure::View {
            kernel: &$s.kernel,
            domain: $s.forces.domain,
            x: &$s.p.x,
            local: &$s.local,
            fluid: &$s.p.fluid,
            fluid_mass: &$s.fluid_mass,
            nbr: &$s.nbr,
            bnbr: &$s.bnbr,
            bactive: &$s.bactive,
            bcount: &$s.bcount,
            brev: &$s.brev,
            boundary: &$s.boundary,
        }
    };
}
use view;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{0}")]
    Setup(String),
    #[error("frame {frame}, step {step}: particle id {id} has a non-finite {what}; the run is stopped and nothing of this frame is written (try a smaller solver.cfl or solver.dt)")]
    NonFinite { frame: u32, step: u64, id: u32, what: &'static str },
    #[error("frame {frame}: solver.dt = {dt} s exceeds the {limit_name} stability limit {limit:.3e} s (--strict makes this an error; without it the step is sub-stepped)")]
    StepLimit { frame: u32, dt: f64, limit: f64, limit_name: &'static str },
    #[error("frame {frame}: more than solver.max_steps_per_frame = {max} steps (dt fell to {dt:.3e} s); the scene is too stiff or unstable")]
    TooManySteps { frame: u32, max: u64, dt: f64 },
}

/// Wall time per phase of the step, summed over the run.
#[derive(Debug, Clone, Default)]
pub struct PhaseTimes {
    pub lists: Duration,
    pub density: Duration,
    pub boundary_pressure: Duration,
    /// Forces, with the mixing, the gas diffusion and the pairwise tension
    /// summed in the same pass.
    pub forces: Duration,
    /// The rest of the tension: each particle's mixture tension, and the
    /// `paper` model's own passes.
    pub tension: Duration,
    /// DFSPH's factors and solves.
    pub pressure_solve: Duration,
}

/// Per-fluid constants.
#[derive(Debug, Clone)]
pub struct FluidParams {
    pub name: String,
    pub polarity: i8,
    pub mass: f64,
    pub mu: f64,
    pub eos: Eos,
}

/// What the solver reads of a scene: its liquid's sections, typed, and
/// nothing of the stages after it.
#[derive(Debug, Clone, Copy)]
pub struct Settings<'a> {
    /// `[solver]`.
    pub solver: &'a scene::Solver,
    /// `[[fluid]]`, in the scene's order (a particle's fluid index).
    pub fluids: &'a [scene::Fluid],
    /// `[[solid]]`, with mesh solids already read.
    pub solids: &'a [scene::Solid],
    /// `[interface]` (the tension between the polarity groups).
    pub interface: &'a scene::Interface,
    /// `[bubbles]`: the dissolved gas's diffusion and the nucleation
    /// depth, when the scene has bubbles.
    pub bubbles: Option<&'a scene::BubbleSettings>,
    /// `scene.gravity`.
    pub gravity: Vector3<f64>,
    /// `--strict`: a fixed `solver.dt` past a stability limit is an error,
    /// not sub-stepped.
    pub strict: bool,
}

impl<'a> Settings<'a> {
    /// The settings of `scene`.
    pub fn of(scene: &'a Scene, strict: bool) -> Settings<'a> {
        Settings {
            solver: &scene.solver,
            fluids: &scene.fluids,
            solids: &scene.solids,
            interface: &scene.interface,
            bubbles: scene.bubbles.as_ref(),
            gravity: Vector3::from(scene.scene.gravity),
            strict,
        }
    }
}

/// The liquid of a scene and everything it needs to step.
pub struct Solver {
    pub kernel: Kernel,
    pub fluids: Vec<FluidParams>,
    pub p: Particles,
    pub boundary: Boundary,
    pub forces: ForceParams,
    pub settings: StepSettings,
    pub spacing: f64,
    /// Simulation time and step count.
    pub time: f64,
    pub step: u64,
    /// The last step's dt (0 before the first step).
    pub last_dt: f64,
    /// Particles removed by leaving the bounds, in total.
    pub removed: u64,
    // Buffers, reused every step.
    pub rho: Vec<f64>,
    pub pressure: Vec<f64>,
    sound: Vec<f64>,
    bsum: Vec<f64>,
    local: Vec<Local>,
    // Boundary -> fluid lists (CSR by boundary index) and boundary pressures.
    bcount: Vec<u32>,
    bcursor: Vec<u32>,
    brev: Vec<u32>,
    bactive: Vec<u32>,
    /// Zeros, one per boundary particle: the walls' pressure in the force
    /// pass where the scheme gives them none.
    no_wall_pressure: Vec<f64>,
    acc: Vec<Vector3<f64>>,
    grid: SpatialHash,
    /// The fluid hash of the support alone, for tight lists.
    tight_grid: SpatialHash,
    bgrid: SpatialHash,
    /// Verlet skin: lists hold pairs within `s + skin` and are reused until
    /// some particle has moved [`Solver::drift_limit`] since its anchor.
    skin: f64,
    /// Where each particle was at the last full build, or when it last
    /// moved past the drift limit (and its list and its neighbours' were
    /// made again). A list remade only for being near such a particle
    /// keeps its particle's anchor ([`Solver::refresh_lists`]).
    anchor: Vec<Vector3<f64>>,
    lists_valid: bool,
    /// The fluid lists hold only the pairs within the support, no skin
    /// (DFSPH, see [`Solver::update_lists`]): valid only at the positions
    /// they were built at.
    tight: bool,
    /// The scheme's cache of the pairs within the support is at the
    /// current positions: set when its work before the forces ran, cleared
    /// by the force pass that reads it (nothing moves a particle between the
    /// two).
    pairs_fresh: bool,
    /// Neighbour-list rebuilds so far, and partial ones (for reports and
    /// benchmarks).
    pub rebuilds: u64,
    pub partial_rebuilds: u64,
    /// Of the rebuilds, the tight ones ([`Solver::update_lists`]).
    pub tight_rebuilds: u64,
    /// Wall time spent in each phase of the step.
    pub timing: PhaseTimes,
    /// LLSPH mixing, when the scene mixes.
    pub mix: Option<Mixing>,
    /// Surface and interface tension, when the scene has any.
    pub tension: Option<Tension>,
    pub emitters: Vec<Emitter>,
    /// Initial dissolved gas per fluid, when the scene has `[bubbles]`.
    pub gas_fraction: Option<Vec<f64>>,
    /// Diffusion coefficient of the dissolved gas (eq. 8, kg m^-1 s^-1; 0:
    /// none), and its rates from the last force pass.
    pub gas_diffusion: f64,
    dgdt: Vec<f64>,
    /// Particles sampled at the start, and the id the next emitted one gets.
    pub initial_count: u32,
    pub next_id: u32,
    nbr: NeighborLists,
    bnbr: NeighborLists,
    /// Each fluid's particle mass (what the density sums read).
    fluid_mass: Vec<f64>,
    /// The pressure scheme, `solver.method` (`crate::pressure`).
    pub scheme: Box<dyn PressureScheme>,
}

impl Solver {
    /// Visit the fluid particles within the kernel support of any point `p`
    /// (from the hash of the last neighbour-list build, whose cells are a
    /// skin larger than the support, or of the support alone at the current
    /// positions for tight lists), in a fixed order: `visit(j, r^2)`.
    pub fn for_each_near_point(&self, p: &Vector3<f64>, mut visit: impl FnMut(usize, f64)) {
        let s2 = self.kernel.s * self.kernel.s;
        let x = &self.p.x;
        let dom = self.forces.domain;
        let grid = if self.tight { &self.tight_grid } else { &self.grid };
        grid.for_each_near(p, |j, _| {
            let r2 = dom.delta(p, &x[j]).norm_squared();
            if r2 < s2 {
                visit(j, r2);
            }
        });
    }

    /// Neighbours of particle `i` within the support, from its list:
    /// `visit(j, x_i - x_j)`.
    pub fn for_each_neighbour(&self, i: usize, mut visit: impl FnMut(usize, Vector3<f64>)) {
        let s2 = self.kernel.s * self.kernel.s;
        let dom = self.forces.domain;
        for &j in self.nbr.of(i) {
            let d = dom.delta(&self.p.x[i], &self.p.x[j as usize]);
            if d.norm_squared() < s2 {
                visit(j as usize, d);
            }
        }
    }

    /// Release the emitters' due layers at the current time.
    pub fn emit(&mut self) {
        let mut pts = Vec::new();
        for ei in 0..self.emitters.len() {
            pts.clear();
            let v = self.emitters[ei].release(self.time, &mut pts);
            let fluid = self.emitters[ei].fluid;
            for x in &pts {
                self.p.x.push(*x);
                self.p.v.push(v);
                self.p.id.push(self.next_id);
                self.p.fluid.push(fluid);
                if self.p.nf > 0 {
                    let base = self.p.c.len();
                    self.p.c.resize(base + self.p.nf, 0.0);
                    self.p.c[base + fluid as usize] = 1.0;
                }
                if let Some(g) = &self.gas_fraction {
                    self.p.gas.push(g[fluid as usize]);
                }
                self.next_id += 1;
            }
            // New particles are listed by the next `update_lists`, with
            // their neighbours (they have no anchor yet).
        }
    }

    /// After restoring a frame's state: the emitters' progress and the next
    /// id follow from the time alone.
    pub fn resume_emitters(&mut self) {
        let mut next = self.initial_count;
        for e in &mut self.emitters {
            e.released = e.due(self.time);
            next += (e.released * e.disk.len() as u64) as u32;
        }
        self.next_id = next;
    }

    /// Kinetic energy, summed in fixed chunks combined in order.
    pub fn kinetic_energy(&self) -> f64 {
        let parts: Vec<f64> = self
            .p
            .v
            .par_chunks(CHUNK)
            .zip(self.p.fluid.par_chunks(CHUNK))
            .map(|(v, f)| v.iter().zip(f).map(|(v, &f)| 0.5 * self.fluids[f as usize].mass * v.norm_squared()).sum())
            .collect();
        parts.iter().sum()
    }

    /// Total momentum, summed in fixed chunks combined in order.
    pub fn momentum(&self) -> Vector3<f64> {
        let parts: Vec<Vector3<f64>> = self
            .p
            .v
            .par_chunks(CHUNK)
            .zip(self.p.fluid.par_chunks(CHUNK))
            .map(|(v, f)| v.iter().zip(f).map(|(v, &f)| v * self.fluids[f as usize].mass).sum())
            .collect();
        parts.iter().sum()
    }
}

/// |g| of a scene.
pub fn gravity_norm(scene: &Scene) -> f64 {
    Vector3::from(scene.scene.gravity).norm()
}
