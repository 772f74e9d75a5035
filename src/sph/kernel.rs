//! SPH kernels, all with compact support radius `s` (the scene's
//! `solver.support` times the spacing). The smoothing length is `h = s / 2`
//! for every family, the convention the time-step limits use.
//!
//! Each kernel gives `w(r)` and `f(r) = W'(r) / r`, so that
//! `grad W(r_ij) = r_ij * f(r)`; `f` is the form the pressure, viscosity and
//! diffusion sums need, and it stays finite at `r = 0` for the smooth
//! kernels. The paper's spiky gradient is singular there and is guarded.
//!
//! - cubic: Monaghan (1992) cubic B-spline, `sigma = 1 / (pi h^3)`.
//! - wendland: Wendland C2 (Dehnen & Aly 2012), `sigma = 21 / (16 pi h^3)`.
//! - paper: Müller et al. (2003) as used by Liu et al. (2011): poly6 for
//!   density, spiky gradient for pressure, the viscosity kernel's Laplacian.
//!
//! (docs/method.md#kernels)

use crate::scene::KernelKind;
use std::f64::consts::PI;

/// Compile-time kernel family tags for `w2k` / `fk`.
pub const CUBIC: u8 = 0;
pub const WENDLAND: u8 = 1;
pub const PAPER: u8 = 2;

