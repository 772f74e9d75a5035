//! `froth check`: the resolved scene, particle counts, the time-step limits
//! at the expected top speed, and a memory estimate, without simulating.

use super::StageError;
use crate::scene::Loaded;
use crate::solver::{expected_speed, Limits};
use crate::solver::{Settings, Solver};
use nalgebra::Vector3;
use std::fmt::Write;

pub fn check_report(loaded: &Loaded) -> Result<String, StageError> {
    let scene = &loaded.scene;
    let solver = Solver::new(&Settings::of(scene, false)).map_err(|e| StageError::sim(&loaded.file, e))?;
    let mut s = String::new();
    let _ = writeln!(s, "# resolved scene ({})", loaded.file);
    for (k, o) in &loaded.overridden {
        let _ = writeln!(s, "# {k} from {o}");
    }
    s.push_str(&scene.to_toml());
    let _ = writeln!(s, "\n# particles");
    for (fi, f) in solver.fluids().iter().enumerate() {
        let n = solver.particles().fluid.iter().filter(|&&x| x as usize == fi).count();
        let _ = writeln!(s, "fluid {:<12} {n:>9}  mass {:.4e} kg  speed of sound {:.3} m/s", f.name, f.mass, f.eos.c0);
    }
    for e in solver.emitters() {
        let stop = if e.stop.is_finite() { e.stop } else { scene.frame_time(scene.scene.frames) };
        let layers = e.due(stop + 1e-12 * stop.max(1.0));
        let _ = writeln!(
            s,
            "emitter ({:<8}) {:>9}  ({} per layer, {} layers from {} s to {} s)",
            solver.fluids()[e.fluid as usize].name,
            layers * e.disk.len() as u64,
            e.disk.len(),
            layers,
            e.start,
            stop
        );
    }
    let _ = writeln!(s, "boundary          {:>9}  ({} solids)", solver.boundary_particles(), scene.solids.len());
    let h = solver.kernel().h;
    let v = expected_speed(&Settings::of(scene, false)).unwrap_or(0.0);
    let c = solver.fluids().iter().map(|f| f.eos.c0).fold(0.0, f64::max);
    let g = Vector3::from(scene.scene.gravity).norm();
    let nu = scene.fluids.iter().map(|f| f.viscosity / f.density).fold(0.0, f64::max);
    // The solver's limits at the expected top speed, with gravity alone.
    let Limits { cfl, force, viscous: visc, .. } = Limits::new(scene.solver.cfl, h, c + v, g, nu, f64::INFINITY);
    let _ = writeln!(s, "\n# time step (smoothing length h = {h:.4e} m, expected top speed {v:.3} m/s)");
    let _ = writeln!(s, "CFL limit      {cfl:.3e} s  (cfl {} h / (c + v))", scene.solver.cfl);
    let _ = writeln!(s, "force limit    {force:.3e} s  (0.25 sqrt(h / |g|), at rest)");
    let _ = writeln!(s, "viscous limit  {visc:.3e} s  (0.125 h^2 / nu)");
    let mut lim = cfl.min(force).min(visc);
    if let Some((cap, sigma)) = solver.capillary_limit() {
        let _ = writeln!(s, "capillary limit {cap:.3e} s  (0.25 sqrt(rho h^3 / (2 pi sigma)), sigma {sigma} N/m)");
        lim = lim.min(cap);
    }
    match scene.solver.dt {
        Some(dt) if dt > lim => {
            let _ =
                writeln!(s, "fixed dt       {dt:.3e} s  EXCEEDS the limit: it will be sub-stepped (--strict: error)");
        }
        Some(dt) => {
            let _ = writeln!(s, "fixed dt       {dt:.3e} s");
        }
        None => {
            let frame = 1.0 / scene.scene.fps;
            let _ = writeln!(s, "adaptive dt    about {lim:.3e} s, {:.0} steps per frame", (frame / lim).ceil());
        }
    }
    let n = solver.particles().len() as f64;
    let nb = solver.boundary_particles() as f64;
    let neigh = 4.0 / 3.0 * std::f64::consts::PI * (scene.solver.support).powi(3);
    // x, v, acc (72) + rho, p, c (24) + id, fluid (5) + hash (12) + neighbour lists.
    let per = 72.0 + 24.0 + 5.0 + 12.0 + 4.0 * (neigh + 1.0) * 1.5;
    let bytes = n * per + nb * 60.0;
    let _ =
        writeln!(s, "\n# memory estimate  {:.1} MiB ({:.0} fluid, {:.0} boundary particles)", bytes / 1048576.0, n, nb);
    let _ = writeln!(s, "scene hash {}", scene.sim_hash());
    Ok(s)
}
