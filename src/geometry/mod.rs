//! Geometry: the plain shapes and meshes every other layer builds on, and
//! their distances. It imports nothing else of froth.
//!
//! `blocks` holds the keys of sparse lattices cut into blocks, `distance`
//! the signed distances of the analytic solids (box, upright cylinder, open
//! glass), `triangle` the distance from a point to a triangle, `trimesh`
//! the closed triangle meshes of solids (and the boxes and lathed profiles
//! they are built from), `mesh` the attributed meshes the surface stage
//! makes and the formats write, and the enclosed volume of a triangle mesh,
//! `noise` a deterministic hash noise, `obj` the solids' OBJ files read into
//! triangle meshes.

pub mod blocks;
pub mod distance;
pub mod mesh;
pub mod noise;
pub mod obj;
pub mod triangle;
pub mod trimesh;

pub use distance::{box_distance, cylinder_distance, glass_distance};
pub use mesh::Mesh;
pub use noise::uniform;
pub use triangle::{point_triangle_d2, point_triangle_distance};
pub use trimesh::{box_mesh, lathe, TriMesh};
