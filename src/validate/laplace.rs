//! Surface and interface tension against Laplace's law.
//!
//! - `droplet`: a free droplet of radius `R` in zero gravity starts as a
//!   lattice sphere (or a cube of the same volume) and settles under surface
//!   tension `sigma`; the pressure inside is `2 sigma / R` (the outside is
//!   air at 0). The cube must round into a sphere.
//! - `inclusion`: a non-polar droplet inside a polar liquid in a periodic
//!   box, both of one density, with interface tension `sigma`; the pressure
//!   jump across the interface is `2 sigma / R`. Both liquids also have
//!   surface tension `sigma` (unused without a free surface), so that the
//!   pairwise model's cross-group pairs attract (`sigma_ij = sigma / 2`) and
//!   the two bulks carry the same cohesive pressure, which cancels.
//!
//! `R` is the radius of the sphere of the droplet's rest volume (`N` times
//! the particle volume); the measured pressure is the mean over particles
//! within `R / 2` of the droplet's centre of mass, minus (for `inclusion`)
//! the mean over particles more than `R + 2 h` away from it, time-averaged
//! over the last quarter of the run.

use crate::solver::Solver;
use nalgebra::Vector3;
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct LaplaceResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub radius: f64,
    /// `2 sigma / R`.
    pub expected: f64,
    pub measured: f64,
    /// The bulk cohesive pressure subtracted from the measured one.
    pub offset: f64,
    /// `measured / expected - 1`.
    pub error: f64,
    /// RMS over the droplet's outer particles of their distance from the
    /// centre, relative to its mean (0 for a sphere).
    pub asphericity: f64,
    /// The same at the start.
    pub initial_asphericity: f64,
    /// Top particle speed at the end, m/s.
    pub vmax: f64,
}

/// Shape the droplet starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    Sphere,
    Cube,
}

/// Viscosity of the settling cases: damps the shape oscillation within the run.
const SETTLING_VISCOSITY: f64 = 0.02;

fn droplet_text(spacing: f64, radius: f64, sigma: f64, viscosity: f64, start: Start) -> String {
    let shape = match start {
        Start::Sphere => format!("[[fluid.sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = {radius}\n"),
        Start::Cube => {
            let a = 0.5 * radius * (4.0 * std::f64::consts::PI / 3.0).cbrt();
            format!("[[fluid.box]]\nmin = [{m}, {m}, {m}]\nmax = [{a}, {a}, {a}]\n", m = -a)
        }
    };
    let c0 = sound(spacing, radius, sigma);
    format!(
        r#"
[scene]
name = "droplet"
fps = 100
frames = 2
gravity = [0.0, 0.0, 0.0]
[solver]
spacing = {spacing}
[[fluid]]
name = "water"
density = 1000.0
viscosity = {viscosity}
speed_of_sound = {c0}
surface_tension = {sigma}
{shape}"#
    )
}

/// Speed of sound for the tension cases: the pair forces' pressure
/// (about `6.5 sigma / dx`, `Tension::flat_pull`) compresses the liquid by at
/// most 1%, and the capillary velocity is below a tenth of it.
fn sound(spacing: f64, radius: f64, sigma: f64) -> f64 {
    (100.0 * 6.5 * sigma / (1000.0 * spacing)).sqrt().max(10.0 * (sigma / (1000.0 * radius)).sqrt())
}

