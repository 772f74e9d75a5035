//! Dam break against Martin & Moyce (1952), column width `a`, height `2a`.
//!
//! Front `Z` = the 99.9th percentile of `x` over particles below `y = a/2`,
//! divided by `a`; time `T = t sqrt(2 g / a)`. Score: RMS of the relative
//! errors `(Z - Z_exp) / Z_exp` over the series' points with `T <= 6`.

use crate::scene::Loaded;
use crate::solver::Solver;
use std::time::Instant;

/// Martin & Moyce, a = 2.25 in series (docs/validation.md#dam-break).
pub const MM_T: [f64; 10] = [0.832, 1.219, 1.997, 2.547, 3.345, 4.034, 4.418, 5.091, 5.685, 6.306];
pub const MM_Z: [f64; 10] = [1.217, 1.474, 2.292, 2.995, 4.134, 4.944, 5.881, 6.980, 7.945, 8.966];

pub const SCENE: &str = include_str!("../../pipeline/dambreak/scene.toml");

#[derive(Debug, Clone)]
pub struct DamBreakResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// (T, Z simulated, Z experiment)
    pub points: Vec<(f64, f64, f64)>,
    pub rms: f64,
    pub timing: crate::solver::PhaseTimes,
    pub rebuilds: u64,
}

/// The front position over `a`: 99.9th percentile of x below y = a/2.
pub fn front(s: &Solver, a: f64) -> f64 {
    let mut xs: Vec<f64> = s.p.x.iter().filter(|p| p.y < 0.5 * a).map(|p| p.x).collect();
    if xs.is_empty() {
        return 0.0;
    }
    xs.sort_by(|p, q| p.total_cmp(q));
    let k = ((0.999 * xs.len() as f64).ceil() as usize).clamp(1, xs.len()) - 1;
    xs[k] / a
}

pub fn load(sets: &[String]) -> Result<Loaded, crate::scene::SceneError> {
    crate::scene::load_str("pipeline/dambreak/scene.toml", SCENE, None, sets)
}

/// Run the dam break at `spacing` with extra overrides and score it.
pub fn run(spacing: f64, extra: &[String]) -> anyhow::Result<DamBreakResult> {
    let mut sets = vec![format!("solver.spacing={spacing}")];
    sets.extend_from_slice(extra);
    let loaded = load(&sets)?;
    let scene = &loaded.scene;
    let a = 0.1;
    let g = crate::solver::gravity_norm(scene);
    let t0 = Instant::now();
    let mut s = Solver::from_scene(scene, false)?;
    let tscale = (2.0 * g / a).sqrt();
    let mut points = Vec::new();
    for (i, (&tt, &ze)) in MM_T.iter().zip(MM_Z.iter()).enumerate() {
        if tt > 6.0 {
            break;
        }
        s.reorder();
        s.advance_to(tt / tscale, i as u32 + 2, |_| {})?;
        points.push((tt, front(&s, a), ze));
    }
    let rms = (points.iter().map(|(_, z, ze)| ((z - ze) / ze).powi(2)).sum::<f64>() / points.len() as f64).sqrt();
    Ok(DamBreakResult {
        spacing,
        particles: s.p.len(),
        steps: s.step,
        wall_seconds: t0.elapsed().as_secs_f64(),
        points,
        rms,
        timing: s.timing.clone(),
        rebuilds: s.rebuilds,
    })
}
