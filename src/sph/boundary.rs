//! Solid boundaries as boundary particles (Akinci et al. 2012).
//!
//! A solid is anything with a signed distance (negative inside): it is
//! sampled on a lattice of the fluid spacing in a shell one support radius
//! thick under its surface, so a fluid particle next to a wall sees a full
//! kernel of fluid plus boundary, and cannot leak through. Each boundary
//! particle carries a volume `V_b`; it stands for fluid of the neighbour's
//! own density in the density sum (`rho_i = rho_f / (1 - sum_b V_b W_ib)`)
//! and carries a pressure extrapolated from the fluid around it (Adami et
//! al. 2012) in the symmetric pressure force (see `forces::boundary`). Lattice-sampled shells use the lattice volume
//! `1 / sum W`; a later sampler for thin or irregular surfaces (meshes) can
//! use Akinci's `V_b = 1 / sum_k W_bk` over its own neighbours instead.
//! Boundary particles carry a velocity so moving solids can be added
//! without changing the force code.

use crate::geometry::{box_distance, cylinder_distance, glass_distance};
use crate::scene::{Motion, ShapeKind, Solid};
use nalgebra::Vector3;

/// A solid's geometry.
#[derive(Debug, Clone)]
pub enum Shape {
    Box {
        min: Vector3<f64>,
        max: Vector3<f64>,
    },
    /// Upright (y) cylinder from `base` up `height`.
    Cylinder {
        base: Vector3<f64>,
        radius: f64,
        height: f64,
    },
    /// A closed mesh, as its signed distance grid.
    Mesh(std::sync::Arc<super::sdf::MeshSdf>),
    /// Open glass: inside radius and height above the inside floor at
    /// `floor`, walls and floor `thickness` thick.
    Glass {
        floor: Vector3<f64>,
        radius: f64,
        height: f64,
        thickness: f64,
    },
}

impl Shape {
    /// The shape of a checked scene solid (`scene::check` guarantees the
    /// fields its shape needs).
    /// A mesh's distance grid has the spacing `dx / 2` and is exact within
    /// `support + 2 dx` of the surface (see `sdf`).
    pub fn from_scene(s: &Solid, support: f64, dx: f64) -> Shape {
        let v = |a: Option<[f64; 3]>| Vector3::from(a.unwrap_or_default());
        match s.shape {
            ShapeKind::Box => Shape::Box { min: v(s.min), max: v(s.max) },
            ShapeKind::Cylinder => {
                Shape::Cylinder { base: v(s.center), radius: s.radius.unwrap_or(0.0), height: s.height.unwrap_or(0.0) }
            }
            ShapeKind::Glass => Shape::Glass {
                floor: v(s.center),
                radius: s.radius.unwrap_or(0.0),
                height: s.height.unwrap_or(0.0),
                thickness: s.thickness.unwrap_or(support),
            },
            ShapeKind::Mesh => {
                let mesh = s.mesh.clone().unwrap_or_default();
                Shape::Mesh(std::sync::Arc::new(super::sdf::MeshSdf::build(&mesh, 0.5 * dx, support + 2.0 * dx)))
            }
        }
    }

