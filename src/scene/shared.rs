//! Names and values the scene's checks and defaults share with the layers
//! above: the render layers and template materials, the solver's
//! neighbour-list skin and the default foam liquid fraction. Each is
//! defined here, once; the renderer, the solver and the bubbles use these.

/// The layers rendered apart, with their ids in the templates' `Put`
/// macro (`Layer` 0 is the beauty pass, 9 the id mask).
pub const LAYERS: &[&str] = &["liquid", "bubbles", "glass"];

/// The templates' materials (`templates/materials.inc`, `M_<Name>`).
pub const MATERIALS: &[&str] = &["water", "ink", "oil", "ale", "stout", "glass", "bubble_wet", "bubble_dry", "matte"];

/// The material of a liquid mesh coloured by its mass fractions: each
/// vertex's texture blended from the fluids' looks (`[fluid.look]`).
pub const MIXTURE: &str = "mixture";

/// Verlet skin of the solver's neighbour lists as a fraction of the
/// support radius (measured in docs/design/neighbour-lists.md: the lists
/// are then rebuilt every few steps).
pub const SOLVER_SKIN: f64 = 0.15;

/// Liquid volume fraction of foam by default (a fresh beer head holds
/// 10-25% liquid, a drained foam a few percent).
pub const DEFAULT_FOAM_LIQUID: f64 = 0.1;
