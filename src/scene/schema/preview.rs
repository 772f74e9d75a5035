//! `[preview]`: the settings of `froth preview`, the quick-look flipbook
//! drawn from the particle cache without a renderer. None of them enter
//! the simulation's settings hash.

use serde::{Deserialize, Serialize};

use super::default_true;

/// What the particles' colours show: `[preview] color_by`.
pub const PREVIEW_COLORS: &[&str] = &["fluid", "speed", "pressure", "density", "fraction:NAME"];

/// Where `froth preview` looks from.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PreviewView {
    /// The scene's camera: `[render] camera`, `look_at` and `angle`, or the
    /// framing `froth scene` computes.
    #[default]
    Camera,
    /// Orthographic, looking down the axis from its positive side.
    X,
    Y,
    Z,
}

/// `[preview]`: picture size, colouring, view, splat size and movies.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PreviewSettings {
    /// Picture size in pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    #[serde(default = "default_height")]
    pub height: u32,
    /// `fluid`, `speed`, `pressure`, `density` or `fraction:<fluid name>`.
    #[serde(default = "default_color_by")]
    pub color_by: String,
    #[serde(default)]
    pub view: PreviewView,
    /// The colour bar's `[min, max]`; default frame 1's range of the
    /// attribute, fixed for the whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Splat radius in particle spacings.
    #[serde(default = "default_splat")]
    pub splat: f64,
    /// Also write `preview/preview.gif`.
    #[serde(default = "default_true")]
    pub gif: bool,
    /// Also write `preview/preview.mp4` where ffmpeg is on `PATH`.
    #[serde(default = "default_true")]
    pub mp4: bool,
}

fn default_width() -> u32 {
    640
}
fn default_height() -> u32 {
    360
}
fn default_color_by() -> String {
    "fluid".into()
}
fn default_splat() -> f64 {
    0.6
}

impl Default for PreviewSettings {
    fn default() -> Self {
        PreviewSettings {
            width: default_width(),
            height: default_height(),
            color_by: default_color_by(),
            view: PreviewView::Camera,
            range: None,
            splat: default_splat(),
            gif: true,
            mp4: true,
        }
    }
}

impl PreviewSettings {
    pub(super) fn is_default(&self) -> bool {
        *self == PreviewSettings::default()
    }
}
