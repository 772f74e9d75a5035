//! Solid boundaries as boundary particles (Akinci et al. 2012).
//!
//! A solid is anything with a signed distance (negative inside): it is
//! sampled on a lattice of the fluid spacing in a shell one support radius
//! thick under its surface, so a fluid particle next to a wall sees a full
//! kernel of fluid plus boundary, and cannot leak through. Each boundary
//! particle carries a volume `V_b`; it stands for fluid of the neighbour's
//! own density in the density sum (`rho_i = rho_f / (1 - sum_b V_b W_ib)`)
//! and carries a pressure extrapolated from the fluid around it (Adami et
//! al. 2012) in the symmetric pressure force (see `forces.rs`). Lattice-sampled shells use the lattice volume
//! `1 / sum W`; a later sampler for thin or irregular surfaces (meshes) can
//! use Akinci's `V_b = 1 / sum_k W_bk` over its own neighbours instead.
//! Boundary particles carry a velocity so moving solids can be added
//! without changing the force code.

use crate::scene::{ShapeKind, Solid};
use nalgebra::Vector3;

/// A solid's geometry.
#[derive(Debug, Clone)]
pub enum Shape {
    Box { min: Vector3<f64>, max: Vector3<f64> },
}

impl Shape {
    pub fn from_scene(s: &Solid) -> Shape {
        match s.shape {
            ShapeKind::Box => Shape::Box { min: Vector3::from(s.min), max: Vector3::from(s.max) },
        }
    }

    /// Signed distance, negative inside.
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        match self {
            Shape::Box { min, max } => {
                let c = (min + max) * 0.5;
                let e = (max - min) * 0.5;
                let d = (p - c).abs() - e;
                let outside = Vector3::new(d.x.max(0.0), d.y.max(0.0), d.z.max(0.0)).norm();
                outside + d.max().min(0.0)
            }
        }
    }

    /// Lattice sample points (spacing `dx`) inside, within `depth` of the surface.
    pub fn sample_shell(&self, dx: f64, depth: f64) -> Vec<Vector3<f64>> {
        let mut out = Vec::new();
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
        }
        out
    }
}

/// All boundary particles of a scene.
#[derive(Debug, Default, Clone)]
pub struct Boundary {
    pub shapes: Vec<Shape>,
    pub x: Vec<Vector3<f64>>,
    pub v: Vec<Vector3<f64>>,
    pub volume: Vec<f64>,
    /// Index of the solid each particle samples.
    pub solid: Vec<u16>,
}

impl Boundary {
    /// Sample every solid. Points of one solid lying deeper than `depth`
    /// inside another are dropped (they can never reach fluid), and so are
    /// points closer than half a spacing to one already kept, so tanks made
    /// of overlapping walls get one clean shell.
    pub fn sample(solids: &[Solid], dx: f64, depth: f64, lattice_volume: f64) -> Boundary {
        let shapes: Vec<Shape> = solids.iter().map(Shape::from_scene).collect();
        let mut b = Boundary { shapes: shapes.clone(), ..Default::default() };
        let mut grid = super::hash::SpatialHash::new(0.5 * dx);
        for (si, shape) in shapes.iter().enumerate() {
            let pts = shape.sample_shell(dx, depth);
            grid.build(&b.x);
            let mut added = Vec::new();
            for p in pts {
                let buried = shapes.iter().enumerate().any(|(o, s)| o != si && s.distance(&p) < -depth);
                if buried {
                    continue;
                }
                let mut close = false;
                grid.for_each_near(&b.x, &p, |_, _| close = true);
                if !close {
                    added.push(p);
                }
            }
            for p in added {
                b.x.push(p);
                b.v.push(Vector3::zeros());
                b.volume.push(lattice_volume);
                b.solid.push(si as u16);
            }
        }
        b
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Signed distance to the nearest solid (infinite without solids).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.shapes.iter().map(|s| s.distance(p)).fold(f64::INFINITY, f64::min)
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
        let wall =
            |min: [f64; 3], max: [f64; 3], name: &str| Solid { name: name.into(), shape: ShapeKind::Box, min, max };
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
