//! Divergence-free SPH (Bender & Koschier 2015, 2017), the implicit
//! pressure solver of `solver.method = "dfsph"`.
//!
//! Weakly compressible SPH must step below `0.4 h / c` with a speed of sound
//! ten times the flow's; DFSPH solves for the pressure that keeps the
//! density at rest instead, so its step is limited by the flow speed alone
//! (`0.4 h / v_max`), about ten times longer.
//!
//! Number-density form (Solenthaler & Pajarola 2008, as the WCSPH density),
//! so liquids of different rest density meet without a pressure jump: a
//! particle of mass `m_i` has
//! `delta_i = sum_j W_ij + delta0_i sum_b V_b W_ib`, `delta0_i = rho0_i / m_i`,
//! `rho_i = m_i delta_i` (a boundary particle of volume `V_b` counts as fluid
//! at the particle's rest density, Akinci et al. 2012). With
//! `kappa_i = p_i / delta_i^2` the pressure acceleration is
//! `a_i = -(1 / m_i) [sum_j (kappa_i + kappa_j) grad W_ij + delta0_i sum_b V_b (kappa_i + kappa_b) grad W_ib]`
//! (pairwise antisymmetric between fluid particles; `kappa_b` of the walls
//! below).
//!
//! A step (`Solver::advance_to`):
//! 1. divergence solve: impulses that make `D delta_i / Dt <= 0` for the
//!    current velocities (only particles with a full neighbourhood, so free
//!    surfaces may expand);
//! 2. non-pressure forces and the step `dt`;
//! 3. `v* = v + dt a`;
//! 4. density solve: `kappa` so that the predicted
//!    `delta_i + dt D delta_i / Dt (v*)` is at most `delta0_i`;
//! 5. `x += dt v*`.
//!
//! Both solves are Jacobi iterations (the density solve optionally
//! Chebyshev-accelerated, `Chebyshev` below) whose diagonal is exact for one
//! particle's own unknown: pressure on `i` alone changes its predicted
//! `delta_i` by `-dt^2 kappa_i / alpha_i`, with
//! `1 / alpha_i = |g_i|^2 / m_i + sum_j |grad W_ij|^2 / m_j` and
//! `g_i = sum_j grad W_ij + delta0_i sum_b V_b grad W_ib`, floored at half
//! a full lattice's value (a particle driven into a wall, whose boundary
//! gradients cancel, would otherwise get a huge factor). Compression only
//! is corrected (`kappa >= 0`, no tensile pull at free surfaces). The
//! divergence solve starts from half the last step's impulses (warm start,
//! kept within a frame only, so a run resumed from a frame's state continues
//! bit for bit); the density solve starts from zero, or with
//! `dfsph.warm_start` from half the last step's pressure on the particles
//! that are compressing (with `dfsph.chebyshev`, which can take pressure
//! back: 0.8 of it on every particle that had some).
//!
//! Walls: a boundary particle carries the value extrapolated from the fluid
//! around it (Adami et al. 2012, as the WCSPH walls), with the hydrostatic
//! part in the density solve. Mirroring each particle's own pressure onto
//! the wall (Akinci; Bender & Koschier) was measured first: it carries no
//! pressure gradient along a wall, and liquid at the vertical edges of a
//! still tank slid down at 0.3 m/s. Only particles whose constraint acted in
//! the round feel the walls (pushing every one threw lone drops on a glass
//! out at 15 m/s). Compression already present is taken out over
//! `relax_time` (`10 h / c`), not in one step.
//!
//! Measured limits (`tests/dfsph.rs`, docs/design/dfsph.md): a step
//! over `0.1 sqrt(h / g)` lets a column at rest bounce (the solver adds that
//! limit), a full warm start of the density solve makes it boil, and a still tank
//! keeps sloshing at about 0.07 m/s (an ignored test).
//!
//! Every sum is a gather over the particle's own list, and the error means
//! are summed in fixed chunks combined in order, so the result does not
//! depend on the thread count.

use super::pairs::PairCache;
use super::{Counts, PressureScheme, State, StepHint, View};
use crate::forces::Local;
use crate::scene::{Dfsph as Settings, KernelKind, Solver as SolverSettings};
use crate::sph::eos::Eos;
use crate::sph::kernel::{Kernel, CUBIC, PAPER, WENDLAND};
use nalgebra::Vector3;
use rayon::prelude::*;

mod factors;
mod solves;
mod walls;

use walls::WallWeights;

