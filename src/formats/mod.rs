//! File formats: the particle and bubble caches (PLY), the resume state,
//! mesh frames (OBJ and PLY), OBJ solids, OpenVDB volumes (`.vdb`, the
//! adaptor to `crates/vdb`), POV-Ray `df3` density grids, preview pictures
//! (PNG with text chunks, GIF), atomic writes. `ply` is the PLY header and
//! body code and the error the three PLY formats share.

pub mod atomic;
pub mod bubbles;
pub mod df3;
pub mod mesh;
pub mod obj_mesh;
pub mod particles;
pub mod picture;
pub mod ply;
pub mod state;
pub mod vdb;
