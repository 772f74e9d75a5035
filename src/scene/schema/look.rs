//! `[fluid.look]`: how a fluid renders (docs/rendering.md#looks). A look
//! starts from a preset and any key overrides it; the scene stage writes
//! each fluid's look as POV-Ray identifiers, and the surface stage blends
//! the looks of a mixture by its mass fractions.

use serde::{Deserialize, Serialize};

/// A fluid's look as the scene gives it: every key optional.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Look {
    /// The look the other keys start from (`LOOK_PRESETS`); default: the
    /// fluid's name when it names one, `oil` for a non-polar fluid, else
    /// `water`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// Surface colour, RGB in 0-1 (POV-Ray's pigment).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
    /// The part of the light reaching the surface that passes into the
    /// liquid, tinted by `color` (POV-Ray's `filter`), 0-1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<f64>,
    /// The colour white light has after `distance` metres in the liquid
    /// (Beer-Lambert absorption; POV-Ray's `fade_color`), RGB in 0-1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub absorption: Option<[f64; 3]>,
    /// m, see `absorption`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance: Option<f64>,
    /// Index of refraction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ior: Option<f64>,
    /// A dye: seen inside the liquid that carries it, as participating
    /// media of its mass fraction (the volume stage's `df3` grid), not on
    /// the surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub media: Option<bool>,
}

/// A look with every value resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    pub color: [f64; 3],
    pub filter: f64,
    pub absorption: [f64; 3],
    pub distance: f64,
    pub ior: f64,
    pub media: bool,
}

/// The presets' names, in the order of [`preset`].
pub const LOOK_PRESETS: &[&str] = &["water", "ink", "oil", "ale", "stout", "milk", "syrup"];

/// A preset by name. The beers and the ink take their colour from
/// absorption over depth, as real ones do: a thin film of ale is pale, a
/// glass of it amber; stout is near-black at a few millimetres.
pub fn preset(name: &str) -> Option<Resolved> {
    let r =
        |color, filter, absorption, distance, ior, media| Resolved { color, filter, absorption, distance, ior, media };
    Some(match name {
        "water" => r([1.0, 1.0, 1.0], 0.97, [0.8, 0.92, 1.0], 0.2, 1.33, false),
        "ink" => r([0.55, 0.65, 1.0], 0.9, [0.02, 0.06, 0.45], 0.01, 1.34, true),
        "oil" => r([1.0, 0.95, 0.7], 0.92, [0.9, 0.7, 0.2], 0.03, 1.47, false),
        "ale" => r([1.0, 0.97, 0.9], 0.96, [0.92, 0.5, 0.08], 0.025, 1.34, false),
        "stout" => r([0.95, 0.9, 0.85], 0.85, [0.12, 0.05, 0.02], 0.004, 1.34, false),
        "milk" => r([0.95, 0.95, 0.92], 0.0, [1.0, 1.0, 1.0], 1.0, 1.35, false),
        "syrup" => r([1.0, 0.9, 0.6], 0.9, [0.7, 0.35, 0.05], 0.02, 1.45, false),
        _ => return None,
    })
}

impl Look {
    pub fn is_default(&self) -> bool {
        *self == Look::default()
    }

    /// The preset this look starts from, for a fluid named `fluid` of
    /// polarity `polarity`.
    pub fn preset_name(&self, fluid: &str, polarity: i8) -> String {
        match &self.preset {
            Some(p) => p.clone(),
            None if preset(fluid).is_some() => fluid.to_string(),
            None if polarity < 0 => "oil".into(),
            None => "water".into(),
        }
    }

    /// The look with every key resolved (`None` for an unknown preset, which
    /// the scene's checks reject first).
    pub fn resolve(&self, fluid: &str, polarity: i8) -> Option<Resolved> {
        let mut l = preset(&self.preset_name(fluid, polarity))?;
        if let Some(c) = self.color {
            l.color = c;
        }
        if let Some(f) = self.filter {
            l.filter = f;
        }
        if let Some(a) = self.absorption {
            l.absorption = a;
        }
        if let Some(d) = self.distance {
            l.distance = d;
        }
        if let Some(i) = self.ior {
            l.ior = i;
        }
        if let Some(m) = self.media {
            l.media = m;
        }
        Some(l)
    }
}
