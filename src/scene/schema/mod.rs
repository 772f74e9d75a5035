//! The scene schema: one TOML file, SI units, y up, drives every stage.
//!
//! Every struct denies unknown fields, so a typo is an error; `load.rs` turns
//! serde's message into one that names the file, the line and the nearest
//! valid key. Defaults live here, next to the fields they belong to, and the
//! docs/scene-reference.md documents each key.
//!
//! `mod.rs` holds the whole scene and its `[scene]` table; the sections are
//! grouped by what they drive: `solver` (`[solver]`), `fluids` (`[[fluid]]`
//! and its volumes, `[interface]`), `solids` (`[[solid]]`, motions),
//! `bubbles` (`[bubbles]`, `[instance]`), `outputs` (`[surface]`,
//! `[volume]`, `[render]`) and `preview` (`[preview]`).

mod bubbles;
mod fluids;
mod look;
mod outputs;
mod preview;
mod solids;
mod solver;

pub use bubbles::*;
pub use fluids::*;
pub use look::{preset as look_preset, Look, Resolved as ResolvedLook, LOOK_PRESETS};
pub use outputs::*;
pub use preview::*;
pub use solids::*;
pub use solver::*;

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
    /// Settings of `froth preview` (the quick-look flipbook).
    #[serde(default, skip_serializing_if = "PreviewSettings::is_default")]
    pub preview: PreviewSettings,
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

fn default_true() -> bool {
    true
}
