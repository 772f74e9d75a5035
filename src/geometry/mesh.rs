//! The attributed triangle mesh of a liquid's surface: positions, normals,
//! velocities and mass fractions per vertex. `surface` makes it, `formats`
//! writes and reads it.

/// An indexed triangle mesh with per-vertex attributes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub pos: Vec<[f64; 3]>,
    /// Unit vertex normals (area-weighted face normals).
    pub normal: Vec<[f32; 3]>,
    /// Liquid velocity at the vertex (m/s).
    pub velocity: Vec<[f32; 3]>,
    /// Per fluid (in scene order), the interpolated mass fraction.
    pub fractions: Vec<(String, Vec<f32>)>,
    pub tris: Vec<[u32; 3]>,
}
