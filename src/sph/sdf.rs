//! Signed distance to a closed triangle mesh, sampled once on a grid and
//! read back trilinearly (negative inside).
//!
//! Written by hand: no maintained crate builds a signed distance grid from
//! a mesh without pulling in a geometry kernel. The method is the usual one
//! (as in Bridson's SDFGen): exact point-triangle distances at every node
//! within a band of each triangle, magnitudes beyond the band clamped to
//! the band (the solver only asks near walls: boundary particles within a
//! support of the surface, bubbles within their radius), and the sign from
//! the parity of the mesh's crossings along each grid row in x. Rows are
//! offset by a tiny irrational fraction of a cell so that they never pass
//! exactly through an edge or a vertex of a mesh built on round numbers.
//!
//! The grid has half the particle spacing. Interpolation is exact on flat
//! faces, errs by about `h^2 / (8 R)` on a wall of curvature radius `R`
//! (2 um for a 3.5 cm glass at 1.4 mm spacing), and by up to a quarter of
//! a cell where two faces are equally near (the crease of the distance
//! along a concave corner: `min(x, y)` read at a cell's centre; 0.28 cells
//! measured along a glass's floor), half a cell
//! on a ridge inside the solid, where only the sign is ever asked.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::geometry::{point_triangle_distance, TriMesh};

/// A signed distance grid.
#[derive(Clone)]
pub struct MeshSdf {
    origin: Vector3<f64>,
    h: f64,
    n: [usize; 3],
    d: Vec<f64>,
    band: f64,
    /// The mesh's bounding box.
    pub lo: Vector3<f64>,
    pub hi: Vector3<f64>,
}

impl std::fmt::Debug for MeshSdf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MeshSdf {{ {:?} nodes of {} m over {:?}..{:?} }}", self.n, self.h, self.lo, self.hi)
    }
}

impl MeshSdf {
    /// Sample `mesh` on nodes of spacing `h`, exactly within `band` of it.
    pub fn build(mesh: &TriMesh, h: f64, band: f64) -> MeshSdf {
        let vs: Vec<Vector3<f64>> = mesh.vertices.iter().map(|v| Vector3::from(*v)).collect();
        let (mut lo, mut hi) = (vs[0], vs[0]);
        for v in &vs {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let pad = band + 2.0 * h;
        let origin = lo - Vector3::repeat(pad);
        let n = [0, 1, 2].map(|a| ((hi[a] - lo[a] + 2.0 * pad) / h).ceil() as usize + 1);
        let grid = Nodes { origin, h, n };
        let mut d = unsigned_distances(mesh, &vs, &grid, band);
        sign_by_rows(&mut d, mesh, &vs, &grid);
        MeshSdf { origin, h, n, d, band, lo, hi }
    }

    /// Signed distance at `p` (trilinear inside the grid; outside it, the
    /// distance to the mesh's box, at least the band).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        let q = (p - self.origin) / self.h;
        let inside = (0..3).all(|a| q[a] >= 0.0 && q[a] <= (self.n[a] - 1) as f64);
        if !inside {
            let out = (self.lo - p).sup(&(p - self.hi)).sup(&Vector3::zeros()).norm();
            return out.max(self.band);
        }
        let base = [0, 1, 2].map(|a| (q[a].floor() as usize).min(self.n[a] - 2));
        let t = [0, 1, 2].map(|a| q[a] - base[a] as f64);
        let mut v = 0.0;
        for c in 0..8 {
            let o = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
            let w: f64 = (0..3).map(|a| if o[a] == 1 { t[a] } else { 1.0 - t[a] }).product();
            if w > 0.0 {
                let (i, j, k) = (base[0] + o[0], base[1] + o[1], base[2] + o[2]);
                v += w * self.d[i + self.n[0] * (j + self.n[1] * k)];
            }
        }
        v
    }
}

/// The grid's nodes: `origin + (i, j, k) h` for `i < n[0]`, `j < n[1]`,
/// `k < n[2]`.
struct Nodes {
    origin: Vector3<f64>,
    h: f64,
    n: [usize; 3],
}

