//! Pressure schemes.

pub mod dfsph;
