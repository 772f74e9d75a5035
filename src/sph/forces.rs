//! The force terms of weakly compressible SPH, each a sum over one
//! particle's neighbours (gather only: a particle writes its own outputs, so
//! the result does not depend on the thread count).
//!
//! Fluid-fluid (pairwise antisymmetric, so total momentum is conserved):
//! - `pressure_force`: `a_i = -sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij`
//!   (Monaghan 1992); the `paper` kernel family uses Liu et al.'s form
//!   `f_i = -sum_j m_j (p_i + p_j) / (2 rho_j) grad W_spiky`, `a = f / rho_i`.
//! - `artificial_viscosity`: Monaghan's `Pi_ij = -alpha c_ij mu_ij / rho_ij`,
//!   `mu_ij = h v_ij . r_ij / (r^2 + 0.01 h^2)` for approaching pairs.
//! - `laminar_viscosity`: Morris et al. (1997),
//!   `a_i = sum_j m_j (mu_i + mu_j) / (rho_i rho_j) (r_ij . grad W) / (r^2 + 0.01 h^2) v_ij`;
//!   the `paper` family uses Müller's `f = mu sum_j m_j (u_j - u_i) / rho_j lap W_visc`
//!   with the physical sign (PHYSICS.md §1).
//!
//! Fluid-boundary (Akinci et al. 2012): a boundary particle acts as fluid of
//! the neighbour's rest density with volume `V_b`, mirrored pressure
//! corrected by the hydrostatic head between the two points,
//! `p_b = max(0, p_i + rho_i g . (x_b - x_i))`, and a no-slip viscous term
//! against the wall's velocity.

use super::kernel::Kernel;
use crate::scene::KernelKind;
use nalgebra::Vector3;

/// What the force loop reads about one particle.
#[derive(Debug, Clone, Copy)]
pub struct Local {
    pub x: Vector3<f64>,
    pub v: Vector3<f64>,
    pub rho: f64,
    pub p: f64,
    pub c: f64,
    pub mass: f64,
    pub mu: f64,
    pub rho0: f64,
}

/// Switches and constants of the force sum.
#[derive(Debug, Clone, Copy)]
pub struct ForceParams {
    pub kernel: Kernel,
    pub alpha: f64,
    pub laminar: bool,
    pub gravity: Vector3<f64>,
}

/// Acceleration of particle `me` from one fluid neighbour `o` (`o != me`).
#[inline(always)]
pub fn fluid_pair(fp: &ForceParams, me: &Local, o: &Local) -> Vector3<f64> {
    let k = &fp.kernel;
    let r = me.x - o.x;
    let r2 = r.norm_squared();
    let rr = r2.sqrt();
    let f = k.f(rr);
    if f == 0.0 {
        return Vector3::zeros();
    }
    let grad = r * f;
    let h = k.h;
    let mut a = match k.kind {
        KernelKind::Paper => grad * (-o.mass * (me.p + o.p) / (2.0 * o.rho * me.rho)),
        _ => grad * (-o.mass * (me.p / (me.rho * me.rho) + o.p / (o.rho * o.rho))),
    };
    let vij = me.v - o.v;
    if fp.alpha > 0.0 {
        let vr = vij.dot(&r);
        if vr < 0.0 {
            let mu = h * vr / (r2 + 0.01 * h * h);
            let pi = -fp.alpha * 0.5 * (me.c + o.c) * mu / (0.5 * (me.rho + o.rho));
            a -= grad * (o.mass * pi);
        }
    }
    if fp.laminar {
        match k.kind {
            KernelKind::Paper => {
                let mu = 0.5 * (me.mu + o.mu);
                a -= vij * (mu * o.mass / (o.rho * me.rho) * k.visc_lap(rr));
            }
            _ => {
                let coef = o.mass * (me.mu + o.mu) / (me.rho * o.rho) * (r2 * f) / (r2 + 0.01 * h * h);
                a += vij * coef;
            }
        }
    }
    a
}

/// Acceleration of fluid particle `me` from a boundary particle at `xb`
/// moving with `vb`, of volume `vol`.
#[inline(always)]
pub fn boundary_pair(fp: &ForceParams, me: &Local, xb: &Vector3<f64>, vb: &Vector3<f64>, vol: f64) -> Vector3<f64> {
    let k = &fp.kernel;
    let r = me.x - xb;
    let r2 = r.norm_squared();
    let rr = r2.sqrt();
    let f = k.f(rr);
    if f == 0.0 {
        return Vector3::zeros();
    }
    let grad = r * f;
    let h = k.h;
    let mb = me.rho0 * vol; // the mass the boundary particle stands for
    let pb = (me.p + me.rho * fp.gravity.dot(&(xb - me.x))).max(0.0);
    let mut a = match k.kind {
        KernelKind::Paper => grad * (-mb * (me.p + pb) / (2.0 * me.rho * me.rho)),
        _ => grad * (-mb * (me.p + pb) / (me.rho * me.rho)),
    };
    let vib = me.v - vb;
    if fp.alpha > 0.0 {
        let vr = vib.dot(&r);
        if vr < 0.0 {
            let mu = h * vr / (r2 + 0.01 * h * h);
            let pi = -fp.alpha * me.c * mu / me.rho;
            a -= grad * (mb * pi);
        }
    }
    if fp.laminar {
        match k.kind {
            KernelKind::Paper => a -= vib * (me.mu * mb / (me.rho * me.rho) * k.visc_lap(rr)),
            _ => {
                let coef = mb * 2.0 * me.mu / (me.rho * me.rho) * (r2 * f) / (r2 + 0.01 * h * h);
                a += vib * coef;
            }
        }
    }
    a
}