/// Unsigned distances to `mesh` (vertices `vs`) within `band` of it, the
/// band beyond, by z-slab so slabs fill in parallel; each slab takes the
/// triangles that reach it, in order.
fn unsigned_distances(mesh: &TriMesh, vs: &[Vector3<f64>], grid: &Nodes, band: f64) -> Vec<f64> {
    let Nodes { origin, h, n } = *grid;
    let node = |i: usize, j: usize, k: usize| origin + Vector3::new(i as f64, j as f64, k as f64) * h;
    let reach = (band / h).ceil() as i64 + 1;
    let range = |t: &[u32; 3], a: usize| {
        let (mut l, mut u) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in t {
            l = l.min(vs[v as usize][a]);
            u = u.max(vs[v as usize][a]);
        }
        let l = (((l - origin[a]) / h).floor() as i64 - reach).max(0) as usize;
        let u = ((((u - origin[a]) / h).ceil() as i64 + reach).max(0) as usize).min(n[a] - 1);
        (l, u)
    };
    let ranges: Vec<[(usize, usize); 3]> = mesh.triangles.iter().map(|t| [0, 1, 2].map(|a| range(t, a))).collect();
    let slab = n[0] * n[1];
    let mut d = vec![band; slab * n[2]];
    d.par_chunks_mut(slab).enumerate().for_each(|(k, plane)| {
        for (t, r) in mesh.triangles.iter().zip(&ranges) {
            if k < r[2].0 || k > r[2].1 {
                continue;
            }
            let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
            for j in r[1].0..=r[1].1 {
                for i in r[0].0..=r[0].1 {
                    let e = &mut plane[i + n[0] * j];
                    *e = e.min(point_triangle_distance(node(i, j, k).into(), a, b, c));
                }
            }
        }
    });
    d
}

/// Negate the distances inside the mesh: by the parity of the crossings
/// of each row `(y_j, z_k)` along x.
fn sign_by_rows(d: &mut [f64], mesh: &TriMesh, vs: &[Vector3<f64>], grid: &Nodes) {
    let Nodes { origin, h, n } = *grid;
    let slab = n[0] * n[1];
    let jitter = [std::f64::consts::SQRT_2 * 1e-7 * h, std::f64::consts::PI * 1e-7 * h];
    d.par_chunks_mut(slab).enumerate().for_each(|(k, plane)| {
        let z = origin.z + k as f64 * h + jitter[1];
        let mut xs: Vec<f64> = Vec::new();
        let tris: Vec<&[u32; 3]> = mesh
            .triangles
            .iter()
            .filter(|t| {
                let (l, u) = t
                    .iter()
                    .map(|&v| vs[v as usize].z)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |m, v| (m.0.min(v), m.1.max(v)));
                l <= z && z <= u
            })
            .collect();
        for j in 0..n[1] {
            let y = origin.y + j as f64 * h + jitter[0];
            xs.clear();
            for t in &tris {
                if let Some(x) = row_crossing(&vs[t[0] as usize], &vs[t[1] as usize], &vs[t[2] as usize], y, z) {
                    xs.push(x);
                }
            }
            xs.sort_by(f64::total_cmp);
            let mut c = 0;
            for i in 0..n[0] {
                let x = origin.x + i as f64 * h;
                while c < xs.len() && xs[c] < x {
                    c += 1;
                }
                if c % 2 == 1 {
                    let e = &mut plane[i + n[0] * j];
                    *e = -*e;
                }
            }
        }
    });
}

