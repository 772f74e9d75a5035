//! The weakly compressible SPH solver: owns the particles and every buffer,
//! and advances them to exact frame times with an adaptive (or fixed,
//! automatically sub-stepped) time step.
//!
//! One step (symplectic Euler, Becker & Teschner 2007):
//! 1. neighbour lists by spatial hashing (fluid-fluid, fluid-boundary);
//! 2. density by summation, `rho_i = sum_j m_j W_ij + rho_i sum_b V_b W_ib`
//!    (boundary particles stand for fluid of the neighbour's own density, so
//!    a compressed layer at a wall is not under-counted);
//! 3. pressure from the equation of state;
//! 4. accelerations (`forces.rs`) and the step limits
//!    `dt <= cfl h / (c + v_max)`, `0.25 sqrt(h / a_max)`, `0.125 h^2 / nu`;
//! 5. `v += dt a`, `x += dt v`; particles outside `bounds` are removed.
//!
//! Particles are reordered along a Morton curve only at frame boundaries,
//! so a run resumed from a frame's state continues bit for bit.

use crate::forces::tension::{Inputs, PairSum, Tension};
use crate::forces::{boundary_pair, boundary_pressure, fluid_pair, ForceParams, Local};
use crate::mixing::Mixing;
use crate::pressure::dfsph::{Dfsph, View};
use crate::scene::{EosKind, KernelKind, Method, Scene};
use crate::sph::boundary::Boundary;
use crate::sph::domain::Domain;
use crate::sph::emitter::Emitter;
use crate::sph::eos::Eos;
use crate::sph::hash::{NeighborLists, SpatialHash, CHUNK};
use crate::sph::kernel::{Kernel, CUBIC, PAPER, WENDLAND};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::{Duration, Instant};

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

/// Structure-of-arrays particle storage.
#[derive(Debug, Default, Clone)]
pub struct Particles {
    pub x: Vec<Vector3<f64>>,
    pub v: Vec<Vector3<f64>>,
    pub id: Vec<u32>,
    pub fluid: Vec<u8>,
    /// Mass fractions, `nf` per particle (empty when the scene does not mix).
    pub c: Vec<f64>,
    pub nf: usize,
    /// Dissolved gas per particle, as a volume fraction of free gas (empty
    /// when the scene has no `[bubbles]`); `bubbles::System` evolves it.
    pub gas: Vec<f64>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let n: Vec<T> = order.iter().map(|&i| v[i as usize]).collect();
            *v = n;
        }
        apply(&mut self.x, order);
        apply(&mut self.v, order);
        apply(&mut self.id, order);
        apply(&mut self.fluid, order);
        if !self.gas.is_empty() {
            apply(&mut self.gas, order);
        }
        if self.nf > 0 {
            let nf = self.nf;
            let c: Vec<f64> =
                order.iter().flat_map(|&i| self.c[i as usize * nf..(i as usize + 1) * nf].to_vec()).collect();
            self.c = c;
        }
    }
    /// Keep the particles whose `keep` is true, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn apply<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        apply(&mut self.x, keep);
        apply(&mut self.v, keep);
        apply(&mut self.id, keep);
        apply(&mut self.fluid, keep);
        if !self.gas.is_empty() {
            apply(&mut self.gas, keep);
        }
        if self.nf > 0 {
            let nf = self.nf;
            let c: Vec<f64> = self.c.chunks(nf).zip(keep).filter(|(_, k)| **k).flat_map(|(c, _)| c.to_vec()).collect();
            self.c = c;
        }
    }
}

/// Settings of the time integration.
#[derive(Debug, Clone)]
pub struct StepSettings {
    pub cfl: f64,
    pub fixed_dt: Option<f64>,
    pub strict: bool,
    pub max_steps_per_frame: u64,
    pub bounds: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// What happened while advancing one frame.
#[derive(Debug, Clone, Default)]
pub struct FrameReport {
    pub steps: u64,
    pub min_dt: f64,
    pub max_dt: f64,
    /// Fixed steps that exceeded a stability limit and were sub-stepped.
    pub substepped: u64,
    pub limit_name: &'static str,
    pub removed: u64,
    /// DFSPH iterations in this frame (density, divergence), and solves
    /// that stopped at `max_iterations` above their tolerance.
    pub iterations: (u64, u64),
    pub capped: u64,
    /// Chebyshev density solves that diverged and finished as plain Jacobi.
    pub fallbacks: u64,
    /// How many adaptive steps each limit set (in `Limits::NAMES` order),
    /// so a slow frame says why it is slow. A step cut to land on the
    /// frame's end counts for the limit it was cut from; fixed steps
    /// (`solver.dt`) count for none.
    pub limited_by: [u64; Limits::NAMES.len()],
}

impl FrameReport {
    /// The limits that set this frame's steps, most frequent first
    /// (`CFL 120, force 8`).
    pub fn limits_summary(&self) -> String {
        let mut v: Vec<(u64, &str)> =
            self.limited_by.iter().zip(Limits::NAMES.iter()).filter(|(n, _)| **n > 0).map(|(n, s)| (*n, *s)).collect();
        v.sort_by_key(|e| std::cmp::Reverse(e.0));
        v.iter().map(|(n, s)| format!("{s} {n}")).collect::<Vec<_>>().join(", ")
    }
}

/// The solver's time-step limits for the current state.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub cfl: f64,
    pub force: f64,
    pub viscous: f64,
    /// The LLSPH positivity bound (infinite without mixing).
    pub diffusion: f64,
    /// The capillary wave limit (infinite without tension).
    pub capillary: f64,
}

impl Limits {
    /// The limits for smoothing length `h`, Courant number `cfl`, a signal
    /// speed `c + v`, a top acceleration, a top kinematic viscosity and the
    /// diffusion bound: `cfl h / (c + v)`, `0.25 sqrt(h / a)`, `0.125 h^2 / nu`.
    pub fn new(cfl: f64, h: f64, speed: f64, accel: f64, nu: f64, diffusion: f64) -> Limits {
        Limits {
            cfl: cfl * h / speed.max(1e-300),
            force: if accel > 0.0 { 0.25 * (h / accel).sqrt() } else { f64::INFINITY },
            viscous: if nu > 0.0 { 0.125 * h * h / nu } else { f64::INFINITY },
            diffusion,
            capillary: f64::INFINITY,
        }
    }

