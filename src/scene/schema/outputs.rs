//! The settings of the stages after the simulation: `[surface]` (the
//! meshes), `[volume]` (the OpenVDB grids) and `[render]` (the POV-Ray
//! scenes).

use serde::{Deserialize, Serialize};

use super::default_true;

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
    pub(super) fn is_default(&self) -> bool {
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
    pub(super) fn is_default(&self) -> bool {
        *self == VolumeSettings::default()
    }

    /// The voxel edge: `voxel_size`, else the surface's cube.
    pub fn voxel(&self, surface: &SurfaceSettings, spacing: f64) -> f64 {
        self.voxel_size.unwrap_or_else(|| surface.lengths(spacing).0)
    }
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
    pub(super) fn is_default(&self) -> bool {
        *self == RenderSettings::default()
    }
}
