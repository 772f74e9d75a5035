//! Flux continuity of the LLSPH operator across a jump in diffusivity
//! (Cleary & Monaghan 1999's test of the harmonic-mean coefficient).
//!
//! Two slabs on a periodic lattice, `x < L/2` with coefficient `D1` and
//! `C = 1`, `x > L/2` with `D2 = ratio D1` and `C = 0`, equal density and
//! no motion: only the operator acts, with each particle's `D` fixed (in a
//! simulation `D` is the mixture of the fractions, which would move the jump
//! itself). While the spreading stays far from the other interface, the
//! exact solution is that of two semi-infinite bodies in contact: the
//! interface holds `C* = sqrt(a1) / (sqrt(a1) + sqrt(a2))` (`a = D / rho`),
//!
//! ```text
//! x < 0: C = C* + (1 - C*) erf(-x / (2 sqrt(a1 t)))
//! x > 0: C = C* erfc(x / (2 sqrt(a2 t)))
//! ```
//!
//! and the matter carried across per area is `2 C* sqrt(a2 t / pi)`. The
//! flux on each side is `D dC/dx`; the harmonic mean makes the discrete
//! flux through the interface the series resistance of the two sides, so
//! both the profile and the carried matter follow. Scored: relative error
//! of the carried matter and relative L2 error of the profile within three
//! diffusion lengths of the interface, at the time the faster side's
//! diffusion length `2 sqrt(a2 t)` is a tenth of the box.

use crate::mixing::llsph_weight;
use crate::scene::KernelKind;
use crate::sph::domain::Domain;
use crate::sph::hash::{NeighborLists, SpatialHash};
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct SlabResult {
    pub ratio: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Matter carried across one interface, relative error.
    pub flux_error: f64,
    /// Relative L2 error of the profile near the interface.
    pub l2_error: f64,
    /// The interface value, from the two rows beside it extrapolated by the
    /// exact slopes, against `C*`.
    pub c_star: f64,
    pub c_star_expected: f64,
}

/// How the pair coefficient combines the two sides' `D` (the harmonic mean
/// is LLSPH's; the arithmetic mean is a control the test must reject).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mean {
    Harmonic,
    Arithmetic,
}

fn erf(x: f64) -> f64 {
    // Abramowitz & Stegun 7.1.26 is only 1e-7; use the series / continued
    // fraction pair for 1e-15 (no crate in the tree provides erf).
    if x < 0.0 {
        return -erf(-x);
    }
    if x < 2.5 {
        let (mut term, mut sum, x2) = (x, x, x * x);
        let mut k = 0.0;
        loop {
            k += 1.0;
            term *= -x2 / k;
            let add = term / (2.0 * k + 1.0);
            sum += add;
            if add.abs() < 1e-17 * sum.abs() {
                break;
            }
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    } else {
        // erfc by Lentz's continued fraction.
        let mut f = x;
        let (mut c, mut d) = (x, 0.0);
        for n in 1..200 {
            let an = n as f64 * 0.5;
            d = x + an * d;
            d = 1.0 / d;
            c = x + an / c;
            let delta = c * d;
            f *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (-x * x).exp() / (f * std::f64::consts::PI.sqrt())
    }
}

pub fn run(ratio: f64, cells: usize, mean: Mean) -> SlabResult {
    let dx = 1.0 / cells as f64;
    let (lx, ly) = (1.0, 6.0 * dx);
    let (nx, ny) = (cells, 6);
    let rho = 1000.0;
    let (d1, d2) = (1.0, ratio);
    let (a1, a2) = (d1 / rho, d2 / rho);
    let k = Kernel::new(KernelKind::Cubic, 2.0 * dx);
    let m = rho / k.lattice_sum(dx);
    let periodic = crate::scene::Periodic { min: [0.0; 3], max: [lx, ly, ly], axes: [true; 3] };
    let dom = Domain::new(Some(&periodic));
    let x = lattice(nx, ny, dx);
    let half = 0.5 * lx;
    let left: Vec<bool> = x.iter().map(|p| p.x < half).collect();
    let d: Vec<f64> = left.iter().map(|&l| if l { d1 } else { d2 }).collect();
    let mut c: Vec<f64> = left.iter().map(|&l| if l { 1.0 } else { 0.0 }).collect();
    let weights = pair_weights(&x, &d, &dom, &k, (m, 1.0 / rho), mean);
    let wmax = weights.iter().map(|w| w.iter().map(|p| p.1).sum::<f64>()).fold(0.0, f64::max);
    let t_end = (0.1 * lx / 2.0).powi(2) / a2;
    let steps = (t_end * wmax / 0.5).ceil() as u64;
    let dt = t_end / steps as f64;
    let t0 = Instant::now();
    diffuse(&mut c, &weights, steps, dt);
    let case = Case { dx, lx, ly, a1, a2, t_end };
    let (flux_error, l2_error, c_star) = scores(&case, &x, &c);
    SlabResult {
        ratio,
        particles: x.len(),
        steps,
        wall_seconds: t0.elapsed().as_secs_f64(),
        flux_error,
        l2_error,
        c_star,
        c_star_expected: case.c_star(),
    }
}

/// Particles at the centres of an `nx` by `ny` by `ny` lattice of spacing
/// `dx`.
fn lattice(nx: usize, ny: usize, dx: f64) -> Vec<Vector3<f64>> {
    let mut x = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            for l in 0..ny {
                x.push(Vector3::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, (l as f64 + 0.5) * dx));
            }
        }
    }
    x
}

