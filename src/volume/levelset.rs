//! Narrow-band signed distances to a triangle mesh, exact in the band.
//!
//! Every voxel within `band` of a triangle gets its distance to the nearest
//! triangle ([`crate::geometry::triangle`]), and the sign the caller
//! gives it (the grid's own inside test, so the sign agrees with the side of
//! the marched surface a voxel's node is on). Triangles are binned by the
//! 8^3-voxel leaves their band-widened bounding box touches, and each leaf
//! measures only its own triangles: the cost is the band's voxels times the
//! triangles near each, never the bounding box's volume.
//!
//! Written by hand: no maintained crate computes a sparse narrow band over
//! an unbounded index space; mesh SDF crates fill dense boxes.

use rayon::prelude::*;

use crate::geometry::point_triangle_d2;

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