/// Where the line `(*, y, z)` crosses triangle `abc`, if it does.
fn row_crossing(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, y: f64, z: f64) -> Option<f64> {
    // Barycentric coordinates of (y, z) in the triangle's yz projection.
    let det = (b.y - a.y) * (c.z - a.z) - (c.y - a.y) * (b.z - a.z);
    if det == 0.0 {
        return None;
    }
    let u = ((y - a.y) * (c.z - a.z) - (c.y - a.y) * (z - a.z)) / det;
    let v = ((b.y - a.y) * (z - a.z) - (y - a.y) * (b.z - a.z)) / det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(a.x + u * (b.x - a.x) + v * (c.x - a.x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::box_mesh;

    #[test]
    fn a_box_mesh_gives_the_box_distance() {
        let m = box_mesh([-0.1, 0.0, 0.2], [0.3, 0.25, 0.5]);
        assert_eq!(m.open_edges(), 0);
        let sdf = MeshSdf::build(&m, 0.01, 0.03);
        let (lo, hi) = (Vector3::new(-0.1, 0.0, 0.2), Vector3::new(0.3, 0.25, 0.5));
        let mut worst: f64 = 0.0;
        let mut faces = 0;
        for k in 0..4000u32 {
            let u = |p| crate::geometry::uniform(9, k, 0, p);
            let p = Vector3::new(-0.15 + 0.5 * u(1), -0.05 + 0.35 * u(2), 0.15 + 0.4 * u(3));
            let e = crate::geometry::box_distance(&p, &lo, &hi);
            let got = sdf.distance(&p);
            if e.abs() < 0.02 {
                // Within the band. Where one face is nearest across the
                // whole cell, the field is linear and trilinear exact.
                let mut gaps: Vec<f64> = (0..3).flat_map(|a| [(p[a] - lo[a]).abs(), (p[a] - hi[a]).abs()]).collect();
                gaps.sort_by(f64::total_cmp);
                let inside = (0..3).all(|a| p[a] > lo[a] && p[a] < hi[a]);
                let one_face = (0..3).filter(|&a| p[a] < lo[a] - 0.01 || p[a] > hi[a] + 0.01).count() == 0
                    && (0..3).filter(|&a| p[a] < lo[a] || p[a] > hi[a]).count() <= 1
                    && gaps[1] - gaps[0] > 0.03
                    && (inside || gaps[1] > 0.02);
                if one_face {
                    assert!((got - e).abs() < 1e-9, "at {p:?}: {got} vs {e}");
                    faces += 1;
                }
                // Across an edge, trilinear misses the crease by at most a
                // quarter cell (min(x, y) at a cell's centre: 1/4 against 1/2).
                worst = worst.max((got - e).abs());
            } else {
                assert_eq!(got > 0.0, e > 0.0, "sign at {p:?}");
            }
        }
        assert!(faces > 100);
        assert!(worst <= 0.25 * 0.01 + 1e-12, "worst {worst}");
    }
}

#[cfg(test)]
mod glass_tests {
    use super::*;
    use crate::geometry::glass_distance;

    #[test]
    fn a_lathed_glass_gives_the_glass_distance() {
        let profile = [[0.0, -0.01], [0.05, -0.01], [0.05, 0.1], [0.04, 0.1], [0.04, 0.0], [0.0, 0.0]];
        let m = crate::geometry::lathe(&profile, 96);
        let h = 0.005;
        let sdf = MeshSdf::build(&m, h, 0.02);
        let mut worst: (f64, Vector3<f64>) = (0.0, Vector3::zeros());
        let mut wet: f64 = 0.0;
        for k in 0..20000u32 {
            let u = |p| crate::geometry::uniform(4, k, 0, p);
            // Below the rim: above it the analytic glass (a max of two
            // cylinders) is only a bound on the distance.
            let p = Vector3::new(-0.06 + 0.12 * u(1), -0.02 + 0.11 * u(2), -0.06 + 0.12 * u(3));
            let e = glass_distance(&p, &Vector3::zeros(), 0.04, 0.1, 0.01);
            let got = sdf.distance(&p);
            if e.abs() < 0.015 {
                if (got - e).abs() > worst.0 {
                    worst = ((got - e).abs(), p);
                }
                // On the liquid side, off the floor's corner ring.
                let r = (p.x * p.x + p.z * p.z).sqrt();
                if e > 0.0 && r < 0.04 && (p.y > 2.0 * h || r < 0.04 - 2.0 * h) {
                    wet = wet.max((got - e).abs());
                }
            } else {
                assert_eq!(got > 0.0, e > 0.0, "sign at {p:?}: {got} vs {e}");
            }
        }
        // Inside the wall, across its mid-surface (a ridge of the distance),
        // trilinear reads can miss by up to half a cell; that deep the solver
        // only asks the sign.
        assert!(worst.0 <= 0.5 * h, "worst {worst:?}");
        // In the liquid, where floor and wall are equally near (a crease of
        // the distance): a quarter cell for a crease along a cell's
        // diagonal, 0.28 cells measured here on the curved corner.
        assert!(wet <= 0.3 * h, "liquid side {wet}");
    }
}
