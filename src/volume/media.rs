//! A dye as POV-Ray participating media: a fluid's `density_<fluid>` grid
//! (its mass fraction times the liquid presence, `volume::grids`) as a
//! dense `df3` grid (`formats::df3`) and the include declaring the media
//! that reads it.
//!
//! The dense grid covers the bounding box of the grid's active voxels and
//! one zero voxel beyond it on every side, at the volume's voxel size; a box
//! of more than [`MAX_AXIS`] voxels along an axis is coarsened by the
//! smallest whole factor `s` that fits, each coarse voxel the mean of `s^3`
//! fine ones. POV-Ray's `interpolate 1` puts node `n` of an axis of `N` at
//! `n / N` of the unit cube and blends the last node with the first; the
//! zero border makes both blends zero, so the media is the trilinear
//! interpolation of the nodes inside the box and zero outside it, and the
//! node positions are froth's (voxel `(i, j, k)` at `(i, j, k) * voxel`).
//!
//! The df3's z slices run in POV-Ray's order (froth's z negated, POV-Ray is
//! left-handed), so the include maps the unit cube onto the box with a
//! positive `scale` and a `translate`.

use crate::formats::df3::Df3;
use crate::formats::vdb::Grid;
use std::fmt::Write;

/// The largest df3 axis froth writes, in voxels: a 256^3 grid of 16-bit
/// voxels is 32 MB.
pub const MAX_AXIS: usize = 256;

/// Optical depth at most this per `distance` (an absorption colour of
/// `exp(-MAX_DEPTH)`, 1e-6, or darker).
pub const MAX_DEPTH: f64 = 13.8;

/// A dense grid of one fluid's density, in froth's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    /// froth's coordinates (m) of node `(0, 0, 0)`.
    pub origin: [f64; 3],
    /// Node spacing (m): the voxel size times `stride`.
    pub step: f64,
    /// The coarsening factor (1: the volume's voxels).
    pub stride: usize,
    pub size: [usize; 3],
    /// x fastest, then y, then z (froth's z).
    pub values: Vec<f32>,
    /// Nodes above zero.
    pub nonzero: u64,
}

/// `grid` (voxel `(i, j, k)` at `(i, j, k) * voxel`) as a dense grid of at
/// most `max_axis` (>= 3) nodes an axis, with a zero border. An empty grid
/// gives one zero node at the origin.
pub fn dense(grid: &Grid<f32>, max_axis: usize) -> Dense {
    let voxel = grid.voxel_size();
    let mut lo = [i32::MAX; 3];
    let mut hi = [i32::MIN; 3];
    for (v, _) in grid.active() {
        for a in 0..3 {
            lo[a] = lo[a].min(v[a]);
            hi[a] = hi[a].max(v[a]);
        }
    }
    if lo[0] > hi[0] {
        return Dense { origin: [0.0; 3], step: voxel, stride: 1, size: [1; 3], values: vec![0.0], nonzero: 0 };
    }
    let extent = [0, 1, 2].map(|a| (hi[a] - lo[a] + 1) as usize);
    let longest = *extent.iter().max().unwrap_or(&1);
    let inner = max_axis.max(3) - 2;
    let s = longest.div_ceil(inner);
    let size = extent.map(|e| e.div_ceil(s) + 2);
    // Fine voxel `v` falls in coarse node `(v - start) / s`.
    let si = s as i32;
    let start = lo.map(|l| l - si);
    let mut sums = vec![0.0f64; size.iter().product()];
    for (v, d) in grid.active() {
        let c = [0, 1, 2].map(|a| ((v[a] - start[a]) / si) as usize);
        sums[(c[2] * size[1] + c[1]) * size[0] + c[0]] += d as f64;
    }
    let per = (s * s * s) as f64;
    let values: Vec<f32> = sums.iter().map(|&x| (x / per) as f32).collect();
    let nonzero = values.iter().filter(|&&v| v > 0.0).count() as u64;
    // A coarse node sits at the centre of its fine voxels.
    let half = (s as f64 - 1.0) / 2.0;
    let origin = start.map(|st| (st as f64 + half) * voxel);
    Dense { origin, step: voxel * s as f64, stride: s, size, values, nonzero }
}

impl Dense {
    /// The df3 grid: z slices reversed into POV-Ray's order.
    pub fn df3(&self) -> Df3 {
        let [sx, sy, sz] = self.size;
        let slice = sx * sy;
        let mut values = Vec::with_capacity(self.values.len());
        for k in (0..sz).rev() {
            values.extend_from_slice(&self.values[k * slice..(k + 1) * slice]);
        }
        Df3 { size: self.size, values }
    }

    /// POV-Ray's corners of the box the df3's unit cube maps onto (node 0
    /// of every axis at the low corner, the box `size * step` long).
    pub fn pov_box(&self) -> ([f64; 3], [f64; 3]) {
        let len = self.size.map(|n| n as f64 * self.step);
        let [x, y, z] = self.origin;
        // froth's last z node is POV-Ray's first.
        let zlast = z + (self.size[2] - 1) as f64 * self.step;
        let min = [x, y, -zlast];
        (min, [min[0] + len[0], min[1] + len[1], min[2] + len[2]])
    }
}

