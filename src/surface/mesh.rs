//! Triangle meshes and the checks a studio relies on: closed, manifold,
//! consistently oriented, no degenerate triangles; enclosed volume and area.

use std::collections::HashMap;

/// An indexed triangle mesh with per-vertex attributes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub pos: Vec<[f64; 3]>,
    /// Unit vertex normals (area-weighted face normals).
    pub normal: Vec<[f32; 3]>,
    /// Liquid velocity at the vertex (m/s).
    pub velocity: Vec<[f32; 3]>,
    /// Per fluid (in scene order), the interpolated mass fraction.
    pub fractions: Vec<(String, Vec<f32>)>,
    pub tris: Vec<[u32; 3]>,
}

/// What [`check`] found; `is_closed_manifold` says whether all is well.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshReport {
    pub vertices: usize,
    pub triangles: usize,
    /// Edges used by one triangle only.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub nonmanifold_edges: usize,
    /// Edges whose two triangles run them the same way.
    pub misoriented_edges: usize,
    /// Vertices whose triangles form more than one fan (or none closed).
    pub nonmanifold_vertices: usize,
    /// Triangles with repeated vertices or an area below the tolerance.
    pub degenerate: usize,
    /// Vertices no triangle uses.
    pub unused_vertices: usize,
}

impl MeshReport {
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.nonmanifold_edges == 0
            && self.misoriented_edges == 0
            && self.nonmanifold_vertices == 0
            && self.degenerate == 0
            && self.unused_vertices == 0
    }
}

impl std::fmt::Display for MeshReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} vertices, {} triangles, {} boundary edges, {} non-manifold edges, {} misoriented edges, \
             {} non-manifold vertices, {} degenerate triangles, {} unused vertices",
            self.vertices,
            self.triangles,
            self.boundary_edges,
            self.nonmanifold_edges,
            self.misoriented_edges,
            self.nonmanifold_vertices,
            self.degenerate,
            self.unused_vertices
        )
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Twice the area vector of triangle `t`.
pub fn area2(pos: &[[f64; 3]], t: [u32; 3]) -> [f64; 3] {
    let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
    cross(sub(b, a), sub(c, a))
}

/// Topology and shape checks of `(pos, tris)`. A triangle is degenerate
/// when its area is below `min_area` (m^2).
pub fn check(pos: &[[f64; 3]], tris: &[[u32; 3]], min_area: f64) -> MeshReport {
    let mut r = MeshReport { vertices: pos.len(), triangles: tris.len(), ..Default::default() };
    // Directed edges (a, b) with a count; the undirected use is the sum.
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3);
    let mut used = vec![false; pos.len()];
    for t in tris {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || 0.5 * norm(area2(pos, *t)) < min_area {
            r.degenerate += 1;
        }
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            used[a as usize] = true;
            *directed.entry((a, b)).or_default() += 1;
        }
    }
    r.unused_vertices = used.iter().filter(|u| !**u).count();
    for (&(a, b), &n) in &directed {
        if a > b && directed.contains_key(&(b, a)) {
            continue; // counted from the (b, a) side
        }
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        let total = n + back;
        if total == 1 {
            r.boundary_edges += 1;
        } else if total > 2 {
            r.nonmanifold_edges += 1;
        } else if n != 1 || back != 1 {
            r.misoriented_edges += 1;
        }
    }
    // Each vertex's link (the edges opposite it) must be one cycle.
    let mut link: Vec<Vec<(u32, u32)>> = vec![Vec::new(); pos.len()];
    for t in tris {
        for e in 0..3 {
            link[t[e] as usize].push((t[(e + 1) % 3], t[(e + 2) % 3]));
        }
    }
    for l in link.iter().filter(|l| !l.is_empty()) {
        let next: HashMap<u32, u32> = l.iter().copied().collect();
        if next.len() != l.len() {
            r.nonmanifold_vertices += 1;
            continue;
        }
        let (start, mut cur, mut steps) = (l[0].0, l[0].1, 1);
        while cur != start && steps <= l.len() {
            match next.get(&cur) {
                Some(&n) => cur = n,
                None => break,
            }
            steps += 1;
        }
        if cur != start || steps != l.len() {
            r.nonmanifold_vertices += 1;
        }
    }
    r
}

/// Enclosed volume (divergence theorem; positive for outward orientation).
pub fn volume(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            let x = cross(b, c);
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2]
        })
        .sum::<f64>()
        / 6.0
}

/// Total area.
pub fn area(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    tris.iter().map(|t| 0.5 * norm(area2(pos, *t))).sum()
}

/// Area-weighted unit vertex normals (summed in triangle order).
pub fn vertex_normals(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut n = vec![[0.0f64; 3]; pos.len()];
    for t in tris {
        let a = area2(pos, *t);
        for &v in t {
            for k in 0..3 {
                n[v as usize][k] += a[k];
            }
        }
    }
    n.into_iter()
        .map(|v| {
            let l = norm(v);
            if l > 0.0 {
                [(v[0] / l) as f32, (v[1] / l) as f32, (v[2] / l) as f32]
            } else {
                [0.0, 0.0, 0.0]
            }
        })
        .collect()
}