    /// The limits' names, in the order `index` numbers them, then the
    /// emitter's one layer a step (`EMITTER`), which the step adds.
    pub const NAMES: [&'static str; 6] = ["CFL", "force", "viscous", "diffusion", "capillary", "emitter"];
    pub const EMITTER: usize = 5;

    /// The smallest limit and its index in `NAMES`.
    pub fn index(&self) -> (f64, usize) {
        let all = [self.cfl, self.force, self.viscous, self.diffusion, self.capillary];
        let mut best = (all[0], 0);
        for (k, &l) in all.iter().enumerate().skip(1) {
            if l < best.0 {
                best = (l, k);
            }
        }
        best
    }
}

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
    bvals: Vec<f64>,
    bpress: Vec<f64>,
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
    /// DFSPH's cache of the pairs within the support is at the current
    /// positions: set by the step's divergence solve, cleared by the force
    /// pass that reads it (nothing moves a particle between the two).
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
    /// The implicit pressure solver, with `solver.method = "dfsph"`.
    pub dfsph: Option<Dfsph>,
}

/// The expected top speed: the scene's, or free fall over the fluid's
/// initial height, or the fastest initial velocity.
pub fn expected_speed(scene: &Scene) -> Option<f64> {
    if let Some(v) = scene.solver.expected_speed {
        return Some(v);
    }
    let g = Vector3::from(scene.scene.gravity).norm();
    let (mut lo, mut hi, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for f in &scene.fluids {
        let v0 = Vector3::from(f.velocity).norm();
        for b in &f.boxes {
            lo = lo.min(b.min[1]);
            hi = hi.max(b.max[1]);
            vmax = vmax.max(b.velocity.map(|v| Vector3::from(v).norm()).unwrap_or(v0));
        }
        for s in &f.spheres {
            lo = lo.min(s.center[1] - s.radius);
            hi = hi.max(s.center[1] + s.radius);
            vmax = vmax.max(s.velocity.map(|v| Vector3::from(v).norm()).unwrap_or(v0));
        }
        for c in &f.cylinders {
            lo = lo.min(c.center[1]);
            hi = hi.max(c.center[1] + c.height);
            vmax = vmax.max(c.velocity.map(|v| Vector3::from(v).norm()).unwrap_or(v0));
        }
    }
    let fall = if hi > lo { (2.0 * g * (hi - lo)).sqrt() } else { 0.0 };
    let mut v = fall.max(vmax);
    // An emitted stream arrives with its speed plus its fall to the fluid.
    for f in &scene.fluids {
        for e in &f.emitters {
            let drop = if lo.is_finite() { (e.position[1] - lo).max(0.0) } else { 0.0 };
            v = v.max((e.speed * e.speed + 2.0 * g * drop).sqrt());
        }
    }
    (v > 0.0).then_some(v)
}

/// Build each fluid's constants (mass from the lattice sum, EOS).
pub fn fluid_params(scene: &Scene, kernel: &Kernel) -> Result<Vec<FluidParams>, SimError> {
    let dx = scene.solver.spacing;
    let lattice = kernel.lattice_sum(dx);
    let vexp = expected_speed(scene);
    scene
        .fluids
        .iter()
        .map(|f| {
            let eos = match f.eos {
                EosKind::Tait => {
                    let c = match (f.speed_of_sound, vexp) {
                        (Some(c), _) => c,
                        (None, Some(v)) => 10.0 * v,
                        (None, None) => {
                            return Err(SimError::Setup(format!(
                                "fluid.{}: no gravity or initial motion to derive a speed of sound from; set fluid.{}.speed_of_sound or solver.expected_speed",
                                f.name, f.name
                            )))
                        }
                    };
                    Eos::tait(f.density, c, f.gamma)
                }
                EosKind::Linear => Eos::linear(f.density, f.stiffness.unwrap_or(1.0)),
            };
            Ok(FluidParams {
                name: f.name.clone(),
                polarity: f.polarity,
                mass: f.density / lattice,
                mu: f.viscosity,
                eos,
            })
        })
        .collect()
}

/// Sample the scene's initial fluid volumes on a lattice, leaving out points
/// inside solids (closer than half a spacing) or overlapping earlier volumes.
/// Hydrostatic compression of a lattice column of height `height` (along
/// `up`, from `bottom`): the particle at uncompressed height `eta` carries
/// the weight `rho0 g (H - eta)` per unit area (mass is conserved), so its
/// compressed height is `y(eta) = int_0^eta rho0 / rho(p(eta')) d eta'`
/// (trapezoid rule on a fine table, interpolated).
fn hydrostatic_compress(pts: &mut [Vector3<f64>], eos: &Eos, g: f64, up: &Vector3<f64>, bottom: f64, height: f64) {
    const N: usize = 512;
    let ratio = |eta: f64| eos.rho0 / eos.density_at(eos.rho0 * g * (height - eta).max(0.0));
    let d = height / N as f64;
    let mut table = vec![0.0; N + 1];
    for k in 0..N {
        table[k + 1] = table[k] + 0.5 * d * (ratio(k as f64 * d) + ratio((k + 1) as f64 * d));
    }
    for x in pts.iter_mut() {
        let eta = (up.dot(x) - bottom).clamp(0.0, height);
        let t = eta / d;
        let k = (t.floor() as usize).min(N - 1);
        let y = table[k] + (table[k + 1] - table[k]) * (t - k as f64);
        *x += up * (y - eta);
    }
}

pub fn sample_fluid(scene: &Scene, boundary: &Boundary, params: &[FluidParams]) -> Particles {
    let gvec = Vector3::from(scene.scene.gravity);
    let dx = scene.solver.spacing;
    // An incompressible solver starts from the uncompressed lattice.
    let compressible = scene.solver.method == Method::Wcsph;
    let mut p = Particles::default();
    let mut grid = SpatialHash::new(0.5 * dx * 0.999);
    // Filters on the uncompressed lattice, then applies `post` (the
    // hydrostatic compression) to what was kept.
    let push = |p: &mut Particles,
                grid: &mut SpatialHash,
                pts: Vec<Vector3<f64>>,
                v: Vector3<f64>,
                fi: u8,
                post: &dyn Fn(&mut [Vector3<f64>])| {
        grid.build(&p.x);
        let mut added = Vec::new();
        for q in pts {
            if boundary.distance(&q) < 0.499 * dx {
                continue;
            }
            let mut close = false;
            grid.for_each_near(&q, |_, _| close = true);
            if !close {
                added.push(q);
            }
        }
        post(&mut added);
        for q in added {
            p.id.push(p.x.len() as u32);
            p.x.push(q);
            p.v.push(v);
            p.fluid.push(fi);
        }
    };
    for (fi, f) in scene.fluids.iter().enumerate() {
        let v0 = Vector3::from(f.velocity);
        for b in &f.boxes {
            let (min, max) = (Vector3::from(b.min), Vector3::from(b.max));
            let ext = max - min;
            let n = ext.map(|e| ((e / dx) + 1e-9).floor().max(1.0) as i64);
            let off = min + (ext - n.map(|k| k as f64) * dx) * 0.5 + Vector3::repeat(0.5 * dx);
            let mut pts = Vec::new();
            for i in 0..n.x {
                for j in 0..n.y {
                    for k in 0..n.z {
                        pts.push(off + Vector3::new(i as f64, j as f64, k as f64) * dx);
                    }
                }
            }
            let compress = |pts: &mut [Vector3<f64>]| {
                if b.hydrostatic && compressible {
                    compress_volume(pts, &params[fi].eos, &gvec, &min, &max);
                }
            };
            push(&mut p, &mut grid, pts, b.velocity.map(Vector3::from).unwrap_or(v0), fi as u8, &compress);
        }
        for s in &f.spheres {
            let c = Vector3::from(s.center);
            let n = (s.radius / dx).ceil() as i64 + 1;
            let mut pts = Vec::new();
            for i in -n..=n {
                for j in -n..=n {
                    for k in -n..=n {
                        let q = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                        if q.norm() <= s.radius {
                            pts.push(c + q);
                        }
                    }
                }
            }
            push(&mut p, &mut grid, pts, s.velocity.map(Vector3::from).unwrap_or(v0), fi as u8, &|_| {});
        }
        for cy in &f.cylinders {
            let base = Vector3::from(cy.center);
            let n = (cy.radius / dx).ceil() as i64 + 1;
            let ny = ((cy.height / dx) + 1e-9).floor().max(1.0) as i64;
            let mut pts = Vec::new();
            for i in -n..=n {
                for j in 0..ny {
                    for k in -n..=n {
                        let q = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                        if q.x * q.x + q.z * q.z <= cy.radius * cy.radius {
                            pts.push(base + q);
                        }
                    }
                }
            }
            let (min, max) =
                (base - Vector3::new(cy.radius, 0.0, cy.radius), base + Vector3::new(cy.radius, cy.height, cy.radius));
            let compress = |pts: &mut [Vector3<f64>]| {
                if cy.hydrostatic && compressible {
                    compress_volume(pts, &params[fi].eos, &gvec, &min, &max);
                }
            };
            push(&mut p, &mut grid, pts, cy.velocity.map(Vector3::from).unwrap_or(v0), fi as u8, &compress);
        }
    }
    p
}

/// Hydrostatic compression of a volume resting on its lowest point along
/// gravity (the extent of its bounding box `min`..`max` along `-g`).
fn compress_volume(pts: &mut [Vector3<f64>], eos: &Eos, gvec: &Vector3<f64>, min: &Vector3<f64>, max: &Vector3<f64>) {
    let gnorm = gvec.norm();
    if gnorm == 0.0 {
        return;
    }
    let up = -gvec / gnorm;
    let heights: Vec<f64> = (0..8)
        .map(|c| {
            up.dot(&Vector3::new(
                if c & 1 == 0 { min.x } else { max.x },
                if c & 2 == 0 { min.y } else { max.y },
                if c & 4 == 0 { min.z } else { max.z },
            ))
        })
        .collect();
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    hydrostatic_compress(pts, eos, gnorm, &up, lo, hi - lo);
}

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

// The Verlet skin is the scene's, whose periodic-domain check needs it.
pub use crate::scene::SOLVER_SKIN as SKIN;

/// The search radius of tight lists, in supports: a part in a million
/// past the support, so a pair the kernel still weighs where its `q =
/// r / h` rounds below the support while `r^2` does not is listed as in a
/// skinned list.
const TIGHT: f64 = 1.0 + 1e-6;

/// Interleave the low 21 bits of three integers (Morton code).
fn morton(c: [u64; 3]) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        v = (v | v << 2) & 0x1249249249249249;
        v
    }
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

