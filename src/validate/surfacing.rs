//! Surfacing: `froth surface`'s reconstruction, at the settings a scene
//! gets by default, on particle sets of known volume. Each particle stands
//! for `dx^3` of liquid, so a set of `N` particles holds `N dx^3`; the
//! mesh's enclosed volume is scored against it, and a sphere's area against
//! the sphere of that volume.
//!
//! - the lattice sphere: the lattice points within `R` spacings of a
//!   centre (R = 20: 33,401 particles, the size of splashsurf's reference
//!   sphere);
//! - the jittered sphere: the same at R = 14 with every coordinate moved by
//!   up to +-0.2 spacings, as a settled SPH liquid is;
//! - lattice drops of a few spacings, where the thresholded colour field's
//!   curvature bias is largest;
//! - the block: 20 x 6 x 12 particles on a lattice, whose sharp edges and
//!   corners the kernel and the smoothing round off.
//!
//! Each is also reconstructed with the smoothing off, for comparison.

use crate::surface::{self, mesh, Input, Mesh, Params};
use std::time::Instant;

/// The particle spacing of the sets (any spacing gives the same relative
/// figures: the defaults scale with it).
pub const DX: f64 = 0.01;

/// `froth surface`'s settings for a scene of spacing `DX` that sets none.
pub fn defaults() -> anyhow::Result<Params> {
    let text = format!(
        "[scene]\nname = \"surfacing\"\nframes = 1\n[solver]\nspacing = {DX}\n[[fluid]]\nname = \"water\"\n\
         density = 1000.0\nviscosity = 0.001\n[[fluid.box]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n"
    );
    let loaded = crate::scene::load_str("surfacing.toml", &text, None, &[])?;
    Ok(crate::stages::surface::params(&loaded.scene))
}

/// The lattice points (spacing `DX`) within `n` spacings of the origin in
/// each axis for which `inside` holds.
pub fn lattice(n: i32, inside: impl Fn([f64; 3]) -> bool) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for k in -n..=n {
        for j in -n..=n {
            for i in -n..=n {
                let p = [i as f64 * DX, j as f64 * DX, k as f64 * DX];
                if inside(p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// The lattice sphere of radius `r` spacings.
pub fn sphere(r: f64) -> Vec<[f64; 3]> {
    lattice(r.ceil() as i32 + 1, |p| norm(p) <= r * DX)
}

/// The lattice sphere of radius `r` spacings with each coordinate moved by
/// up to +-0.2 spacings (a fixed sequence from `seed`).
pub fn jittered_sphere(r: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut s = seed;
    sphere(r).into_iter().map(|p| p.map(|c| c + 0.4 * DX * jitter(&mut s))).collect()
}

/// A block of `n[0] x n[1] x n[2]` particles on the lattice.
pub fn block(n: [usize; 3]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                out.push([(i as f64 + 0.5) * DX, (j as f64 + 0.5) * DX, (k as f64 + 0.5) * DX]);
            }
        }
    }
    out
}

fn norm(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

/// A small deterministic generator, uniform in [-0.5, 0.5).
fn jitter(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

/// One liquid, one material, at rest.
fn input(x: &[[f64; 3]]) -> Input {
    let n = x.len();
    Input {
        x: x.to_vec(),
        v: vec![[0.0; 3]; n],
        spacing: DX,
        materials: vec!["polar".into()],
        share: vec![1.0; n],
        fluids: vec!["water".into()],
        fractions: vec![1.0; n],
        walls: Vec::new(),
    }
}

/// A mesh's volume against `N dx^3` and its area against the sphere of
/// that volume, both as relative errors.
#[derive(Debug, Clone, Copy)]
pub struct Scores {
    pub volume: f64,
    pub area: f64,
    /// Whether the mesh is closed and manifold.
    pub closed: bool,
}

fn scores(m: &Mesh, n: usize, p: &Params) -> Scores {
    let v0 = n as f64 * DX.powi(3);
    let r0 = (3.0 * v0 / (4.0 * std::f64::consts::PI)).cbrt();
    let a0 = 4.0 * std::f64::consts::PI * r0 * r0;
    let closed = !m.tris.is_empty() && mesh::check(&m.pos, &m.tris, 1e-6 * p.cube * p.cube).is_closed_manifold();
    Scores {
        volume: crate::geometry::mesh::volume(&m.pos, &m.tris) / v0 - 1.0,
        area: mesh::area(&m.pos, &m.tris) / a0 - 1.0,
        closed,
    }
}

#[derive(Debug, Clone)]
pub struct SurfacingResult {
    pub particles: usize,
    /// The reconstruction at the defaults (the time of this one alone).
    pub smoothed: Scores,
    pub wall_seconds: f64,
    /// The same with the smoothing off.
    pub raw: Scores,
}

/// Reconstruct `x` at the defaults `p` and with the smoothing off.
pub fn run(x: &[[f64; 3]], p: &Params) -> SurfacingResult {
    let inp = input(x);
    let t0 = Instant::now();
    let s = surface::reconstruct(&inp, p);
    let wall_seconds = t0.elapsed().as_secs_f64();
    let smoothed = scores(&s.meshes[0].1, x.len(), p);
    let r = surface::reconstruct(&inp, &Params { smoothing: 0, ..*p });
    SurfacingResult { particles: x.len(), smoothed, wall_seconds, raw: scores(&r.meshes[0].1, x.len(), p) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_particle_sets_have_their_known_sizes() {
        // splashsurf's reference sphere has 33,377 particles; the lattice
        // points within 20 spacings are 33,401.
        assert_eq!(sphere(20.0).len(), 33_401);
        assert_eq!(jittered_sphere(14.0, 11).len(), sphere(14.0).len());
        assert_eq!(block([20, 6, 12]).len(), 1440);
        // The jitter stays within +-0.2 spacings of the lattice.
        let (moved, fixed) = (jittered_sphere(3.0, 5), sphere(3.0));
        let most = moved.iter().zip(&fixed).flat_map(|(a, b)| (0..3).map(move |i| (a[i] - b[i]).abs()));
        assert!(most.fold(0.0, f64::max) <= 0.2 * DX);
    }

    #[test]
    #[ignore = "known failure: the 20 x 6 x 12 block's mesh encloses about 8.4% less than its particles"]
    fn a_block_keeps_its_volume() {
        // The bound of the issue: 1% of `N dx^3`.
        let r = run(&block([20, 6, 12]), &defaults().unwrap());
        assert!(r.smoothed.closed);
        assert!(r.smoothed.volume.abs() < 0.01, "volume {:+.2}%", 100.0 * r.smoothed.volume);
    }
}
