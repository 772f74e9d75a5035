//! The resolved settings of a preview run: the camera, what the colours
//! show and over which range, the splat size, and their hash.
//!
//! The default camera is `froth scene`'s: `[render] camera`, `look_at` and
//! `angle`, with the missing ones framing the box of frame 1's liquid and
//! the solids at rest from the front (+z), a little above, for the
//! `[render]` picture's proportions; a preview narrower than the render
//! widens the view so all of the render's picture shows. An axis view is orthographic down the
//! axis onto the same box, with 15% to spare. The default colour range is
//! frame 1's range of the attribute; where that range is empty (a liquid
//! at rest has speed 0 everywhere), speed takes `[0, max(sqrt(2 |g| H),
//! fastest emitter)]`, pressure `[0, rho_max |g| H]` (`H` the box's height,
//! `rho_max` the densest fluid's), density the fluids' rest densities
//! +-1%, a fraction `[0, 1]`.

use super::super::cache::particles_path;
use super::super::StageError;
use crate::formats::particles::ParticleFrame;
use crate::geometry::trimesh::TriMesh;
use crate::preview::{Camera, Outline};
use crate::scene::{PreviewView, Scene};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Segments around the lathed solids when framing, as `froth scene` has.
const SEGMENTS: usize = 96;
/// Margin of an axis view around the framed box.
const AXIS_MARGIN: f64 = 1.15;

/// What the particles' colours show.
#[derive(Debug, Clone, PartialEq)]
pub enum Coloring {
    /// The fluid palette, mixed by the particle's mass fractions.
    Fluid,
    /// An attribute through the colour map over `range`.
    Attribute { attr: Attr, range: [f64; 2] },
}

/// A per-particle value the colours can show.
#[derive(Debug, Clone, PartialEq)]
pub enum Attr {
    Speed,
    Pressure,
    Density,
    /// The mass fraction of fluid `k` (named).
    Fraction(usize, String),
}

impl Attr {
    /// The colour bar's title.
    pub fn title(&self) -> String {
        match self {
            Attr::Speed => "speed (m/s)".into(),
            Attr::Pressure => "pressure (Pa)".into(),
            Attr::Density => "density (kg/m^3)".into(),
            Attr::Fraction(_, n) => format!("fraction of {n}"),
        }
    }

    /// The value of every particle of `pf`.
    pub fn values(&self, pf: &ParticleFrame) -> Vec<f32> {
        match self {
            Attr::Speed => pf.v.iter().map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()).collect(),
            Attr::Pressure => pf.pressure.clone(),
            Attr::Density => pf.density.clone(),
            Attr::Fraction(k, name) => match pf.extra.iter().find(|(c, _)| c.strip_prefix("c_") == Some(name)) {
                Some((_, col)) => col.clone(),
                None => pf.fluid.iter().map(|&f| if f as usize == *k { 1.0 } else { 0.0 }).collect(),
            },
        }
    }
}

/// Everything a preview frame is drawn with.
#[derive(Debug, Clone)]
pub struct Look {
    pub camera: Camera,
    pub coloring: Coloring,
    /// Splat radius, in particle spacings.
    pub splat: f64,
    /// The scene's fluids, in order (the palette's entries).
    pub fluids: Vec<String>,
    /// The solids' line drawings at rest, in the scene's order.
    pub outlines: Vec<Outline>,
    /// The settings hash stored in each picture.
    pub hash: String,
}

/// The attribute `color_by` names (the scene check has made sure it is one).
fn attribute(scene: &Scene) -> Option<Attr> {
    let c = scene.preview.color_by.as_str();
    match c {
        "speed" => Some(Attr::Speed),
        "pressure" => Some(Attr::Pressure),
        "density" => Some(Attr::Density),
        _ => {
            let name = c.strip_prefix("fraction:")?;
            let k = scene.fluids.iter().position(|f| f.name == name)?;
            Some(Attr::Fraction(k, name.to_string()))
        }
    }
}

/// Axis-aligned box of points.
fn bounds(points: impl Iterator<Item = [f64; 3]>) -> Option<([f64; 3], [f64; 3])> {
    points.fold(None, |b, p| {
        let (lo, hi) = b.unwrap_or((p, p));
        Some(([0, 1, 2].map(|a| lo[a].min(p[a])), [0, 1, 2].map(|a| hi[a].max(p[a]))))
    })
}

/// The framed box: frame 1's liquid and the solids at rest.
fn framing(solids: &[TriMesh], first: Option<&ParticleFrame>) -> ([f64; 3], [f64; 3]) {
    let liquid = first.into_iter().flat_map(|pf| pf.x.iter().map(|p| p.map(|c| c as f64)));
    let solids = solids.iter().flat_map(|m| m.vertices.iter().copied());
    bounds(liquid.chain(solids)).unwrap_or(([-0.5; 3], [0.5; 3]))
}

