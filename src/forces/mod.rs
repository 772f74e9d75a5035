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
//!   with the physical sign (docs/method.md#viscosity).
//!
//! Fluid-boundary: a boundary particle of volume `V_b` (Akinci et al. 2012)
//! acts as fluid of the neighbour's density in the density sum and of the
//! neighbour's rest density (mass `rho0_i V_b`) in the symmetric pressure force, with a pressure extrapolated from the fluid
//! around it (Adami et al. 2012, `boundary_pressure`), and a no-slip viscous
//! term against the wall's velocity.
//!
//! Measured (hydrostatic column, `froth validate hydrostatic`): mirroring
//! each fluid particle's own pressure onto the wall (`p_b = p_i`) makes the
//! wall force depend on the particle's own state with no potential behind
//! it, and a column at rest gains energy until it boils; Akinci's
//! conservative one-sided form (`p_i / rho_i^2` only) is stable but lets the
//! fluid sink into the wall with twice the hydrostatic pressure in the first
//! layer. The extrapolated pressure is stable and accurate.

pub mod boundary;
pub mod tension;

use crate::sph::domain::Domain;
use crate::sph::kernel::{Kernel, PAPER};
use nalgebra::Vector3;

/// What the force loop reads about one particle (packed, so a neighbour's
/// values are one cache-friendly read).
#[derive(Debug, Clone, Copy, Default)]
pub struct Local {
    pub x: Vector3<f64>,
    pub v: Vector3<f64>,
    pub rho: f64,
    pub p: f64,
    /// `p / rho^2` and `1 / rho`, precomputed once per particle.
    pub p_rho2: f64,
    pub inv_rho: f64,
    pub c: f64,
    pub mass: f64,
    pub mu: f64,
    pub rho0: f64,
    /// LLSPH diffusion coefficient (mixture) and polarity.
    pub d: f64,
    pub pol: i8,
}

/// Switches and constants of the force sum.
#[derive(Debug, Clone, Copy)]
pub struct ForceParams {
    pub kernel: Kernel,
    pub alpha: f64,
    pub laminar: bool,
    pub gravity: Vector3<f64>,
    pub domain: Domain,
}

/// Acceleration of particle `me` from one fluid neighbour `o` (`o != me`)
/// at `r = x_me - x_o` (the caller's, which the tension term shares), with
/// the kernel's `f = W'(|r|) / |r|` from the caller too (DFSPH's step has
/// it cached for the pairs within the support, see `Solver::particle_accel`).
/// Written for the hot loop: per-particle quotients come precomputed in
/// `Local`, and one division per pair serves both viscosity terms.
/// Also returns `F_ij = r^2 f / (r^2 + eta^2)` (`f = W'(r)/r`,
/// `eta^2 = 0.01 h^2`), the guarded gradient factor that Morris viscosity
/// and LLSPH diffusion share.
#[inline(always)]
pub fn fluid_pair<const K: u8>(
    fp: &ForceParams,
    me: &Local,
    o: &Local,
    r: &Vector3<f64>,
    f: f64,
) -> (Vector3<f64>, f64) {
    let (k, r) = (&fp.kernel, *r);
    let r2 = r.norm_squared();
    // No early exit for pairs in the Verlet skin (f = 0 there): branch-free
    // code is faster than a mispredicted test, and every term is then 0.
    let h = k.h;
    let vij = me.v - o.v;
    // Scalar factor of grad W = r f, accumulated over the terms.
    let mut g = if K == PAPER {
        -o.mass * (me.p + o.p) * 0.5 * o.inv_rho * me.inv_rho
    } else {
        -o.mass * (me.p_rho2 + o.p_rho2)
    };
    let inv_d = 1.0 / (r2 + 0.01 * h * h);
    if fp.alpha > 0.0 {
        // Pi = -alpha c_ij mu_ij / rho_ij (means of c and rho), for
        // approaching pairs only: min(v.r, 0) keeps it free of branches.
        let vr = vij.dot(&r).min(0.0);
        let pi = -fp.alpha * (me.c + o.c) * h * vr * inv_d / (me.rho + o.rho);
        g -= o.mass * pi;
    }
    let mut a = r * (g * f);
    let ftil = r2 * f * inv_d;
    if fp.laminar {
        if K == PAPER {
            let mu = 0.5 * (me.mu + o.mu);
            a -= vij * (mu * o.mass * o.inv_rho * me.inv_rho * k.visc_lap(r2.sqrt()));
        } else {
            let coef = o.mass * (me.mu + o.mu) * me.inv_rho * o.inv_rho * ftil;
            a += vij * coef;
        }
    }
    (a, ftil)
}

/// Acceleration of fluid particle `me` from a boundary particle at
/// `r = x_me - x_b` moving with `vb`, of volume `vol`, carrying the
/// pressure `pb` that `boundary_pressure` extrapolated to it; `f` as in
/// `fluid_pair`.
#[inline(always)]
pub fn boundary_pair<const K: u8>(
    fp: &ForceParams,
    me: &Local,
    r: &Vector3<f64>,
    f: f64,
    vb: &Vector3<f64>,
    vol: f64,
    pb: f64,
) -> Vector3<f64> {
    let (k, r) = (&fp.kernel, *r);
    let r2 = r.norm_squared();
    // Branch-free as in `fluid_pair`: f = 0 beyond the support.
    let h = k.h;
    let mb = me.rho0 * vol; // the mass the boundary particle stands for
    let mut g = if K == PAPER {
        -mb * (me.p + pb) * 0.5 * me.inv_rho * me.inv_rho
    } else {
        -mb * (me.p + pb) * me.inv_rho * me.inv_rho
    };
    let vib = me.v - vb;
    let inv_d = 1.0 / (r2 + 0.01 * h * h);
    if fp.alpha > 0.0 {
        let vr = vib.dot(&r).min(0.0);
        let pi = -fp.alpha * me.c * h * vr * inv_d * me.inv_rho;
        g -= mb * pi;
    }
    let mut a = r * (g * f);
    if fp.laminar {
        if K == PAPER {
            a -= vib * (me.mu * mb * me.inv_rho * me.inv_rho * k.visc_lap(r2.sqrt()));
        } else {
            let coef = mb * 2.0 * me.mu * me.inv_rho * me.inv_rho * (r2 * f) * inv_d;
            a += vib * coef;
        }
    }
    a
}
