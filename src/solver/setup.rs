//! A solver's initial state: each fluid's constants, the fluid volumes
//! sampled on a lattice (hydrostatically compressed where the scheme
//! wants it), the walls' particles, emitters, mixing and tension.

use super::lists::{SKIN, TIGHT};
use super::{FluidParams, PhaseTimes, Settings, SimError, Solver, StepSettings};
use crate::forces::tension::Tension;
use crate::forces::viscosity::Laminar;
use crate::forces::ForceParams;
use crate::mixing::Mixing;
use crate::pressure::PressureScheme;
use crate::scene::{EosKind, Scene};
use crate::sph::boundary::Boundary;
use crate::sph::domain::Domain;
use crate::sph::emitter::Emitter;
use crate::sph::eos::Eos;
use crate::sph::hash::{NeighborLists, SpatialHash};
use crate::sph::kernel::Kernel;
use crate::sph::particles::Particles;
use nalgebra::Vector3;

/// The expected top speed: the scene's, or free fall over the fluid's
/// initial height, or the fastest initial velocity.
pub fn expected_speed(set: &Settings) -> Option<f64> {
    if let Some(v) = set.solver.expected_speed {
        return Some(v);
    }
    let g = set.gravity.norm();
    let (mut lo, mut hi, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for f in set.fluids {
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
    for f in set.fluids {
        for e in &f.emitters {
            let drop = if lo.is_finite() { (e.position[1] - lo).max(0.0) } else { 0.0 };
            v = v.max((e.speed * e.speed + 2.0 * g * drop).sqrt());
        }
    }
    (v > 0.0).then_some(v)
}

/// Build each fluid's constants (mass from the lattice sum, EOS).
pub fn fluid_params(set: &Settings, kernel: &Kernel) -> Result<Vec<FluidParams>, SimError> {
    let dx = set.solver.spacing;
    let lattice = kernel.lattice_sum(dx);
    let vexp = expected_speed(set);
    set.fluids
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

/// Sample the scene's initial fluid volumes on a lattice, leaving out points
/// inside solids (closer than half a spacing) or overlapping earlier volumes.
///
/// With `compressible` (the scheme's [`PressureScheme::starts_compressed`]),
/// volumes marked `hydrostatic` start compressed under their own weight.
pub fn sample_fluid(set: &Settings, boundary: &Boundary, params: &[FluidParams], compressible: bool) -> Particles {
    let gvec = set.gravity;
    let dx = set.solver.spacing;
    let mut p = Particles::default();
    let mut grid = SpatialHash::new(0.5 * dx * 0.999);
    let mut push = |p: &mut Particles, pts, v, fi, post: &dyn Fn(&mut [Vector3<f64>])| {
        add_kept(p, &mut grid, boundary, dx, pts, v, fi, post);
    };
    for (fi, f) in set.fluids.iter().enumerate() {
        let v0 = Vector3::from(f.velocity);
        for b in &f.boxes {
            let (min, max) = (Vector3::from(b.min), Vector3::from(b.max));
            let compress = |pts: &mut [Vector3<f64>]| {
                if b.hydrostatic && compressible {
                    compress_volume(pts, &params[fi].eos, &gvec, &min, &max);
                }
            };
            let v = b.velocity.map(Vector3::from).unwrap_or(v0);
            push(&mut p, box_lattice(&min, &max, dx), v, fi as u8, &compress);
        }
        for s in &f.spheres {
            let pts = sphere_lattice(&Vector3::from(s.center), s.radius, dx);
            push(&mut p, pts, s.velocity.map(Vector3::from).unwrap_or(v0), fi as u8, &|_| {});
        }
        for cy in &f.cylinders {
            let base = Vector3::from(cy.center);
            let (min, max) =
                (base - Vector3::new(cy.radius, 0.0, cy.radius), base + Vector3::new(cy.radius, cy.height, cy.radius));
            let compress = |pts: &mut [Vector3<f64>]| {
                if cy.hydrostatic && compressible {
                    compress_volume(pts, &params[fi].eos, &gvec, &min, &max);
                }
            };
            let v = cy.velocity.map(Vector3::from).unwrap_or(v0);
            push(&mut p, cylinder_lattice(&base, cy.radius, cy.height, dx), v, fi as u8, &compress);
        }
    }
    p
}

/// Append the lattice points `pts` of fluid `fi` with velocity `v`, but
/// those inside solids (closer than half a spacing) or on an earlier
/// volume's points; filters on the uncompressed lattice, then applies
/// `post` (the hydrostatic compression) to what was kept.
#[allow(clippy::too_many_arguments)]
fn add_kept(
    p: &mut Particles,
    grid: &mut SpatialHash,
    boundary: &Boundary,
    dx: f64,
    pts: Vec<Vector3<f64>>,
    v: Vector3<f64>,
    fi: u8,
    post: &dyn Fn(&mut [Vector3<f64>]),
) {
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
}

/// A box's lattice of spacing `dx`, centred in it.
fn box_lattice(min: &Vector3<f64>, max: &Vector3<f64>, dx: f64) -> Vec<Vector3<f64>> {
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
    pts
}

/// The cell centres of spacing `dx` within a sphere.
fn sphere_lattice(c: &Vector3<f64>, radius: f64, dx: f64) -> Vec<Vector3<f64>> {
    let n = (radius / dx).ceil() as i64 + 1;
    let mut pts = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let q = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                if q.norm() <= radius {
                    pts.push(c + q);
                }
            }
        }
    }
    pts
}