/// DFSPH's per-particle buffers and settings.
#[derive(Debug, Clone)]
pub struct Dfsph {
    pub settings: Settings,
    /// The time over which existing compression is removed (`10 h / c`:
    /// the flow crosses a smoothing length in it at a tenth of c).
    pub relax_time: f64,
    alpha: Vec<f64>,
    full: Vec<bool>,
    /// The density solve's total `kappa` of the last step (its pressure is
    /// `kappa delta^2`).
    pub kappa: Vec<f64>,
    /// The divergence solve's total impulse `dt kappa_v` of the last step.
    kappa_v: Vec<f64>,
    /// Both solves' impulses summed over the frame so far, the time they
    /// span, and when each particle came in (an emitted one later than the
    /// frame's start): the pressure reported is their mean.
    impulse: Vec<f64>,
    elapsed: f64,
    born: Vec<f64>,
    incr: Vec<f64>,
    grads: PairCache,
    walls: WallWeights,
    counts: Counts,
}

#[inline(always)]
fn grad<const K: u8>(k: &Kernel, d: Vector3<f64>) -> Vector3<f64> {
    d * k.fk::<K>(d.norm())
}

/// Rest number density of particle `i`.
#[inline(always)]
fn delta0(l: &Local) -> f64 {
    l.rho0 / l.mass
}

impl Dfsph {
    pub fn new(settings: Settings, relax_time: f64) -> Dfsph {
        Dfsph {
            settings,
            relax_time,
            alpha: Vec::new(),
            full: Vec::new(),
            kappa: Vec::new(),
            kappa_v: Vec::new(),
            impulse: Vec::new(),
            elapsed: 0.0,
            born: Vec::new(),
            incr: Vec::new(),
            grads: PairCache::default(),
            walls: WallWeights::default(),
            counts: Counts::default(),
        }
    }

    /// Forget the warm start and the frame's impulses (a new frame).
    pub fn reset(&mut self) {
        self.kappa.clear();
        self.kappa_v.clear();
        self.impulse.clear();
        self.elapsed = 0.0;
        self.born.clear();
    }

    /// Particles removed (`keep` false): the warm start is forgotten, the
    /// frame's impulses of the particles kept stay.
    pub fn retain(&mut self, keep: &[bool]) {
        let (impulse, born) = (std::mem::take(&mut self.impulse), std::mem::take(&mut self.born));
        // Particles emitted this step are in `keep` but not yet here: `fit`
        // appends those kept.
        if impulse.len() <= keep.len() && born.len() == impulse.len() {
            self.impulse = impulse.iter().zip(keep).filter(|(_, &k)| k).map(|(s, _)| *s).collect();
            self.born = born.iter().zip(keep).filter(|(_, &k)| k).map(|(b, _)| *b).collect();
        }
        self.kappa.clear();
        self.kappa_v.clear();
    }

    /// Particles appended at the end (an emitter) start with no pressure.
    fn fit(&mut self, n: usize) {
        if self.kappa.len() > n || self.impulse.len() > n {
            self.reset();
        }
        self.kappa.resize(n, 0.0);
        self.kappa_v.resize(n, 0.0);
        self.impulse.resize(n, 0.0);
        self.born.resize(n, self.elapsed);
    }

    /// The pressure `kappa delta^2` of particle `i`, the mean over the
    /// frame so far of both solves' impulses (0 before the first step).
    /// Neither solve's last value alone is the pressure: both push, and a
    /// solve stops at its tolerance, so a short step (a frame ends on two
    /// of them) can end with little pressure. The settled full-resolution
    /// ale's last density solve of a frame read 0.47 of the hydrostatic
    /// gradient (docs/design/dfsph.md).
    pub fn pressure(&self, i: usize, rho: f64, mass: f64) -> f64 {
        let delta = rho / mass;
        match (self.impulse.get(i), self.born.get(i)) {
            (Some(s), Some(b)) if self.elapsed > *b => s / (self.elapsed - b) * delta * delta,
            _ => 0.0,
        }
    }
}

impl Dfsph {
    /// DFSPH for the scene's `[solver.dfsph]`, with the relaxation time `10
    /// h / c` for the top speed of sound `c_max`.
    pub fn for_scene(settings: &SolverSettings, kernel: &Kernel, c_max: f64) -> Dfsph {
        Dfsph::new(settings.dfsph.unwrap_or_default(), 10.0 * kernel.h / c_max.max(1e-300))
    }

    /// The step must also keep the fall under gravity in one step to 1% of
    /// h: `0.1 sqrt(h / g)` (measured: a column at rest bounces at `0.19
    /// sqrt(h / g)` and settles at 0.13). Infinite without gravity.
    fn fall_limit(h: f64, gravity: &Vector3<f64>) -> f64 {
        let g = gravity.norm();
        if g > 0.0 {
            0.1 * (h / g).sqrt()
        } else {
            f64::INFINITY
        }
    }
}

