//! Rendering with POV-Ray: the frame's surfaces, bubbles and solids as
//! POV-Ray includes, the scene templates with their camera, lights,
//! materials and layers, and the compositing of the rendered layers.

pub mod composite;
pub mod looks;
pub mod mesh2;
pub mod solids;

// The render layers and template materials are the scene's, which checks
// `render.layers` and `render.materials` against them.
pub use crate::scene::{LAYERS, MATERIALS};

/// `[render]`'s camera and target: the given ones, or framing the box
/// `lo..hi` from the front (+z), a little above, so the box fills the
/// picture's width or height with a quarter to spare (froth's frame).
pub fn camera(r: &crate::scene::RenderSettings, lo: [f64; 3], hi: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let c = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
    let half = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]));
    let size = (half[0].max(half[2]).max(half[1] * r.width as f64 / r.height as f64)).max(1e-3);
    let dist = 1.25 * size / (0.5 * r.angle.to_radians()).tan() + half[2];
    let look = r.look_at.unwrap_or(c);
    let cam = r.camera.unwrap_or([c[0], c[1] + 0.45 * dist, c[2] + dist]);
    (cam, look)
}