#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    pub kind: KernelKind,
    /// Support radius.
    pub s: f64,
    /// Smoothing length `s / 2`.
    pub h: f64,
    s2: f64,
    inv_h: f64,
    norm_w: f64,
    norm_f: f64,
    norm_lap: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, support: f64) -> Kernel {
        let s = support;
        let h = s / 2.0;
        let (norm_w, norm_f, norm_lap) = match kind {
            KernelKind::Cubic => {
                let sigma = 1.0 / (PI * h * h * h);
                (sigma, sigma / (h * h), 0.0)
            }
            KernelKind::Wendland => {
                let sigma = 21.0 / (16.0 * PI * h * h * h);
                (sigma, sigma / (h * h), 0.0)
            }
            KernelKind::Paper => {
                let s6 = s.powi(6);
                (315.0 / (64.0 * PI * s6 * s * s * s), 45.0 / (PI * s6), 45.0 / (PI * s6))
            }
        };
        Kernel { kind, s, h, s2: s * s, inv_h: 1.0 / h, norm_w, norm_f, norm_lap }
    }

    /// Density kernel at squared distance `r2`.
    #[inline(always)]
    pub fn w2(&self, r2: f64) -> f64 {
        match self.kind {
            KernelKind::Cubic => self.w2k::<CUBIC>(r2),
            KernelKind::Wendland => self.w2k::<WENDLAND>(r2),
            KernelKind::Paper => self.w2k::<PAPER>(r2),
        }
    }

    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        self.w2(r * r)
    }

    /// `W'(r) / r` of the gradient kernel (negative inside the support).
    #[inline(always)]
    pub fn f(&self, r: f64) -> f64 {
        match self.kind {
            KernelKind::Cubic => self.fk::<CUBIC>(r),
            KernelKind::Wendland => self.fk::<WENDLAND>(r),
            KernelKind::Paper => self.fk::<PAPER>(r),
        }
    }

    /// The density kernel for a family fixed at compile time (`K` is one of
    /// `CUBIC`, `WENDLAND`, `PAPER`), so hot loops carry no branch on the
    /// family; written without data-dependent branches where possible.
    #[inline(always)]
    pub fn w2k<const K: u8>(&self, r2: f64) -> f64 {
        match K {
            CUBIC => {
                // 0.25 (2 - q)^3 - (1 - q)^3 for q < 1, 0.25 (2 - q)^3 up to 2.
                let q = r2.sqrt() * self.inv_h;
                let t2 = (2.0 - q).max(0.0);
                let t1 = (1.0 - q).max(0.0);
                self.norm_w * (0.25 * t2 * t2 * t2 - t1 * t1 * t1)
            }
            WENDLAND => {
                let q = r2.sqrt() * self.inv_h;
                let t = (1.0 - 0.5 * q).max(0.0);
                let t2 = t * t;
                self.norm_w * t2 * t2 * (2.0 * q + 1.0)
            }
            _ => {
                let d = (self.s2 - r2).max(0.0);
                self.norm_w * d * d * d
            }
        }
    }

    /// `W'(r) / r` for a family fixed at compile time.
    #[inline(always)]
    pub fn fk<const K: u8>(&self, r: f64) -> f64 {
        match K {
            CUBIC => {
                let q = r * self.inv_h;
                let t2 = (2.0 - q).max(0.0);
                // q < 1: -3 + 2.25 q; 1 <= q < 2: -0.75 (2 - q)^2 / q.
                let inner = -3.0 + 2.25 * q;
                let outer = -0.75 * t2 * t2 / q.max(1.0);
                self.norm_f * if q < 1.0 { inner } else { outer }
            }
            WENDLAND => {
                let q = r * self.inv_h;
                let t = (1.0 - 0.5 * q).max(0.0);
                self.norm_f * (-5.0 * t * t * t)
            }
            _ => {
                // Spiky: dW/dr = -45/(pi s^6) (s - r)^2, singular over r at 0.
                if r < 1e-9 * self.s || r >= self.s {
                    return 0.0;
                }
                let d = self.s - r;
                -self.norm_f * d * d / r
            }
        }
    }

    /// `W'(r) / r` of the density kernel at squared distance `r2` (the
    /// colour-field gradient): `fk` for the spline kernels, poly6's
    /// `-6 K (s^2 - r^2)^2` for the paper's.
    #[inline(always)]
    pub fn fwk<const K: u8>(&self, r2: f64) -> f64 {
        match K {
            CUBIC | WENDLAND => self.fk::<K>(r2.sqrt()),
            _ => {
                let d = (self.s2 - r2).max(0.0);
                -6.0 * self.norm_w * d * d
            }
        }
    }

    /// Laplacian of the density kernel, `W'' + 2 W' / r` (the colour-field
    /// curvature of `tension`'s paper model). Cubic: `sigma/h^2 (-9 + 9q)` for
    /// `q < 1`, `sigma/h^2 (1.5 (2-q) - 1.5 (2-q)^2 / q)` up to 2; Wendland
    /// C2: `sigma/h^2 15 (1 - q/2)^2 (q - 1)`; poly6:
    /// `-6 K (s^2 - r^2)(3 s^2 - 7 r^2)`.
    #[inline(always)]
    pub fn lap<const K: u8>(&self, r2: f64) -> f64 {
        match K {
            CUBIC => {
                let q = r2.sqrt() * self.inv_h;
                let c = self.norm_w * self.inv_h * self.inv_h;
                if q < 1.0 {
                    c * (-9.0 + 9.0 * q)
                } else if q < 2.0 {
                    let t = 2.0 - q;
                    c * (1.5 * t - 1.5 * t * t / q)
                } else {
                    0.0
                }
            }
            WENDLAND => {
                let q = r2.sqrt() * self.inv_h;
                let t = (1.0 - 0.5 * q).max(0.0);
                self.norm_w * self.inv_h * self.inv_h * 15.0 * t * t * (q - 1.0)
            }
            _ => {
                let d = (self.s2 - r2).max(0.0);
                -6.0 * self.norm_w * d * (3.0 * self.s2 - 7.0 * r2)
            }
        }
    }

    /// Laplacian of the paper's viscosity kernel, `45 / (pi s^6) (s - r)`.
    #[inline(always)]
    pub fn visc_lap(&self, r: f64) -> f64 {
        if r >= self.s {
            0.0
        } else {
            self.norm_lap * (self.s - r)
        }
    }

    /// Sum of `W` over an infinite cubic lattice of spacing `dx` around one
    /// of its points: the number density a lattice-filled interior has.
    /// Particle masses are `rho0 / lattice_sum`, so the initial lattice sits
    /// exactly at rest density.
    pub fn lattice_sum(&self, dx: f64) -> f64 {
        let n = (self.s / dx).ceil() as i64 + 1;
        let mut sum = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    let r2 = ((i * i + j * j + k * k) as f64) * dx * dx;
                    sum += self.w2(r2);
                }
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(k: &Kernel) -> f64 {
        // Midpoint rule in spherical shells.
        let n = 20000;
        let dr = k.s / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * PI * r * r * k.w(r) * dr
            })
            .sum()
    }

    #[test]
    fn kernels_are_normalised() {
        for kind in [KernelKind::Cubic, KernelKind::Wendland, KernelKind::Paper] {
            let k = Kernel::new(kind, 0.02);
            let m = integrate(&k);
            assert!((m - 1.0).abs() < 1e-6, "{kind:?}: integral {m}");
        }
    }

    #[test]
    fn gradient_matches_finite_difference() {
        for kind in [KernelKind::Cubic, KernelKind::Wendland] {
            let k = Kernel::new(kind, 0.02);
            for i in 1..40 {
                let r = k.s * i as f64 / 40.0;
                let e = 1e-7;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                let an = k.f(r) * r;
                assert!((fd - an).abs() < 1e-5 * k.w(0.0) / k.h, "{kind:?} r={r}: {fd} vs {an}");
            }
        }
        // The paper's spiky gradient is its own kernel's gradient, not poly6's.
        let k = Kernel::new(KernelKind::Paper, 0.02);
        let r = 0.01;
        let spiky = -45.0 / (PI * 0.02f64.powi(6)) * (0.02 - r) * (0.02 - r);
        assert!((k.f(r) * r - spiky).abs() < 1e-9 * spiky.abs());
        assert_eq!(k.f(0.0), 0.0);
    }

    #[test]
    fn laplacian_matches_finite_difference() {
        fn check<const K: u8>(k: &Kernel) {
            for i in 1..39 {
                let r = k.s * i as f64 / 40.0;
                let e = 1e-6 * k.s;
                let w = |r: f64| k.w2k::<K>(r * r);
                let fd = (w(r + e) - 2.0 * w(r) + w(r - e)) / (e * e) + 2.0 / r * (w(r + e) - w(r - e)) / (2.0 * e);
                let an = k.lap::<K>(r * r);
                let scale = k.w(0.0) / (k.h * k.h);
                assert!((fd - an).abs() < 1e-3 * scale, "{:?} r={r}: {fd} vs {an}", k.kind);
            }
        }
        check::<CUBIC>(&Kernel::new(KernelKind::Cubic, 0.02));
        check::<WENDLAND>(&Kernel::new(KernelKind::Wendland, 0.02));
        check::<PAPER>(&Kernel::new(KernelKind::Paper, 0.02));
    }

    #[test]
    fn lattice_sum_near_continuum() {
        let dx = 0.01;
        let k = Kernel::new(KernelKind::Cubic, 2.0 * dx);
        let s = k.lattice_sum(dx) * dx * dx * dx;
        assert!((s - 1.0).abs() < 0.05, "lattice sum {s}");
    }
}