    /// Bounding box (min, max).
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Shape::Box { min, max } => (*min, *max),
            Shape::Cylinder { base, radius, height } => {
                (base - Vector3::new(*radius, 0.0, *radius), base + Vector3::new(*radius, *height, *radius))
            }
            Shape::Glass { floor, radius, height, thickness } => {
                let r = radius + thickness;
                (floor - Vector3::new(r, *thickness, r), floor + Vector3::new(r, *height, r))
            }
            Shape::Mesh(m) => (m.lo, m.hi),
        }
    }

    /// Signed distance, negative inside.
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        match self {
            Shape::Box { min, max } => box_distance(p, min, max),
            Shape::Cylinder { base, radius, height } => cylinder_distance(p, base, *radius, base.y, base.y + height),
            Shape::Glass { floor, radius, height, thickness } => glass_distance(p, floor, *radius, *height, *thickness),
            Shape::Mesh(m) => m.distance(p),
        }
    }

    /// Lattice sample points (spacing about `dx`) inside, within `depth` of
    /// the surface, and the volume of one lattice cell.
    pub fn sample_shell(&self, dx: f64, depth: f64) -> (Vec<Vector3<f64>>, f64) {
        let mut out = Vec::new();
        let mut cell = dx * dx * dx;
        match self {
            Shape::Box { min, max } => {
                let n = ((max - min) / dx).map(|v| (v.round() as i64).max(1));
                // Spread the lattice to fill the box exactly when its size is
                // not a multiple of dx.
                let step = Vector3::new(
                    (max.x - min.x) / n.x as f64,
                    (max.y - min.y) / n.y as f64,
                    (max.z - min.z) / n.z as f64,
                );
                cell = step.x * step.y * step.z;
                for i in 0..n.x {
                    for j in 0..n.y {
                        for k in 0..n.z {
                            let p = min
                                + Vector3::new(
                                    (i as f64 + 0.5) * step.x,
                                    (j as f64 + 0.5) * step.y,
                                    (k as f64 + 0.5) * step.z,
                                );
                            if self.distance(&p) >= -depth {
                                out.push(p);
                            }
                        }
                    }
                }
            }
            _ => {
                let (lo, hi) = self.bounds();
                let n = ((hi - lo) / dx).map(|v| v.ceil() as i64 + 1);
                for i in 0..n.x {
                    for j in 0..n.y {
                        for k in 0..n.z {
                            let p = lo + Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * dx;
                            let d = self.distance(&p);
                            if d <= 0.0 && d >= -depth {
                                out.push(p);
                            }
                        }
                    }
                }
            }
        }
        (out, cell)
    }
}

/// All boundary particles of a scene.
#[derive(Debug, Default, Clone)]
pub struct Boundary {
    pub shapes: Vec<Shape>,
    pub x: Vec<Vector3<f64>>,
    pub v: Vec<Vector3<f64>>,
    pub volume: Vec<f64>,
    /// Moving solids: each shape's motion (None: fixed), its current
    /// offset, velocity and acceleration, and every particle's shape and
    /// position at offset zero. Empty `motions` when nothing moves.
    pub motions: Vec<Option<Motion>>,
    pub offset: Vec<Vector3<f64>>,
    pub shape_v: Vec<Vector3<f64>>,
    pub shape_a: Vec<Vector3<f64>>,
    pub owner: Vec<u16>,
    pub base: Vec<Vector3<f64>>,
}

impl Boundary {
    /// Sample every solid. Points of one solid lying deeper than `depth`
    /// inside another are dropped (they can never reach fluid), and so are
    /// points closer than half a spacing to one already kept, so tanks made
    /// of overlapping walls get one clean shell.
    pub fn sample(solids: &[Solid], dx: f64, depth: f64, lattice_volume: f64) -> Boundary {
        Self::sample_with(solids, dx, depth, lattice_volume, depth)
    }

    /// [`Boundary::sample`] with the meshes' distance grids exact within
    /// `reach + 2 dx` of their surfaces instead of `depth + 2 dx` (the
    /// nucleation sites' wall region may be deeper than the kernel's
    /// support); `reach <= depth` changes nothing.
    pub fn sample_with(solids: &[Solid], dx: f64, depth: f64, lattice_volume: f64, reach: f64) -> Boundary {
        let shapes: Vec<Shape> = solids.iter().map(|s| Shape::from_scene(s, depth.max(reach), dx)).collect();
        let mut b = Boundary { shapes: shapes.clone(), ..Default::default() };
        let mut grid = super::hash::SpatialHash::new(0.5 * dx);
        for (si, shape) in shapes.iter().enumerate() {
            // A box lattice stretched to fit the box exactly holds cells a
            // little larger or smaller than dx^3; the volume follows.
            let (pts, cell) = shape.sample_shell(dx, depth);
            let volume = lattice_volume * cell / (dx * dx * dx);
            grid.build(&b.x);
            let mut added = Vec::new();
            for p in pts {
                let buried = shapes.iter().enumerate().any(|(o, s)| o != si && s.distance(&p) < -depth);
                if buried {
                    continue;
                }
                let mut close = false;
                grid.for_each_near(&p, |_, _| close = true);
                if !close {
                    added.push(p);
                }
            }
            for p in added {
                b.x.push(p);
                b.v.push(Vector3::zeros());
                b.volume.push(volume);
                b.owner.push(si as u16);
            }
        }
        if solids.iter().any(|s| s.motion.is_some()) {
            b.motions = solids.iter().map(|s| s.motion.clone()).collect();
            b.base.clone_from(&b.x);
            b.offset = vec![Vector3::zeros(); solids.len()];
            b.shape_v = vec![Vector3::zeros(); solids.len()];
            b.shape_a = vec![Vector3::zeros(); solids.len()];
            b.move_to(0.0);
        } else {
            b.owner.clear();
        }
        b
    }