fn inclusion_text(spacing: f64, radius: f64, sigma: f64) -> String {
    let l = 2.0 * (2.0 * radius).max(radius + 6.0 * spacing);
    let c0 = sound(spacing, radius, sigma);
    format!(
        r#"
[scene]
name = "inclusion"
fps = 100
frames = 2
gravity = [0.0, 0.0, 0.0]
[solver]
spacing = {spacing}
periodic = {{ min = [{m}, {m}, {m}], max = [{a}, {a}, {a}], axes = [true, true, true] }}
[interface]
tension = {sigma}
[[fluid]]
name = "oil"
density = 1000.0
viscosity = 0.02
polarity = -1
speed_of_sound = {c0}
surface_tension = {sigma}
[[fluid.sphere]]
center = [0.0, 0.0, 0.0]
radius = {radius}
[[fluid]]
name = "water"
density = 1000.0
viscosity = 0.02
speed_of_sound = {c0}
surface_tension = {sigma}
[[fluid.box]]
min = [{m}, {m}, {m}]
max = [{a}, {a}, {a}]
hydrostatic = false
"#,
        m = -0.5 * l,
        a = 0.5 * l,
    )
}

/// A free droplet (`inclusion = false`) or an oil inclusion in water.
pub fn run(
    spacing: f64,
    radius: f64,
    sigma: f64,
    start: Start,
    inclusion: bool,
    settle: f64,
    extra: &[String],
) -> anyhow::Result<LaplaceResult> {
    let text = if inclusion {
        inclusion_text(spacing, radius, sigma)
    } else {
        droplet_text(spacing, radius, sigma, SETTLING_VISCOSITY, start)
    };
    let loaded = crate::scene::load_str("laplace.toml", &text, None, extra)?;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(&loaded.scene, false)?;
    let drop: Vec<bool> = s.p.fluid.iter().map(|&f| f == 0).collect();
    let nd = drop.iter().filter(|&&d| d).count();
    let r_eq = (3.0 * nd as f64 / (4.0 * std::f64::consts::PI)).cbrt() * spacing;
    let initial_asphericity = asphericity(&s);
    let n_out = 40;
    let (mut sum, mut count) = (0.0, 0);
    for k in 1..=n_out {
        s.reorder();
        s.advance_to(settle * k as f64 / n_out as f64, k as u32 + 1, |_| {})?;
        if k > n_out - n_out / 4 {
            s.compute_density();
            sum += pressure_jump(&s, r_eq);
            count += 1;
        }
    }
    // The bulk's cohesive pressure, the same at every curvature.
    let offset = match (&s.tension, inclusion) {
        (Some(t), false) if t.model == crate::scene::TensionModel::Pairwise => t.flat_pull(sigma),
        _ => 0.0,
    };
    let measured = sum / count as f64 - offset;
    let expected = 2.0 * sigma / r_eq;
    let asphericity = asphericity(&s);
    let vmax = s.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    Ok(LaplaceResult {
        spacing,
        particles: s.p.len(),
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        radius: r_eq,
        expected,
        measured,
        offset,
        error: measured / expected - 1.0,
        asphericity,
        initial_asphericity,
        vmax,
    })
}

fn centre(s: &Solver) -> Vector3<f64> {
    let (mut c, mut n) = (Vector3::zeros(), 0.0);
    for (x, &f) in s.p.x.iter().zip(&s.p.fluid) {
        if f == 0 {
            c += x;
            n += 1.0;
        }
    }
    c / n
}

/// Mean pressure inside `R / 2` minus the mean outside `R + 2 h` (fluid 1,
/// if any).
fn pressure_jump(s: &Solver, r: f64) -> f64 {
    let c = centre(s);
    let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0.0f64, 0.0, 0.0);
    let far = r + s.kernel.s;
    for i in 0..s.p.len() {
        let d = (s.p.x[i] - c).norm();
        if s.p.fluid[i] == 0 && d < 0.5 * r {
            pin += s.pressure[i];
            nin += 1.0;
        } else if s.p.fluid[i] == 1 && d > far {
            pout += s.pressure[i];
            nout += 1.0;
        }
    }
    pin / nin.max(1.0) - if nout > 0.0 { pout / nout } else { 0.0 }
}

