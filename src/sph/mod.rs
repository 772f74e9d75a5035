//! Weakly compressible SPH: kernels, spatial hashing, boundary particles,
//! equations of state, forces, surface tension and the time-stepping solver.

pub mod boundary;
pub mod dfsph;
pub mod domain;
pub mod emitter;
pub mod eos;
pub mod forces;
pub mod hash;
pub mod kernel;
pub mod sdf;
pub mod solver;
pub mod tension;

pub use solver::{SimError, Solver};
