//! Smoothing of the marched vertices at the particle scale.
//!
//! It runs once on the shared vertices of all materials, so a vertex on an
//! interface moves once and both meshes that use it keep meeting exactly.
//! Each pass gathers from the previous positions, so the result does not
//! depend on the thread count.

use rayon::prelude::*;

use super::field::Bins;
use super::tets::EPS;

/// Moving-least-squares projection (a weighted smoothing of vertices at the
/// particle scale): each vertex moves along its grid edge onto the quadric
/// height field `h = a + b u + c v + d u^2 + e u v + f v^2` fitted, with
/// weights `(1 - (r/rho)^2)^2`, to the vertices of the same kind (same pair
/// of labels) within `rho` whose normals face its way. A quadric follows a
/// sphere or a cylinder to second order, so curvature, and with it the
/// volume, is kept while bumps narrower than about `rho` are removed; umbrella
/// operators (Taubin) act on the scale of the mesh's edges and leave
/// particle-sized bumps (a few cubes wide) almost untouched.
pub fn mls(
    pos: &mut Vec<[f64; 3]>,
    normal: &[[f64; 3]],
    kind: &[[u8; 2]],
    edge: &[([f64; 3], [f64; 3])],
    rho: f64,
    passes: u32,
    curvature_shift: f64,
) {
    for pass in 0..passes {
        let shift = if pass == 0 { curvature_shift } else { 0.0 };
        let bins = Bins::new(pos, rho);
        let next: Vec<[f64; 3]> = (0..pos.len())
            .into_par_iter()
            .map(|v| {
                let p = pos[v];
                if normal[v] == [0.0; 3] {
                    return p;
                }
                let (nb, nsum) = neighbours(pos, normal, kind, &bins, v, rho);
                // The frame is the weighted mean normal and every weight
                // fades to 0 (at the radius, and for vertices facing away,
                // such as the far side of a thin sheet), so the move is a
                // smooth function of position: close vertices move alike and
                // small triangles keep their shape.
                if nb.len() < 12 || dot3(nsum, nsum) == 0.0 {
                    return p;
                }
                let frame = Frame::new(nsum);
                let Some(mut f) = fit(&nb, &frame, rho) else { return p };
                // The colour field's iso surface lies inside a curved
                // surface by `sigma^2 H / 2` (H = k1 + k2, sigma^2 the
                // kernel's variance per axis); the fit's curvature undoes it
                // once, in the first pass (the later ones smooth its noise).
                let h_sum = -2.0 * (f[3] + f[5]) / (rho * rho);
                f[0] += shift * h_sum;
                slide(p, edge[v], &f, &frame, rho)
            })
            .collect();
        *pos = next;
    }
}

/// A neighbour of the vertex being moved: its weight `(1 - (r/rho)^2)^2`,
/// its offset from the vertex and its normal.
type Neighbour = (f64, [f64; 3], [f64; 3]);

/// The vertices of `v`'s kind within `rho` of it (in the bins' fixed
/// order) and their weighted normal sum.
fn neighbours(
    pos: &[[f64; 3]],
    normal: &[[f64; 3]],
    kind: &[[u8; 2]],
    bins: &Bins,
    v: usize,
    rho: f64,
) -> (Vec<Neighbour>, [f64; 3]) {
    let p = pos[v];
    let r2 = rho * rho;
    let c = [0, 1, 2].map(|k| (p[k] / rho).floor() as i32);
    let mut nb: Vec<Neighbour> = Vec::new();
    let mut nsum = [0.0; 3];
    for dk in -1..=1 {
        for dj in -1..=1 {
            for di in -1..=1 {
                for &u in bins.get(&[c[0] + di, c[1] + dj, c[2] + dk]) {
                    let u = u as usize;
                    if kind[u] != kind[v] {
                        continue;
                    }
                    let d = [0, 1, 2].map(|k| pos[u][k] - p[k]);
                    let d2 = dot3(d, d);
                    if d2 < r2 {
                        let w = (1.0 - d2 / r2).powi(2);
                        nb.push((w, d, normal[u]));
                        for k in 0..3 {
                            nsum[k] += w * normal[u][k];
                        }
                    }
                }
            }
        }
    }
    (nb, nsum)
}

