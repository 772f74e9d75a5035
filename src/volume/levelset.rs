//! Narrow-band signed distances to a triangle mesh, exact in the band.
//!
//! Every voxel within `band` of a triangle gets its distance to the nearest
//! triangle (Ericson, *Real-Time Collision Detection*, §5.1.5: the closest
//! point on a triangle by its Voronoi regions), and the sign the caller
//! gives it (the grid's own inside test, so the sign agrees with the side of
//! the marched surface a voxel's node is on). Triangles are binned by the
//! 8^3-voxel leaves their band-widened bounding box touches, and each leaf
//! measures only its own triangles: the cost is the band's voxels times the
//! triangles near each, never the bounding box's volume.
//!
//! Written by hand: no maintained crate computes a sparse narrow band over
//! an unbounded index space; mesh SDF crates fill dense boxes.

use rayon::prelude::*;

/// Voxels per leaf side and per leaf (OpenVDB's 8^3 leaves).
pub const LEAF: i32 = 8;
pub const LEAF_VOXELS: usize = 512;

/// One leaf of a narrow band: origin (multiple of 8), values in OpenVDB's
/// slot order (`x * 64 + y * 8 + z`) and which are in the band.
#[derive(Debug, Clone)]
pub struct BandLeaf {
    pub origin: [i32; 3],
    pub values: Box<[f32; LEAF_VOXELS]>,
    pub active: [u64; 8],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn axpy(p: [f64; 3], s: f64, d: [f64; 3]) -> [f64; 3] {
    [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]]
}

/// Squared distance from `p` to triangle `(a, b, c)`.
pub fn point_triangle_d2(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let closest = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else {
            let vc = d1 * d4 - d3 * d2;
            if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
                axpy(a, d1 / (d1 - d3), ab)
            } else {
                let cp = sub(p, c);
                let (d5, d6) = (dot(ab, cp), dot(ac, cp));
                if d6 >= 0.0 && d5 <= d6 {
                    c
                } else {
                    let vb = d5 * d2 - d1 * d6;
                    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
                        axpy(a, d2 / (d2 - d6), ac)
                    } else {
                        let va = d3 * d6 - d5 * d4;
                        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
                            axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b))
                        } else {
                            let denom = 1.0 / (va + vb + vc);
                            let (v, w) = (vb * denom, vc * denom);
                            axpy(axpy(a, v, ab), w, ac)
                        }
                    }
                }
            }
        }
    };
    let d = sub(p, closest);
    dot(d, d)
}

/// Leaf origin of voxel `v`.
pub fn leaf_of(v: [i32; 3]) -> [i32; 3] {
    v.map(|c| c & !(LEAF - 1))
}

/// The voxel at `slot` of the leaf at `origin` (the inverse of
/// [`crate::formats::vdb::leaf_slot`]).
pub fn voxel(origin: [i32; 3], slot: usize) -> [i32; 3] {
    let s = slot as i32;
    [origin[0] + (s >> 6), origin[1] + ((s >> 3) & 7), origin[2] + (s & 7)]
}

