//! `[bubbles]`: dissolved gas, nucleation, growth, contacts and foam; and
//! `[instance]`, the bubbles as spheres for renderers.

use serde::{Deserialize, Serialize};

use super::default_true;

/// How fast a wet bubble takes gas: the m^3 of liquid per second it clears
/// of its dissolved gas, which times the gas fraction `c` around it is its
/// uptake in m^3 of gas per second.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum GrowthLaw {
    /// As a gas-free SPH particle drinking from a full neighbourhood by
    /// eq. 8's sink, `2 D I dx^3 / rho` (`I` the integral of its guarded
    /// factor), about `6 D dx / rho`: the same for every bubble, and
    /// proportional to the spacing.
    #[default]
    Particle,
    /// Mass transfer to a sphere through its boundary layer, `pi d Sh
    /// D_m` with `D_m` the gas's molecular diffusivity and the Sherwood
    /// number of Ranz and Marshall (1952), `Sh = 2 + 0.6 Re^1/2 Sc^1/3`
    /// from the bubble's slip: a still bubble grows as `r dr/dt = D_m c`
    /// (Epstein and Plesset 1950), at any spacing.
    Sphere,
}

impl GrowthLaw {
    fn is_default(&self) -> bool {
        *self == GrowthLaw::Particle
    }
}

/// `[bubbles]` (Cleary et al. 2007; Table 1's beer values are the defaults).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BubbleSettings {
    /// Gas diffusion coefficient `D` of eq. 8, kg m^-1 s^-1 like the
    /// mixing's: the diffusivity is `D / rho` (beer 0.05; range 1e-4 to 100).
    #[serde(default = "default_gas_diffusion")]
    pub gas_diffusion: f64,
    /// Nucleation sites per m^3 of the wall region, the layer
    /// `nucleation_depth` deep along every solid (Table 1: 5 per cm^3 = 5e6
    /// per m^3); 0: none.
    #[serde(default = "default_nucleation_density")]
    pub nucleation_density: f64,
    /// Depth of the wall region the nucleation density counts, m; absent:
    /// one particle spacing. Sites drawn deeper are moved along the wall's
    /// normal into the layer one spacing deep, so they always sit on the
    /// wall; a set depth gives a site count per wall area that does not
    /// change with the resolution (a mesh solid's distance grid is built to
    /// reach it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nucleation_depth: Option<f64>,
    /// Radius range of a released bubble, m (Table 1: 0.4-0.5 mm).
    #[serde(default = "default_nucleation_radius")]
    pub nucleation_radius: [f64; 2],
    /// Bubbles take dissolved gas from the liquid around them.
    #[serde(default = "default_true")]
    pub growth: bool,
    /// How fast a wet bubble takes gas (see [`GrowthLaw`]).
    #[serde(default, skip_serializing_if = "GrowthLaw::is_default")]
    pub growth_law: GrowthLaw,
    /// Molecular diffusivity of the gas in the liquid, m^2/s, of the
    /// `sphere` growth law (CO2: 1.9e-9 in water at 25 C, about 1.4e-9 in
    /// beer).
    #[serde(default = "default_gas_diffusivity", skip_serializing_if = "is_default_gas_diffusivity")]
    pub gas_diffusivity: f64,
    /// Restitution of a contact, 0 to 1 (Table 1: 0.25; typical 0.2-0.4).
    #[serde(default = "default_restitution")]
    pub collision_coefficient: f64,
    /// Contact spring stiffness, N/m (Table 1: 0.01).
    #[serde(default = "default_bubble_k")]
    pub collision_stiffness: f64,
    /// Cohesion spring stiffness between dry bubbles, N/m (Table 1: 0.01).
    #[serde(default = "default_bubble_k")]
    pub cohesion_stiffness: f64,
    /// Cohesive tension at which a dry bond breaks, N.
    #[serde(default = "default_breakage")]
    pub breakage: f64,
    /// Coalescence probability per second of a touching pair (Table 1: 0).
    #[serde(default)]
    pub coalescence: f64,
    /// Splitting probability per second of a bubble (Table 1: 0).
    #[serde(default)]
    pub splitting: f64,
    /// Bursting half-life of dry foam, s (Table 1: 0, off).
    #[serde(default)]
    pub burst_half_life: f64,
    /// Density of the gas, kg/m^3 (CO2 at 1 atm: 1.8).
    #[serde(default = "default_gas_density")]
    pub gas_density: f64,
    /// Liquid volume fraction of the foam, 0 to 0.9: the films' liquid
    /// gives a bubble out of the liquid its mass and weight.
    #[serde(default = "default_foam_liquid")]
    pub foam_liquid_fraction: f64,
    /// Longest bubble step, s; absent: the bubbles step with every liquid
    /// step. Set, they step once over several liquid steps, each bubble
    /// step as long as fits in `max_step` (and a frame's last one ending
    /// at the frame), against the liquid as it is then. The drag is exact
    /// and stiff contacts implicit at any step, so this trades the
    /// bubbles' time resolution for their cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    /// Relative residual the implicit contacts' solve stops at; absent:
    /// `bubbles::implicit::TOLERANCE` (1e-8). The velocities it leaves
    /// err by about this fraction of the step's velocity changes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_tolerance: Option<f64>,
    /// Seed of the random draws (sites, radii, foam rules).
    #[serde(default = "default_seed")]
    pub seed: u64,
}

impl Default for BubbleSettings {
    /// Every key at its default: what an empty `[bubbles]` table reads as.
    fn default() -> Self {
        toml::from_str("").expect("every [bubbles] key has a default")
    }
}

fn default_gas_diffusion() -> f64 {
    0.05
}
fn default_gas_diffusivity() -> f64 {
    1.4e-9
}
// Caches made before the key existed keep their settings hash.
fn is_default_gas_diffusivity(d: &f64) -> bool {
    *d == default_gas_diffusivity()
}
fn default_nucleation_density() -> f64 {
    5e6
}
fn default_nucleation_radius() -> [f64; 2] {
    [0.4e-3, 0.5e-3]
}
fn default_restitution() -> f64 {
    0.25
}
fn default_bubble_k() -> f64 {
    0.01
}
fn default_breakage() -> f64 {
    1e-6
}
fn default_gas_density() -> f64 {
    1.8
}
fn default_foam_liquid() -> f64 {
    crate::scene::shared::DEFAULT_FOAM_LIQUID
}
fn default_seed() -> u64 {
    1
}

/// `[instance]`: bubbles as spheres for renderers.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InstanceSettings {
    /// Also write `instance/bubbles.<f>.obj`: icospheres, for renderers
    /// without instancing.
    #[serde(default)]
    pub obj: bool,
    /// Subdivisions of the icosahedron (0: 20 triangles, each level x4).
    #[serde(default = "default_subdivision")]
    pub subdivision: u32,
}

fn default_subdivision() -> u32 {
    1
}

impl Default for InstanceSettings {
    fn default() -> Self {
        InstanceSettings { obj: false, subdivision: default_subdivision() }
    }
}

impl InstanceSettings {
    pub(super) fn is_default(&self) -> bool {
        *self == InstanceSettings::default()
    }
}
