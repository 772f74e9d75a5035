//! File formats: the particle cache (PLY), the resume state, atomic writes.

pub mod atomic;
pub mod particles;
pub mod state;