/// The narrow band of half width `band` (m) around the triangles, on voxels
/// of edge `voxel` centred at `index * voxel`: per leaf, the voxels nearer
/// than `band` to a triangle with `-d` where `inside(index)`, else `+d`.
/// Leaves come sorted by origin and hold at least one voxel.
pub fn narrow_band(
    pos: &[[f64; 3]],
    tris: &[[u32; 3]],
    voxel: f64,
    band: f64,
    inside: impl Fn([i32; 3]) -> bool + Sync,
) -> Vec<BandLeaf> {
    let inv = 1.0 / voxel;
    // (leaf, triangle) for every leaf a triangle's widened box touches.
    let mut pairs: Vec<([i32; 3], u32)> = tris
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| {
            let v = tri.map(|i| pos[i as usize]);
            let lo = [0, 1, 2].map(|a| ((v[0][a].min(v[1][a]).min(v[2][a]) - band) * inv).ceil() as i32);
            let hi = [0, 1, 2].map(|a| ((v[0][a].max(v[1][a]).max(v[2][a]) + band) * inv).floor() as i32);
            let (l0, l1) = (leaf_of(lo), leaf_of(hi));
            let mut out = Vec::new();
            let mut x = l0[0];
            while x <= l1[0] {
                let mut y = l0[1];
                while y <= l1[1] {
                    let mut z = l0[2];
                    while z <= l1[2] {
                        out.push(([x, y, z], t as u32));
                        z += LEAF;
                    }
                    y += LEAF;
                }
                x += LEAF;
            }
            out.into_iter()
        })
        .collect();
    pairs.par_sort_unstable();
    let mut groups: Vec<(usize, usize)> = Vec::new();
    for (n, p) in pairs.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if pairs[g.0].0 == p.0 => g.1 = n + 1,
            _ => groups.push((n, n + 1)),
        }
    }
    let band2 = band * band;
    groups
        .par_iter()
        .filter_map(|&(s, e)| {
            let origin = pairs[s].0;
            let mine: Vec<[[f64; 3]; 3]> =
                pairs[s..e].iter().map(|&(_, t)| tris[t as usize].map(|i| pos[i as usize])).collect();
            let mut values = Box::new([0.0f32; LEAF_VOXELS]);
            let mut active = [0u64; 8];
            let mut any = false;
            for i in 0..LEAF {
                for j in 0..LEAF {
                    for k in 0..LEAF {
                        let v = [origin[0] + i, origin[1] + j, origin[2] + k];
                        let p = v.map(|c| c as f64 * voxel);
                        let mut best = band2;
                        for t in &mine {
                            best = best.min(point_triangle_d2(p, t[0], t[1], t[2]));
                        }
                        if best < band2 {
                            let d = best.sqrt() as f32;
                            let n = crate::formats::vdb::leaf_slot(v);
                            values[n] = if inside(v) { -d } else { d };
                            active[n / 64] |= 1 << (n % 64);
                            any = true;
                        }
                    }
                }
            }
            any.then_some(BandLeaf { origin, values, active })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(s: &mut u64) -> f64 {
        *s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The closest point against a dense sampling of the triangle.
    #[test]
    fn point_triangle_distance_matches_sampling() {
        let mut s = 7u64;
        for _ in 0..200 {
            let mut r = || [lcg(&mut s) * 2.0 - 1.0, lcg(&mut s) * 2.0 - 1.0, lcg(&mut s) * 2.0 - 1.0];
            let (a, b, c, p) = (r(), r(), r(), r());
            let exact = point_triangle_d2(p, a, b, c).sqrt();
            let mut best = f64::INFINITY;
            let n = 300;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q = [0, 1, 2].map(|k| a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]));
                    best = best.min(dot(sub(p, q), sub(p, q)).sqrt());
                }
            }
            assert!(exact <= best + 1e-12, "{exact} above a sample at {best}");
            assert!(best - exact < 0.02, "{exact} against sampled {best}");
        }
    }

    /// An octahedron's band: every voxel within it is listed with its exact
    /// distance, none beyond it, signs from the inside test.
    #[test]
    fn band_of_an_octahedron_is_exact_and_complete() {
        let r = 1.0;
        let pos = vec![[r, 0.0, 0.0], [-r, 0.0, 0.0], [0.0, r, 0.0], [0.0, -r, 0.0], [0.0, 0.0, r], [0.0, 0.0, -r]];
        let tris: Vec<[u32; 3]> =
            vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        let voxel = 0.1;
        let band = 0.3;
        let inside = |v: [i32; 3]| v.iter().map(|c| (*c as f64 * voxel).abs()).sum::<f64>() < r;
        let leaves = narrow_band(&pos, &tris, voxel, band, inside);
        let mut count = 0;
        for l in &leaves {
            for n in 0..LEAF_VOXELS {
                if l.active[n / 64] >> (n % 64) & 1 == 1 {
                    count += 1;
                    let v = super::voxel(l.origin, n);
                    let p = v.map(|c| c as f64 * voxel);
                    // Octahedron distance: outside, to the nearest face, edge
                    // or vertex; brute force over the faces here.
                    let exact = tris
                        .iter()
                        .map(|t| point_triangle_d2(p, pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]))
                        .fold(f64::INFINITY, f64::min)
                        .sqrt();
                    let sign = if inside(v) { -1.0 } else { 1.0 };
                    assert!((l.values[n] as f64 - sign * exact).abs() < 1e-6);
                }
            }
        }
        // Brute force count over the box.
        let mut expect = 0;
        for i in -15..=15 {
            for j in -15..=15 {
                for k in -15..=15 {
                    let p = [i, j, k].map(|c| c as f64 * voxel);
                    let d = tris
                        .iter()
                        .map(|t| point_triangle_d2(p, pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]))
                        .fold(f64::INFINITY, f64::min);
                    if d < band * band {
                        expect += 1;
                    }
                }
            }
        }
        assert_eq!(count, expect);
        assert!(leaves.windows(2).all(|w| w[0].origin < w[1].origin));
    }
}
