//! The checks a studio relies on for a triangle mesh: closed, manifold,
//! consistently oriented, no degenerate triangles; area and vertex normals.
//! The mesh type itself is [`crate::geometry::Mesh`], its enclosed volume
//! [`crate::geometry::mesh::volume`].

pub use crate::geometry::Mesh;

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
/// when its area is below `min_area` (m^2). Sorted edge lists instead of
/// hash maps: about 30 bytes a triangle at the peak.
pub fn check(pos: &[[f64; 3]], tris: &[[u32; 3]], min_area: f64) -> MeshReport {
    let mut r = MeshReport { vertices: pos.len(), triangles: tris.len(), ..Default::default() };
    let mut used = vec![false; pos.len()];
    // Undirected edges (low, high, forward?), sorted: each must appear twice,
    // once each way.
    let mut edges: Vec<(u32, u32, bool)> = Vec::with_capacity(tris.len() * 3);
    for t in tris {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || 0.5 * norm(area2(pos, *t)) < min_area {
            r.degenerate += 1;
        }
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            used[a as usize] = true;
            edges.push((a.min(b), a.max(b), a < b));
        }
    }
    r.unused_vertices = used.iter().filter(|u| !**u).count();
    edges.sort_unstable();
    for g in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        match g.len() {
            1 => r.boundary_edges += 1,
            2 if g[0].2 == g[1].2 => r.misoriented_edges += 1,
            2 => {}
            _ => r.nonmanifold_edges += 1,
        }
    }
    drop(edges);
    // Each vertex's link (the edges opposite it) must be one cycle.
    let mut link: Vec<(u32, u32, u32)> = Vec::with_capacity(tris.len() * 3);
    for t in tris {
        for e in 0..3 {
            link.push((t[e], t[(e + 1) % 3], t[(e + 2) % 3]));
        }
    }
    link.sort_unstable();
    for g in link.chunk_by(|x, y| x.0 == y.0) {
        let next = |from: u32| g.iter().filter(move |l| l.1 == from).map(|l| l.2);
        if g.iter().any(|l| next(l.1).count() != 1) {
            r.nonmanifold_vertices += 1;
            continue;
        }
        let (start, mut cur, mut steps) = (g[0].1, g[0].2, 1);
        while cur != start && steps <= g.len() {
            match next(cur).next() {
                Some(n) => cur = n,
                None => break,
            }
            steps += 1;
        }
        if cur != start || steps != g.len() {
            r.nonmanifold_vertices += 1;
        }
    }
    r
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::volume;

    fn tet(o: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let p = vec![o, [o[0] + 1.0, o[1], o[2]], [o[0], o[1] + 1.0, o[2]], [o[0], o[1], o[2] + 1.0]];
        (p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn a_closed_tetrahedron_passes_and_each_defect_is_caught() {
        let (p, t) = tet([0.0; 3]);
        let r = check(&p, &t, 1e-9);
        assert!(r.is_closed_manifold(), "{r}");
        assert!((volume(&p, &t) - 1.0 / 6.0).abs() < 1e-12);
        // Open: one face missing.
        let r = check(&p, &t[..3], 1e-9);
        assert_eq!(r.boundary_edges, 3);
        // One face flipped.
        let mut f = t.clone();
        f[3] = [1, 3, 2];
        assert_eq!(check(&p, &f, 1e-9).misoriented_edges, 3);
        // A face used twice: three triangles on its edges.
        let mut d = t.clone();
        d.push([1, 2, 3]);
        assert!(check(&p, &d, 1e-9).nonmanifold_edges > 0);
        // Two tetrahedra touching at one vertex: every edge fine, the vertex not.
        let (mut p2, mut t2) = tet([0.0; 3]);
        let (q, s) = tet([-1.0, -1.0, -1.0]);
        // Share vertex 0 of the first with vertex 1 of the second... by
        // moving the second so its corner (o + x) lands on the origin.
        let base = p2.len() as u32;
        p2.extend(q.iter().map(|v| [v[0], v[1] + 1.0, v[2] + 1.0]));
        let remap = |v: u32| if v == 1 { 0 } else { v + base };
        t2.extend(s.iter().map(|tri| tri.map(remap)));
        let r = check(&p2, &t2, 1e-9);
        assert_eq!((r.boundary_edges, r.nonmanifold_edges, r.misoriented_edges), (0, 0, 0), "{r}");
        assert_eq!(r.nonmanifold_vertices, 1, "{r}");
        assert_eq!(r.unused_vertices, 1); // the second tet's own copy of the shared corner
                                          // Degenerate: a zero-area triangle.
        let z = vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(check(&z, &[[0, 1, 2]], 1e-9).degenerate, 1);
    }
}
