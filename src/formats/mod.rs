//! File formats: the particle cache (PLY), the resume state, mesh frames
//! (OBJ and PLY), OpenVDB volumes (`.vdb`, the adaptor to `crates/vdb`),
//! atomic writes.

pub mod atomic;
pub mod bubbles;
pub mod mesh;
pub mod obj_mesh;
pub mod particles;
pub mod state;
pub mod vdb;