impl PressureScheme for Dfsph {
    fn name(&self) -> &'static str {
        "dfsph"
    }

    /// An incompressible solver starts from the uncompressed lattice.
    fn starts_compressed(&self) -> bool {
        false
    }

    /// The step moves a pour's stream past the drift limit every step, so
    /// the lists are refreshed in part, in ascending index.
    fn refreshes_lists_in_part(&self) -> bool {
        true
    }

    fn reads_rest_state(&self) -> bool {
        true
    }

    /// The warm starts live within one frame, so a resumed run (which
    /// starts a frame from its saved state) takes the same steps.
    fn begin_frame(&mut self) {
        self.reset();
    }

    /// The density sums and the solves' factors and gradients in one pass
    /// over the lists (`factors`).
    fn density(&mut self, view: &View, rho: &mut [f64], bsum: &mut [f64]) {
        match view.kernel.kind {
            KernelKind::Cubic => self.factors::<CUBIC>(view, rho, bsum),
            KernelKind::Wendland => self.factors::<WENDLAND>(view, rho, bsum),
            // `check` rejects DFSPH with the paper's mixed kernels.
            KernelKind::Paper => self.factors::<PAPER>(view, rho, bsum),
        }
    }

    /// A boundary particle is fluid at rest density (Akinci), the additive
    /// form the constraint is written in; the force pass gets no pressure
    /// (the solves apply it), and the artificial viscosity keeps the EOS's
    /// sound speed.
    #[inline]
    fn state(&self, i: usize, rho: &mut f64, bsum: f64, eos: &Eos, mass: f64) -> State {
        *rho += eos.rho0 * bsum;
        State { pressure: self.pressure(i, *rho, mass), sound: eos.c0, force: 0.0 }
    }

    /// The divergence solve of the current velocities. Its tolerance is a
    /// rate times the step to come, estimated from the flow speed (the
    /// solve itself does not depend on dt).
    fn before_forces(&mut self, view: &View, v: &mut [Vector3<f64>], hint: &StepHint) -> bool {
        let vmax = v.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max);
        let h = view.kernel.h;
        let mut dt = (hint.cfl * h / vmax.max(1e-300)).min(Self::fall_limit(h, &hint.gravity));
        if let Some(f) = hint.fixed_dt {
            dt = dt.min(f);
        }
        match view.kernel.kind {
            KernelKind::Cubic => self.divergence::<CUBIC>(view, v, dt),
            KernelKind::Wendland => self.divergence::<WENDLAND>(view, v, dt),
            KernelKind::Paper => self.divergence::<PAPER>(view, v, dt),
        }
        true
    }

    fn pairs(&self) -> Option<&PairCache> {
        Some(&self.grads)
    }

    /// A signal crosses at the flow's speed: the pressure is implicit.
    fn signal_speed(&self, vmax: f64, _cmax: f64) -> f64 {
        vmax
    }

    fn step_limit(&self, h: f64, gravity: &Vector3<f64>) -> f64 {
        Self::fall_limit(h, gravity)
    }

    /// The density solve; the pressure reported is the frame's mean
    /// (`Dfsph::pressure`).
    fn correct(&mut self, view: &View, v: &mut [Vector3<f64>], dt: f64, gravity: Vector3<f64>, pressure: &mut [f64]) {
        match view.kernel.kind {
            KernelKind::Cubic => self.density::<CUBIC>(view, v, dt, gravity),
            KernelKind::Wendland => self.density::<WENDLAND>(view, v, dt, gravity),
            KernelKind::Paper => self.density::<PAPER>(view, v, dt, gravity),
        }
        let local = view.local;
        pressure.par_iter_mut().enumerate().for_each(|(i, p)| *p = self.pressure(i, local[i].rho, local[i].mass));
    }

    fn retain(&mut self, keep: &[bool]) {
        Dfsph::retain(self, keep);
    }

    fn counts(&self) -> Option<Counts> {
        Some(self.counts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removal_keeps_the_frame_impulses_of_the_particles_kept() {
        // Four particles with impulses over a frame; a fifth emitted this
        // step (not yet in the buffers); the second and the fifth removed.
        let mut d = Dfsph::new(Settings::default(), 1.0);
        d.fit(4);
        d.impulse.copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        d.elapsed = 2.0;
        d.born[3] = 1.0;
        d.retain(&[true, false, true, true, false]);
        d.fit(3);
        assert_eq!(d.impulse, vec![1.0, 3.0, 4.0]);
        assert_eq!(d.born, vec![0.0, 0.0, 1.0]);
        // delta = rho / m = 1: pressure = impulse / time lived.
        assert_eq!([d.pressure(0, 1.0, 1.0), d.pressure(1, 1.0, 1.0), d.pressure(2, 1.0, 1.0)], [0.5, 1.5, 4.0]);
        // A kept particle emitted this step joins with nothing yet.
        let mut e = Dfsph::new(Settings::default(), 1.0);
        e.fit(2);
        e.impulse.copy_from_slice(&[1.0, 2.0]);
        e.elapsed = 1.0;
        e.retain(&[false, true, true]);
        e.fit(2);
        assert_eq!(e.impulse, vec![2.0, 0.0]);
        assert_eq!(e.pressure(1, 1.0, 1.0), 0.0);
        assert!(e.kappa.iter().all(|&k| k == 0.0));
    }
}
