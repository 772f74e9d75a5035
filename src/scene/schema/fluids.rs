//! `[[fluid]]`: each fluid's properties and the volumes and emitters it
//! starts in; `[interface]`, the tension between the polarity groups.

use super::look::{Look, Resolved as ResolvedLook};
use serde::{Deserialize, Serialize};

/// Properties of the polar / non-polar interface.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Interface {
    /// Interface tension between the two polarity groups, N/m (oil-water
    /// is about 0.03); 0 switches it off.
    #[serde(default)]
    pub tension: f64,
}

impl Interface {
    pub(super) fn is_default(&self) -> bool {
        *self == Interface::default()
    }
}

/// Equation of state.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum EosKind {
    /// `p = B ((rho / rho0)^gamma - 1)`, `B = rho0 c^2 / gamma`.
    Tait,
    /// The LLSPH paper's `p = k (rho - rho0)`.
    Linear,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    pub name: String,
    /// Rest density in kg/m^3.
    pub density: f64,
    /// Dynamic viscosity in Pa s.
    #[serde(default = "default_viscosity")]
    pub viscosity: f64,
    /// `1` polar, `-1` non-polar. Fluids of one polarity are miscible and
    /// mix by diffusion; fluids of opposite polarity never mix.
    #[serde(default = "default_polarity")]
    pub polarity: i8,
    /// Self-diffusion coefficient `D` of the LLSPH model, kg m^-1 s^-1
    /// (`rho dC/dt = D lap C`: the diffusivity is `D / rho`, m^2/s).
    /// 0 switches mixing off for this fluid.
    #[serde(default)]
    pub diffusion: f64,
    /// Surface tension against air, N/m (water 0.0728); 0 switches it off.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub surface_tension: f64,
    /// Dissolved gas at the start, as the volume of free gas it would make
    /// per volume of liquid (Cleary Table 1, beer: 0.15); needs `[bubbles]`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub gas_fraction: f64,
    #[serde(default = "default_eos")]
    pub eos: EosKind,
    /// Tait speed of sound in m/s; absent means 10x the expected top speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_of_sound: Option<f64>,
    /// Tait exponent.
    #[serde(default = "default_gamma")]
    pub gamma: u32,
    /// Linear EOS stiffness `k` (m^2/s^2, `p = k (rho - rho0)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Initial velocity of every volume of this fluid, m/s.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub velocity: [f64; 3],
    #[serde(default, rename = "box", skip_serializing_if = "Vec::is_empty")]
    pub boxes: Vec<BoxVolume>,
    #[serde(default, rename = "sphere", skip_serializing_if = "Vec::is_empty")]
    pub spheres: Vec<SphereVolume>,
    #[serde(default, rename = "cylinder", skip_serializing_if = "Vec::is_empty")]
    pub cylinders: Vec<CylinderVolume>,
    #[serde(default, rename = "emitter", skip_serializing_if = "Vec::is_empty")]
    pub emitters: Vec<Emitter>,
    /// How the fluid renders (`[fluid.look]`); not part of the simulation.
    #[serde(default, skip_serializing_if = "Look::is_default")]
    pub look: Look,
}

impl Fluid {
    /// The fluid's look with every value resolved.
    pub fn resolved_look(&self) -> ResolvedLook {
        self.look.resolve(&self.name, self.polarity).unwrap_or_else(|| super::look::preset("water").expect("water"))
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_zero3(v: &[f64; 3]) -> bool {
    v.iter().all(|&c| c == 0.0)
}
fn default_viscosity() -> f64 {
    1e-3
}
fn default_polarity() -> i8 {
    1
}
fn default_eos() -> EosKind {
    EosKind::Tait
}
fn default_gamma() -> u32 {
    7
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxVolume {
    pub min: [f64; 3],
    pub max: [f64; 3],
    /// Velocity of this volume, overriding the fluid's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Start at hydrostatic equilibrium: compress the lattice along gravity
    /// so each particle's density is the EOS density of the weight above it
    /// (a column at rest, held by a gate or a tank). Off for a volume that
    /// starts in free fall.
    #[serde(default = "yes")]
    pub hydrostatic: bool,
}

fn yes() -> bool {
    true
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphereVolume {
    pub center: [f64; 3],
    pub radius: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
}

/// A nozzle: a disk of `radius` at `position` facing `direction` that
/// emits a lattice-spaced column of fluid at `speed` from `start` to `stop`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Emitter {
    pub position: [f64; 3],
    pub direction: [f64; 3],
    pub radius: f64,
    pub speed: f64,
    #[serde(default)]
    pub start: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<f64>,
}

/// An upright (y) cylinder of fluid: `center` of its base, `radius`, `height`
/// (water standing in a glass).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CylinderVolume {
    pub center: [f64; 3],
    pub radius: f64,
    pub height: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Start at hydrostatic equilibrium, as for boxes.
    #[serde(default = "yes")]
    pub hydrostatic: bool,
}
