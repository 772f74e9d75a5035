//! Viscosity (docs/method.md#viscosity): Monaghan's artificial viscosity,
//! which keeps the explicit scheme stable (`solver.artificial_viscosity`),
//! and the liquids' own, `fluid.viscosity`, by the model the kernel family
//! takes ([`Laminar`]):
//! - [`morris`]: Morris et al. (1997), with the `cubic` and `wendland`
//!   kernels;
//! - [`muller`]: Müller et al. (2003)'s viscosity Laplacian, with the
//!   `paper` kernels.
//!
//! A model is a file here with a `fluid` and a `wall` term, called from
//! `forces::fluid_pair` and `forces::boundary_pair`, and a variant of
//! [`Laminar`] chosen in [`Laminar::for_scene`].

pub mod monaghan;
pub mod morris;
pub mod muller;

use crate::scene::KernelKind;

/// The liquids' viscosity model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Laminar {
    /// No fluid has a viscosity: the term is skipped.
    None,
    Morris,
    Muller,
}

impl Laminar {
    /// The model for a scene whose fluids are `viscous` (any
    /// `fluid.viscosity > 0`), with kernels `kernel`.
    pub fn for_scene(viscous: bool, kernel: KernelKind) -> Laminar {
        match (viscous, kernel) {
            (false, _) => Laminar::None,
            (true, KernelKind::Paper) => Laminar::Muller,
            (true, _) => Laminar::Morris,
        }
    }
}