/// Every particle's neighbours and pair weights (of mass and inverse
/// density `(m, inv_rho)`, the pair's coefficient by `mean`), built once:
/// nothing moves.
fn pair_weights(
    x: &[Vector3<f64>],
    d: &[f64],
    dom: &Domain,
    k: &Kernel,
    (m, inv_rho): (f64, f64),
    mean: Mean,
) -> Vec<Vec<(u32, f64)>> {
    let mut grid = SpatialHash::with_domain(k.s, *dom);
    grid.build(x);
    let mut nbr = NeighborLists::default();
    nbr.build(&grid, x);
    let h = k.h;
    (0..x.len())
        .into_par_iter()
        .map(|i| {
            nbr.of(i)
                .iter()
                .filter(|&&j| j as usize != i)
                .map(|&j| {
                    let r = dom.delta(&x[i], &x[j as usize]);
                    let r2 = r.norm_squared();
                    let ftil = r2 * k.f(r2.sqrt()) / (r2 + 0.01 * h * h);
                    let (di, dj) = (d[i], d[j as usize]);
                    let w = match mean {
                        Mean::Harmonic => llsph_weight(m, inv_rho, inv_rho, di, dj, ftil),
                        // 2 * (di + dj) / 2, the same scale as 4 di dj / (di + dj).
                        Mean::Arithmetic => llsph_weight(m, inv_rho, inv_rho, 0.5 * (di + dj), 0.5 * (di + dj), ftil),
                    };
                    (j, w)
                })
                .collect()
        })
        .collect()
}

/// `steps` explicit Euler steps of `dt` of the operator.
fn diffuse(c: &mut Vec<f64>, weights: &[Vec<(u32, f64)>], steps: u64, dt: f64) {
    let mut next = vec![0.0; c.len()];
    for _ in 0..steps {
        next.par_iter_mut().enumerate().for_each(|(i, n)| {
            let ci = c[i];
            *n = ci + dt * weights[i].iter().map(|&(j, w)| w * (c[j as usize] - ci)).sum::<f64>();
        });
        std::mem::swap(c, &mut next);
    }
}

/// The case the profile is scored against: spacing, box, the two sides'
/// `a = D / rho` and the end time.
struct Case {
    dx: f64,
    lx: f64,
    ly: f64,
    a1: f64,
    a2: f64,
    t_end: f64,
}

impl Case {
    /// The interface's value `C*`.
    fn c_star(&self) -> f64 {
        self.a1.sqrt() / (self.a1.sqrt() + self.a2.sqrt())
    }

    /// The exact profile at `xp` at the end time.
    fn exact(&self, xp: f64) -> f64 {
        let (cs, half) = (self.c_star(), 0.5 * self.lx);
        let s = xp - half;
        if s < 0.0 {
            cs + (1.0 - cs) * erf(-s / (2.0 * (self.a1 * self.t_end).sqrt()))
        } else {
            cs * (1.0 - erf(s / (2.0 * (self.a2 * self.t_end).sqrt())))
        }
    }
}

/// The relative error of the carried matter, the relative L2 error of the
/// profile near the interface and the interface value, of the profile `c`.
fn scores(case: &Case, x: &[Vector3<f64>], c: &[f64]) -> (f64, f64, f64) {
    let Case { dx, lx, ly, a1, a2, t_end } = *case;
    let (cs, half) = (case.c_star(), 0.5 * lx);
    let exact = |xp: f64| case.exact(xp);
    // Matter carried into the right slab near the middle interface (the
    // half nearer to it: the other interface at x = 0 feeds the far half).
    let area = ly * ly;
    let carried: f64 =
        x.iter().zip(c).filter(|(p, _)| p.x > half && p.x < half + 0.25 * lx).map(|(_, c)| c).sum::<f64>()
            * dx
            * dx
            * dx
            / area;
    let carried_exact = 2.0 * cs * (a2 * t_end / std::f64::consts::PI).sqrt();
    let (mut num, mut den) = (0.0, 0.0);
    for (p, ci) in x.iter().zip(c) {
        let s = p.x - half;
        let len = 2.0 * if s < 0.0 { a1 } else { a2 }.sqrt() * t_end.sqrt();
        if s.abs() < 3.0 * len {
            let e = exact(p.x);
            num += (ci - e).powi(2);
            den += e * e;
        }
    }
    // The two rows beside the interface, each extrapolated to it with the
    // exact slope of its side.
    let row = |xc: f64| -> f64 {
        let v: Vec<f64> = x.iter().zip(c).filter(|(p, _)| (p.x - xc).abs() < 0.1 * dx).map(|(_, c)| *c).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (xl, xr) = (half - 0.5 * dx, half + 0.5 * dx);
    let slope = |xp: f64| (exact(xp + 1e-6 * dx) - exact(xp - 1e-6 * dx)) / (2e-6 * dx);
    let c_star = 0.5 * ((row(xl) + slope(xl) * 0.5 * dx) + (row(xr) - slope(xr) * 0.5 * dx));
    (carried / carried_exact - 1.0, (num / den).sqrt(), c_star)
}

#[cfg(test)]
mod tests {
    use super::erf;

    #[test]
    fn erf_reference_values() {
        // Values from Abramowitz & Stegun table 7.1.
        for (x, e) in [
            (0.1, 0.1124629160182849),
            (0.5, 0.5204998778130465),
            (1.0, 0.8427007929497149),
            (2.0, 0.9953222650189527),
            (3.0, 0.9999779095030014),
        ] {
            assert!((erf(x) - e).abs() < 1e-14, "erf({x}) = {} vs {e}", erf(x));
            assert!((erf(-x) + e).abs() < 1e-14);
        }
    }
}
