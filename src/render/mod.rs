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
