//! `[[solid]]`: each solid's shape and its keys, and its motion.

use serde::{Deserialize, Serialize};

use super::default_true;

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