/// The media absorption coefficient (per m) of pure dye whose look gives
/// white light the colour `absorption` after `distance` m:
/// `-ln(absorption) / distance`, each channel's optical depth per distance
/// clamped to 0..[`MAX_DEPTH`].
pub fn sigma(absorption: [f64; 3], distance: f64) -> [f64; 3] {
    let d = distance.max(1e-9);
    absorption.map(|a| {
        let depth = if a.is_nan() { MAX_DEPTH } else { -a.clamp(f64::MIN_POSITIVE, 1.0).ln() };
        depth.clamp(0.0, MAX_DEPTH) / d
    })
}

/// Samples per ray interval: half the df3's longest axis, 10 to 64.
pub fn samples(d: &Dense) -> usize {
    (d.size.iter().max().copied().unwrap_or(1) / 2).clamp(10, 64)
}

/// What the include says besides the grid.
pub struct IncludeInfo<'a> {
    /// The fluid's name (`Media_<fluid>`).
    pub fluid: &'a str,
    /// The df3 as POV-Ray opens it (`../volume/<fluid>.<f>.df3`).
    pub df3: &'a str,
    /// Comment lines at the top (froth, the frame, the hash).
    pub header: &'a [String],
    pub sigma: [f64; 3],
}

/// The include declaring `Media_<fluid>` (absorbing media of the df3's
/// density), `Media_<fluid>_Min` and `_Max` (the box it spans, POV-Ray's
/// frame) and `Media_<fluid>_Voxels` (its nodes above zero).
pub fn include(d: &Dense, info: &IncludeInfo) -> String {
    let id = format!("Media_{}", info.fluid);
    // `+ 0.0` writes -0 as 0.
    let v = |p: [f64; 3]| format!("<{:?}, {:?}, {:?}>", p[0] + 0.0, p[1] + 0.0, p[2] + 0.0);
    let (min, max) = d.pov_box();
    let scale = [0, 1, 2].map(|a| max[a] - min[a]);
    let mut s = String::new();
    for line in info.header {
        let _ = writeln!(s, "// {line}");
    }
    let _ = writeln!(s, "#declare {id}_Voxels = {};", d.nonzero);
    let _ = writeln!(s, "#declare {id}_Min = {};", v(min));
    let _ = writeln!(s, "#declare {id}_Max = {};", v(max));
    let _ = writeln!(s, "#declare {id} = media {{");
    let _ = writeln!(s, "  method 3 intervals 1 samples {} jitter 0 aa_level 3 aa_threshold 0.05", samples(d));
    let _ = writeln!(s, "  absorption {}", v(info.sigma));
    let _ = writeln!(s, "  density {{");
    let _ = writeln!(s, "    density_file df3 \"{}\" interpolate 1", info.df3);
    let _ = writeln!(s, "    scale {}", v(scale));
    let _ = writeln!(s, "    translate {}", v(min));
    let _ = writeln!(s, "  }}");
    let _ = writeln!(s, "}}");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::vdb::GridClass;

    fn grid(voxels: &[([i32; 3], f32)]) -> Grid<f32> {
        let mut g = Grid::new("density_ink", GridClass::FogVolume, 0.01, 0.0f32);
        for &(v, d) in voxels {
            g.set(v, d);
        }
        g
    }

    #[test]
    fn a_dense_grid_holds_the_active_voxels_inside_a_zero_border() {
        let d = dense(&grid(&[([2, -1, 5], 0.5), ([4, -1, 6], 1.0)]), 256);
        assert_eq!((d.size, d.stride, d.nonzero), ([5, 3, 4], 1, 2));
        let at = |i: usize, j: usize, k: usize| d.values[(k * 3 + j) * 5 + i];
        // Node 0 is voxel (1, -2, 4).
        assert_eq!((at(1, 1, 1), at(3, 1, 2)), (0.5, 1.0));
        for a in 0..3 {
            assert!((d.origin[a] - [0.01, -0.02, 0.04][a]).abs() < 1e-12);
        }
        // POV-Ray's box: z negated, froth's last z node first.
        let (min, max) = d.pov_box();
        assert!((min[2] - -0.07).abs() < 1e-12 && (max[2] - -0.03).abs() < 1e-12, "{min:?} {max:?}");
        let f = d.df3();
        assert_eq!(f.values[(2 * 3 + 1) * 5 + 1], 0.5, "froth's z slice 1 is POV-Ray's slice 2");
    }

    #[test]
    fn a_long_grid_is_coarsened_by_a_whole_factor_keeping_the_mean() {
        let voxels: Vec<([i32; 3], f32)> = (0..20).map(|i| ([i, 0, 0], 1.0)).collect();
        let d = dense(&grid(&voxels), 8);
        // 20 voxels in at most 6 inner nodes: stride 4, 5 inner nodes.
        assert_eq!((d.stride, d.size), (4, [7, 3, 3]));
        // Along x the blocks are full; across, one voxel of four.
        assert_eq!(d.values[(3 + 1) * 7 + 3], 1.0 / 16.0);
        assert!((d.step - 0.04).abs() < 1e-12);
        assert!((d.origin[0] - -0.025).abs() < 1e-12, "{:?}", d.origin);
    }

    #[test]
    fn sigma_gives_the_looks_colour_after_its_distance() {
        let s = sigma([0.02, 0.5, 1.0], 0.01);
        assert!(((-s[0] * 0.01).exp() - 0.02).abs() < 1e-12);
        assert!(((-s[1] * 0.01).exp() - 0.5).abs() < 1e-12);
        assert_eq!(s[2], 0.0);
        assert_eq!(sigma([0.0, 0.0, 0.0], 1.0), [MAX_DEPTH; 3]);
    }
}