/// RMS deviation of the outermost droplet particles' distances from the
/// centre (those within two spacings of the farthest in their direction
/// are approximated by those beyond the 80th percentile radius).
fn asphericity(s: &Solver) -> f64 {
    let c = centre(s);
    let mut d: Vec<f64> = s.p.x.iter().zip(&s.p.fluid).filter(|(_, &f)| f == 0).map(|(x, _)| (x - c).norm()).collect();
    d.sort_by(f64::total_cmp);
    let outer = &d[(d.len() * 4 / 5)..];
    let mean = outer.iter().sum::<f64>() / outer.len() as f64;
    let var = outer.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / outer.len() as f64;
    var.sqrt() / mean
}

/// The second-mode oscillation of a free droplet (Rayleigh 1879, Lamb
/// 1932): a lattice sphere of radius `R` is set moving with the mode's
/// potential flow `v = A (-x, -y, 2 z)` and rings at
/// `omega^2 = 8 sigma / (rho R^3)`, less a viscous shift of order
/// `(5 nu / R^2 / omega)^2` (below 1e-3 here). The measured period is the
/// twice the time of the first zero crossing of `<z^2> - (<x^2> + <y^2>) / 2`,
/// run for `periods` periods. Independent of the bulk pressure, so it checks the
/// tension of the pairwise model directly.
#[derive(Debug, Clone)]
pub struct OscillationResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub radius: f64,
    pub period_expected: f64,
    pub period_measured: f64,
    /// `period_measured / period_expected - 1`.
    pub error: f64,
    /// Downward zero crossings in the run.
    pub crossings: usize,
}

pub fn oscillation(
    spacing: f64,
    radius: f64,
    sigma: f64,
    periods: f64,
    extra: &[String],
) -> anyhow::Result<OscillationResult> {
    let rho = 1000.0;
    let text = droplet_text(spacing, radius, sigma, 1.0e-3, Start::Sphere);
    let loaded = crate::scene::load_str("oscillation.toml", &text, None, extra)?;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(&loaded.scene, false)?;
    let n = s.p.len();
    let r_eq = (3.0 * n as f64 / (4.0 * std::f64::consts::PI)).cbrt() * spacing;
    let omega = (8.0 * sigma / (rho * r_eq.powi(3))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    // Amplitude: the surface moves 4% of R.
    let a = 0.02 * omega;
    for (x, v) in s.p.x.iter().zip(s.p.v.iter_mut()) {
        *v = Vector3::new(-x.x, -x.y, 2.0 * x.z) * a;
    }
    let samples = (periods * 40.0).ceil() as usize;
    let mut series = Vec::with_capacity(samples + 1);
    let moment = |s: &Solver| -> f64 {
        let c = s.p.x.iter().sum::<Vector3<f64>>() / s.p.len() as f64;
        s.p.x.iter().map(|x| x - c).map(|d| d.z * d.z - 0.5 * (d.x * d.x + d.y * d.y)).sum::<f64>() / s.p.len() as f64
    };
    series.push((0.0, moment(&s)));
    for k in 1..=samples {
        s.reorder();
        let t = periods * period * k as f64 / samples as f64;
        s.advance_to(t, k as u32 + 1, |_| {})?;
        series.push((t, moment(&s)));
    }
    // The first zero crossing is half a period. (Later crossings are not
    // used: after the first swing the cohesive particle arrangement holds
    // a residual deformation of a fraction of a percent, a small yield
    // stress of the pair model, and the ringing stops; see
    // docs/method.md#surface-tension.)
    let mut measured = f64::NAN;
    let mut crossings = 0;
    for w in series.windows(2).skip(1) {
        let (a, b) = (w[0].1, w[1].1);
        if a > 0.0 && b <= 0.0 {
            if crossings == 0 {
                measured = 2.0 * (w[0].0 + (w[1].0 - w[0].0) * a / (a - b));
            }
            crossings += 1;
        }
    }
    Ok(OscillationResult {
        spacing,
        particles: n,
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        radius: r_eq,
        period_expected: period,
        period_measured: measured,
        error: measured / period - 1.0,
        crossings,
    })
}
