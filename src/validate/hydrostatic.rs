//! Hydrostatic column: water of height `H` at rest in a square tank, speed
//! of sound `c0 = 10 sqrt(g H)` (docs/validation.md#hydrostatic-column),
//! settled for `settle` s.
//!
//! Reference: the weight of the water above, `p = g / A * (mass above)`
//! per particle (the exact hydrostatic pressure of the particle system,
//! `rho0 g (H - y)` in the continuum), and the density the equation of
//! state gives at that pressure. Metrics:
//! - the profile: particles binned in horizontal layers one spacing thick;
//!   pressure error, max over layers of the layer mean, relative to
//!   `rho0 g H`; density error likewise relative to `rho0`, over the layers
//!   more than one support radius below the surface (SPH summation is
//!   deficient in the top layers by construction);
//! - the particle noise around the profile: RMS of the per-particle
//!   pressure error, relative to `rho0 g H`;
//! - kinetic energy: its value at the end relative to its peak.

use crate::solver::Solver;
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct HydroResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Max over layers of the layer-mean pressure error, over `rho0 g H`.
    pub pressure_error: f64,
    /// Mean height of the layer with the largest pressure error.
    pub worst_layer_y: f64,
    /// RMS over particles of the pressure error, over `rho0 g H` (the
    /// particle noise around the profile).
    pub particle_rms: f64,
    pub density_error: f64,
    /// Kinetic energy at the end over its peak during the run.
    pub ke_ratio: f64,
    /// Kinetic energy over the last and the previous quarter of the run.
    pub ke_late: f64,
    pub ke_mid: f64,
    /// DFSPH's density-solve iterations per step (0 with WCSPH).
    pub density_iterations: f64,
}

pub fn scene_text(spacing: f64, height: f64, width: f64) -> String {
    let c0 = 10.0 * (9.81 * height).sqrt();
    let t = 3.0 * spacing;
    format!(
        r#"
[scene]
name = "hydrostatic"
fps = 25
frames = 2
[solver]
spacing = {spacing}
[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
speed_of_sound = {c0}
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [{width}, {height}, {width}]
[[solid]]
name = "floor"
min = [{mt}, {mt}, {mt}]
max = [{wt}, 0.0, {wt}]
[[solid]]
name = "x0"
min = [{mt}, {mt}, {mt}]
max = [0.0, {top}, {wt}]
[[solid]]
name = "x1"
min = [{width}, {mt}, {mt}]
max = [{wt}, {top}, {wt}]
[[solid]]
name = "z0"
min = [{mt}, {mt}, {mt}]
max = [{wt}, {top}, 0.0]
[[solid]]
name = "z1"
min = [{mt}, {mt}, {width}]
max = [{wt}, {top}, {wt}]
"#,
        mt = -t,
        wt = width + t,
        top = 1.5 * height,
    )
}

pub fn run(spacing: f64, height: f64, width: f64, settle: f64, extra: &[String]) -> anyhow::Result<HydroResult> {
    let loaded = crate::scene::load_str("hydrostatic.toml", &scene_text(spacing, height, width), None, extra)?;
    let scene = &loaded.scene;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(scene, false)?;
    let n_out = 40;
    let q = n_out / 4;
    let mut ke = Vec::with_capacity(n_out);
    // Layer sums (y, p, rho, p_ref, count) over the samples of the last
    // quarter: the profile is the time average, as the column still rings
    // acoustically around its equilibrium.
    let mut bins: Vec<(f64, f64, f64, f64, usize)> = Vec::new();
    let mut particle_rms = 0.0;
    for k in 1..=n_out {
        s.reorder();
        s.advance_to(settle * k as f64 / n_out as f64, k as u32 + 1, |_| {})?;
        ke.push(s.kinetic_energy());
        if k > n_out - q {
            particle_rms = sample_profile(&mut s, spacing, height, width, &mut bins);
        }
    }
    let g = crate::solver::gravity_norm(scene);
    let fluid = &s.fluids[0];
    let rho0 = fluid.eos.rho0;
    let pbottom = rho0 * g * height;
    let hs = s.p.x.iter().map(|x| x.y).fold(f64::NEG_INFINITY, f64::max) + 0.5 * spacing;
    let mut perr = 0.0f64;
    let mut worst_y = 0.0;
    let mut derr = 0.0f64;
    for (y, p, r, pr, c) in bins.iter().filter(|b| b.4 > 0) {
        let c = *c as f64;
        let (y, p, r, pr) = (y / c, p / c, r / c, pr / c);
        if (p - pr).abs() / pbottom > perr {
            perr = (p - pr).abs() / pbottom;
            worst_y = y;
        }
        if y < hs - s.kernel.s {
            // The EOS's density at the weight above, or with the
            // incompressible solver the rest density.
            let reference = if s.scheme.starts_compressed() { fluid.eos.density_at(pr) } else { rho0 };
            derr = derr.max((r - reference).abs() / rho0);
        }
    }
    let peak = ke.iter().copied().fold(0.0, f64::max);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Ok(HydroResult {
        spacing,
        particles: s.p.len(),
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        pressure_error: perr,
        worst_layer_y: worst_y,
        particle_rms,
        density_error: derr,
        ke_ratio: ke.last().copied().unwrap_or(0.0) / peak.max(1e-300),
        ke_late: mean(&ke[n_out - q..]),
        ke_mid: mean(&ke[n_out - 2 * q..n_out - q]),
        density_iterations: s.scheme.counts().map_or(0.0, |c| c.density as f64 / s.step.max(1) as f64),
    })
}

/// Add the current state to the layer sums (layers one spacing thick):
/// mean height, pressure, density and the reference pressure, the weight of
/// the water above, `p_ref = g / A (mass above + half its own)`. Returns the
/// RMS over particles of the pressure error over `rho0 g H`.
fn sample_profile(
    s: &mut Solver,
    spacing: f64,
    height: f64,
    width: f64,
    bins: &mut Vec<(f64, f64, f64, f64, usize)>,
) -> f64 {
    s.compute_density();
    let g = s.forces.gravity.norm();
    let area = width * width;
    let mut order: Vec<usize> = (0..s.p.len()).collect();
    order.sort_by(|&a, &b| s.p.x[b].y.total_cmp(&s.p.x[a].y));
    let mut pref = vec![0.0; s.p.len()];
    let mut above = 0.0;
    for &i in &order {
        let m = s.fluids[s.p.fluid[i] as usize].mass;
        pref[i] = g / area * (above + 0.5 * m);
        above += m;
    }
    let pbottom = s.fluids[0].eos.rho0 * g * height;
    let mut sq = 0.0;
    for (i, &pr) in pref.iter().enumerate() {
        let y = s.p.x[i].y;
        let l = (y / spacing).floor().max(0.0) as usize;
        if bins.len() <= l {
            bins.resize(l + 1, (0.0, 0.0, 0.0, 0.0, 0));
        }
        let b = &mut bins[l];
        b.0 += y;
        b.1 += s.pressure[i];
        b.2 += s.rho[i];
        b.3 += pr;
        b.4 += 1;
        sq += ((s.pressure[i] - pr) / pbottom).powi(2);
    }
    (sq / s.p.len() as f64).sqrt()
}