/// The cell centres of spacing `dx` within an upright cylinder on `base`.
fn cylinder_lattice(base: &Vector3<f64>, radius: f64, height: f64, dx: f64) -> Vec<Vector3<f64>> {
    let n = (radius / dx).ceil() as i64 + 1;
    let ny = ((height / dx) + 1e-9).floor().max(1.0) as i64;
    let mut pts = Vec::new();
    for i in -n..=n {
        for j in 0..ny {
            for k in -n..=n {
                let q = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                if q.x * q.x + q.z * q.z <= radius * radius {
                    pts.push(base + q);
                }
            }
        }
    }
    pts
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

/// Every emitter's nozzle is clear of the solids, and there is fluid to
/// start with or to come.
fn check_sources(set: &Settings, p: &Particles, emitters: &[Emitter], boundary: &Boundary) -> Result<(), SimError> {
    if p.is_empty() && emitters.is_empty() {
        return Err(SimError::Setup(
            "the fluid volumes hold no particles (inside solids, or smaller than the spacing)".into(),
        ));
    }
    let dx = set.solver.spacing;
    let mut k = 0;
    for f in set.fluids {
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
    Ok(())
}

/// What a new solver is made of besides empty buffers.
struct Parts {
    kernel: Kernel,
    fluids: Vec<FluidParams>,
    p: Particles,
    boundary: Boundary,
    forces: ForceParams,
    settings: StepSettings,
    spacing: f64,
    mix: Option<Mixing>,
    tension: Option<Tension>,
    emitters: Vec<Emitter>,
    gas_fraction: Option<Vec<f64>>,
    gas_diffusion: f64,
    scheme: Box<dyn PressureScheme>,
}

impl Solver {
    /// A solver for a scene in its initial state (time 0).
    pub fn from_scene(scene: &Scene, strict: bool) -> Result<Solver, SimError> {
        Solver::new(&Settings::of(scene, strict))
    }

    /// A solver for `set` in its initial state (time 0).
    pub fn new(set: &Settings) -> Result<Solver, SimError> {
        let sv = set.solver;
        let dx = sv.spacing;
        let kernel = Kernel::new(sv.kernel, sv.support * dx);
        let fluids = fluid_params(set, &kernel)?;
        let lattice_volume = 1.0 / kernel.lattice_sum(dx);
        // A mesh's distance grid reaches the nucleation sites' wall region
        // with a spacing to spare (`bubbles::system::sample_sites`).
        let sites = set.bubbles.and_then(|b| b.nucleation_depth).map_or(0.0, |d| d - dx);
        let boundary = Boundary::sample_with(set.solids, dx, kernel.s, lattice_volume, sites);
        let c_max = fluids.iter().map(|f| f.eos.c0).fold(0.0, f64::max);
        let scheme = crate::pressure::for_method(sv, &kernel, c_max);
        let mut p = sample_fluid(set, &boundary, &fluids, scheme.starts_compressed());
        let mix = Mixing::new(set.fluids);
        if let Some(m) = &mix {
            p.c = m.initial(&p.fluid);
            p.nf = m.nf;
        }
        let tension = Tension::new(set.fluids, set.interface.tension, sv.tension_model, &kernel, dx);
        let gas_fraction = set.bubbles.map(|_| set.fluids.iter().map(|f| f.gas_fraction).collect::<Vec<_>>());
        if let Some(g) = &gas_fraction {
            p.gas = p.fluid.iter().map(|&f| g[f as usize]).collect();
        }
        let emitters = Emitter::for_fluids(set.fluids, dx);
        check_sources(set, &p, &emitters, &boundary)?;
        let forces = ForceParams {
            kernel,
            alpha: sv.artificial_viscosity,
            laminar: Laminar::for_scene(set.fluids.iter().any(|f| f.viscosity > 0.0), sv.kernel),
            gravity: set.gravity,
            domain: Domain::new(sv.periodic.as_ref()),
        };
        let settings = StepSettings {
            cfl: sv.cfl,
            fixed_dt: sv.dt,
            strict: set.strict,
            max_steps_per_frame: sv.max_steps_per_frame,
            bounds: sv.bounds.as_ref().map(|b| (Vector3::from(b.min), Vector3::from(b.max))),
        };
        let gas_diffusion = set.bubbles.map_or(0.0, |b| b.gas_diffusion);
        Ok(Solver::assemble(Parts {
            kernel,
            fluids,
            p,
            boundary,
            forces,
            settings,
            spacing: dx,
            mix,
            tension,
            emitters,
            gas_fraction,
            gas_diffusion,
            scheme,
        }))
    }

    /// The solver of `parts` at time 0, its buffers empty and its lists
    /// not yet built.
    fn assemble(parts: Parts) -> Solver {
        let Parts { kernel, fluids, p, boundary, forces, settings, spacing, mix, tension, emitters, .. } = parts;
        let (gas_fraction, gas_diffusion, scheme) = (parts.gas_fraction, parts.gas_diffusion, parts.scheme);
        let skin = SKIN * kernel.s;
        let domain = forces.domain;
        // Lists refreshed in part are kept in ascending index (`update_lists`);
        // sorted lists do not depend on the order the hash visits points,
        // so they may use the faster fine row buckets.
        let sorted = scheme.refreshes_lists_in_part();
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
        let initial_count = p.len() as u32;
        Solver {
            fluid_mass: fluids.iter().map(|f| f.mass).collect(),
            kernel,
            fluids,
            p,
            boundary,
            forces,
            settings,
            spacing,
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
            no_wall_pressure: Vec::new(),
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
            gas_diffusion,
            dgdt: Vec::new(),
            initial_count,
            next_id: initial_count,
            bgrid,
            nbr: NeighborLists::new(sorted),
            bnbr: NeighborLists::new(sorted),
            scheme,
        }
    }
}
