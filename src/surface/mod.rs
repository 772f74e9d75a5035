//! Surface reconstruction: particles -> one closed mesh per material (a
//! polarity group or a fluid) and the interface between liquids (Liu et al.
//! 2011 §4.1: marching over each group's colour field, the interface where
//! two groups' fields are equal).
//!
//! `field` samples the colour fields sparsely, `tets` marches them (shared
//! crossings, so two liquids' meshes meet exactly), `smooth` optionally
//! fairs the result, `mesh` checks and measures it. Per-vertex velocity and
//! mass fractions are Shepard-interpolated from the material's particles.

pub mod field;
pub mod mesh;
pub mod smooth;
pub mod tets;

use rayon::prelude::*;

use crate::scene::KernelKind;
use crate::sph::kernel::Kernel;
use field::{Bins, FieldInput, Grid};
pub use mesh::{check, Mesh, MeshReport};

/// Reconstruction settings, all in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Grid cube edge.
    pub cube: f64,
    /// Support radius of the field's kernel.
    pub radius: f64,
    /// Iso value of the liquid presence (1 in the bulk).
    pub threshold: f64,
    /// Moving-least-squares smoothing passes (0: off) and their radius.
    pub smoothing: u32,
    pub smoothing_radius: f64,
}

/// Particles as the surface stage sees them.
#[derive(Debug, Clone, Default)]
pub struct Input {
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f32; 3]>,
    /// Particle spacing: each particle stands for `spacing^3` of liquid.
    pub spacing: f64,
    /// Material names (mesh names).
    pub materials: Vec<String>,
    /// `n * materials.len()`: each particle's share of each material.
    pub share: Vec<f32>,
    /// Fluid names, for the per-vertex fractions.
    pub fluids: Vec<String>,
    /// `n * fluids.len()`: each particle's mass fraction of each fluid.
    pub fractions: Vec<f32>,
    /// Solids the surface reaches (`[surface] walls`), placed at the
    /// frame's time; empty: none.
    pub walls: Vec<field::Wall>,
}

/// The meshes of one frame.
#[derive(Debug, Clone, Default)]
pub struct Surfaces {
    /// One closed mesh per material, in `Input::materials` order.
    pub meshes: Vec<(String, Mesh)>,
    /// Where two liquids meet, oriented from the lower-numbered material
    /// into the other; open along triple lines.
    pub interface: Mesh,
}

/// Compact the vertices `tris` uses (in order of their global id).
fn extract(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut map = vec![u32::MAX; pos.len()];
    for t in tris {
        for &v in t {
            map[v as usize] = 0;
        }
    }
    let mut out = Vec::new();
    for (g, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = out.len() as u32;
            out.push(pos[g]);
        }
    }
    (out, tris.iter().map(|t| t.map(|v| map[v as usize])).collect())
}

/// Shepard interpolation of velocity and fractions at `pos`, weighting
/// particle `j` by `W * share_j` (material `m`) or `W` (`None`).
fn attributes(input: &Input, bins: &Bins, kernel: &Kernel, mesh: &mut Mesh, m: Option<usize>) {
    let (nm, nf) = (input.materials.len(), input.fluids.len());
    let side = kernel.s;
    let mut velocity = vec![[0.0f32; 3]; mesh.pos.len()];
    // Scenes have at least one fluid (scene::check), so rows are never empty.
    let mut fractions = vec![0.0f32; mesh.pos.len() * nf];
    velocity.par_iter_mut().zip(fractions.par_chunks_mut(nf.max(1))).zip(&mesh.pos).for_each(|((vel, frac), p)| {
        let c = [0, 1, 2].map(|a| (p[a] / side).floor() as i32);
        // Sums weighted by the material's share, and unweighted (used when
        // no particle of the material is in reach).
        let mut sums = [(0.0f64, [0.0f64; 3]), (0.0, [0.0; 3])];
        let mut fs = [vec![0.0f64; nf], vec![0.0f64; nf]];
        for dk in -1..=1 {
            for dj in -1..=1 {
                for di in -1..=1 {
                    for &j in bins.get(&[c[0] + di, c[1] + dj, c[2] + dk]) {
                        let j = j as usize;
                        let q = input.x[j];
                        let r2 = (0..3).map(|a| (q[a] - p[a]).powi(2)).sum::<f64>();
                        let w = kernel.w2(r2);
                        if w <= 0.0 {
                            continue;
                        }
                        let share = m.map_or(1.0, |m| input.share[j * nm + m] as f64);
                        for (s, (w, f)) in sums.iter_mut().zip([w * share, w].into_iter().zip(0..2)) {
                            s.0 += w;
                            for a in 0..3 {
                                s.1[a] += w * input.v[j][a] as f64;
                            }
                            for (k, acc) in fs[f].iter_mut().enumerate() {
                                *acc += w * input.fractions[j * nf + k] as f64;
                            }
                        }
                    }
                }
            }
        }
        let f = if sums[0].0 > 0.0 { 0 } else { 1 };
        let s = sums[f];
        if s.0 > 0.0 {
            let inv = 1.0 / s.0;
            *vel = s.1.map(|x| (x * inv) as f32);
            for (out, acc) in frac.iter_mut().zip(&fs[f]) {
                *out = (acc * inv) as f32;
            }
        }
    });
    mesh.velocity = velocity;
    mesh.fractions = input
        .fluids
        .iter()
        .enumerate()
        .map(|(k, n)| (n.clone(), fractions.chunks(nf).map(|r| r[k]).collect()))
        .collect();
}