/// The fit's frame: the unit mean normal `n` and two tangents.
struct Frame {
    n: [f64; 3],
    t1: [f64; 3],
    t2: [f64; 3],
}

impl Frame {
    fn new(nsum: [f64; 3]) -> Frame {
        let n = normalise(nsum);
        let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let t1 = normalise(cross3(n, a));
        let t2 = cross3(n, t1);
        Frame { n, t1, t2 }
    }
}

/// The quadric's coefficients `(a, b, c, d, e, f)` by weighted least
/// squares over the neighbours (each weight times its facing squared);
/// `None` if the normal equations are singular.
fn fit(nb: &[Neighbour], frame: &Frame, rho: f64) -> Option<nalgebra::Vector6<f64>> {
    use nalgebra::{Matrix6, Vector6};
    let Frame { n, t1, t2 } = *frame;
    // Normal equations, upper triangle only (symmetric).
    let mut up = [0.0f64; 21];
    let mut atb = Vector6::<f64>::zeros();
    let inv = 1.0 / rho;
    for (w, d, nu) in nb {
        let facing = dot3(*nu, n).max(0.0);
        let w = w * facing * facing;
        let (x, y, h) = (dot3(*d, t1) * inv, dot3(*d, t2) * inv, dot3(*d, n));
        let row = [1.0, x, y, x * x, x * y, y * y];
        let mut k = 0;
        for a in 0..6 {
            let wa = w * row[a];
            for rb in &row[a..] {
                up[k] += wa * rb;
                k += 1;
            }
            atb[a] += wa * h;
        }
    }
    let mut ata = Matrix6::<f64>::zeros();
    let mut k = 0;
    for a in 0..6 {
        for b in a..6 {
            ata[(a, b)] = up[k];
            ata[(b, a)] = up[k];
            k += 1;
        }
    }
    let ch = ata.cholesky()?;
    Some(ch.solve(&atb))
}

/// Slide the vertex at `p` along its own grid edge `(o, e)` to where it
/// meets the fitted surface `f`, inside the same margin as the marching:
/// vertices stay on distinct edges, so none can merge and no triangle can
/// collapse, which a move along the normal allows (it maps two vertices
/// that differ only along the normal onto one point). Newton on
/// `g(t) = h - poly(x, y)` along `q(t) = o + t e`; `p` itself where the
/// edge runs along the surface.
fn slide(p: [f64; 3], (o, e): ([f64; 3], [f64; 3]), f: &nalgebra::Vector6<f64>, frame: &Frame, rho: f64) -> [f64; 3] {
    let Frame { n, t1, t2 } = *frame;
    let (ex, ey, eh) = (dot3(e, t1) / rho, dot3(e, t2) / rho, dot3(e, n));
    let d0 = [o[0] - p[0], o[1] - p[1], o[2] - p[2]];
    let (ox, oy, oh) = (dot3(d0, t1) / rho, dot3(d0, t2) / rho, dot3(d0, n));
    let len = dot3(e, e).sqrt();
    let mut t = dot3([p[0] - o[0], p[1] - o[1], p[2] - o[2]], e) / (len * len);
    for _ in 0..4 {
        let (x, y, h) = (ox + t * ex, oy + t * ey, oh + t * eh);
        let g = h - (f[0] + f[1] * x + f[2] * y + f[3] * x * x + f[4] * x * y + f[5] * y * y);
        let dg = eh - ((f[1] + 2.0 * f[3] * x + f[4] * y) * ex + (f[2] + f[4] * x + 2.0 * f[5] * y) * ey);
        if dg.abs() < 0.2 * len {
            return p; // the edge runs along the surface
        }
        t = (t - g / dg).clamp(EPS, 1.0 - EPS);
    }
    [0, 1, 2].map(|k| o[k] + t * e[k])
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalise(a: [f64; 3]) -> [f64; 3] {
    let l = dot3(a, a).sqrt();
    a.map(|c| c / l)
}
