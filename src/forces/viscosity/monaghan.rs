//! Monaghan (1992)'s artificial viscosity, for approaching pairs only:
//!
//! ```text
//! Pi_ij = -alpha c_ij mu_ij / rho_ij,   mu_ij = h v_ij . r_ij / (r^2 + 0.01 h^2)
//! ```
//!
//! with `c_ij` and `rho_ij` the pair's means; its acceleration is
//! `-m_j Pi_ij grad W_ij`, so it returns `m_j Pi_ij` for the force pass to
//! take off the pressure's factor. `min(v . r, 0)` keeps it free of
//! branches. It acts as a kinematic viscosity `nu = alpha h c / 10` (in
//! 3-D), which the viscous step limit counts.
//!
//! (docs/method.md#viscosity)

use crate::forces::Local;
use nalgebra::Vector3;

/// The fluid pair's `m_j Pi_ij` (`inv_d = 1 / (r^2 + 0.01 h^2)`).
#[inline(always)]
pub fn fluid(alpha: f64, h: f64, me: &Local, o: &Local, vij: &Vector3<f64>, r: &Vector3<f64>, inv_d: f64) -> f64 {
    let vr = vij.dot(r).min(0.0);
    let pi = -alpha * (me.c + o.c) * h * vr * inv_d / (me.rho + o.rho);
    o.mass * pi
}

/// The wall pair's, with the particle's own sound speed and density, for
/// the mass `mb` the wall particle stands for.
#[inline(always)]
pub fn wall(alpha: f64, h: f64, me: &Local, mb: f64, vib: &Vector3<f64>, r: &Vector3<f64>, inv_d: f64) -> f64 {
    let vr = vib.dot(r).min(0.0);
    let pi = -alpha * me.c * h * vr * inv_d * me.inv_rho;
    mb * pi
}