impl Solver {
    /// A solver for `scene` in its initial state (time 0).
    pub fn new(scene: &Scene, strict: bool) -> Result<Solver, SimError> {
        let sv = &scene.solver;
        let dx = sv.spacing;
        let kernel = Kernel::new(sv.kernel, sv.support * dx);
        let fluids = fluid_params(scene, &kernel)?;
        let lattice_volume = 1.0 / kernel.lattice_sum(dx);
        // A mesh's distance grid reaches the nucleation sites' wall region
        // with a spacing to spare (`bubbles::system::sample_sites`).
        let sites = scene.bubbles.as_ref().and_then(|b| b.nucleation_depth).map_or(0.0, |d| d - dx);
        let boundary = Boundary::sample_with(&scene.solids, dx, kernel.s, lattice_volume, sites);
        let mut p = sample_fluid(scene, &boundary, &fluids);
        let mix = Mixing::new(scene);
        if let Some(m) = &mix {
            p.c = m.initial(&p.fluid);
            p.nf = m.nf;
        }
        let tension = Tension::new(scene, &kernel, dx);
        let gas_fraction =
            scene.bubbles.as_ref().map(|_| scene.fluids.iter().map(|f| f.gas_fraction).collect::<Vec<_>>());
        if let Some(g) = &gas_fraction {
            p.gas = p.fluid.iter().map(|&f| g[f as usize]).collect();
        }
        let emitters = Emitter::from_scene(scene);
        if p.is_empty() && emitters.is_empty() {
            return Err(SimError::Setup(
                "the fluid volumes hold no particles (inside solids, or smaller than the spacing)".into(),
            ));
        }
        {
            let mut k = 0;
            for f in &scene.fluids {
                for (j, _) in f.emitters.iter().enumerate() {
                    let e = &emitters[k];
                    let inside = e.disk.iter().any(|o| boundary.distance(&(e.position + o)) < 0.5 * dx);
                    if inside {
                        return Err(SimError::Setup(format!(
                            "fluid.{}.emitter {}: the nozzle at {:?} is inside a solid (or within half a spacing of one)",
                            f.name,
                            j + 1,
                            [e.position.x, e.position.y, e.position.z]
                        )));
                    }
                    k += 1;
                }
            }
        }
        let initial_count = p.len() as u32;
        let dfsph = (sv.method == Method::Dfsph).then(|| {
            let c = fluids.iter().map(|f| f.eos.c0).fold(0.0, f64::max);
            Dfsph::new(sv.dfsph.unwrap_or_default(), 10.0 * kernel.h / c.max(1e-300))
        });
        let laminar = scene.fluids.iter().any(|f| f.viscosity > 0.0);
        let forces = ForceParams {
            kernel,
            alpha: sv.artificial_viscosity,
            laminar,
            gravity: Vector3::from(scene.scene.gravity),
            domain: Domain::new(sv.periodic.as_ref()),
        };
        let settings = StepSettings {
            cfl: sv.cfl,
            fixed_dt: sv.dt,
            strict,
            max_steps_per_frame: sv.max_steps_per_frame,
            bounds: sv.bounds.as_ref().map(|b| (Vector3::from(b.min), Vector3::from(b.max))),
        };
        let skin = SKIN * kernel.s;
        let domain = Domain::new(sv.periodic.as_ref());
        let sorted = dfsph.is_some();
        // Sorted lists do not depend on the order the hash visits points,
        // so they may use the faster fine row buckets.
        let hash = || {
            let h = SpatialHash::with_domain(kernel.s + skin, domain);
            if sorted {
                h.fine()
            } else {
                h
            }
        };
        let mut bgrid = hash();
        bgrid.build(&boundary.x);
        bgrid.mark_reach();
        Ok(Solver {
            kernel,
            fluids,
            p,
            boundary,
            forces,
            settings,
            spacing: dx,
            time: 0.0,
            step: 0,
            last_dt: 0.0,
            removed: 0,
            rho: Vec::new(),
            pressure: Vec::new(),
            sound: Vec::new(),
            bsum: Vec::new(),
            local: Vec::new(),
            bcount: Vec::new(),
            bcursor: Vec::new(),
            brev: Vec::new(),
            bactive: Vec::new(),
            bvals: Vec::new(),
            bpress: Vec::new(),
            acc: Vec::new(),
            grid: hash(),
            tight_grid: SpatialHash::with_domain(kernel.s * TIGHT, domain).fine(),
            skin,
            anchor: Vec::new(),
            lists_valid: false,
            tight: false,
            pairs_fresh: false,
            rebuilds: 0,
            partial_rebuilds: 0,
            tight_rebuilds: 0,
            timing: PhaseTimes::default(),
            mix,
            tension,
            emitters,
            gas_fraction,
            gas_diffusion: scene.bubbles.as_ref().map_or(0.0, |b| b.gas_diffusion),
            dgdt: Vec::new(),
            initial_count,
            next_id: initial_count,
            bgrid,
            // DFSPH's lists are refreshed in part, so they are kept in
            // ascending index (`update_lists`).
            nbr: NeighborLists::new(sorted),
            bnbr: NeighborLists::new(sorted),
            dfsph,
        })
    }

