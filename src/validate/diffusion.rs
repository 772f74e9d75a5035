//! LLSPH diffusion against exact solutions (docs/method.md#mixing,
//! docs/validation.md#diffusion).
//!
//! A periodic box of side `L` filled with two miscible fluids of equal
//! density at rest (no gravity, so the particles stay on their lattice and
//! only the fractions evolve), `C = 0.5 + 0.5 sin(2 pi x / L)`. The exact
//! amplitude decays as `exp(-4 pi^2 (D/rho) t / L^2)`; scored at the time the
//! amplitude is `e^-1`: the relative L2 error of the evolved field and
//! `D_eff / D` from the decay of its sine component. Conservation of
//! `sum m C` and the bounds `0 <= C <= 1` are measured on the way.

use crate::solver::Solver;
use std::f64::consts::PI;
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct DiffusionResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub l2_error: f64,
    pub d_eff_ratio: f64,
    /// max over the run of |sum m C - initial| / initial, per fluid.
    pub conservation: f64,
    pub c_min: f64,
    pub c_max: f64,
}

pub fn scene_text(spacing: f64, side: f64, diffusion: f64, kernel: &str) -> String {
    // Fluid `b` fills the same box as `a`, so the sampler keeps none of its
    // particles: every particle is an `a` particle whose fractions the case
    // then sets.
    let fluid = |name: &str| {
        format!(
            "[[fluid]]\nname = \"{name}\"\ndensity = 1000.0\ndiffusion = {diffusion}\nspeed_of_sound = 1.0\n\
             [[fluid.box]]\nmin = [0.0, 0.0, 0.0]\nmax = [{side}, {side}, {side}]\nhydrostatic = false\n"
        )
    };
    format!(
        r#"
[scene]
name = "diffusion"
fps = 10
frames = 2
gravity = [0.0, 0.0, 0.0]
[solver]
spacing = {spacing}
kernel = "{kernel}"
periodic = {{ min = [0.0, 0.0, 0.0], max = [{side}, {side}, {side}], axes = [true, true, true] }}
{}{}"#,
        fluid("a"),
        fluid("b")
    )
}

/// Sum of `m C_k` per fluid, in fixed order.
pub fn fraction_mass(s: &Solver) -> Vec<f64> {
    let nf = s.p.nf;
    let mut out = vec![0.0; nf];
    for (i, c) in s.p.c.chunks(nf).enumerate() {
        let m = s.fluids[s.p.fluid[i] as usize].mass;
        for k in 0..nf {
            out[k] += m * c[k];
        }
    }
    out
}

pub fn run(spacing: f64, kernel: &str) -> anyhow::Result<DiffusionResult> {
    let side = 0.1;
    let diffusion = 1.5; // Liu et al.'s tables: D / rho = 1.5e-3 m^2/s
    let loaded = crate::scene::load_str("diffusion.toml", &scene_text(spacing, side, diffusion, kernel), None, &[])?;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(&loaded.scene, false)?;
    let nf = s.p.nf;
    anyhow::ensure!(nf == 2, "the diffusion case needs mixing on");
    let k = 2.0 * PI / side;
    for i in 0..s.p.len() {
        let ca = 0.5 + 0.5 * (k * s.p.x[i].x).sin();
        s.p.c[i * nf] = ca;
        s.p.c[i * nf + 1] = 1.0 - ca;
    }
    let m0 = fraction_mass(&s);
    let nu = diffusion / 1000.0;
    let t_end = side * side / (4.0 * PI * PI * nu);
    let (mut cons, mut cmin, mut cmax) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    let n_out = 8;
    for f in 1..=n_out {
        s.advance_to(t_end * f as f64 / n_out as f64, f + 1, |_| {})?;
        for (a, b) in fraction_mass(&s).iter().zip(&m0) {
            cons = cons.max((a - b).abs() / b.abs());
        }
        for &c in &s.p.c {
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
    }
    let amp = (-1.0f64).exp();
    let (mut num, mut den, mut proj, mut norm) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..s.p.len() {
        let sn = (k * s.p.x[i].x).sin();
        let exact = 0.5 + 0.5 * amp * sn;
        let c = s.p.c[i * nf];
        num += (c - exact).powi(2);
        den += (exact - 0.5).powi(2);
        proj += (c - 0.5) * sn;
        norm += sn * sn;
    }
    // The sine component relative to its initial amplitude 0.5.
    let a_sim = 2.0 * proj / norm;
    let d_eff_ratio = (1.0 / a_sim).ln() / (4.0 * PI * PI * nu * t_end / (side * side));
    Ok(DiffusionResult {
        spacing,
        particles: s.p.len(),
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        l2_error: (num / den).sqrt(),
        d_eff_ratio,
        conservation: cons,
        c_min: cmin,
        c_max: cmax,
    })
}

#[derive(Debug, Clone)]
pub struct GaussianResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Spreading rate over the exact one: `(sigma^2(t) - sigma^2(0)) / (2 (D/rho) t)`.
    pub d_eff_ratio: f64,
    /// Relative L2 error of the field against the exact Gaussian
    /// `(sigma0^2 / sigma^2)^(3/2) exp(-r^2 / (2 sigma^2))`.
    pub l2_error: f64,
}

/// A Gaussian blob of fluid `a` in `b`, `C = exp(-r^2 / (2 sigma0^2))`,
/// spreading until its variance has doubled: `sigma^2 = sigma0^2 + 2 (D/rho) t`.
pub fn run_gaussian(spacing: f64) -> anyhow::Result<GaussianResult> {
    let side = 0.12;
    let diffusion = 1.5;
    let loaded = crate::scene::load_str("gaussian.toml", &scene_text(spacing, side, diffusion, "cubic"), None, &[])?;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(&loaded.scene, false)?;
    let nf = s.p.nf;
    let centre = nalgebra::Vector3::repeat(0.5 * side);
    let sigma0 = 0.012;
    for i in 0..s.p.len() {
        let r2 = s.forces.domain.delta(&s.p.x[i], &centre).norm_squared();
        let ca = (-r2 / (2.0 * sigma0 * sigma0)).exp();
        s.p.c[i * nf] = ca;
        s.p.c[i * nf + 1] = 1.0 - ca;
    }
    let variance = |s: &Solver| {
        let (mut m0, mut m2) = (0.0, 0.0);
        for i in 0..s.p.len() {
            let c = s.p.c[i * nf];
            m0 += c;
            m2 += c * s.forces.domain.delta(&s.p.x[i], &centre).norm_squared();
        }
        m2 / (3.0 * m0)
    };
    let var0 = variance(&s);
    let nu = diffusion / 1000.0;
    let t_end = sigma0 * sigma0 / (2.0 * nu);
    s.advance_to(t_end, 2, |_| {})?;
    let var1 = variance(&s);
    let sig2 = sigma0 * sigma0 + 2.0 * nu * t_end;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..s.p.len() {
        let r2 = s.forces.domain.delta(&s.p.x[i], &centre).norm_squared();
        let exact = (sigma0 * sigma0 / sig2).powf(1.5) * (-r2 / (2.0 * sig2)).exp();
        num += (s.p.c[i * nf] - exact).powi(2);
        den += exact * exact;
    }
    Ok(GaussianResult {
        spacing,
        particles: s.p.len(),
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        d_eff_ratio: (var1 - var0) / (2.0 * nu * t_end),
        l2_error: (num / den).sqrt(),
    })
}
