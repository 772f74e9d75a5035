//! `[solver]`: spacing, kernel, time step, bounds and periodic axes, the
//! tension model, and the pressure solver with DFSPH's settings.

use serde::{Deserialize, Serialize};

/// SPH kernel family.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum KernelKind {
    /// Monaghan's cubic B-spline for density and every gradient.
    Cubic,
    /// Wendland C2 for density and every gradient.
    Wendland,
    /// The LLSPH paper's choice (Müller et al. 2003): poly6 density, spiky
    /// pressure gradient, viscosity-kernel Laplacian for viscosity.
    Paper,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Particle spacing in m.
    #[serde(default = "default_spacing")]
    pub spacing: f64,
    #[serde(default = "default_kernel")]
    pub kernel: KernelKind,
    /// Kernel support radius as a multiple of `spacing`.
    #[serde(default = "default_support")]
    pub support: f64,
    /// Fixed time step in s; absent means adaptive from `cfl`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Courant number of the adaptive step, `dt = cfl h / (c + v_max)`.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Monaghan artificial viscosity alpha (0 switches it off).
    #[serde(default = "default_alpha")]
    pub artificial_viscosity: f64,
    /// Expected top speed in m/s, which sets the default speed of sound
    /// (10x); absent means `sqrt(2 g H)` over the fluid's initial height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_speed: Option<f64>,
    /// Optional domain bounds; particles that leave them are removed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Bounds>,
    /// Periodic axes (for analytic tests and tileable effects): particles
    /// leaving `[min, max)` on a periodic axis re-enter on the other side,
    /// and neighbours are found across it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic: Option<Periodic>,
    /// Upper bound on solver steps in one frame (a guard against a scene
    /// that would run for ever).
    #[serde(default = "default_max_steps")]
    pub max_steps_per_frame: u64,
    /// Curvature model of surface and interface tension.
    #[serde(default, skip_serializing_if = "TensionModel::is_default")]
    pub tension_model: TensionModel,
    /// Pressure solver: `wcsph` (equation of state) or `dfsph` (implicit,
    /// divergence-free SPH).
    #[serde(default, skip_serializing_if = "Method::is_default")]
    pub method: Method,
    /// DFSPH tolerances, iteration cap and warm start (used with
    /// `method = "dfsph"`). A table that only repeats the defaults is
    /// written as none, so it leaves the settings hash as it is.
    #[serde(default, skip_serializing_if = "Dfsph::is_default")]
    pub dfsph: Option<Dfsph>,
}

/// Pressure solver (`solver`, `pressure::dfsph`).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Weakly compressible: pressure from the Tait or linear EOS, an
    /// explicit step limited by the speed of sound.
    #[default]
    Wcsph,
    /// Divergence-free SPH (Bender & Koschier): pressure solved each step so
    /// the density stays at rest and the velocity divergence-free; the step
    /// is limited by the flow speed, not the speed of sound.
    Dfsph,
}

impl Method {
    fn is_default(&self) -> bool {
        *self == Method::Wcsph
    }
}

/// DFSPH's solver settings.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Dfsph {
    /// Mean compression left after the density solve, as a fraction of the
    /// rest density.
    #[serde(default = "default_density_error")]
    pub density_error: f64,
    /// Mean compression rate left after the divergence solve, times the step,
    /// as a fraction of the rest density.
    #[serde(default = "default_divergence_error")]
    pub divergence_error: f64,
    /// Iteration cap of each solve (a solve that reaches it is reported).
    #[serde(default = "default_max_iterations")]
    pub max_iterations: u32,
    /// Start each density solve from half the last step's pressure on the
    /// particles that are compressing, instead of from zero.
    #[serde(default = "default_warm_start", skip_serializing_if = "is_false")]
    pub warm_start: bool,
    /// Accelerate the density solve with Chebyshev's semi-iteration on a
    /// projected Jacobi iteration (pressure may also be taken off, never
    /// below zero) instead of the Jacobi iteration that only adds pressure;
    /// a warm-started solve runs two rounds of the plain iteration first.
    #[serde(default, skip_serializing_if = "is_false")]
    pub chebyshev: bool,
}

impl Dfsph {
    fn is_default(d: &Option<Dfsph>) -> bool {
        d.is_none_or(|d| d == Dfsph::default())
    }
}

impl Default for Dfsph {
    fn default() -> Self {
        Dfsph {
            density_error: default_density_error(),
            divergence_error: default_divergence_error(),
            max_iterations: default_max_iterations(),
            warm_start: default_warm_start(),
            chebyshev: false,
        }
    }
}

fn default_density_error() -> f64 {
    1e-3
}
fn default_divergence_error() -> f64 {
    1e-3
}
fn default_warm_start() -> bool {
    false
}
// Caches made before the key existed keep their settings hash.
fn is_false(b: &bool) -> bool {
    !*b
}
fn default_max_iterations() -> u32 {
    100
}

/// Curvature model of the colour-field tension force (`forces::tension`).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TensionModel {
    /// Pairwise cohesion calibrated to `sigma` (free surfaces, interfaces
    /// and triple lines in one model).
    #[default]
    Pairwise,
    /// Müller et al. 2003 as in Liu et al. 2011: `kappa = -lap c / |n|`.
    Paper,
}

impl TensionModel {
    fn is_default(&self) -> bool {
        *self == TensionModel::Pairwise
    }
}

fn default_spacing() -> f64 {
    0.01
}
fn default_kernel() -> KernelKind {
    KernelKind::Cubic
}
fn default_support() -> f64 {
    2.0
}
fn default_cfl() -> f64 {
    0.4
}
fn default_alpha() -> f64 {
    0.02
}
fn default_max_steps() -> u64 {
    1_000_000
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            spacing: default_spacing(),
            kernel: default_kernel(),
            support: default_support(),
            dt: None,
            cfl: default_cfl(),
            artificial_viscosity: default_alpha(),
            expected_speed: None,
            bounds: None,
            periodic: None,
            max_steps_per_frame: default_max_steps(),
            tension_model: TensionModel::Pairwise,
            method: Method::Wcsph,
            dfsph: None,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Periodic {
    pub min: [f64; 3],
    pub max: [f64; 3],
    /// Which of x, y, z wrap around.
    pub axes: [bool; 3],
}