    /// Sort particles along a Morton curve of kernel-sized cells (ties by
    /// id), for cache locality. Called only at frame boundaries.
    pub fn reorder(&mut self) {
        let n = self.p.len();
        if n == 0 {
            return;
        }
        let inv = 1.0 / self.kernel.s;
        let mut lo = [f64::INFINITY; 3];
        for x in &self.p.x {
            for a in 0..3 {
                lo[a] = lo[a].min(x[a]);
            }
        }
        let mut keys: Vec<(u64, u32, u32)> = (0..n)
            .map(|i| {
                let x = &self.p.x[i];
                let c = [0, 1, 2].map(|a| (((x[a] - lo[a]) * inv).floor().clamp(0.0, 2_097_151.0)) as u64);
                (morton(c), self.p.id[i], i as u32)
            })
            .collect();
        keys.sort_unstable();
        let order: Vec<u32> = keys.iter().map(|k| k.2).collect();
        self.p.permute(&order);
        self.lists_valid = false;
    }

    /// The transpose of the fluid -> boundary lists: for each boundary
    /// particle with fluid in reach, its fluid neighbours in index order.
    fn build_reverse_boundary_lists(&mut self) {
        let nb = self.boundary.len();
        self.bcount.clear();
        self.bcount.resize(nb + 1, 0);
        for i in 0..self.p.len() {
            for &b in self.bnbr.of(i) {
                self.bcount[b as usize + 1] += 1;
            }
        }
        self.bactive.clear();
        for b in 0..nb {
            if self.bcount[b + 1] > 0 {
                self.bactive.push(b as u32);
            }
            self.bcount[b + 1] += self.bcount[b];
        }
        self.brev.resize(self.bcount[nb] as usize, 0);
        self.bcursor.clone_from(&self.bcount);
        for i in 0..self.p.len() {
            for &b in self.bnbr.of(i) {
                let c = &mut self.bcursor[b as usize];
                self.brev[*c as usize] = i as u32;
                *c += 1;
            }
        }
        self.bpress.resize(nb, 0.0);
    }

    /// Boundary pressures (Adami et al. 2012) of the boundary particles
    /// that have fluid in reach, from the current fluid pressures.
    fn compute_boundary_pressure(&mut self) {
        let (k, g, dom) = (&self.kernel, &self.forces.gravity, self.forces.domain);
        let (x, p, rho, bx, bc, brev) =
            (&self.p.x, &self.pressure, &self.rho, &self.boundary.x, &self.bcount, &self.brev);
        let (bnd, moving) = (&self.boundary, self.boundary.moving());
        self.bvals.resize(self.bactive.len(), 0.0);
        self.bvals.par_iter_mut().zip(self.bactive.par_iter()).with_min_len(CHUNK).for_each(|(out, &b)| {
            let b = b as usize;
            let fl = brev[bc[b] as usize..bc[b + 1] as usize].iter().map(|&f| {
                let f = f as usize;
                (x[f], p[f], rho[f])
            });
            // A wall accelerating at a_b pushes like gravity g - a_b.
            let ge = if moving { g - bnd.accel(b) } else { *g };
            *out = boundary_pressure(k, &dom, &ge, &bx[b], fl);
        });
        for (&b, &v) in self.bactive.iter().zip(&self.bvals) {
            self.bpress[b as usize] = v;
        }
    }

    /// How far a particle may move from its anchor before lists are made
    /// again: half the skin when all lists are built at once (each of a
    /// pair then moved at most half, together at most the skin), a quarter
    /// when they are refreshed in part (`Solver::refresh_lists`).
    pub fn drift_limit(&self) -> f64 {
        if self.dfsph.is_some() {
            0.25 * self.skin
        } else {
            0.5 * self.skin
        }
    }

