//! Closed triangle meshes of solids (a glass, a tank, an OBJ file's
//! object): the plain data type, its closedness check and transforms, and
//! the boxes and lathed profiles solids are built from.

/// A triangle mesh: positions (m) and triangles as indices into them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Edges used by other than exactly two triangles, or used twice in the
    /// same direction (an inconsistently wound or non-manifold mesh).
    pub fn open_edges(&self) -> usize {
        let mut edges: Vec<(u32, u32, bool)> = Vec::with_capacity(3 * self.triangles.len());
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.push((a.min(b), a.max(b), a < b));
            }
        }
        edges.sort_unstable();
        let mut bad = 0;
        let mut i = 0;
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
                j += 1;
            }
            if j - i != 2 || edges[i].2 == edges[i + 1].2 {
                bad += 1;
            }
            i = j;
        }
        bad
    }

    /// Scaled about the origin, then moved.
    pub fn transformed(mut self, scale: f64, translate: [f64; 3]) -> TriMesh {
        for v in &mut self.vertices {
            for a in 0..3 {
                v[a] = v[a] * scale + translate[a];
            }
        }
        self
    }

    /// Moved by `by`.
    pub fn translated(mut self, by: [f64; 3]) -> TriMesh {
        for p in &mut self.vertices {
            for a in 0..3 {
                p[a] += by[a];
            }
        }
        self
    }
}

/// The box `lo..hi`: its 8 corners exactly, two triangles a face,
/// counter-clockwise seen from outside (closed and outward-wound).
pub fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
    // Corner c has bit a set where its coordinate a is hi's.
    let vertices: Vec<[f64; 3]> =
        (0..8).map(|c| [0, 1, 2].map(|a| if (c >> a) & 1 == 1 { hi[a] } else { lo[a] })).collect();
    let quads: [[u32; 4]; 6] = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    TriMesh { vertices, triangles }
}

/// The closed surface swept by revolving a profile about the y axis: the
/// profile is a closed loop of `(r, y)` points (its ends on the axis, `r =
/// 0`, become single vertices), `segments` around. Used for glasses.
pub fn lathe(profile: &[[f64; 2]], segments: usize) -> TriMesh {
    let mut m = TriMesh::default();
    // Vertex indices of each profile point: one on the axis, else a ring.
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &[r, y] in profile {
        let start = m.vertices.len() as u32;
        if r == 0.0 {
            m.vertices.push([0.0, y, 0.0]);
            rings.push(vec![start; segments]);
        } else {
            for s in 0..segments {
                let a = 2.0 * std::f64::consts::PI * s as f64 / segments as f64;
                m.vertices.push([r * a.cos(), y, r * a.sin()]);
            }
            rings.push((0..segments as u32).map(|s| start + s).collect());
        }
    }
    for k in 0..profile.len() {
        let (a, b) = (&rings[k], &rings[(k + 1) % profile.len()]);
        for s in 0..segments {
            let t = (s + 1) % segments;
            let quad = [a[s], b[s], b[t], a[t]];
            if quad[0] != quad[3] {
                m.triangles.push([quad[0], quad[1], quad[3]]);
            }
            if quad[1] != quad[2] {
                m.triangles.push([quad[1], quad[2], quad[3]]);
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_is_closed_and_an_open_or_flipped_one_is_found() {
        let m = box_mesh([0.0; 3], [1.0; 3]);
        assert_eq!((m.vertices.len(), m.triangles.len(), m.open_edges()), (8, 12, 0));
        let mut open = m.clone();
        open.triangles.pop();
        assert!(open.open_edges() > 0);
        let mut flipped = m.clone();
        flipped.triangles[0].swap(1, 2);
        assert!(flipped.open_edges() > 0, "a flipped face is caught");
    }

    #[test]
    fn a_lathed_cup_is_closed_with_its_profile_radii() {
        let cup = [[0.0, -0.01], [0.05, -0.01], [0.05, 0.1], [0.04, 0.1], [0.04, 0.0], [0.0, 0.0]];
        let m = lathe(&cup, 48);
        assert_eq!(m.open_edges(), 0);
        // Two axis points, four rings of 48.
        assert_eq!(m.vertices.len(), 2 + 4 * 48);
        for v in &m.vertices {
            let r = (v[0] * v[0] + v[2] * v[2]).sqrt();
            assert!(cup.iter().any(|p| (p[0] - r).abs() < 1e-15 && p[1] == v[1]), "{v:?}");
        }
    }

    #[test]
    fn transforms_scale_then_move() {
        let m = box_mesh([0.0; 3], [1.0; 3]);
        let t = m.clone().transformed(2.0, [1.0, -1.0, 0.5]);
        assert_eq!(t.vertices[7], [3.0, 1.0, 2.5]);
        assert_eq!(m.clone().translated([1.0, -1.0, 0.5]), m.transformed(1.0, [1.0, -1.0, 0.5]));
    }
}
