//! Rendering with POV-Ray: the frame's surfaces, bubbles and solids as
//! POV-Ray includes, the scene templates with their camera, lights,
//! materials and layers, and the compositing of the rendered layers.

pub mod composite;
pub mod mesh2;
pub mod solids;

/// The layers rendered apart, with their ids in the templates' `Put`
/// macro (`Layer` 0 is the beauty pass, 9 the id mask).
pub const LAYERS: &[&str] = &["liquid", "bubbles", "glass"];

/// The templates' materials (`templates/materials.inc`, `M_<Name>`).
pub const MATERIALS: &[&str] = &["water", "ink", "oil", "ale", "stout", "glass", "bubble_wet", "bubble_dry", "matte"];
