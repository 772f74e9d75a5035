//! froth: render caches of mixing liquids, bubbles and foam.
//!
//! Data flows one way: `scene` -> `stages::simulate` (using `sph`) -> cache
//! files (`formats`) -> later stages. `main.rs` only parses arguments.
//! `geometry` (shapes, meshes, distances) sits below every other module.

pub mod bubbles;
pub mod forces;
pub mod formats;
pub mod geometry;
pub mod mixing;
pub mod pressure;
pub mod preview;
pub mod render;
pub mod scene;
pub mod solver;
pub mod sph;
pub mod stages;
pub mod surface;
pub mod validate;
pub mod volume;
