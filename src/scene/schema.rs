//! The scene schema: one TOML file, SI units, y up, drives every stage.
//!
//! Every struct denies unknown fields, so a typo is an error; `load.rs` turns
//! serde's message into one that names the file, the line and the nearest
//! valid key. Defaults live here, next to the fields they belong to, and the
//! docs/scene-reference.md documents each key.

use serde::{Deserialize, Serialize};

/// A whole scene as resolved from the file, its variant and `--set` overrides.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub scene: SceneSection,
    #[serde(default)]
    pub solver: Solver,
    #[serde(default, rename = "fluid")]
    pub fluids: Vec<Fluid>,
    #[serde(default, rename = "solid")]
    pub solids: Vec<Solid>,
    /// The interface between the polar and the non-polar group.
    #[serde(default, skip_serializing_if = "Interface::is_default")]
    pub interface: Interface,
    /// Dissolved gas, nucleation, bubbles and foam; absent: none of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubbles: Option<BubbleSettings>,
    /// Settings of `froth instance`.
    #[serde(default, skip_serializing_if = "InstanceSettings::is_default")]
    pub instance: InstanceSettings,
    /// Settings of `froth surface`.
    #[serde(default, skip_serializing_if = "SurfaceSettings::is_default")]
    pub surface: SurfaceSettings,
    /// Settings of `froth volume`.
    #[serde(default, skip_serializing_if = "VolumeSettings::is_default")]
    pub volume: VolumeSettings,
    /// Settings of `froth scene` (POV-Ray).
    #[serde(default, skip_serializing_if = "RenderSettings::is_default")]
    pub render: RenderSettings,
    /// Named override tables, applied by `--variant NAME`; kept raw here and
    /// emptied once applied.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub variant: toml::Table,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneSection {
    /// Scene name; the default output folder is `out/<name>`.
    pub name: String,
    /// Frames per second; frame `f` is time `(f - 1) / fps`.
    #[serde(default = "default_fps")]
    pub fps: f64,
    /// Last frame (frame 1 is the initial state).
    pub frames: u32,
    /// Gravity in m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
}

fn default_fps() -> f64 {
    25.0
}
fn default_gravity() -> [f64; 3] {
    [0.0, -9.81, 0.0]
}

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

/// Pressure solver (`sph::solver`, `sph::dfsph`).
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

/// Curvature model of the colour-field tension force (`sph::tension`).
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
    fn is_default(&self) -> bool {
        *self == Interface::default()
    }
}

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
    super::shared::DEFAULT_FOAM_LIQUID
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
    fn is_default(&self) -> bool {
        *self == InstanceSettings::default()
    }
}

/// What `froth surface` makes a closed mesh of.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SurfaceGroups {
    /// One mesh per polarity group, `polar` and `nonpolar`.
    #[default]
    Polarity,
    /// One mesh per fluid, named by the fluid (miscible fluids split where
    /// their mass fractions are equal).
    Fluid,
}

/// `[render]`: the POV-Ray scenes of `froth scene`. Positions are froth's
/// (right-handed, y up, m); the templates turn them into POV-Ray's frame.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RenderSettings {
    /// Image size in pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    #[serde(default = "default_height")]
    pub height: u32,
    /// Antialiasing threshold (POV-Ray `+A`); 0: off.
    #[serde(default = "default_antialias")]
    pub antialias: f64,
    /// Camera position and target, m; default: framing the liquid of
    /// frame 1 and the solids from the front, a little above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub look_at: Option<[f64; 3]>,
    /// Horizontal field of view, degrees.
    #[serde(default = "default_angle")]
    pub angle: f64,
    /// Layers rendered apart, of `liquid`, `bubbles`, `glass`; default:
    /// those the scene has.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<String>>,
    /// Material per surface mesh (`polar`, `nonpolar`, a fluid's name),
    /// per solid (by name), and `bubbles_wet`, `bubbles_dry`: one of the
    /// templates' materials (`water`, `ink`, `oil`, `ale`, `stout`,
    /// `glass`, `bubble_wet`, `bubble_dry`, `matte`).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub materials: std::collections::BTreeMap<String, String>,
    /// A floor plane under everything (in the glass layer).
    #[serde(default)]
    pub floor: bool,
}

