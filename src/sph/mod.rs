//! The SPH core: kernels, spatial hashing and neighbour lists, periodic
//! domains, boundary particles, equations of state, emitters and signed
//! distances. Everything here is shared by the force terms
//! ([`crate::forces`]), the pressure schemes ([`crate::pressure`]) and the
//! solver that steps them ([`crate::solver`]), and imports none of them.

pub mod boundary;
pub mod domain;
pub mod emitter;
pub mod eos;
pub mod hash;
pub mod kernel;
pub mod particles;
pub mod sdf;