    /// Rebuild the neighbour lists if they are invalid or a particle moved
    /// past the drift limit since its anchor.
    ///
    /// With DFSPH, fluid lists that did not last (a refresh found a whole
    /// rebuild due) are built again tight, without the skin, for as long
    /// as many particles keep moving past the drift limit in a step: a
    /// pour's stream does, and lists a skin wide then cost 1.15^3 = 1.5
    /// times the pairs to find, sort and read, only to be rebuilt at the
    /// next step. A tight list is the skinned list without the pairs
    /// beyond the support (the same ascending order), which every sum
    /// skips, so the results are the same. Each frame starts with
    /// invalid lists (the particles are reordered), so a resumed run makes
    /// the same choices.
    pub fn update_lists(&mut self) {
        // DFSPH's step moves the stream past the drift limit every step, so
        // its lists are refreshed in part, in ascending index; WCSPH's ten
        // times shorter step keeps its lists for several steps, and they
        // keep the order (and the outputs) they always had.
        let partial = self.dfsph.is_some();
        let t0 = Instant::now();
        let valid = self.lists_valid && self.anchor.len() <= self.p.len();
        let keep = valid && if self.tight { self.unmoved() } else { self.refresh_lists(partial) };
        if !keep {
            let tight = partial && valid && (!self.tight || self.many_fast());
            if tight {
                self.tight_grid.build(&self.p.x);
                self.nbr.build(&self.tight_grid, &self.p.x);
            } else {
                self.grid.build(&self.p.x);
                self.nbr.build(&self.grid, &self.p.x);
            }
            self.bnbr.build(&self.bgrid, &self.p.x);
            self.build_reverse_boundary_lists();
            self.anchor.clone_from(&self.p.x);
            self.lists_valid = true;
            self.tight = tight;
            self.rebuilds += 1;
            self.tight_rebuilds += tight as u64;
        }
        self.timing.lists += t0.elapsed();
    }

    /// Tight lists are valid: no particle came or moved since they were
    /// built.
    fn unmoved(&self) -> bool {
        let (x, anchor) = (&self.p.x, &self.anchor);
        anchor.len() == x.len() && (0..x.len()).into_par_iter().all(|i| x[i] == anchor[i])
    }

    /// Whether listed particle `i` has moved past the drift limit since
    /// its anchor (it is fast, [`Solver::refresh_lists`]).
    #[inline]
    fn drifted(&self, i: usize) -> bool {
        let d = self.drift_limit();
        self.forces.domain.delta(&self.p.x[i], &self.anchor[i]).norm_squared() > d * d
    }

    /// Too many fast particles (moved past the drift limit, or new) out of
    /// `n` for a refresh in part: more than an eighth.
    fn too_many_fast(fast: usize, n: usize) -> bool {
        fast * 8 > n
    }

    /// More particles are fast than a refresh in part takes.
    fn many_fast(&self) -> bool {
        let (n, listed) = (self.p.len(), self.anchor.len());
        let fast = (0..listed).into_par_iter().filter(|&i| self.drifted(i)).count();
        Self::too_many_fast(fast + n - listed, n)
    }

    /// A fluid or wall pair within the support that the lists miss, found
    /// through fresh hashes of the current positions (for tests). `None`
    /// when the lists are complete or not built.
    #[doc(hidden)]
    pub fn missing_pair(&self) -> Option<(usize, usize, bool)> {
        if !self.lists_valid {
            return None;
        }
        let (dom, x) = (self.forces.domain, &self.p.x);
        let mut fluid = SpatialHash::with_domain(self.kernel.s, dom);
        fluid.build(x);
        let mut walls = SpatialHash::with_domain(self.kernel.s, dom);
        walls.build(&self.boundary.x);
        (0..x.len()).into_par_iter().find_map_first(|i| {
            let mut miss = None;
            fluid.for_each_near(&x[i], |j, _| {
                if miss.is_none() && !self.nbr.of(i).contains(&(j as u32)) {
                    miss = Some((i, j, false));
                }
            });
            walls.for_each_near(&x[i], |b, _| {
                if miss.is_none() && !self.bnbr.of(i).contains(&(b as u32)) {
                    miss = Some((i, b, true));
                }
            });
            miss
        })
    }

    /// Valid lists brought up to date in part, if that is worth it. A
    /// particle is fast when it has moved more than the drift limit `d =
    /// skin / 4` from its anchor, or was just emitted. The lists of the
    /// fast particles are made again, with those of every particle within
    /// `s + 3 d` of one, by whole chunks, and only the fast particles'
    /// anchors move. In a pour the stream and the splash move a skin a step
    /// while the glass's liquid barely moves, and a full rebuild every step
    /// cost more than the pressure solve. Returns false when a full rebuild
    /// is due (any particle fast without `partial`; many fast particles,
    /// most chunks touched, or a periodic domain).
    ///
    /// Why every pair within `s` stays listed. Take particle `i`, its list
    /// made at time `T` (holding all within `s + skin` then), and a
    /// partner `j`. An anchor moves only when its particle's list is made,
    /// so `i`'s anchor is at least as old as `T`, and `i` moved at most `2
    /// d` since `T` (it was within `d` of the anchor then and is now). If
    /// `j`'s anchor is older than `T` too, `j` also moved at most `2 d`: the
    /// two closed in by at most `4 d = skin`. If `j`'s anchor moved after
    /// `T`, at time `A`, `j` was fast then and `i`'s list was not made, so
    /// `i` was more than `s + 3 d` away; since `A`, `j` moved at most `d` and
    /// `i` at most `2 d`, so they are still `s` apart. (With half the skin
    /// for `d`, or with every remade list moving its anchor, a partner that
    /// drifts back and forth, or on and on, while its neighbours' lists are
    /// remade could close in by more than the skin: the tests
    /// `a_partner_drifting_past_a_remade_list_stays_listed` and
    /// `a_partner_drifting_on_through_remade_lists_is_listed`.)
    fn refresh_lists(&mut self, partial: bool) -> bool {
        let n = self.p.len();
        let listed = self.anchor.len();
        let d = self.drift_limit();
        let dom = self.forces.domain;
        if !partial {
            return listed == n && !(0..listed).into_par_iter().any(|i| self.drifted(i));
        }
        let mut fast: Vec<usize> = (0..listed).into_par_iter().filter(|&i| self.drifted(i)).collect();
        fast.extend(listed..n);
        if fast.is_empty() {
            return true;
        }
        if dom.periodic || Self::too_many_fast(fast.len(), n) {
            return false;
        }
        self.grid.build(&self.p.x);
        let nchunks = n.div_ceil(CHUNK);
        let reach = self.kernel.s + 3.0 * d;
        let (grid, x) = (&self.grid, &self.p.x);
        let touched: Vec<Vec<usize>> = fast
            .par_iter()
            .map(|&i| {
                let mut near = vec![i / CHUNK];
                grid.for_each_in_ball(&x[i], reach, |j, _| near.push(j / CHUNK));
                near.sort_unstable();
                near.dedup();
                near
            })
            .collect();
        let mut redo = vec![false; nchunks];
        for c in touched.iter().flatten() {
            redo[*c] = true;
        }
        let count = redo.iter().filter(|r| **r).count();
        if count * 2 > nchunks {
            return false;
        }
        self.nbr.rebuild(&self.grid, &self.p.x, Some(&redo));
        self.bnbr.rebuild(&self.bgrid, &self.p.x, Some(&redo));
        self.build_reverse_boundary_lists();
        self.anchor.resize(n, Vector3::zeros());
        for &i in &fast {
            self.anchor[i] = self.p.x[i];
        }
        self.partial_rebuilds += 1;
        true
    }