fn default_width() -> u32 {
    640
}
fn default_height() -> u32 {
    360
}
fn default_antialias() -> f64 {
    0.3
}
fn default_angle() -> f64 {
    40.0
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: default_width(),
            height: default_height(),
            antialias: default_antialias(),
            camera: None,
            look_at: None,
            angle: default_angle(),
            layers: None,
            materials: Default::default(),
            floor: false,
        }
    }
}

impl RenderSettings {
    fn is_default(&self) -> bool {
        *self == RenderSettings::default()
    }
}

/// `[volume]`: the OpenVDB grids of `froth volume`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VolumeSettings {
    /// Voxel edge in m; default the surface's cube (`solver.spacing`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxel_size: Option<f64>,
    /// Half width of the level sets' narrow band, in voxels.
    #[serde(default = "default_band")]
    pub band: f64,
    /// Store values as 16-bit halves (half the size, 3 significant digits).
    #[serde(default)]
    pub half: bool,
    /// zlib-compress the values.
    #[serde(default = "default_true")]
    pub zip: bool,
    /// Write `density_<fluid>` fog volumes.
    #[serde(default = "default_true")]
    pub density: bool,
    /// Write `surface_<group>` level sets.
    #[serde(default = "default_true")]
    pub surface: bool,
    /// Write the `velocity` vec3s grid.
    #[serde(default)]
    pub velocity: bool,
    /// Densities (and presences, for the velocity) at or below this are
    /// empty, inactive voxels.
    #[serde(default = "default_cutoff")]
    pub cutoff: f64,
}

fn default_band() -> f64 {
    3.0
}
fn default_cutoff() -> f64 {
    1e-4
}

impl Default for VolumeSettings {
    fn default() -> Self {
        VolumeSettings {
            voxel_size: None,
            band: default_band(),
            half: false,
            zip: true,
            density: true,
            surface: true,
            velocity: false,
            cutoff: default_cutoff(),
        }
    }
}

impl VolumeSettings {
    fn is_default(&self) -> bool {
        *self == VolumeSettings::default()
    }

    /// The voxel edge: `voxel_size`, else the surface's cube.
    pub fn voxel(&self, surface: &SurfaceSettings, spacing: f64) -> f64 {
        self.voxel_size.unwrap_or_else(|| surface.lengths(spacing).0)
    }
}

/// `[surface]`: marching over the particles' colour fields.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSettings {
    /// Grid cube edge in m; default `solver.spacing`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cube: Option<f64>,
    /// Support radius of the field's kernel in m; default twice
    /// `solver.spacing`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Iso value of the liquid presence (1 inside, 1/2 half a spacing past a
    /// flat layer of particles).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// Passes of moving-least-squares vertex smoothing (0: off).
    #[serde(default = "default_smoothing")]
    pub smoothing: u32,
    /// Radius of the smoothing's fit in m; default three `solver.spacing`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothing_radius: Option<f64>,
    #[serde(default)]
    pub groups: SurfaceGroups,
    /// Also write the interface between liquids as its own mesh.
    #[serde(default = "default_true")]
    pub interface: bool,
    /// The surface reaches the solids where liquid touches them (into them
    /// by less than a cube, never short of them): no gap of air between
    /// liquid and glass in a render.
    #[serde(default)]
    pub walls: bool,
}

fn default_threshold() -> f64 {
    0.5
}
fn default_smoothing() -> u32 {
    3
}
fn default_true() -> bool {
    true
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        SurfaceSettings {
            cube: None,
            radius: None,
            threshold: default_threshold(),
            smoothing: default_smoothing(),
            smoothing_radius: None,
            groups: SurfaceGroups::Polarity,
            interface: true,
            walls: false,
        }
    }
}

