//! Walls as boundary particles (Akinci et al. 2012) carrying the pressure
//! Adami et al. (2012) extrapolate from the fluid around them
//! (docs/method.md#walls).
//!
//! A boundary particle of volume `V_b` acts as fluid of the neighbour's
//! density in the density sum and of the neighbour's rest density (mass
//! `rho0_i V_b`) in the symmetric pressure force, with the pressure
//!
//! ```text
//! p_b = (sum_f p_f W_bf + g . sum_f rho_f (x_b - x_f) W_bf) / sum_f W_bf
//! ```
//!
//! over the fluid particles `f` in reach, clamped at zero; a wall
//! accelerating at `a_b` pushes like gravity `g - a_b`.

use super::Local;
use crate::sph::domain::Domain;
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;

/// Adami et al. (2012) boundary pressure from the fluid neighbours `f` of
/// a boundary particle at `xb`:
/// `p_b = (sum_f p_f W_bf + g . sum_f rho_f (x_b - x_f) W_bf) / sum_f W_bf`,
/// clamped at zero (0 with no fluid in reach).
#[inline]
pub fn boundary_pressure(
    kernel: &Kernel,
    dom: &Domain,
    gravity: &Vector3<f64>,
    xb: &Vector3<f64>,
    fluid: impl Iterator<Item = (Vector3<f64>, f64, f64)>,
) -> f64 {
    let (mut pw, mut hw, mut w) = (0.0, 0.0, 0.0);
    for (xf, pf, rhof) in fluid {
        let d = dom.delta(xb, &xf);
        let wf = kernel.w2(d.norm_squared());
        pw += pf * wf;
        hw += rhof * gravity.dot(&d) * wf;
        w += wf;
    }
    if w > 0.0 {
        ((pw + hw) / w).max(0.0)
    } else {
        0.0
    }
}

/// The mass a wall particle of volume `vol` stands for beside particle
/// `me`: fluid at `me`'s rest density.
#[inline(always)]
pub fn mass(me: &Local, vol: f64) -> f64 {
    me.rho0 * vol
}
