//! The scene's solids as closed, outward-wound triangle meshes, for
//! rendering the glass, the tank and the moving objects.
//!
//! A rendered solid must be the solid the liquid was simulated against, or
//! the liquid would float off the glass's floor or cut into its wall: every
//! mesh here is built from the same keys and the same reading of them as
//! `sph::boundary::Shape` (a box exactly `min..max`; a glass's `radius` and
//! `height` the inside, above the inside floor at `center`, with walls and
//! floor `thickness` thick), and its vertices lie on that shape's surface.
//! Round walls are polygons inscribed in the true circle, so the facets lie
//! a little inside (a relative sagitta of `1 - cos(pi / segments)`, 0.12 %
//! at 64 segments); smooth shading hides the facets, not that sagitta.
//!
//! Meshes are in the solid's rest position (the scene's coordinates, no
//! `motion` offset): a template moves a moving solid by translating it.
//! Closed and consistently wound, they are true solids for POV-Ray
//! (`inside_vector`), as refraction (`interior { ior 1.5 }`) needs.

use crate::geometry::{box_mesh, lathe, TriMesh};
use crate::scene::{Scene, ShapeKind, Solid};

/// Fewest segments around a round solid: fewer is not a closed shell.
const MIN_SEGMENTS: usize = 3;

/// The solid `solid` as a closed mesh, outward-wound, `segments` around its
/// round walls (at least 3). A glass without `thickness` is one support
/// radius thick as for the default `[solver]`; its scene's own solver may
/// differ, so use [`solid_mesh_in`] for a scene's solids. A solid missing a key its shape
/// needs (which `scene::check` rejects) reads it as zero, as
/// `Shape::from_scene` does; a mesh solid without its loaded mesh is empty.
pub fn solid_mesh(solid: &Solid, segments: usize) -> TriMesh {
    let segments = segments.max(MIN_SEGMENTS);
    let v = |a: Option<[f64; 3]>| a.unwrap_or_default();
    match solid.shape {
        ShapeKind::Box => box_mesh(v(solid.min), v(solid.max)),
        ShapeKind::Cylinder => {
            let (r, h) = (solid.radius.unwrap_or(0.0), solid.height.unwrap_or(0.0));
            lathe(&[[0.0, 0.0], [r, 0.0], [r, h], [0.0, h]], segments).translated(v(solid.center))
        }
        ShapeKind::Glass => {
            let (r, h) = (solid.radius.unwrap_or(0.0), solid.height.unwrap_or(0.0));
            let t = solid.thickness.unwrap_or_else(|| {
                let sv = crate::scene::Solver::default();
                sv.support * sv.spacing
            });
            if !(t > 0.0 && r > 0.0) {
                // Not a shell (rejected by `scene::check`): nothing to draw.
                return TriMesh::default();
            }
            // Outer base, outer wall, rim, inner wall, inner floor: the
            // profile runs outward along the bottom, so the lathe winds it
            // outward.
            let profile = [[0.0, -t], [r + t, -t], [r + t, h], [r, h], [r, 0.0], [0.0, 0.0]];
            lathe(&profile, segments).translated(v(solid.center))
        }
        ShapeKind::Mesh => {
            let mut m = solid.mesh.as_deref().cloned().unwrap_or_default();
            // An OBJ may be wound inward; the simulation takes its inside
            // from crossing parity, which ignores winding, so flipping it
            // outward is the same solid.
            if crate::geometry::mesh::volume(&m.vertices, &m.triangles) < 0.0 {
                for t in &mut m.triangles {
                    t.swap(1, 2);
                }
            }
            m
        }
    }
}