    /// Fluid density sums and boundary volume sums, per particle.
    fn density_sums<const K: u8>(&mut self) {
        let (k, x, fl, fluids) = (&self.kernel, &self.p.x, &self.p.fluid, &self.fluids);
        let (nbr, bnbr, bx, bvol) = (&self.nbr, &self.bnbr, &self.boundary.x, &self.boundary.volume);
        let dom = self.forces.domain;
        self.rho.par_iter_mut().zip(self.bsum.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(
            |(i, (rho, bs))| {
                let xi = x[i];
                // Number density (Solenthaler & Pajarola 2008): rho_i =
                // m_i sum_j W_ij, so an interface between fluids of
                // different rest density has no spurious pressure jump.
                let mut sum = 0.0;
                for &j in nbr.of(i) {
                    sum += k.w2k::<K>(dom.delta(&xi, &x[j as usize]).norm_squared());
                }
                *rho = fluids[fl[i] as usize].mass * sum;
                let mut b = 0.0;
                for &j in bnbr.of(i) {
                    let j = j as usize;
                    b += bvol[j] * k.w2k::<K>(dom.delta(&xi, &bx[j]).norm_squared());
                }
                *bs = b;
            },
        );
    }

    /// Neighbour lists, density, pressure and sound speed at the current
    /// positions; also packs the per-particle values the force loop reads.
    pub fn compute_density(&mut self) {
        self.density_pass(false);
    }

    /// `compute_density` for a DFSPH step: the density sums and the
    /// solves' factors and gradients in one pass over the lists
    /// (`Dfsph::factors`), the same values bit for bit.
    fn compute_density_and_factors(&mut self) {
        self.density_pass(self.dfsph.is_some());
    }

    fn density_pass(&mut self, factors: bool) {
        let n = self.p.len();
        self.update_lists();
        let t1 = Instant::now();
        self.rho.resize(n, 0.0);
        self.bsum.resize(n, 0.0);
        if let Some(mut d) = self.dfsph.take_if(|_| factors) {
            // The factors read the masses and rest densities (set again,
            // the same, with the rest below).
            self.local.resize(n, Local::default());
            let (fl, fluids, mix, cfr) = (&self.p.fluid, &self.fluids, self.mix.as_ref(), &self.p.c);
            self.local.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, loc)| {
                let f = &fluids[fl[i] as usize];
                loc.mass = f.mass;
                loc.rho0 = match mix {
                    Some(m) => mixture(fluids, &cfr[i * m.nf..(i + 1) * m.nf], f).0.rho0,
                    None => f.eos.rho0,
                };
            });
            // Out of `self` while the view borrows it (the factors do not
            // read the step).
            let (mut rho, mut bsum) = (std::mem::take(&mut self.rho), std::mem::take(&mut self.bsum));
            let view = self.view(0.0);
            match self.kernel.kind {
                KernelKind::Cubic => d.factors::<CUBIC>(&view, &mut rho, &mut bsum),
                KernelKind::Wendland => d.factors::<WENDLAND>(&view, &mut rho, &mut bsum),
                // `check` rejects DFSPH with the paper's mixed kernels.
                KernelKind::Paper => d.factors::<PAPER>(&view, &mut rho, &mut bsum),
            }
            (self.rho, self.bsum) = (rho, bsum);
            self.dfsph = Some(d);
        } else {
            match self.kernel.kind {
                KernelKind::Cubic => self.density_sums::<CUBIC>(),
                KernelKind::Wendland => self.density_sums::<WENDLAND>(),
                KernelKind::Paper => self.density_sums::<PAPER>(),
            }
        }
        let (x, fl, fluids) = (&self.p.x, &self.p.fluid, &self.fluids);
        self.pressure.resize(n, 0.0);
        self.sound.resize(n, 0.0);
        self.local.resize(n, Local::default());
        let (v, bsum, mix, cfr) = (&self.p.v, &self.bsum, self.mix.as_ref(), &self.p.c);
        let implicit = self.dfsph.as_ref();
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
                let pf = if let Some(d) = implicit {
                    // DFSPH: a boundary particle is fluid at rest density
                    // (Akinci), the additive form its constraint is written
                    // in; the force pass gets no pressure (the solves add it),
                    // and the artificial viscosity keeps the EOS's sound speed.
                    *rho += eos.rho0 * bsum[i];
                    *c = eos.c0;
                    *p = d.pressure(i, *rho, f.mass);
                    0.0
                } else {
                    // Boundary particles count as fluid of this particle's own
                    // density: rho = rho_f + rho V_b-sum, so rho = rho_f / (1 - V);
                    // V is at most about 0.75 (a fluid particle in a corner).
                    *rho /= (1.0 - bsum[i]).max(0.25);
                    *p = eos.pressure(*rho);
                    *c = eos.sound_speed(*rho);
                    *p
                };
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
        let t2 = Instant::now();
        self.timing.density += t2 - t1;
        if !self.bactive.is_empty() && self.dfsph.is_none() {
            self.compute_boundary_pressure();
        }
        self.timing.boundary_pressure += t2.elapsed();
    }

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
        ten: Option<&PairSum>,
    ) -> Vector3<f64> {
        let fp = &self.forces;
        let me = self.local[i];
        let mut sum = fp.gravity;
        let nf = self.p.nf;
        let si = ten.map_or(0.0, |t| t.sigma(i));
        let (mut tf, mut tw) = (Vector3::zeros(), Vector3::zeros());
        let mut fluid = |j: usize, r: Vector3<f64>, f: f64| {
            let o = &self.local[j];
            let (a, ftil) = fluid_pair::<K>(fp, &me, o, &r, f);
            sum += a;
            if let Some(t) = ten {
                tf += t.fluid(&me, si, o, j, &r);
            }
            if GAS {
                let d = self.gas_diffusion;
                let w = crate::mixing::llsph_weight(o.mass, me.inv_rho, o.inv_rho, d, d, ftil);
                g[0] += w * (self.p.gas[j] - self.p.gas[i]);
                g[1] += w;
            }
            if MIX && o.pol == me.pol && me.d + o.d > 0.0 {
                let w = crate::mixing::llsph_weight(o.mass, me.inv_rho, o.inv_rho, me.d, o.d, ftil);
                *ws += w;
                if let Some(m) = &self.mix {
                    let (ci, cj) = (&self.p.c[i * nf..(i + 1) * nf], &self.p.c[j * nf..(j + 1) * nf]);
                    for &k in &m.evolved {
                        dc[k] += w * (cj[k] - ci[k]);
                    }
                }
            }
        };
        // Within a DFSPH step the factors' pass has just listed the pairs
        // inside the support, with `W'(r) / r`, at these positions: the
        // loop skips the Verlet skin's pairs (a third of the lists, every
        // one of whose terms is 0) and the kernel. The sums are the same
        // bit for bit: the terms are added in the same order, and adding a
        // zero changes no sum that starts at +0 or gravity.
        let cached = if self.pairs_fresh { self.dfsph.as_ref().map(|d| d.pairs(i)) } else { None };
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
            sum += boundary_pair::<K>(fp, &me, &r, f, &self.boundary.v[b], vol, self.bpress[b]);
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

    fn accelerations<const K: u8>(
        &self,
        acc: &mut [Vector3<f64>],
        mix: (&mut [f64], &mut [f64]),
        gas: (&mut [f64], &mut [f64]),
        ten: Option<&PairSum>,
    ) {
        match (self.mix.is_some(), self.gas_diffusion > 0.0) {
            (false, false) => self.accel_pass::<K, false, false>(acc, mix, gas, ten),
            (false, true) => self.accel_pass::<K, false, true>(acc, mix, gas, ten),
            (true, false) => self.accel_pass::<K, true, false>(acc, mix, gas, ten),
            (true, true) => self.accel_pass::<K, true, true>(acc, mix, gas, ten),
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
        ten: Option<&PairSum>,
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
                    *a = self.particle_accel::<K, MIX, GAS>(c * CHUNK + k, d, &mut w, &mut g, ten);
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
        let ten = pairs.as_ref();
        match self.kernel.kind {
            KernelKind::Cubic => this.accelerations::<CUBIC>(&mut acc, mix, gas, ten),
            KernelKind::Wendland => this.accelerations::<WENDLAND>(&mut acc, mix, gas, ten),
            KernelKind::Paper => this.accelerations::<PAPER>(&mut acc, mix, gas, ten),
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
        // Maxima are exact whatever the reduction order.
        let vmax = self.p.v.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max);
        let amax = self.acc.par_iter().map(|a| a.norm()).reduce(|| 0.0, f64::max);
        let cmax = self.sound.par_iter().copied().reduce(|| 0.0, f64::max);
        let h = self.kernel.h;
        // Monaghan's viscosity acts as nu = alpha h c / 10 (in 3-D).
        let nu_art = self.forces.alpha * h * cmax / 10.0;
        let nu = self.fluids.iter().map(|f| f.mu / f.eos.rho0).fold(nu_art, f64::max);
        // WCSPH's signal travels at the speed of sound; DFSPH's at the flow's.
        let signal = if self.dfsph.is_some() { vmax } else { cmax + vmax };
        let mut limits = Limits::new(self.settings.cfl, h, signal, amax, nu, diffusion);
        if self.dfsph.is_some() {
            limits.force = limits.force.min(self.fall_limit());
        }
        limits.capillary = capillary;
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

    fn check_finite(&self, frame: u32) -> Result<(), SimError> {
        let bad = |what: &'static str, v: &[Vector3<f64>]| -> Option<SimError> {
            v.par_iter()
                .position_first(|x| !(x.x.is_finite() && x.y.is_finite() && x.z.is_finite()))
                .map(|i| SimError::NonFinite { frame, step: self.step, id: self.p.id[i], what })
        };
        if let Some(e) = bad("position", &self.p.x).or_else(|| bad("velocity", &self.p.v)) {
            return Err(e);
        }
        Ok(())
    }

    /// Advance to exactly `t_end`, the time of `frame`.
    pub fn advance_to(
        &mut self,
        t_end: f64,
        frame: u32,
        mut on_step: impl FnMut(&mut Solver),
    ) -> Result<FrameReport, SimError> {
        let mut rep = FrameReport { min_dt: f64::INFINITY, ..Default::default() };
        let mut steps = 0u64;
        // DFSPH's warm start lives within one frame, so a resumed run (which
        // starts a frame from its saved state) takes the same steps.
        let counts0 = self.dfsph.as_ref().map(|d| d.counts).unwrap_or_default();
        if let Some(d) = self.dfsph.as_mut() {
            d.reset();
        }
        while self.time < t_end {
            if self.p.is_empty() {
                // Nothing to step until an emitter starts.
                let next = self.emitters.iter().map(|e| e.start).filter(|&t| t <= t_end).fold(f64::INFINITY, f64::min);
                if !next.is_finite() {
                    self.time = t_end;
                    break;
                }
                if next > self.time {
                    self.time = next;
                } else {
                    // A layer is due strictly after its time: step to the
                    // next one (nothing else moves while the scene is empty).
                    let gap = self.emitters.iter().map(|e| e.spacing / e.speed).fold(f64::INFINITY, f64::min);
                    self.time = (self.time + gap).min(t_end);
                }
                self.emit();
                continue;
            }
            if steps == 0 {
                // Name the particle that brought a non-finite value in.
                self.check_finite(frame)?;
            }
            if self.boundary.moving() {
                // Moving solids: the boundary particles go where their
                // motion has them now, and every list is rebuilt.
                self.boundary.move_to(self.time);
                self.bgrid.build(&self.boundary.x);
                self.bgrid.mark_reach();
                self.lists_valid = false;
            }
            self.compute_density_and_factors();
            if self.dfsph.is_some() {
                self.implicit_divergence();
            }
            let limits = self.compute_forces();
            if let Some((i, what)) =
                self.acc.iter().position(|a| !a.iter().all(|c| c.is_finite())).map(|i| (i, "acceleration"))
            {
                return Err(SimError::NonFinite { frame, step: self.step, id: self.p.id[i], what });
            }
            let (mut limit, mut which) = limits.index();
            // At most one emitted layer per step.
            for e in &self.emitters {
                if e.stop > self.time && e.spacing / e.speed < limit {
                    limit = e.spacing / e.speed;
                    which = Limits::EMITTER;
                }
            }
            let name = Limits::NAMES[which];
            let mut dt = match self.settings.fixed_dt {
                Some(fixed) => {
                    if fixed > limit {
                        if self.settings.strict {
                            return Err(SimError::StepLimit { frame, dt: fixed, limit, limit_name: name });
                        }
                        rep.substepped += 1;
                        rep.limit_name = name;
                        fixed / (fixed / limit).ceil()
                    } else {
                        fixed
                    }
                }
                None => limit,
            };
            if dt == limit {
                rep.limited_by[which] += 1;
            }
            let remaining = t_end - self.time;
            let last = dt >= remaining * (1.0 - 1e-12);
            if last {
                dt = remaining;
            } else if dt > 0.5 * remaining {
                dt = 0.5 * remaining;
            }
            let acc = &self.acc;
            let dom = self.forces.domain;
            if self.dfsph.is_some() {
                self.p.v.par_iter_mut().zip(acc.par_iter()).for_each(|(v, a)| *v += a * dt);
                self.implicit_density(dt);
                self.p.v.par_iter().zip(self.p.x.par_iter_mut()).for_each(|(v, x)| {
                    *x += *v * dt;
                    dom.wrap(x);
                });
            } else {
                self.p.v.par_iter_mut().zip(self.p.x.par_iter_mut()).zip(acc.par_iter()).for_each(|((v, x), a)| {
                    *v += a * dt;
                    *x += *v * dt;
                    dom.wrap(x);
                });
            }
            if let Some(m) = &self.mix {
                m.integrate(dt, &self.p.fluid, &mut self.p.c);
            }
            if !self.dgdt.is_empty() {
                self.p.gas.par_iter_mut().zip(self.dgdt.par_iter()).for_each(|(g, r)| *g += dt * r);
            }
            self.time = if last { t_end } else { self.time + dt };
            self.step += 1;
            self.last_dt = dt;
            steps += 1;
            rep.min_dt = rep.min_dt.min(dt);
            rep.max_dt = rep.max_dt.max(dt);
            self.check_finite(frame)?;
            self.emit();
            if let Some((lo, hi)) = self.settings.bounds {
                let inside = |x: &Vector3<f64>| (0..3).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
                let gone = self.p.x.iter().filter(|x| !inside(x)).count() as u64;
                if gone > 0 {
                    let keep: Vec<bool> = self.p.x.iter().map(inside).collect();
                    self.p.retain(&keep);
                    self.lists_valid = false;
                    if let Some(d) = self.dfsph.as_mut() {
                        d.retain(&keep);
                    }
                    self.removed += gone;
                    rep.removed += gone;
                }
            }
            on_step(self);
            if steps >= self.settings.max_steps_per_frame && self.time < t_end {
                return Err(SimError::TooManySteps { frame, max: self.settings.max_steps_per_frame, dt });
            }
        }
        rep.steps = steps;
        if steps == 0 {
            rep.min_dt = 0.0;
        }
        if let Some(d) = &self.dfsph {
            rep.iterations = (d.counts.density - counts0.density, d.counts.divergence - counts0.divergence);
            rep.capped = d.counts.capped - counts0.capped;
            rep.fallbacks = d.counts.fallbacks - counts0.fallbacks;
        }
        Ok(rep)
    }

    /// DFSPH's step must also keep the fall under gravity in one step to 1%
    /// of h: `0.1 sqrt(h / g)` (measured: a column at rest bounces at
    /// `0.19 sqrt(h / g)` and settles at 0.13). Infinite without gravity.
    fn fall_limit(&self) -> f64 {
        let g = self.forces.gravity.norm();
        if g > 0.0 {
            0.1 * (self.kernel.h / g).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// What DFSPH's passes read (`dt`: the step, for moving walls).
    fn view(&self, dt: f64) -> View<'_> {
        View {
            kernel: &self.kernel,
            domain: self.forces.domain,
            x: &self.p.x,
            local: &self.local,
            nbr: &self.nbr,
            bnbr: &self.bnbr,
            bactive: &self.bactive,
            bcount: &self.bcount,
            brev: &self.brev,
            boundary: &self.boundary,
            dt,
        }
    }

    /// DFSPH, after `compute_density_and_factors` (which made the factors
    /// at the current positions): the divergence solve of the current
    /// velocities (the force pass then sees the corrected velocities).
    fn implicit_divergence(&mut self) {
        let t0 = Instant::now();
        let (Some(mut d), mut v) = (self.dfsph.take(), std::mem::take(&mut self.p.v)) else { return };
        // The tolerance is a rate times the step to come, estimated from
        // the flow speed (the solve itself does not depend on dt).
        let vmax = v.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max);
        let mut dt = (self.settings.cfl * self.kernel.h / vmax.max(1e-300)).min(self.fall_limit());
        if let Some(f) = self.settings.fixed_dt {
            dt = dt.min(f);
        }
        {
            let view = self.view(dt);
            match self.kernel.kind {
                KernelKind::Cubic => d.divergence::<CUBIC>(&view, &mut v, dt),
                KernelKind::Wendland => d.divergence::<WENDLAND>(&view, &mut v, dt),
                KernelKind::Paper => d.divergence::<PAPER>(&view, &mut v, dt),
            }
        }
        self.local.par_iter_mut().zip(v.par_iter()).for_each(|(l, v)| l.v = *v);
        self.p.v = v;
        self.dfsph = Some(d);
        self.pairs_fresh = true;
        self.timing.pressure_solve += t0.elapsed();
    }

    /// DFSPH: correct the predicted velocities so the density stays at rest
    /// over the step `dt`; the pressure buffer gets the solved pressure.
    fn implicit_density(&mut self, dt: f64) {
        let t0 = Instant::now();
        let (Some(mut d), mut v) = (self.dfsph.take(), std::mem::take(&mut self.p.v)) else { return };
        {
            let (view, g) = (self.view(dt), self.forces.gravity);
            match self.kernel.kind {
                KernelKind::Cubic => d.density::<CUBIC>(&view, &mut v, dt, g),
                KernelKind::Wendland => d.density::<WENDLAND>(&view, &mut v, dt, g),
                KernelKind::Paper => d.density::<PAPER>(&view, &mut v, dt, g),
            }
        }
        let local = &self.local;
        self.pressure.par_iter_mut().enumerate().for_each(|(i, p)| *p = d.pressure(i, local[i].rho, local[i].mass));
        self.p.v = v;
        self.dfsph = Some(d);
        self.timing.pressure_solve += t0.elapsed();
    }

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
