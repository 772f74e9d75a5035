//! Bubble motion (Cleary et al. 2007, §3.2, eqs. 3-6, 9-10), one-way coupled.
//!
//! `m_eff dv/dt = F_b + F_d + F_c`, with
//! - buoyancy `F_b = g V (rho_g - rho_l)` (upward: `g` points down);
//! - drag against the interpolated liquid velocity `u`, `w = v - u`,
//!   `Re = 2 rho_l |w| r / mu`: Stokes `F_d = -6 pi mu r w` for `Re < 1`,
//!   else `F_d = -0.5 C_d rho_l pi r^2 |w| w` with `C_d = 0.2` (the liquid's
//!   density: with the gas density the paper prints, terminal speeds come
//!   out in metres per second; docs/method.md#bubble-motion);
//! - `m_eff = rho_g V + C_a rho_l V`: the gas's own mass and the added mass
//!   of the liquid it pushes aside (`C_a = 1/2` for a sphere). Without the
//!   added mass a 25 um bubble's drag relaxation time is 1e-7 s, a thousand
//!   times below the liquid's step.
//!
//! Integration: the drag is linear in `w` with the coefficient `beta`
//! (`6 pi mu r`, or `0.5 C_d rho_l pi r^2 |w|` frozen over the step), so over
//! a step with constant `u` and other forces `F` the velocity relaxes
//! exactly, `v(t + dt) = v_inf + (v - v_inf) exp(-beta dt / m_eff)` with
//! `v_inf = u + F / beta`: unconditionally stable, and a bubble's terminal
//! speed is the fixed point of the drag law itself.

use nalgebra::Vector3;

/// Drag coefficient of the quadratic law (Cleary Table 1 text).
pub const CD: f64 = 0.2;
/// Added-mass coefficient of a sphere.
pub const ADDED_MASS: f64 = 0.5;

/// The liquid a bubble moves in, at the bubble.
#[derive(Debug, Clone, Copy)]
pub struct LiquidAt {
    pub velocity: Vector3<f64>,
    pub density: f64,
    pub viscosity: f64,
}

/// Volume of a sphere.
pub fn volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r * r * r
}

/// Effective mass (gas plus added liquid mass).
pub fn effective_mass(r: f64, gas_density: f64, liquid_density: f64) -> f64 {
    volume(r) * (gas_density + ADDED_MASS * liquid_density)
}

/// Buoyancy `g V (rho_g - rho_l)`.
pub fn buoyancy(r: f64, gravity: Vector3<f64>, gas_density: f64, liquid_density: f64) -> Vector3<f64> {
    gravity * (volume(r) * (gas_density - liquid_density))
}

/// Reynolds number of a bubble of radius `r` slipping at `w`.
pub fn reynolds(r: f64, w: f64, l: &LiquidAt) -> f64 {
    2.0 * l.density * w * r / l.viscosity
}

/// Linear drag coefficient `beta` (force = `-beta w`) at slip speed `w`.
pub fn drag_beta(r: f64, w: f64, l: &LiquidAt) -> f64 {
    if reynolds(r, w, l) < 1.0 {
        6.0 * std::f64::consts::PI * l.viscosity * r
    } else {
        0.5 * CD * l.density * std::f64::consts::PI * r * r * w
    }
}

/// New velocity after `dt` under drag, with the other forces `f` (N)
/// constant over the step.
pub fn relax(v: Vector3<f64>, r: f64, m_eff: f64, f: Vector3<f64>, l: &LiquidAt, dt: f64) -> Vector3<f64> {
    relax_path(v, r, m_eff, f, l, dt).0
}

/// `relax`'s new velocity, and the mean velocity over the step (the
/// exact displacement over `dt`): `v_inf + (v - v_inf) (1 - e^-x) / x`
/// with `x = beta dt / m_eff`, so a bubble released at rest covers the
/// distance of its acceleration at any step, not that of its new speed.
pub fn relax_path(
    v: Vector3<f64>,
    r: f64,
    m_eff: f64,
    f: Vector3<f64>,
    l: &LiquidAt,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = (v - l.velocity).norm();
    let beta = drag_beta(r, w, l);
    if beta <= 0.0 {
        let a = f * (dt / m_eff);
        return (v + a, v + a * 0.5);
    }
    let v_inf = l.velocity + f / beta;
    let x = beta * dt / m_eff;
    // (1 - e^-x) / x, by its series where x is small.
    let mean = if x < 1e-4 { 1.0 - 0.5 * x + x * x / 6.0 } else { -(-x).exp_m1() / x };
    (v_inf + (v - v_inf) * (-x).exp(), v_inf + (v - v_inf) * mean)
}

/// Terminal rise speed in still liquid under the Stokes law,
/// `2/9 (rho_l - rho_g) g r^2 / mu`.
pub fn stokes_speed(r: f64, g: f64, gas_density: f64, l: &LiquidAt) -> f64 {
    2.0 / 9.0 * (l.density - gas_density) * g * r * r / l.viscosity
}

/// Terminal rise speed under the quadratic law, `sqrt(8 g r (rho_l -
/// rho_g) / (3 C_d rho_l))` (`sqrt(8 g r / (3 C_d))` for a light gas).
pub fn quadratic_speed(r: f64, g: f64, gas_density: f64, l: &LiquidAt) -> f64 {
    (8.0 * g * r * (l.density - gas_density) / (3.0 * CD * l.density)).sqrt()
}
