//! Momentum: two water blobs of different size collide head-on in free
//! space (no gravity, no walls). Every fluid-fluid force is pairwise
//! antisymmetric, so total momentum must stay constant to round-off.
//! Metric: `max_t |P(t) - P(0)| / |P(0)|`.

use crate::solver::Solver;
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct MomentumResult {
    pub spacing: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub drift: f64,
}

pub fn scene_text(spacing: f64) -> String {
    format!(
        r#"
[scene]
name = "momentum"
fps = 100
frames = 11
gravity = [0.0, 0.0, 0.0]
[solver]
spacing = {spacing}
[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
speed_of_sound = 30.0
[[fluid.sphere]]
center = [-0.06, 0.0, 0.0]
radius = 0.05
velocity = [1.5, 0.0, 0.0]
[[fluid.sphere]]
center = [0.05, 0.01, 0.0]
radius = 0.035
velocity = [-2.0, 0.3, 0.1]
"#
    )
}

pub fn run(spacing: f64, duration: f64) -> anyhow::Result<MomentumResult> {
    let loaded = crate::scene::load_str("momentum.toml", &scene_text(spacing), None, &[])?;
    let t0 = Instant::now();
    let mut s = Solver::from_scene(&loaded.scene, false)?;
    let p0 = s.momentum();
    let mut drift = 0.0f64;
    let n = 10;
    for k in 1..=n {
        s.reorder();
        s.advance_to(duration * k as f64 / n as f64, k + 1, |_| {})?;
        drift = drift.max((s.momentum() - p0).norm() / p0.norm());
    }
    Ok(MomentumResult { spacing, particles: s.p.len(), steps: s.step, wall_seconds: t0.elapsed().as_secs_f64(), drift })
}
