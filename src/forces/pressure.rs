//! The pressure force of the explicit scheme, the symmetric gradient of
//! Monaghan (1992), and Liu et al. (2011)'s form for the `paper` kernels
//! (docs/method.md#wcsph).
//!
//! ```text
//! a_i = -sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij
//! paper:  f_i = -sum_j m_j (p_i + p_j) / (2 rho_j) grad W_spiky,   a_i = f_i / rho_i
//! ```
//!
//! Against a wall particle of volume `V_b` with extrapolated pressure `p_b`
//! (`boundary`), the pair is fluid of the particle's own rest density, mass
//! `m_b = rho0_i V_b`, and density: `p_i / rho_i^2 + p_b / rho_i^2`.
//!
//! Both return the scalar factor `g` of `grad W = r F`: the pair's
//! acceleration is `r (g F)`, so the force pass adds the artificial
//! viscosity's factor to the same `g` before the one multiplication.

use super::Local;
use crate::sph::kernel::PAPER;

/// The fluid pair's factor (`o != me`).
#[inline(always)]
pub fn fluid<const K: u8>(me: &Local, o: &Local) -> f64 {
    if K == PAPER {
        -o.mass * (me.p + o.p) * 0.5 * o.inv_rho * me.inv_rho
    } else {
        -o.mass * (me.p_rho2 + o.p_rho2)
    }
}

/// The wall pair's factor, for the mass `mb` the wall particle stands for
/// and its pressure `pb`.
#[inline(always)]
pub fn wall<const K: u8>(me: &Local, mb: f64, pb: f64) -> f64 {
    if K == PAPER {
        -mb * (me.p + pb) * 0.5 * me.inv_rho * me.inv_rho
    } else {
        -mb * (me.p + pb) * me.inv_rho * me.inv_rho
    }
}
