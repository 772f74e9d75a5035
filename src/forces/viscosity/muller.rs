//! Müller et al. (2003)'s viscosity, with the `paper` kernels, with the
//! physical sign (the printed one damps the wrong way):
//!
//! ```text
//! f_i = mu sum_j m_j (u_j - u_i) / rho_j lap W_visc(r_ij),   a_i = f_i / rho_i
//! ```
//!
//! with `mu` the pair's mean; against a wall, the particle's own.
//!
//! (docs/method.md#viscosity)

use crate::forces::Local;
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;

/// The fluid pair's acceleration, to subtract (`vij = u_i - u_j`).
#[inline(always)]
pub fn fluid(k: &Kernel, me: &Local, o: &Local, vij: &Vector3<f64>, r2: f64) -> Vector3<f64> {
    let mu = 0.5 * (me.mu + o.mu);
    vij * (mu * o.mass * o.inv_rho * me.inv_rho * k.visc_lap(r2.sqrt()))
}

/// The wall pair's, to subtract, for the mass `mb` the wall particle
/// stands for.
#[inline(always)]
pub fn wall(k: &Kernel, me: &Local, mb: f64, vib: &Vector3<f64>, r2: f64) -> Vector3<f64> {
    vib * (me.mu * mb * me.inv_rho * me.inv_rho * k.visc_lap(r2.sqrt()))
}