    /// Whether any solid moves.
    pub fn moving(&self) -> bool {
        !self.motions.is_empty()
    }

    /// Put every moving solid where its motion has it at time `t`.
    pub fn move_to(&mut self, t: f64) {
        if !self.moving() {
            return;
        }
        for (k, m) in self.motions.iter().enumerate() {
            let (x, v, a) = m.as_ref().map(|m| m.at(t)).unwrap_or_default();
            self.offset[k] = Vector3::from(x);
            self.shape_v[k] = Vector3::from(v);
            self.shape_a[k] = Vector3::from(a);
        }
        for i in 0..self.x.len() {
            let o = self.owner[i] as usize;
            self.x[i] = self.base[i] + self.offset[o];
            self.v[i] = self.shape_v[o];
        }
    }

    /// Acceleration of boundary particle `i` (0 when nothing moves).
    pub fn accel(&self, i: usize) -> Vector3<f64> {
        if self.moving() {
            self.shape_a[self.owner[i] as usize]
        } else {
            Vector3::zeros()
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Signed distance to the nearest solid where it is now (infinite
    /// without solids).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.nearest(p).map_or(f64::INFINITY, |n| n.0)
    }

    /// Where solid `k` stands against where it was sampled (zero for a
    /// solid that does not move).
    pub fn offset_of(&self, k: usize) -> Vector3<f64> {
        self.offset.get(k).copied().unwrap_or_else(Vector3::zeros)
    }

    /// Signed distance to the nearest solid and that solid's index.
    pub fn nearest(&self, p: &Vector3<f64>) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        for (k, s) in self.shapes.iter().enumerate() {
            let q = if self.moving() { p - self.offset[k] } else { *p };
            let d = s.distance(&q);
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, k));
            }
        }
        best
    }

    /// Velocity of solid `k` now.
    pub fn velocity_of(&self, k: usize) -> Vector3<f64> {
        if self.moving() {
            self.shape_v[k]
        } else {
            Vector3::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance() {
        let s = Shape::Box { min: Vector3::new(0.0, 0.0, 0.0), max: Vector3::new(1.0, 2.0, 3.0) };
        assert!((s.distance(&Vector3::new(0.5, 1.0, 1.5)) + 0.5).abs() < 1e-12);
        assert!((s.distance(&Vector3::new(2.0, 1.0, 1.5)) - 1.0).abs() < 1e-12);
        assert!((s.distance(&Vector3::new(2.0, 3.0, 1.5)) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn overlapping_walls_give_one_shell() {
        let wall = |min: [f64; 3], max: [f64; 3], name: &str| Solid {
            name: name.into(),
            shape: ShapeKind::Box,
            min: Some(min),
            max: Some(max),
            center: None,
            radius: None,
            height: None,
            thickness: None,
            file: None,
            scale: None,
            translate: None,
            mesh: None,
            mesh_sha256: None,
            motion: None,
            nucleation: true,
        };
        let solids =
            vec![wall([-0.1, -0.1, 0.0], [1.0, 0.0, 0.1], "floor"), wall([-0.1, -0.1, 0.0], [0.0, 1.0, 0.1], "left")];
        let b = Boundary::sample(&solids, 0.02, 0.05, 1.0);
        for i in 0..b.len() {
            for j in 0..i {
                assert!((b.x[i] - b.x[j]).norm() >= 0.01 - 1e-12, "duplicate boundary particles");
            }
        }
        // Floor: 0.1 m thick, 0.05 m shell -> 3 layers of 55 x 5.
        assert!(b.len() > 3 * 50 * 5);
    }
}
