//! The attributed triangle mesh of a liquid's surface: positions, normals,
//! velocities and mass fractions per vertex. `surface` makes it, `formats`
//! writes and reads it. Also the volume any closed triangle mesh encloses.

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

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Enclosed volume (divergence theorem; positive for outward orientation).
pub fn volume(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            let x = cross(b, c);
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2]
        })
        .sum::<f64>()
        / 6.0
}
