//! Quick-look pictures of particles without a renderer: a pinhole or
//! orthographic [`camera`], splats and bubble rings drawn through a
//! z-buffer ([`raster`]), the solids' line drawings ([`outline`]), the fluid palette and attribute colour map
//! ([`color`]), and the colour bar, legend and caption ([`text`]).
//! `stages::preview` turns cache frames into these pictures; nothing here
//! reads a file but the font.

pub mod camera;
pub mod color;
pub mod outline;
pub mod raster;
pub mod text;

pub use camera::{Camera, Projection};
pub use outline::Outline;
pub use raster::{draw, Ring, Splat};
