//! A solid's line drawing: its feature edges (where faces meet at more
//! than 30 degrees, and open edges) and, for each view, its silhouette
//! edges (between a face turned to the camera and one turned away), and
//! the drawing of such segments over a picture, fainter behind the splats.

use super::camera::{Camera, Projection};
use super::color::over;
use crate::geometry::trimesh::TriMesh;
use image::RgbImage;
use std::collections::BTreeMap;

/// A segment between two points, m.
pub type Segment = ([f64; 3], [f64; 3]);

/// An edge between two faces that meet smoothly, with the faces' centres
/// and outward normals.
type SmoothEdge = ([u32; 2], [[f64; 3]; 2], [[f64; 3]; 2]);

/// Faces meeting at a smaller angle than this (its cosine) make an edge.
const FEATURE_COS: f64 = 0.866;

/// The edges of a closed mesh a line drawing is made of.
#[derive(Debug, Clone, Default)]
pub struct Outline {
    vertices: Vec<[f64; 3]>,
    /// Always drawn.
    features: Vec<[u32; 2]>,
    /// Drawn where one of the two faces faces the camera and the other
    /// does not.
    smooth: Vec<SmoothEdge>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Unit outward normal and centre of triangle `t` of `m`.
fn face(m: &TriMesh, t: [u32; 3]) -> ([f64; 3], [f64; 3]) {
    let [a, b, c] = t.map(|i| m.vertices[i as usize]);
    let (u, v) = (sub(b, a), sub(c, a));
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let len = dot(n, n).sqrt().max(1e-300);
    (n.map(|x| x / len), [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0))
}

impl Outline {
    /// The outline of `m` (outward-wound triangles).
    pub fn new(m: &TriMesh) -> Outline {
        let mut edges: BTreeMap<[u32; 2], Vec<usize>> = BTreeMap::new();
        for (k, t) in m.triangles.iter().enumerate() {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                edges.entry([a.min(b), a.max(b)]).or_default().push(k);
            }
        }
        let mut o = Outline { vertices: m.vertices.clone(), ..Default::default() };
        for (e, tris) in edges {
            if tris.len() != 2 {
                o.features.push(e);
                continue;
            }
            let (f0, f1) = (face(m, m.triangles[tris[0]]), face(m, m.triangles[tris[1]]));
            if dot(f0.0, f1.0) < FEATURE_COS {
                o.features.push(e);
            } else {
                o.smooth.push((e, [f0.1, f1.1], [f0.0, f1.0]));
            }
        }
        o
    }

    /// The segments `camera` sees of the outline moved by `offset`.
    pub fn segments(&self, camera: &Camera, offset: [f64; 3]) -> Vec<Segment> {
        let at = |i: u32| {
            let p = self.vertices[i as usize];
            [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]
        };
        let facing = |centre: [f64; 3], n: [f64; 3]| match camera.projection {
            Projection::Perspective { .. } => {
                let c = [centre[0] + offset[0], centre[1] + offset[1], centre[2] + offset[2]];
                dot(n, sub(c, camera.eye)) < 0.0
            }
            Projection::Orthographic { .. } => dot(n, camera.forward) < 0.0,
        };
        let silhouettes = self.smooth.iter().filter(|(_, c, n)| facing(c[0], n[0]) != facing(c[1], n[1]));
        self.features.iter().chain(silhouettes.map(|(e, _, _)| e)).map(|e| (at(e[0]), at(e[1]))).collect()
    }
}

/// Draw `segments` in `color` over `img`, `alpha.0` opaque where nothing
/// in `depth` (per pixel, m, infinite where empty) is in front, `alpha.1`
/// behind it. A pixel several segments cross takes the most opaque.
pub fn draw_segments(
    camera: &Camera,
    img: &mut RgbImage,
    depth: &[f64],
    segments: &[Segment],
    (color, alpha): ([u8; 3], (f32, f32)),
) {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut cover = vec![0.0f32; w * h];
    for (a, b) in segments {
        let (Some(p), Some(q)) = (camera.project(*a), camera.project(*b)) else { continue };
        let steps = (p.x - q.x).abs().max((p.y - q.y).abs()).ceil().min(1e5) as usize + 1;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (p.x + t * (q.x - p.x), p.y + t * (q.y - p.y));
            if !(x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64) {
                continue;
            }
            let k = y as usize * w + x as usize;
            let z = p.depth + t * (q.depth - p.depth);
            let a = if z <= depth[k] { alpha.0 } else { alpha.1 };
            cover[k] = cover[k].max(a);
        }
    }
    for (k, &a) in cover.iter().enumerate() {
        if a > 0.0 {
            over(&mut img.get_pixel_mut((k % w) as u32, (k / w) as u32).0, color, a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::trimesh::box_mesh;

    #[test]
    fn a_box_is_its_twelve_edges() {
        let o = Outline::new(&box_mesh([0.0; 3], [1.0; 3]));
        assert_eq!(o.features.len(), 12);
        let c = Camera::look([0.5, 0.5, 4.0], [0.5; 3], 40.0, 64, 64);
        assert_eq!(o.segments(&c, [0.0; 3]).len(), 12);
        let mut img = RgbImage::new(64, 64);
        draw_segments(&c, &mut img, &vec![f64::INFINITY; 64 * 64], &o.segments(&c, [0.0; 3]), ([255; 3], (1.0, 0.3)));
        assert!(img.pixels().filter(|p| p.0 == [255; 3]).count() > 40);
    }
}