/// [`solid_mesh`] of one of `scene`'s solids, with a glass's default
/// thickness filled in as the simulation does: one kernel support radius,
/// `solver.support * solver.spacing`.
pub fn solid_mesh_in(scene: &Scene, solid: &Solid, segments: usize) -> TriMesh {
    if solid.shape == ShapeKind::Glass && solid.thickness.is_none() {
        let mut s = solid.clone();
        s.thickness = Some(scene.solver.support * scene.solver.spacing);
        return solid_mesh(&s, segments);
    }
    solid_mesh(solid, segments)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::boundary::Shape;
    use nalgebra::Vector3;
    use std::f64::consts::PI;

    fn solid(shape: ShapeKind) -> Solid {
        Solid {
            name: "s".into(),
            shape,
            min: None,
            max: None,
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
        }
    }

    fn volume(m: &TriMesh) -> f64 {
        crate::geometry::mesh::volume(&m.vertices, &m.triangles)
    }

    /// Closed, outward, and every vertex within `tol` of the simulated
    /// shape's surface; returns the volume.
    fn check(s: &Solid, m: &TriMesh, support: f64, dx: f64, tol: f64) -> f64 {
        assert!(!m.triangles.is_empty(), "{:?}", s.shape);
        assert_eq!(m.open_edges(), 0, "{:?} closed", s.shape);
        let vol = volume(m);
        assert!(vol > 0.0, "{:?} outward: volume {vol}", s.shape);
        let shape = Shape::from_scene(s, support, dx);
        for v in &m.vertices {
            let d = shape.distance(&Vector3::from(*v));
            assert!(d.abs() < tol, "{:?}: vertex {v:?} is {d} m off the surface", s.shape);
        }
        vol
    }

    #[test]
    fn a_box_is_exactly_min_to_max() {
        let mut s = solid(ShapeKind::Box);
        (s.min, s.max) = (Some([-0.03, -0.03, -0.03]), Some([0.23, 0.0, 0.15]));
        let m = solid_mesh(&s, 64);
        assert_eq!((m.vertices.len(), m.triangles.len()), (8, 12));
        let vol = check(&s, &m, 0.02, 0.01, 1e-15);
        assert!((vol - 0.26 * 0.03 * 0.18).abs() < 1e-15, "{vol}");
        let (lo, hi) = (s.min.unwrap(), s.max.unwrap());
        for a in 0..3 {
            assert_eq!(m.vertices.iter().map(|v| v[a]).fold(f64::INFINITY, f64::min), lo[a]);
            assert_eq!(m.vertices.iter().map(|v| v[a]).fold(f64::NEG_INFINITY, f64::max), hi[a]);
        }
    }

    #[test]
    fn a_cylinder_is_closed_outward_and_on_its_surface() {
        let mut s = solid(ShapeKind::Cylinder);
        (s.center, s.radius, s.height) = (Some([0.1, 0.02, -0.05]), Some(0.03), Some(0.08));
        let m = solid_mesh(&s, 64);
        let vol = check(&s, &m, 0.02, 0.01, 1e-12);
        let exact = PI * 0.03 * 0.03 * 0.08;
        assert!((vol / exact - 1.0).abs() < 0.01, "{vol} vs {exact}");
        // Too few segments are raised to a closed minimum.
        assert_eq!(solid_mesh(&s, 0).open_edges(), 0);
    }

    #[test]
    fn a_glass_is_the_simulated_shell() {
        let mut s = solid(ShapeKind::Glass);
        (s.center, s.radius, s.height, s.thickness) = (Some([0.05, 0.01, 0.02]), Some(0.035), Some(0.1), Some(0.004));
        let m = solid_mesh(&s, 64);
        let vol = check(&s, &m, 0.02, 0.01, 1e-12);
        let (r, h, t) = (0.035, 0.1, 0.004);
        let exact = PI * (r + t) * (r + t) * (h + t) - PI * r * r * h;
        assert!((vol / exact - 1.0).abs() < 0.01, "{vol} vs {exact}");
        // The inside floor is at `center`, the outer base a thickness lower,
        // the rim at the inside height.
        let ys: Vec<f64> = m.vertices.iter().map(|v| v[1]).collect();
        assert!(ys.contains(&(0.0 + 0.01)) && ys.contains(&(-t + 0.01)) && ys.contains(&(h + 0.01)));
        assert!(ys.iter().all(|&y| (-t + 0.01..=h + 0.01).contains(&y)));
        // Points just inside the inner and outer walls are outside and
        // inside the simulated shell, as the mesh says.
        let shape = Shape::from_scene(&s, 0.02, 0.01);
        assert!(shape.distance(&Vector3::new(0.05 + r - 1e-4, 0.05, 0.02)) > 0.0);
        assert!(shape.distance(&Vector3::new(0.05 + r + 1e-4, 0.05, 0.02)) < 0.0);
    }

    #[test]
    fn a_glass_without_thickness_takes_the_scenes_support_radius() {
        let text = "[scene]\nname = \"g\"\nframes = 1\n\n[solver]\nspacing = 0.004\nsupport = 2.5\n\n\
                    [[fluid]]\nname = \"water\"\ndensity = 1000.0\n\n[[fluid.box]]\n\
                    min = [-0.02, 0.0, -0.02]\nmax = [0.02, 0.05, 0.02]\n\n\
                    [[solid]]\nname = \"glass\"\nshape = \"glass\"\ncenter = [0.0, 0.0, 0.0]\n\
                    radius = 0.035\nheight = 0.1\n";
        let scene = crate::scene::load_str("g.toml", text, None, &[]).unwrap().scene;
        let s = &scene.solids[0];
        // The simulation's reading: support = kernel support radius.
        let (dx, support) = (scene.solver.spacing, scene.solver.support * scene.solver.spacing);
        let m = solid_mesh_in(&scene, s, 32);
        check(s, &m, support, dx, 1e-12);
        let lowest = m.vertices.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        assert!((lowest + 0.01).abs() < 1e-15, "{lowest}");
        // Alone, the default solver's: 2 x 10 mm.
        let lowest = solid_mesh(s, 32).vertices.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        assert!((lowest + 0.02).abs() < 1e-15, "{lowest}");
        let mut bad = s.clone();
        bad.radius = Some(-1.0);
        assert!(solid_mesh(&bad, 32).triangles.is_empty());
    }

    #[test]
    fn a_mesh_solid_is_its_loaded_mesh_wound_outward() {
        let mut s = solid(ShapeKind::Mesh);
        assert!(solid_mesh(&s, 16).triangles.is_empty(), "no mesh loaded: empty, no panic");
        let mut inward = box_mesh([0.0, 0.0, 0.0], [0.1, 0.05, 0.08]);
        for t in &mut inward.triangles {
            t.swap(0, 1);
        }
        assert!(volume(&inward) < 0.0);
        s.mesh = Some(std::sync::Arc::new(inward.clone()));
        let m = solid_mesh(&s, 16);
        assert_eq!(m.vertices, inward.vertices);
        // The distance grid (spacing dx / 2) is exact on flat faces, off by
        // up to a quarter cell along creases: corners and edges.
        let vol = check(&s, &m, 0.02, 0.01, 0.3 * 0.005);
        assert!((vol - 0.1 * 0.05 * 0.08).abs() < 1e-15);
    }
}
