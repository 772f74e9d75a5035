//! What the bubbles see of the liquid: its fields sampled on a lattice
//! around the bubbles (density, velocity, viscosity, gas, presence) and the
//! solids' distance and normal (docs/method.md#bubble-motion).

use nalgebra::Vector3;
use rayon::prelude::*;

use super::super::lattice::{Corners, Lattice, CHANNELS, DENSITY, PRESENCE, VELOCITY, VISCOSITY};
use super::super::motion::LiquidAt;
use super::super::Liquid;
use crate::solver::Solver;

/// What the bubbles see of the solver's liquid.
pub(super) struct View<'a> {
    pub(super) s: &'a Solver,
    pub(super) lattice: &'a Lattice,
}

/// Signed distance to the nearest solid, its outward normal (central
/// differences of the distance) and the solid's index.
pub(super) fn solid_normal(s: &Solver, p: &Vector3<f64>) -> Option<(f64, Vector3<f64>, usize)> {
    if s.boundary.is_empty() {
        return None;
    }
    let (d, k) = s.boundary.nearest(p)?;
    let e = 1e-6;
    let g = Vector3::new(
        s.boundary.distance(&(p + Vector3::x() * e)) - s.boundary.distance(&(p - Vector3::x() * e)),
        s.boundary.distance(&(p + Vector3::y() * e)) - s.boundary.distance(&(p - Vector3::y() * e)),
        s.boundary.distance(&(p + Vector3::z() * e)) - s.boundary.distance(&(p - Vector3::z() * e)),
    );
    let n = g.norm();
    (n > 0.0).then(|| (d, g / n, k))
}

/// What a solid adds to the presence at signed distance `d` from it: the
/// mirror of the liquid's fall at a flat free surface (1/2 at the surface,
/// over a width `2 w` for a field smoothed over `w`).
pub(super) fn solid_presence(d: f64, w: f64) -> f64 {
    (0.5 - d / (2.0 * w)).clamp(0.0, 1.0)
}

/// The lattice's node spacing in particle spacings: coarse enough that a
/// node sums about 8 particles (a smooth presence), fine enough to resolve
/// the kernel's reach (2 spacings).
const LATTICE_SPACINGS: f64 = 2.0;

/// Spread the liquid onto the lattice (see `lattice`): each particle
/// carries its presence share `dx^3 / c^3`, times its velocity, rest
/// density and viscosity, and its dissolved gas (m^3).
pub(super) fn liquid_lattice(s: &Solver, volume: f64, spare: Vec<f64>) -> Lattice {
    let cube = LATTICE_SPACINGS * s.spacing;
    let share = volume / (cube * cube * cube);
    let vals: Vec<[f64; CHANNELS]> = (0..s.p.len())
        .into_par_iter()
        .map(|j| {
            let f = &s.fluids[s.p.fluid[j] as usize];
            let v = s.p.v[j] * share;
            let g = s.p.gas.get(j).copied().unwrap_or(0.0) * volume;
            [share, v.x, v.y, v.z, f.eos.rho0 * share, f.mu * share, g]
        })
        .collect();
    Lattice::build_in(cube, &s.p.x, &vals, spare)
}

impl View<'_> {
    /// [`Liquid::at`] with the lattice corners of `p` already found.
    pub(super) fn at_corners(&self, p: &Vector3<f64>, corners: &Corners) -> (LiquidAt, f64) {
        let (l, presence) = self.liquid(corners);
        if presence <= 0.0 {
            return (l, 0.0);
        }
        let d = self.s.boundary.nearest(p).map_or(f64::INFINITY, |n| n.0);
        (l, presence + solid_presence(d, self.lattice.cube))
    }

    /// The liquid at the point of `corners`, and its presence.
    fn liquid(&self, corners: &Corners) -> (LiquidAt, f64) {
        let f = self.lattice.sample(corners);
        let w = f[PRESENCE];
        if w <= 1e-9 {
            return (LiquidAt { velocity: Vector3::zeros(), density: 0.0, viscosity: 0.0 }, 0.0);
        }
        let v = Vector3::new(f[VELOCITY], f[VELOCITY + 1], f[VELOCITY + 2]) / w;
        (LiquidAt { velocity: v, density: f[DENSITY] / w, viscosity: f[VISCOSITY] / w }, w)
    }
}

impl Liquid for View<'_> {
    /// The presence counts solids as filled: next to a wall the liquid's
    /// own presence falls to 1/2 as at a free surface, and a bubble there
    /// is in the liquid, not in foam.
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64) {
        self.at_corners(p, &self.lattice.corners(p))
    }
    fn solid(&self, p: &Vector3<f64>, within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        if self.s.boundary.nearest(p)?.0 >= within {
            return None;
        }
        let (d, n, k) = solid_normal(self.s, p)?;
        Some((d, n, self.s.boundary.velocity_of(k)))
    }
}
