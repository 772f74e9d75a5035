//! Morris et al. (1997)'s laminar viscosity, with the `cubic` and
//! `wendland` kernels:
//!
//! ```text
//! a_i = sum_j m_j (mu_i + mu_j) / (rho_i rho_j) F_ij v_ij,
//! F_ij = (r_ij . grad W_ij) / (r^2 + 0.01 h^2)
//! ```
//!
//! (`F_ij` the guarded gradient factor the LLSPH diffusion shares,
//! `forces::fluid_pair`). Against a wall it is no-slip: the wall moves
//! with its velocity and stands for fluid of the particle's own viscosity
//! and density.
//!
//! (docs/method.md#viscosity)

use crate::forces::Local;
use nalgebra::Vector3;

/// The fluid pair's acceleration, for `ftil = F_ij`.
#[inline(always)]
pub fn fluid(me: &Local, o: &Local, vij: &Vector3<f64>, ftil: f64) -> Vector3<f64> {
    let coef = o.mass * (me.mu + o.mu) * me.inv_rho * o.inv_rho * ftil;
    vij * coef
}

/// The wall pair's, for the mass `mb` the wall particle stands for and
/// `r2 f inv_d = F_ib`.
#[inline(always)]
pub fn wall(me: &Local, mb: f64, vib: &Vector3<f64>, r2f: f64, inv_d: f64) -> Vector3<f64> {
    let coef = mb * 2.0 * me.mu * me.inv_rho * me.inv_rho * r2f * inv_d;
    vib * coef
}
