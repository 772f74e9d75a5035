//! The `pairwise` tension model: Akinci et al. 2013's cohesion spline
//! between every pair of particles, its strength calibrated so a flat
//! lattice surface holds the scene's tension (docs/method.md#surface-tension).
//!
//! ```text
//! a_i = -(V^2 / m_i) sum_j k_ij C(|r_ij|) r_ij / |r_ij|,   k_ij = sigma_ij / (V^2 S)
//! ```
//!
//! with `S` the work per area to pull two lattice half-spaces of
//! unit-strength pairs apart (`half_space`).

use super::Local;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Akinci et al. 2013's cohesion spline with support `s`: attractive for
/// `r > s / 2` (and most of the inner half), repulsive near 0.
#[inline(always)]
pub fn cohesion(r: f64, s: f64) -> f64 {
    Spline::new(s).at(r)
}

/// The cohesion spline's constants for one support, worked out once (per
/// pair they were a division and two powers).
#[derive(Debug, Clone, Copy)]
pub struct Spline {
    s: f64,
    c: f64,
    inner: f64,
}

impl Spline {
    pub fn new(s: f64) -> Spline {
        Spline { s, c: 32.0 / (PI * s.powi(9)), inner: s.powi(6) / 64.0 }
    }

    #[inline(always)]
    pub fn at(&self, r: f64) -> f64 {
        let s = self.s;
        if r >= s {
            return 0.0;
        }
        let t = (s - r) * r;
        let t3 = t * t * t;
        if 2.0 * r > s {
            self.c * t3
        } else {
            self.c * (2.0 * t3 - self.inner)
        }
    }
}

/// The pairwise model's terms for one step, summed by the force loop:
/// particle `i` gets `(scale / m_i) (F + sigma_i / 2 W)` with
/// `F = -sum_j sigma_ij C(r) r / |r|` over its fluid neighbours and
/// `W = -sum_b (V_b / V) C(r) r / |r|` over its walls (when `sigma_i > 0`).
#[derive(Debug, Clone, Copy)]
pub struct PairSum<'a> {
    pub(super) sig: &'a [f64],
    pub(super) interface: f64,
    pub(super) spline: Spline,
    pub(super) volume: f64,
    pub(super) scale: f64,
}

impl PairSum<'_> {
    /// Particle `i`'s mixture tension.
    #[inline(always)]
    pub fn sigma(&self, i: usize) -> f64 {
        self.sig[i]
    }

    /// The term of fluid neighbour `j` (`r = x_i - x_j`), 0 outside the
    /// support and at coincident points.
    #[inline(always)]
    pub fn fluid(&self, me: &Local, si: f64, o: &Local, j: usize, r: &Vector3<f64>) -> Vector3<f64> {
        let (s, rr) = (self.spline.s, r.norm());
        if rr >= s || rr < 1e-9 * s {
            return Vector3::zeros();
        }
        let sij = if o.pol == me.pol { 0.5 * (si + self.sig[j]) } else { 0.5 * (si + self.sig[j] - self.interface) };
        -r * (sij * self.spline.at(rr) / rr)
    }

    /// The term of a wall particle of volume `vol` at `r = x_i - x_b`.
    #[inline(always)]
    pub fn wall(&self, r: &Vector3<f64>, vol: f64) -> Vector3<f64> {
        let (s, rr) = (self.spline.s, r.norm());
        if rr >= s || rr < 1e-9 * s {
            return Vector3::zeros();
        }
        -r * (vol / self.volume * self.spline.at(rr) / rr)
    }

    /// The acceleration from the fluid and wall sums of particle `i`.
    #[inline(always)]
    pub fn finish(&self, fluid: Vector3<f64>, wall: Vector3<f64>, si: f64, mass: f64) -> Vector3<f64> {
        let mut sum = fluid;
        if si > 0.0 {
            sum += wall * (0.5 * si);
        }
        sum * (self.scale / mass)
    }
}

/// For unit pair strength and unit volumes on the cubic lattice of spacing
/// `dx` split by a plane between two rows: the work per area to separate
/// the halves, `sum_pairs int_r^s C`, and their pull per area,
/// `sum_pairs C(r) |r_z| / r`.
pub(super) fn half_space(s: f64, dx: f64) -> (f64, f64) {
    // int_r^s C by Simpson's rule (C is a polynomial on each half).
    let integral = |r: f64| -> f64 {
        let n = 400;
        let hgt = (s - r) / n as f64;
        let mut sum = cohesion(r, s) + cohesion(s, s);
        for k in 1..n {
            let w = if k % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * cohesion(r + k as f64 * hgt, s);
        }
        sum * hgt / 3.0
    };
    let m = (s / dx).ceil() as i64 + 1;
    let (mut work, mut pull) = (0.0, 0.0);
    for k in 0..=m {
        // Particle above the plane at height (k + 1/2) dx; partners below.
        for a in -m..=m {
            for b in -m..=m {
                for l in 0..=m {
                    let dz = (k + l + 1) as f64 * dx;
                    let r = ((a * a + b * b) as f64 * dx * dx + dz * dz).sqrt();
                    if r < s {
                        work += integral(r);
                        pull += cohesion(r, s) * dz / r;
                    }
                }
            }
        }
    }
    (work / (dx * dx), pull / (dx * dx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cohesion_spline_shape() {
        let s = 0.02;
        // Repulsive at contact, attractive beyond, zero at the support.
        assert!(cohesion(0.001 * s, s) < 0.0);
        assert!(cohesion(0.5 * s, s) > 0.0);
        assert!(cohesion(0.75 * s, s) > 0.0);
        assert_eq!(cohesion(s, s), 0.0);
        // The two branches meet at r = s / 2.
        let e = 1e-9 * s;
        let (lo, hi) = (cohesion(0.5 * s - e, s), cohesion(0.5 * s + e, s));
        assert!((hi - lo).abs() < 1e-6 * hi, "{lo} vs {hi}");
    }

    #[test]
    fn half_space_work_matches_continuum() {
        // The lattice sum of the separation work tends to the continuum
        // integral pi / 4 int_0^s r^4 C(r) dr (per unit volume squared) as
        // the lattice refines.
        let s = 1.0;
        let n = 20000;
        let dr = s / n as f64;
        let cont: f64 =
            (0..n).map(|k| (k as f64 + 0.5) * dr).map(|r| r.powi(4) * cohesion(r, s) * dr).sum::<f64>() * PI / 4.0;
        let (w, _) = half_space(s, s / 12.0);
        let dx: f64 = s / 12.0;
        let w = w * dx.powi(6);
        assert!((w / cont - 1.0).abs() < 0.02, "lattice {w} vs continuum {cont}");
    }
}
