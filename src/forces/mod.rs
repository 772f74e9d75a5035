//! The force terms, each a sum over one particle's neighbours (gather
//! only: a particle writes its own outputs, so the result does not depend
//! on the thread count), and each in a module named for its method:
//!
//! - [`pressure`]: the explicit scheme's pressure force (Monaghan 1992; Liu
//!   et al. 2011 for the `paper` kernels);
//! - [`viscosity`]: Monaghan's artificial viscosity, and the liquids' own
//!   (Morris et al. 1997; Müller et al. 2003 for the `paper` kernels);
//! - [`boundary`]: walls as particles (Akinci et al. 2012) at the pressure
//!   Adami et al. (2012) extrapolate;
//! - [`tension`]: surface and interface tension (Akinci et al. 2013's
//!   cohesion, or Müller et al. 2003's colour field);
//! - the diffusion of mass fractions and dissolved gas rides in the same
//!   loop (`crate::mixing`, LLSPH), and the bubbles' coupling to the liquid
//!   is `crate::bubbles`.
//!
//! Between fluid particles every term is pairwise antisymmetric, so total
//! momentum is conserved. [`fluid_pair`] and [`boundary_pair`] add up one
//! pair's terms for the solver's force pass (`solver::accel`); the
//! pressure and the artificial viscosity share the scalar factor of `grad
//! W = r F`, and one division per pair serves both viscosity terms
//! (docs/method.md#viscosity, docs/method.md#walls).

pub mod boundary;
pub mod pressure;
pub mod tension;
pub mod viscosity;

use crate::sph::domain::Domain;
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;
use viscosity::{monaghan, morris, muller, Laminar};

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
    /// Monaghan's `alpha` (`solver.artificial_viscosity`; 0: off).
    pub alpha: f64,
    pub laminar: Laminar,
    pub gravity: Vector3<f64>,
    pub domain: Domain,
}

/// Acceleration of particle `me` from one fluid neighbour `o` (`o != me`)
/// at `r = x_me - x_o` (the caller's, which the tension term shares), with
/// the kernel's `f = W'(|r|) / |r|` from the caller too (a scheme's pair
/// cache may hold it, `solver::accel`). Written for the hot loop:
/// per-particle quotients come precomputed in `Local`, and there is no early
/// exit for pairs in the Verlet skin (`f = 0` there, and every term is then
/// 0): branch-free code is faster than a mispredicted test. Also returns
/// `F_ij = r^2 f / (r^2 + eta^2)` (`eta^2 = 0.01 h^2`), the guarded gradient
/// factor that Morris viscosity and LLSPH diffusion share.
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
    let h = k.h;
    let vij = me.v - o.v;
    let mut g = pressure::fluid::<K>(me, o);
    let inv_d = 1.0 / (r2 + 0.01 * h * h);
    if fp.alpha > 0.0 {
        g -= monaghan::fluid(fp.alpha, h, me, o, &vij, &r, inv_d);
    }
    let mut a = r * (g * f);
    let ftil = r2 * f * inv_d;
    match fp.laminar {
        Laminar::None => {}
        Laminar::Morris => a += morris::fluid(me, o, &vij, ftil),
        Laminar::Muller => a -= muller::fluid(k, me, o, &vij, r2),
    }
    (a, ftil)
}

/// Acceleration of fluid particle `me` from a boundary particle at
/// `r = x_me - x_b` moving with `vb`, of volume `vol`, carrying the
/// pressure `pb` the scheme gives it (`boundary::boundary_pressure`); `f`
/// as in `fluid_pair`.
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
    let h = k.h;
    let mb = boundary::mass(me, vol);
    let mut g = pressure::wall::<K>(me, mb, pb);
    let vib = me.v - vb;
    let inv_d = 1.0 / (r2 + 0.01 * h * h);
    if fp.alpha > 0.0 {
        g -= monaghan::wall(fp.alpha, h, me, mb, &vib, &r, inv_d);
    }
    let mut a = r * (g * f);
    match fp.laminar {
        Laminar::None => {}
        Laminar::Morris => a += morris::wall(me, mb, &vib, r2 * f, inv_d),
        Laminar::Muller => a -= muller::wall(k, me, mb, &vib, r2),
    }
    a
}