/// `froth scene`'s camera and target for the box `lo..hi`.
fn scene_camera(scene: &Scene, lo: [f64; 3], hi: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    crate::render::camera(&scene.render, lo, hi)
}

/// The horizontal field of view of the preview's camera: `[render]
/// angle`, widened where the preview is narrower than the render so all
/// of the render's picture shows, centred.
fn preview_angle(scene: &Scene) -> f64 {
    let (r, p) = (&scene.render, &scene.preview);
    let half = (0.5 * r.angle.to_radians()).tan();
    let tall = half * (r.height as f64 / r.width as f64) * (p.width as f64 / p.height as f64);
    2.0 * half.max(tall).atan().to_degrees()
}

/// The range of `values` (finite ones), if it is not empty.
fn range_of(values: &[f32]) -> Option<[f64; 2]> {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v as f64), b.max(v as f64)));
    let span = 1e-6 * lo.abs().max(hi.abs()).max(1e-12);
    (hi - lo > span).then_some([lo, hi])
}

/// The range where frame 1's is empty (see the module's doc).
fn fallback_range(scene: &Scene, attr: &Attr, height: f64) -> [f64; 2] {
    let g = scene.scene.gravity.iter().map(|c| c * c).sum::<f64>().sqrt();
    let densities = || scene.fluids.iter().map(|f| f.density);
    let [lo, hi] = match attr {
        Attr::Speed => {
            let emitted = scene.fluids.iter().flat_map(|f| &f.emitters).map(|e| e.speed).fold(0.0, f64::max);
            [0.0, (2.0 * g * height).sqrt().max(emitted)]
        }
        Attr::Pressure => [0.0, densities().fold(0.0, f64::max) * g * height],
        Attr::Density => [0.99 * densities().fold(f64::MAX, f64::min), 1.01 * densities().fold(0.0, f64::max)],
        Attr::Fraction(..) => [0.0, 1.0],
    };
    if hi > lo && hi.is_finite() && lo.is_finite() {
        [lo, hi]
    } else {
        [0.0, 1.0]
    }
}

/// Whether resolving the look needs frame 1's particles.
pub fn needs_first_frame(scene: &Scene) -> bool {
    let p = &scene.preview;
    let framed = p.view != PreviewView::Camera || scene.render.camera.is_none() || scene.render.look_at.is_none();
    framed || (p.range.is_none() && attribute(scene).is_some())
}

/// The look of a run, from the scene and (where [`needs_first_frame`])
/// frame 1's particles, hashed with the cache's `sim_hash`.
pub fn resolve(scene: &Scene, first: Option<&ParticleFrame>, sim_hash: &str) -> Look {
    let p = &scene.preview;
    let solids: Vec<TriMesh> =
        scene.solids.iter().map(|s| crate::render::solids::solid_mesh_in(scene, s, SEGMENTS)).collect();
    let (lo, hi) = framing(&solids, first);
    let camera = match p.view {
        PreviewView::Camera => {
            let (eye, target) = scene_camera(scene, lo, hi);
            Camera::look(eye, target, preview_angle(scene), p.width, p.height)
        }
        PreviewView::X => Camera::axis(0, lo, hi, AXIS_MARGIN, p.width, p.height),
        PreviewView::Y => Camera::axis(1, lo, hi, AXIS_MARGIN, p.width, p.height),
        PreviewView::Z => Camera::axis(2, lo, hi, AXIS_MARGIN, p.width, p.height),
    };
    let coloring = match attribute(scene) {
        None => Coloring::Fluid,
        Some(attr) => {
            let own = p.range.or_else(|| range_of(&attr.values(first?)));
            let range = own.unwrap_or_else(|| fallback_range(scene, &attr, hi[1] - lo[1]));
            Coloring::Attribute { attr, range }
        }
    };
    let fluids: Vec<String> = scene.fluids.iter().map(|f| f.name.clone()).collect();
    let key = format!("{:?}", (env!("CARGO_PKG_VERSION"), sim_hash, &camera, &coloring, p.splat, &fluids));
    let hash = Sha256::digest(key.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    let outlines = solids.iter().map(Outline::new).collect();
    Look { camera, coloring, splat: p.splat, fluids, outlines, hash }
}

/// The error for a missing frame 1 the look needs.
pub fn missing_first(out: &Path) -> StageError {
    StageError::Missing {
        file: particles_path(out, 1),
        what: "the preview frames its view and colour range by frame 1: run `froth simulate` for it first, \
               or set [render] camera and look_at and [preview] range"
            .into(),
    }
}
