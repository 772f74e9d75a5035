//! Volumes from the particles, for renderers and compositors: per fluid a
//! fog density, per polarity group a narrow-band level set of its surface,
//! and the velocity, as sparse grids (written by `formats::vdb`).
//!
//! - `density_<fluid>` at a voxel is the fluid's SPH colour field `sum_j V
//!   c_jf W` (mass fraction `c_jf`) divided by `max(1, L)`, `L = sum_j V W`
//!   the liquid presence: the mass fraction times the presence normalised to
//!   at most 1, so the fluids' densities sum to the presence, 1 in the bulk
//!   and falling to 0 across the surface. Active where it exceeds the
//!   cutoff.
//! - `surface_<group>` is the signed distance (m, negative inside) to the
//!   group's surface marched as `froth surface` marches it, on a grid of the
//!   voxel size (`levelset`): exact in the band, signed by which side of the
//!   marched surface the voxel's node is on.
//! - `velocity` is the Shepard mean `sum_j V W v_j / L` where `L` exceeds the
//!   cutoff.
//!
//! `media` turns a dye's density into POV-Ray media (a dense `df3` grid
//! and the include that reads it).
//!
//! Voxel `(i, j, k)` is centred at `(i, j, k) * voxel` (no translation), the
//! nodes of the surface stage's grid, so the fields here are the ones the
//! meshes are cut from.

pub mod levelset;
pub mod media;

use crate::formats::vdb::{AnyGrid, Grid, GridClass};
use crate::geometry::blocks::{split, vertex, BV};
use crate::surface::field::{self, FieldInput, Grid as Field};
use crate::surface::{self, Input};

/// What to make and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Voxel edge (m), also the marching grid's cube for the level sets.
    pub voxel: f64,
    /// The fields' kernel support (m) and the surface's iso value, smoothing
    /// passes and radius: as for `froth surface`.
    pub radius: f64,
    pub threshold: f64,
    pub smoothing: u32,
    pub smoothing_radius: f64,
    /// Level-set narrow band half width, in voxels.
    pub band: f64,
    /// Fog densities (and the presence the velocity needs) at or below this
    /// are empty.
    pub cutoff: f64,
    pub density: bool,
    pub surface: bool,
    pub velocity: bool,
}

/// The grids of one frame, in a fixed order: densities by fluid, surfaces
/// by group, then the velocity.
pub fn grids(input: &Input, groups: &[(String, Vec<f32>)], p: &Params) -> Vec<AnyGrid> {
    let mut out: Vec<AnyGrid> = Vec::new();
    let nf = input.fluids.len();
    let n = input.x.len();
    if p.density || p.velocity {
        // Channels: presence, each fluid's fraction, the velocity.
        let vel = if p.velocity { 3 } else { 0 };
        let nc = 1 + nf + vel;
        let mut share = vec![0.0f32; n * nc];
        for i in 0..n {
            let row = &mut share[i * nc..(i + 1) * nc];
            row[0] = 1.0;
            row[1..1 + nf].copy_from_slice(&input.fractions[i * nf..(i + 1) * nf]);
            if p.velocity {
                row[1 + nf..].copy_from_slice(&input.v[i]);
            }
        }
        // The densities are the plain colour field: the walls only move
        // where a surface is cut (the level sets below).
        let fi = FieldInput { walls: &[], x: &input.x, share: &share, materials: nc, volume: input.spacing.powi(3) };
        let (blocks, sums) = field::sample(&fi, p.voxel, p.radius);
        if p.density {
            for (k, name) in input.fluids.iter().enumerate() {
                let mut g = Grid::new(format!("density_{name}"), GridClass::FogVolume, p.voxel, 0.0f32);
                for (b, acc) in blocks.iter().zip(&sums) {
                    for l in 0..BV {
                        let row = &acc[l * nc..(l + 1) * nc];
                        let d = row[1 + k] / row[0].max(1.0);
                        if d > p.cutoff {
                            g.set(vertex(b, l), d.min(1.0) as f32);
                        }
                    }
                }
                out.push(g.into());
            }
        }
        if p.velocity {
            let mut g = Grid::new("velocity", GridClass::Unknown, p.voxel, [0.0f32; 3]);
            for (b, acc) in blocks.iter().zip(&sums) {
                for l in 0..BV {
                    let row = &acc[l * nc..(l + 1) * nc];
                    if row[0] > p.cutoff {
                        let v = [0, 1, 2].map(|a| (row[1 + nf + a] / row[0]) as f32);
                        g.set(vertex(b, l), v);
                    }
                }
            }
            out.push(g.into());
        }
    }
    if p.surface {
        for (m, (name, _)) in groups.iter().enumerate() {
            out.push(level_set(input, groups, m, name, p).into());
        }
    }
    out
}

/// Group `m`'s level set: march the groups' fields on the voxel grid as
/// `froth surface` does, then measure the band around group `m`'s mesh.
fn level_set(input: &Input, groups: &[(String, Vec<f32>)], m: usize, name: &str, p: &Params) -> Grid<f32> {
    let ng = groups.len();
    let n = input.x.len();
    let mut share = vec![0.0f32; n * ng];
    for (g, (_, s)) in groups.iter().enumerate() {
        for i in 0..n {
            share[i * ng + g] = s[i];
        }
    }
    let inp = Input { materials: groups.iter().map(|g| g.0.clone()).collect(), share, ..input.clone() };
    let sp = surface::Params {
        cube: p.voxel,
        radius: p.radius,
        threshold: p.threshold,
        smoothing: p.smoothing,
        smoothing_radius: p.smoothing_radius,
    };
    let (grid, marched) = surface::march(&inp, &sp);
    let half_width = p.band * p.voxel;
    let inside = |v: [i32; 3]| label(&grid, v) == 1 + m as u8;
    let leaves = levelset::narrow_band(&marched.pos, &marched.tris[m], p.voxel, half_width, inside);
    let mut g = Grid::new(format!("surface_{name}"), GridClass::LevelSet, p.voxel, half_width as f32);
    for l in &leaves {
        for (s, &v) in l.values.iter().enumerate() {
            if l.active[s / 64] >> (s % 64) & 1 == 1 {
                g.set(levelset::voxel(l.origin, s), v);
            }
        }
    }
    g
}

/// The marching label of node `v` (0: air, also where no block is).
fn label(grid: &Field, v: [i32; 3]) -> u8 {
    let (b, l) = split(v);
    grid.block(&b).map_or(0, |k| grid.label[k][l])
}