impl SurfaceSettings {
    fn is_default(&self) -> bool {
        *self == SurfaceSettings::default()
    }
    /// Cube edge, kernel radius and smoothing radius in m, defaults
    /// resolved for `spacing`.
    pub fn lengths(&self, spacing: f64) -> (f64, f64, f64) {
        (
            self.cube.unwrap_or(spacing),
            self.radius.unwrap_or(2.0 * spacing),
            self.smoothing_radius.unwrap_or(3.0 * spacing),
        )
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

/// Solid shape kinds. Each is sampled with boundary particles through its
/// signed distance (see `sph::boundary`), so a new shape adds a variant and
/// a distance function, nothing else.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// `min`, `max`.
    Box,
    /// A solid upright cylinder: `center` of its base, `radius`, `height`.
    Cylinder,
    /// An open glass: a cylinder shell with a floor; `center` is the middle
    /// of the inside floor, `radius` and `height` the inside, `thickness`
    /// the wall and floor (default one support radius).
    Glass,
    /// A closed triangle mesh from an OBJ `file` (relative to the scene
    /// file), scaled by `scale` about its origin, then moved by `translate`.
    Mesh,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub name: String,
    #[serde(default = "default_shape")]
    pub shape: ShapeKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// OBJ file of a `mesh` solid, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Scale of a `mesh` solid's coordinates (default 1: the file is in m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Offset of a `mesh` solid after scaling, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<[f64; 3]>,
    /// The mesh, read when the scene is loaded (not a key).
    #[serde(skip)]
    pub mesh: Option<std::sync::Arc<crate::geometry::TriMesh>>,
    /// SHA-256 of the mesh file, so the simulation's hash follows its
    /// content (not a key).
    #[serde(skip_deserializing, skip_serializing_if = "Option::is_none")]
    pub mesh_sha256: Option<String>,
    /// Rigid translation of the solid over time; absent: it stays put.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// Bubbles nucleate on this solid (with `[bubbles]`).
    #[serde(default = "default_true", skip_serializing_if = "is_true")]
    pub nucleation: bool,
}

fn is_true(b: &bool) -> bool {
    *b
}

/// A solid's translation from where the scene places it, m.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Keyframes `[t, dx, dy, dz]` (s, m), linear between them, held before
    /// the first and after the last.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 4]>,
    /// `amplitude * sin(2 pi t / period + phase)` (m, s, rad), added to the path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<Sine>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sine {
    pub amplitude: [f64; 3],
    pub period: f64,
    #[serde(default)]
    pub phase: f64,
}

impl Motion {
    /// Offset, velocity and acceleration at time `t`.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let (mut x, mut v, mut a) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let p = &self.path;
        if let (Some(first), Some(last)) = (p.first(), p.last()) {
            if t < first[0] || p.len() == 1 {
                x = [first[1], first[2], first[3]];
            } else if t >= last[0] {
                x = [last[1], last[2], last[3]];
            } else {
                let k = p.windows(2).position(|w| t >= w[0][0] && t < w[1][0]).unwrap_or(0);
                let (p0, p1) = (p[k], p[k + 1]);
                let span = p1[0] - p0[0];
                let u = if span > 0.0 { (t - p0[0]) / span } else { 0.0 };
                for c in 0..3 {
                    x[c] = p0[c + 1] + u * (p1[c + 1] - p0[c + 1]);
                    v[c] = if span > 0.0 { (p1[c + 1] - p0[c + 1]) / span } else { 0.0 };
                }
            }
        }
        if let Some(s) = &self.sine {
            let w = 2.0 * std::f64::consts::PI / s.period;
            let ph = w * t + s.phase;
            for c in 0..3 {
                x[c] += s.amplitude[c] * ph.sin();
                v[c] += s.amplitude[c] * w * ph.cos();
                a[c] -= s.amplitude[c] * w * w * ph.sin();
            }
        }
        (x, v, a)
    }
}

fn default_shape() -> ShapeKind {
    ShapeKind::Box
}