/// Unit normals of the shared vertices, each from the triangles of the
/// lower-labelled liquid at its edge (so an interface vertex gets one side's
/// normal instead of the two cancelling).
fn kind_normals(m: &tets::Marched) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0f64; 3]; m.pos.len()];
    for (k, tris) in m.tris.iter().enumerate() {
        for t in tris {
            let a = mesh::area2(&m.pos, *t);
            for &v in t {
                let e = m.ends[v as usize];
                let owner = if e[0] == 0 { e[1] } else { e[0] };
                if owner as usize == k + 1 {
                    for c in 0..3 {
                        n[v as usize][c] += a[c];
                    }
                }
            }
        }
    }
    n.into_iter()
        .map(|v| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if l > 0.0 {
                v.map(|c| c / l)
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

/// The materials' fields on the grid and the marched (and, if asked,
/// smoothed) surface over them: what the meshes are cut from, and what the
/// volume stage's level sets measure their distances to.
pub fn march(input: &Input, p: &Params) -> (Grid, tets::Marched) {
    let nm = input.materials.len();
    let grid = Grid::build(
        &FieldInput {
            walls: &input.walls,
            x: &input.x,
            share: &input.share,
            materials: nm,
            volume: input.spacing.powi(3),
        },
        p.cube,
        p.radius,
        p.threshold as f32,
    );
    let mut marched = tets::march(&grid);
    if p.smoothing > 0 {
        let normal = kind_normals(&marched);
        // Cubic spline of support `radius`: h = radius / 2, variance per
        // axis 0.3 h^2; the iso surface of a sphere of radius R sits
        // sigma^2 / R inside it.
        let sigma2 = 0.3 * (p.radius / 2.0).powi(2);
        smooth::mls(
            &mut marched.pos,
            &normal,
            &marched.ends,
            &marched.edge,
            p.smoothing_radius,
            p.smoothing,
            sigma2 / 2.0,
        );
    }
    (grid, marched)
}

/// Reconstruct every material's closed surface and the interfaces.
pub fn reconstruct(input: &Input, p: &Params) -> Surfaces {
    let nm = input.materials.len();
    let (_, marched) = march(input, p);
    let kernel = Kernel::new(KernelKind::Cubic, p.radius);
    let bins = Bins::new(&input.x, p.radius);
    let build = |tris: &[[u32; 3]], m: Option<usize>| {
        let (pos, tris) = extract(&marched.pos, tris);
        let normal = mesh::vertex_normals(&pos, &tris);
        let mut mesh = Mesh { pos, normal, tris, ..Default::default() };
        attributes(input, &bins, &kernel, &mut mesh, m);
        mesh
    };
    let meshes = (0..nm).map(|m| (input.materials[m].clone(), build(&marched.tris[m], Some(m)))).collect();
    let iface: Vec<[u32; 3]> = (0..nm)
        .flat_map(|m| marched.tris[m].iter().zip(&marched.liquid[m]).filter(|(_, &l)| l).map(|(t, _)| *t))
        .collect();
    let interface = build(&iface, None);
    Surfaces { meshes, interface }
}
