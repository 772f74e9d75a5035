//! Weakly compressible SPH (Becker & Teschner 2007), the default pressure
//! scheme (`solver.method = "wcsph"`; docs/method.md#wcsph).
//!
//! The density is the number-density sum (Solenthaler & Pajarola 2008),
//! `rho_i = m_i sum_j W_ij`, so fluids of different rest density meet
//! without a spurious pressure jump. Boundary particles count as fluid of
//! the particle's own density: `rho = rho_f + rho sum_b V_b W_ib`, so
//! `rho = rho_f / (1 - sum_b V_b W_ib)` (the sum is at most about 0.75, a
//! particle in a corner). The pressure is the equation of state's,
//! `p = B ((rho / rho0)^gamma - 1)`, `B = rho0 c^2 / gamma` (Tait; or the
//! `linear` EOS), and the force pass applies it as
//! `a_i = -sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij`
//! (`forces::pressure`). The walls carry the pressure Adami et al. (2012)
//! extrapolate from the fluid around them (`forces::boundary`).
//!
//! The step is explicit, so the Courant limit counts the speed of sound:
//! `dt <= cfl h / (c + v)`.

use super::{PressureScheme, State, View};
use crate::forces::boundary::boundary_pressure;
use crate::scene::KernelKind;
use crate::sph::eos::Eos;
use crate::sph::hash::CHUNK;
use crate::sph::kernel::{CUBIC, PAPER, WENDLAND};
use nalgebra::Vector3;
use rayon::prelude::*;

/// WCSPH's wall pressures (its only state).
#[derive(Debug, Clone, Default)]
pub struct Wcsph {
    /// By boundary index, and of the active walls in their order.
    bpress: Vec<f64>,
    bvals: Vec<f64>,
}

impl Wcsph {
    /// Fluid density sums and boundary volume sums, per particle.
    fn sums<const K: u8>(view: &View, rho: &mut [f64], bsum: &mut [f64]) {
        let (k, x, fl, mass) = (view.kernel, view.x, view.fluid, view.fluid_mass);
        let (nbr, bnbr, bx, bvol) = (view.nbr, view.bnbr, &view.boundary.x, &view.boundary.volume);
        let dom = view.domain;
        rho.par_iter_mut().zip(bsum.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(|(i, (rho, bs))| {
            let xi = x[i];
            let mut sum = 0.0;
            for &j in nbr.of(i) {
                sum += k.w2k::<K>(dom.delta(&xi, &x[j as usize]).norm_squared());
            }
            *rho = mass[fl[i] as usize] * sum;
            let mut b = 0.0;
            for &j in bnbr.of(i) {
                let j = j as usize;
                b += bvol[j] * k.w2k::<K>(dom.delta(&xi, &bx[j]).norm_squared());
            }
            *bs = b;
        });
    }
}

impl PressureScheme for Wcsph {
    fn name(&self) -> &'static str {
        "wcsph"
    }

    fn density(&mut self, view: &View, rho: &mut [f64], bsum: &mut [f64]) {
        match view.kernel.kind {
            KernelKind::Cubic => Self::sums::<CUBIC>(view, rho, bsum),
            KernelKind::Wendland => Self::sums::<WENDLAND>(view, rho, bsum),
            KernelKind::Paper => Self::sums::<PAPER>(view, rho, bsum),
        }
    }

    #[inline]
    fn state(&self, _i: usize, rho: &mut f64, bsum: f64, eos: &Eos, _mass: f64) -> State {
        *rho /= (1.0 - bsum).max(0.25);
        let p = eos.pressure(*rho);
        State { pressure: p, sound: eos.sound_speed(*rho), force: p }
    }

    /// Adami et al.'s pressure of every boundary particle with fluid in
    /// reach.
    fn walls(&mut self, view: &View, pressure: &[f64], rho: &[f64], gravity: &Vector3<f64>) {
        self.bpress.resize(view.boundary.len(), 0.0);
        if view.bactive.is_empty() {
            return;
        }
        let (k, dom, x, bnd) = (view.kernel, view.domain, view.x, view.boundary);
        let (bc, brev, moving) = (view.bcount, view.brev, bnd.moving());
        self.bvals.resize(view.bactive.len(), 0.0);
        self.bvals.par_iter_mut().zip(view.bactive.par_iter()).with_min_len(CHUNK).for_each(|(out, &b)| {
            let b = b as usize;
            let fl = brev[bc[b] as usize..bc[b + 1] as usize].iter().map(|&f| {
                let f = f as usize;
                (x[f], pressure[f], rho[f])
            });
            // A wall accelerating at a_b pushes like gravity g - a_b.
            let ge = if moving { gravity - bnd.accel(b) } else { *gravity };
            *out = boundary_pressure(k, &dom, &ge, &bnd.x[b], fl);
        });
        for (&b, &v) in view.bactive.iter().zip(&self.bvals) {
            self.bpress[b as usize] = v;
        }
    }

    fn wall_pressure(&self) -> &[f64] {
        &self.bpress
    }
}
