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

use crate::forces::Local;
use crate::scene::Dfsph as Settings;
use crate::sph::boundary::Boundary;
use crate::sph::domain::Domain;
use crate::sph::hash::{NeighborLists, CHUNK};
use crate::sph::kernel::Kernel;
use nalgebra::Vector3;
use rayon::prelude::*;

/// A solve also iterates until no particle is off by more than this many
/// tolerances (a mean alone lets a few particles at a wall sink into it).
const WORST: f64 = 10.0;

/// Solver iterations, summed over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub density: u64,
    pub divergence: u64,
    /// Solves that stopped at `max_iterations` above their tolerance.
    pub capped: u64,
    /// Chebyshev density solves that diverged and finished as plain Jacobi.
    pub fallbacks: u64,
}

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
    grads: Gradients,
    walls: WallWeights,
    pub counts: Counts,
}

/// What the passes read: positions, packed particle values, lists, walls.
pub struct View<'a> {
    pub kernel: &'a Kernel,
    pub domain: Domain,
    pub x: &'a [Vector3<f64>],
    pub local: &'a [Local],
    pub nbr: &'a NeighborLists,
    pub bnbr: &'a NeighborLists,
    /// Boundary particles with fluid in reach, and their fluid neighbours
    /// (CSR by boundary index).
    pub bactive: &'a [u32],
    pub bcount: &'a [u32],
    pub brev: &'a [u32],
    /// The boundary particles (positions, velocities, volumes, and the
    /// acceleration of moving walls), and the step.
    pub boundary: &'a Boundary,
    pub dt: f64,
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

/// A sum over particles in fixed chunks combined in order.
fn ordered_sum(v: &[f64]) -> f64 {
    let parts: Vec<f64> = v.par_chunks(CHUNK).map(|c| c.iter().sum::<f64>()).collect();
    parts.iter().sum()
}

/// Whether a density solve's error counts the expansion of particles under
/// pressure, not only compression: while the semi-iteration runs (it can
/// take pressure back), and in a warm Chebyshev solve's plain rounds before
/// it starts (a warm start may push too hard, and the semi-iteration takes
/// that back). After a fallback the plain iteration only adds pressure, so
/// only compression counts again: counting expansion too, such a solve
/// could stop only at `max_iterations` (frame 6 of the full ale did).
fn counts_expansion(semi: bool, warm_chebyshev: bool, iterations: u32, after: u32) -> bool {
    semi || (warm_chebyshev && iterations < after)
}

/// Particles per block of the [`Gradients`] cache.
const BLOCK: usize = 1024;

/// One block of particles' kernel gradients.
#[derive(Debug, Clone, Default)]
struct Block {
    /// Per particle of the block, where its fluid and wall pairs start
    /// (one more entry than particles).
    start: Vec<u32>,
    bstart: Vec<u32>,
    /// Fluid partner and the gradient's factor `F_ij`, with
    /// `grad W_ij = (x_i - x_j) F_ij`.
    j: Vec<u32>,
    g: Vec<f64>,
    /// Wall partner and its factor (`V_b grad W_ib = (x_i - x_b) F_ib V_b`).
    b: Vec<u32>,
    bg: Vec<f64>,
}

/// The kernel gradients of every pair within the support, worked out once a
/// step with the factors. Positions do not change during the two solves, so
/// every iteration reads a gradient instead of a square root and the
/// kernel, and skips the Verlet skin's pairs (a third of the lists): the
/// solve takes half the time (docs/design/dfsph.md). A pair keeps
/// the scalar factor of its gradient and the iteration takes the direction
/// from the positions again, which it reads from cache (neighbours lie
/// close in memory): 12 bytes a pair instead of 28, for a solve bound by
/// memory traffic, with the same gradient bit for bit. Single precision
/// was measured too: no faster, and the still column's pressure error rose
/// from 1.5% to 3.2%.
#[derive(Debug, Clone, Default)]
pub struct Gradients {
    blocks: Vec<Block>,
}

/// A particle's fluid partners and gradients, then its walls'.
pub type PairsOf<'a> = (&'a [u32], &'a [f64], &'a [u32], &'a [f64]);

impl Gradients {
    /// Particle `i`'s fluid pairs and wall pairs.
    #[inline(always)]
    fn of(&self, i: usize) -> PairsOf<'_> {
        let (blk, k) = (&self.blocks[i / BLOCK], i % BLOCK);
        let (a, b) = (blk.start[k] as usize, blk.start[k + 1] as usize);
        let (c, d) = (blk.bstart[k] as usize, blk.bstart[k + 1] as usize);
        (&blk.j[a..b], &blk.g[a..b], &blk.b[c..d], &blk.bg[c..d])
    }
}

/// Active walls per block of the [`WallWeights`] cache.
const WALL_BLOCK: usize = 256;

/// One block of active walls' interpolation weights.
#[derive(Debug, Clone, Default)]
struct WallBlock {
    /// Per wall of the block, where its fluid pairs start (one more entry
    /// than walls).
    start: Vec<u32>,
    /// Fluid partner, `W_bf`, and the hydrostatic term `(m_f / delta0_f) h
    /// . (x_b - x_f)` (the density solve's only), of the pairs within the
    /// support.
    f: Vec<u32>,
    w: Vec<f64>,
    h: Vec<f64>,
    /// Per wall, `sum_f W_bf`.
    sum: Vec<f64>,
}

/// The weights with which the walls take their impulses from the fluid
/// (`View::walls`), worked out once a solve: positions do not change
/// during it, and every round of the solve extrapolates the walls again.
/// Working out each pair's kernel and hydrostatic term every round was 5%
/// of the samples of a settled frame of the full ale (where the glass is
/// wetted all over); a round now reads them. The skin's pairs (weight 0) are left
/// out, which changes no sum: they only ever added zeros.
#[derive(Debug, Clone, Default)]
pub struct WallWeights {
    blocks: Vec<WallBlock>,
    /// Built with the hydrostatic term (the density solve).
    hydro: bool,
}

/// Chebyshev's semi-iteration (Golub & Varga 1961) on the projected Jacobi
/// iteration of the density solve, `kappa <- max(0, kappa + omega (gamma r
/// / a_ii) + (omega - 1) (last change))`, for a spectrum of the diagonally
/// scaled operator taken in `[LOW, HIGH]`.
///
/// Measured (docs/design/dfsph.md): the plain signed Jacobi
/// iteration diverges (the spectrum reaches past 2), the interval
/// `[0.05, 2.5]` blew the settled ale up and `[0.05, 3]` did not, so
/// `HIGH = 4` leaves a third of margin; `LOW` is the smooth, hydrostatic
/// error the plain iteration removes by about 1% an iteration, taken at
/// 0.05 (0.02 and 0.1 took more iterations on the ale). Where the error
/// grows anyway, the solve finishes as plain Jacobi.
///
/// A solve that starts warm (`dfsph.warm_start`) runs `AFTER` rounds of
/// the plain iteration before the semi-iteration starts: they add the
/// pressure still missing at full step, where Chebyshev's first step is
/// damped to `2 / (LOW + HIGH)`. On the full ale's frames resumed from the
/// same states (pouring, frame 40; settling, frame 61), starting after 0,
/// 1, 2, 3, 4 and 6 plain rounds took 1,004, 784, 658, 697, 761 and 853
/// density iterations at frame 40 and 1,115, 1,000, 884, 859, 853 and 865
/// at frame 61 (the plain solve: 807 and 1,247). From a cold start the
/// semi-iteration starts at once: the still column, started after two
/// plain rounds, took 13.8 iterations a step instead of 12.9 and kept
/// more motion (kinetic energy at the end 0.062 of its peak against
/// 0.042).
struct Chebyshev {
    /// The impulses the semi-iteration started from (after the plain
    /// rounds).
    start: Vec<f64>,
    last: Vec<f64>,
    omega: f64,
    k: u32,
    best: f64,
}

impl Chebyshev {
    const LOW: f64 = 0.05;
    const HIGH: f64 = 4.0;
    /// The mean error may grow to this many times its lowest before the
    /// iteration counts as diverging.
    const GROWTH: f64 = 4.0;
    /// Plain rounds before the semi-iteration starts.
    const AFTER: u32 = 2;
    /// The warm start (`dfsph.warm_start`): this much of the last step's
    /// pressure on every particle that had some (the plain solve: half, on
    /// the compressing particles only). The solve's stop counts the
    /// expansion of particles under pressure from the first round, so the
    /// semi-iteration takes back a push that is too hard; without that
    /// (stopping on compression alone in the plain rounds) every particle's
    /// full pressure boiled the ale. Measured (docs/design/dfsph.md): the
    /// still column in 5.3 iterations a step against 10.3 with half on the
    /// compressing particles, and calmer; the full
    /// ale's frame 40 in 432 density iterations (0.9: 448, 1.0: 532 and
    /// expanding) against 659, frames 48-49 in 885 against 1,579.
    const WARM: f64 = 0.8;

    fn new(total: &[f64]) -> Chebyshev {
        Chebyshev { start: total.to_vec(), last: vec![0.0; total.len()], omega: 1.0, k: 0, best: f64::INFINITY }
    }

    fn diverging(&mut self, mean: f64) -> bool {
        self.best = self.best.min(mean);
        mean > Self::GROWTH * self.best
    }

    /// Turn the Jacobi increments `incr` into this round's changes of
    /// `total`, and mark the particles left under pressure `active`.
    fn update(&mut self, total: &mut [f64], incr: &mut [f64], active: &mut [bool]) {
        let (a, b) = (Self::LOW, Self::HIGH);
        let gamma = 2.0 / (a + b);
        let rho2 = ((b - a) / (b + a)).powi(2);
        self.omega = match self.k {
            0 => 1.0,
            1 => 1.0 / (1.0 - 0.5 * rho2),
            _ => 1.0 / (1.0 - 0.25 * rho2 * self.omega),
        };
        self.k += 1;
        let w = self.omega;
        total
            .par_iter_mut()
            .zip(incr.par_iter_mut())
            .zip(self.last.par_iter_mut())
            .zip(active.par_iter_mut())
            .for_each(|(((t, z), p), on)| {
                let new = (*t + w * gamma * *z + (w - 1.0) * *p).max(0.0);
                *z = new - *t;
                *p = *z;
                *t = new;
                *on = new > 0.0;
            });
    }
}

impl View<'_> {
    /// `grad W_ij` of the pair with factor `f` (as [`Gradients`] keeps it),
    /// for `xi` the position of particle `i`.
    #[inline(always)]
    fn fluid_grad(&self, xi: &Vector3<f64>, j: usize, f: f64) -> Vector3<f64> {
        self.domain.delta(xi, &self.x[j]) * f
    }

    /// `V_b grad W_ib` of the wall pair with factor `f`.
    #[inline(always)]
    fn wall_grad(&self, xi: &Vector3<f64>, b: usize, f: f64) -> Vector3<f64> {
        self.domain.delta(xi, &self.boundary.x[b]) * f * self.boundary.volume[b]
    }

    /// `D delta_i / Dt` for velocities `v`.
    #[inline(always)]
    fn rate(&self, grads: &Gradients, v: &[Vector3<f64>], i: usize) -> f64 {
        let (vi, xi) = (v[i], self.x[i]);
        let (js, gs, bs, bgs) = grads.of(i);
        let mut r = 0.0;
        for (&j, &f) in js.iter().zip(gs) {
            let j = j as usize;
            r += (vi - v[j]).dot(&self.fluid_grad(&xi, j, f));
        }
        let mut rb = 0.0;
        for (&b, &f) in bs.iter().zip(bgs) {
            let b = b as usize;
            rb += (vi - self.boundary.v[b]).dot(&self.wall_grad(&xi, b, f));
        }
        r + delta0(&self.local[i]) * rb
    }

    /// `v_i -= (1 / m_i) [sum_j (k_i + k_j) grad W_ij + delta0_i sum_b V_b (k_i + k_b) grad W_ib]`
    /// for impulses `k` of the particles and `kb` of the active walls (`k_b`
    /// only on the `active` particles). `by_wall` (one entry per boundary
    /// particle, 0 off the active walls) receives the wall impulses by
    /// boundary index. With `old` (the walls' earlier impulses and the
    /// particles that felt them), `kb` are the walls' new impulses and
    /// each particle trades what it felt for what it feels now (the
    /// Chebyshev solve, whose impulses fall as well as rise); `by_wall_old`
    /// receives the earlier ones.
    #[allow(clippy::too_many_arguments)]
    fn kick(
        &self,
        grads: &Gradients,
        kap: &[f64],
        kb: &[f64],
        old: Option<(&[f64], &[bool])>,
        active: &[bool],
        by_wall: &mut [f64],
        by_wall_old: &mut [f64],
        v: &mut [Vector3<f64>],
    ) {
        for (&b, &w) in self.bactive.iter().zip(kb) {
            by_wall[b as usize] = w;
        }
        if let Some((kb_old, _)) = old {
            for (&b, &w) in self.bactive.iter().zip(kb_old) {
                by_wall_old[b as usize] = w;
            }
        }
        let (by_wall, by_wall_old) = (&*by_wall, &*by_wall_old);
        v.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, vi)| {
            let (ki, xi) = (kap[i], self.x[i]);
            let (js, gs, bs, bgs) = grads.of(i);
            let mut a = Vector3::zeros();
            for (&j, &f) in js.iter().zip(gs) {
                let j = j as usize;
                a += self.fluid_grad(&xi, j, f) * (ki + kap[j]);
            }
            let mut ab = Vector3::zeros();
            let on = if active[i] { 1.0 } else { 0.0 };
            let off = old.map_or(0.0, |(_, felt)| if felt[i] { 1.0 } else { 0.0 });
            // The earlier walls are read only where a particle felt them
            // (never in the plain solve, whose hot loop stays as it was).
            for (&b, &f) in bs.iter().zip(bgs) {
                let b = b as usize;
                let g = self.wall_grad(&xi, b, f);
                ab += g * if off == 0.0 { ki + on * by_wall[b] } else { ki + on * by_wall[b] - off * by_wall_old[b] };
            }
            a += ab * delta0(&self.local[i]);
            *vi -= a / self.local[i].mass;
        });
    }

    /// The walls' weights for a solve with hydrostatic term `hydro` (`g
    /// dt`, or none), into `cache`.
    fn wall_weights<const K: u8>(&self, hydro: Option<Vector3<f64>>, cache: &mut WallWeights) {
        let (k, dom, moving) = (self.kernel, &self.domain, self.boundary.moving());
        cache.hydro = hydro.is_some();
        cache.blocks.resize_with(self.bactive.len().div_ceil(WALL_BLOCK), WallBlock::default);
        cache.blocks.par_iter_mut().zip(self.bactive.par_chunks(WALL_BLOCK)).for_each(|(blk, walls)| {
            blk.start.clear();
            blk.f.clear();
            blk.w.clear();
            blk.h.clear();
            blk.sum.clear();
            for &b in walls {
                let b = b as usize;
                blk.start.push(blk.f.len() as u32);
                // A wall accelerating at a_b pushes like gravity g - a_b.
                let h = hydro.map(|h| if moving { h - self.boundary.accel(b) * self.dt } else { h });
                let mut w = 0.0;
                for &f in &self.brev[self.bcount[b] as usize..self.bcount[b + 1] as usize] {
                    let d = dom.delta(&self.boundary.x[b], &self.x[f as usize]);
                    let wf = k.w2k::<K>(d.norm_squared());
                    w += wf;
                    if wf == 0.0 {
                        continue;
                    }
                    blk.f.push(f);
                    blk.w.push(wf);
                    if let Some(h) = h {
                        let l = &self.local[f as usize];
                        blk.h.push(l.mass / delta0(l) * h.dot(&d));
                    }
                }
                blk.sum.push(w);
            }
            blk.start.push(blk.f.len() as u32);
        });
    }

    /// The walls' impulses extrapolated from the fluid's `total`:
    /// `k_b = (sum_f k_f W_bf + sum_f (m_f / delta0_f) h . (x_b - x_f) W_bf) / sum_f W_bf`,
    /// at least 0, with `h` the hydrostatic term (`g dt`) or none, as the
    /// solve's weights `cache` were built.
    fn walls(&self, total: &[f64], cache: &WallWeights, out: &mut [f64]) {
        let hydro = cache.hydro;
        out.par_chunks_mut(WALL_BLOCK).zip(cache.blocks.par_iter()).for_each(|(out, blk)| {
            for (q, o) in out.iter_mut().enumerate() {
                let (a, b) = (blk.start[q] as usize, blk.start[q + 1] as usize);
                let (fs, ws) = (&blk.f[a..b], &blk.w[a..b]);
                let mut kw = 0.0;
                if hydro {
                    for ((&f, &wf), &h) in fs.iter().zip(ws).zip(&blk.h[a..b]) {
                        kw += (total[f as usize] + h) * wf;
                    }
                } else {
                    // `+ 0.0` as the sum without the hydrostatic term always had.
                    for (&f, &wf) in fs.iter().zip(ws) {
                        kw += (total[f as usize] + 0.0) * wf;
                    }
                }
                let w = blk.sum[q];
                *o = if w > 0.0 { (kw / w).max(0.0) } else { 0.0 };
            }
        });
    }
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
            grads: Gradients::default(),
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

    /// Particle `i`'s pairs within the support at the positions of the
    /// last `factors`, in list order: fluid partners and `W'(r) / r`, then
    /// walls and theirs (the force pass of the same step reads them).
    #[inline(always)]
    pub fn pairs(&self, i: usize) -> PairsOf<'_> {
        self.grads.of(i)
    }

    /// The factors `alpha_i` and which particles have a full neighbourhood,
    /// at the current positions, with the density sums in the same pass
    /// over the lists: `rho_i = m_i sum_j W_ij` over the fluid list (itself
    /// included) and `bsum_i = sum_b V_b W_ib` (as `Solver::density_sums`,
    /// term for term in the same order, so the same bits). One pass reads
    /// each neighbour's position once for both: the separate density pass
    /// was 5% of a pouring frame. `view.local` needs only the masses and
    /// rest densities.
    pub fn factors<const K: u8>(&mut self, view: &View, rho: &mut [f64], bsum: &mut [f64]) {
        let n = view.x.len();
        self.alpha.resize(n, 0.0);
        self.full.resize(n, false);
        let (k, dom) = (view.kernel, &view.domain);
        // A full neighbourhood: 60% of the lattice neighbours in reach.
        let lattice = (4.0 / 3.0) * std::f64::consts::PI * k.s.powi(3);
        let spacing3 = view.local.first().map_or(1.0, |l| l.mass / l.rho0);
        let need = (0.6 * (lattice / spacing3 - 1.0)).max(1.0) as u32;
        let s2 = k.s * k.s;
        // The floor of the diagonal: half its value for a particle inside a
        // full lattice, `sum_lattice |grad W|^2 / m`. A particle that was
        // driven into a wall sits among boundary particles whose gradients
        // cancel; without the floor its factor is huge and one step's
        // pressure throws it (and its neighbours) out at tens of m/s.
        let dx = spacing3.cbrt();
        let reach = (k.s / dx).ceil() as i64;
        let mut lattice_g2 = 0.0;
        for a in -reach..=reach {
            for b in -reach..=reach {
                for c in -reach..=reach {
                    let d = Vector3::new(a as f64, b as f64, c as f64) * dx;
                    lattice_g2 += grad::<K>(k, d).norm_squared();
                }
            }
        }
        self.grads.blocks.resize_with(n.div_ceil(BLOCK), Block::default);
        self.alpha
            .par_chunks_mut(BLOCK)
            .zip(self.full.par_chunks_mut(BLOCK))
            .zip(self.grads.blocks.par_iter_mut())
            .zip(rho.par_chunks_mut(BLOCK).zip(bsum.par_chunks_mut(BLOCK)))
            .enumerate()
            .for_each(|(c, (((alpha, full), blk), (rho, bsum)))| {
                blk.start.clear();
                blk.bstart.clear();
                blk.j.clear();
                blk.g.clear();
                blk.b.clear();
                blk.bg.clear();
                let rows = alpha.iter_mut().zip(full.iter_mut()).zip(rho.iter_mut().zip(bsum.iter_mut()));
                for (q, ((alpha, full), (rho, bsum))) in rows.enumerate() {
                    let i = c * BLOCK + q;
                    blk.start.push(blk.j.len() as u32);
                    blk.bstart.push(blk.b.len() as u32);
                    let xi = view.x[i];
                    let (mut g, mut sq, mut count) = (Vector3::zeros(), 0.0, 0u32);
                    let mut w = 0.0;
                    for &j in view.nbr.of(i) {
                        let j = j as usize;
                        let d = dom.delta(&xi, &view.x[j]);
                        let r2 = d.norm_squared();
                        w += k.w2k::<K>(r2);
                        if j == i || r2 >= s2 {
                            continue;
                        }
                        let f = k.fk::<K>(d.norm());
                        let gr = d * f;
                        g += gr;
                        sq += gr.norm_squared() / view.local[j].mass;
                        count += 1;
                        blk.j.push(j as u32);
                        blk.g.push(f);
                    }
                    *rho = view.local[i].mass * w;
                    let (mut gb, mut wb) = (Vector3::zeros(), 0.0);
                    for &b in view.bnbr.of(i) {
                        let b = b as usize;
                        let d = dom.delta(&xi, &view.boundary.x[b]);
                        let r2 = d.norm_squared();
                        wb += view.boundary.volume[b] * k.w2k::<K>(r2);
                        if r2 >= s2 {
                            continue;
                        }
                        let f = k.fk::<K>(d.norm());
                        let gr = d * f * view.boundary.volume[b];
                        gb += gr;
                        count += 1;
                        blk.b.push(b as u32);
                        blk.bg.push(f);
                    }
                    *bsum = wb;
                    let me = &view.local[i];
                    g += gb * delta0(me);
                    let den = (g.norm_squared() / me.mass + sq).max(0.5 * lattice_g2 / me.mass);
                    *alpha = if den > 0.0 { 1.0 / den } else { 0.0 };
                    *full = count >= need;
                }
                blk.start.push(blk.j.len() as u32);
                blk.bstart.push(blk.b.len() as u32);
            });
    }

    /// Make the velocity field divergence-free where it compresses. `dt`
    /// scales the tolerance (a rate times the coming step).
    pub fn divergence<const K: u8>(&mut self, view: &View, v: &mut [Vector3<f64>], dt: f64) {
        let n = v.len();
        self.fit(n);
        // Half the last step's impulse: the divergence changes faster than
        // the density, and a full warm start overshoots.
        self.kappa_v.iter_mut().for_each(|k| *k *= 0.5);
        let mut total = std::mem::take(&mut self.kappa_v);
        let it = self.solve::<K>(view, v, &mut total, None, |view, grads, v, i, alpha, full| {
            let s = if full { view.rate(grads, v, i).max(0.0) } else { 0.0 };
            (s * alpha, dt * s / delta0(&view.local[i]))
        });
        self.impulse.iter_mut().zip(&total).for_each(|(s, k)| *s += k);
        self.kappa_v = total;
        self.counts.divergence += it as u64;
    }

    /// Correct the predicted velocities `v*` so the density after a step of
    /// `dt` stays at rest where it would compress.
    pub fn density<const K: u8>(&mut self, view: &View, v: &mut [Vector3<f64>], dt: f64, gravity: Vector3<f64>) {
        let n = v.len();
        self.fit(n);
        let inv_dt2 = 1.0 / (dt * dt);
        // The compression already there is taken out over `relax_time`, not
        // in one step: removing it at once gives the particles `error h / dt`
        // of speed that nothing takes back (the solve pushes, never pulls),
        // so a smaller step would inject more energy (measured: a pour with
        // surface tension blew up, the faster the smaller the step).
        let beta = (dt / self.relax_time).min(1.0);
        let predicted = move |view: &View, grads: &Gradients, v: &[Vector3<f64>], i: usize| {
            let me = &view.local[i];
            let e = me.rho / me.mass - delta0(me);
            let e = if e > 0.0 { beta * e } else { e };
            e + dt * view.rate(grads, v, i)
        };
        // With `warm_start`, half the last step's pressure on the particles
        // that compress under `v*` (Bender & Koschier's warm start as
        // SPlisHSPlasH applies it). A particle that is not compressing
        // starts from zero: pressure left on a surface now falling away
        // would push it on, as the plain solve only adds pressure. Measured on the
        // still column: all of the last pressure on the compressing particles
        // made it boil (density 2.3% off, six times the kinetic energy); half
        // of it settles better than no warm start, in half the iterations, a
        // quarter needs more. The column's frame-mean pressure profile is as
        // close to the weight above as from a cold start
        // (docs/design/dfsph.md). Within a frame only, like the divergence solve's.
        //
        // The Chebyshev solve takes pressure off as well as adding it, and
        // its stop counts the expansion of particles under pressure from
        // the first round: it starts from `Chebyshev::WARM` of the last
        // pressure on every particle that had some, and takes back what is
        // too much (`Chebyshev::WARM` below).
        let mut total = vec![0.0; n];
        if self.settings.warm_start && self.settings.chebyshev {
            let kappa = &self.kappa;
            total.par_iter_mut().zip(kappa.par_iter()).with_min_len(CHUNK).for_each(|(t, &k)| {
                *t = Chebyshev::WARM * k * dt;
            });
        } else if self.settings.warm_start {
            let (grads, kappa, vs) = (&self.grads, &self.kappa, &*v);
            total.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, t)| {
                if kappa[i] > 0.0 && predicted(view, grads, vs, i) > 0.0 {
                    *t = 0.5 * kappa[i] * dt;
                }
            });
        }
        let it = self.solve::<K>(view, v, &mut total, Some(gravity * dt), |view, grads, v, i, alpha, _| {
            let s = predicted(view, grads, v, i);
            (s * alpha * inv_dt2 * dt, s / delta0(&view.local[i]))
        });
        self.impulse.iter_mut().zip(&total).for_each(|(s, k)| *s += k);
        self.elapsed += dt;
        total.iter_mut().for_each(|k| *k /= dt);
        self.kappa = total;
        self.counts.density += it as u64;
    }

    /// The Jacobi iteration shared by both solves. `total` holds each
    /// particle's impulse so far (the warm start, applied first);
    /// `residual(view, grads, v, i, alpha_i, full_i)` gives particle `i`'s impulse
    /// increment and its error, both signed (negative where the particle
    /// expands): the plain iteration adds only the positive part, the
    /// Chebyshev iteration (`dfsph.chebyshev`) both. The walls carry the impulse extrapolated
    /// from the fluid around them (Adami et al. 2012), with the hydrostatic
    /// part `rho g . (x_b - x_f)` (times dt) in the density solve: a wall
    /// that only mirrors its neighbour's own value has no pressure gradient
    /// along it, and liquid slides down vertical edges.
    fn solve<const K: u8>(
        &mut self,
        view: &View,
        v: &mut [Vector3<f64>],
        total: &mut [f64],
        hydro: Option<Vector3<f64>>,
        residual: impl Fn(&View, &Gradients, &[Vector3<f64>], usize, f64, bool) -> (f64, f64) + Sync,
    ) -> u32 {
        let n = v.len();
        let eta = if hydro.is_some() { self.settings.density_error } else { self.settings.divergence_error };
        let mut walls = vec![0.0; view.bactive.len()];
        let mut wall_step = vec![0.0; view.bactive.len()];
        let mut incr = std::mem::take(&mut self.incr);
        incr.clear();
        incr.extend_from_slice(total);
        let mut err = vec![0.0; n];
        // The warm start first, walls included: in the divergence solve on
        // every particle, in the density solve on those it starts with
        // pressure (only a particle whose constraint acts feels the walls).
        let mut active: Vec<bool> =
            if hydro.is_some() { total.iter().map(|&k| k > 0.0).collect() } else { vec![true; n] };
        let grads = &self.grads;
        let mut by_wall = vec![0.0; view.boundary.len()];
        let mut by_wall_old = vec![0.0; view.boundary.len()];
        // With the Chebyshev solve a particle's pressure may fall and rise
        // again, so what each particle feels of the walls is tracked
        // (`felt`): it always holds the walls' latest impulses if it is
        // under pressure, none otherwise. The plain solve's impulses only
        // rise, and a particle takes each round's rise of the walls while
        // its constraint acts.
        let tracked = hydro.is_some() && self.settings.chebyshev;
        let mut cache = std::mem::take(&mut self.walls);
        view.wall_weights::<K>(hydro, &mut cache);
        let wall_cache = &cache;
        let mut felt = vec![false; if tracked { n } else { 0 }];
        let mut round = |incr: &[f64], active: &[bool], total: &[f64], v: &mut [Vector3<f64>]| {
            view.walls(total, wall_cache, &mut wall_step);
            if tracked {
                let old = Some((&walls[..], &felt[..]));
                view.kick(grads, incr, &wall_step, old, active, &mut by_wall, &mut by_wall_old, v);
                walls.copy_from_slice(&wall_step);
                felt.copy_from_slice(active);
            } else {
                wall_step.iter_mut().zip(walls.iter_mut()).for_each(|(new, old)| {
                    let d = *new - *old;
                    *old = *new;
                    *new = d;
                });
                view.kick(grads, incr, &wall_step, None, active, &mut by_wall, &mut by_wall_old, v);
            }
        };
        let warm = incr.iter().any(|&k| k != 0.0);
        if warm {
            round(&incr, &active, total, v);
        }
        let mut iterations = 0;
        let mut cheb = None;
        let after = if warm { Chebyshev::AFTER } else { 0 };
        loop {
            // Once only: a fallback comes rounds later, and the solve then
            // stays plain.
            if tracked && iterations == after {
                cheb = Some(Chebyshev::new(total));
            }
            let (alpha, full) = (&self.alpha, &self.full);
            let signed = counts_expansion(cheb.is_some(), tracked && warm, iterations, after);
            let tot = &*total;
            incr.par_iter_mut().zip(err.par_iter_mut()).enumerate().with_min_len(CHUNK).for_each(|(i, (inc, e))| {
                (*inc, *e) = residual(view, grads, v, i, alpha[i], full[i]);
                // A particle under pressure is off by its expansion too.
                *e = if signed && tot[i] > 0.0 { e.abs() } else { e.max(0.0) };
            });
            let mean = ordered_sum(&err) / n as f64;
            let worst = err.par_iter().copied().reduce(|| 0.0, f64::max);
            if mean <= eta && worst <= WORST * eta {
                break;
            }
            if iterations == self.settings.max_iterations {
                self.counts.capped += 1;
                break;
            }
            if cheb.as_mut().is_some_and(|c| c.diverging(mean)) {
                // The spectrum reached past the interval: the pressure goes
                // back to where the solve started (the plain iteration only
                // adds, so it could not take the overshoot back), and the
                // rest of this solve is the plain iteration.
                self.counts.fallbacks += 1;
                let start = cheb.take().map(|c| c.start).unwrap_or_default();
                incr.iter_mut().zip(total.iter_mut()).zip(&start).zip(active.iter_mut()).for_each(
                    |(((d, t), s), a)| {
                        *d = s - *t;
                        *t = *s;
                        *a = *s > 0.0;
                    },
                );
                round(&incr, &active, total, v);
                iterations += 1;
                continue;
            }
            if let Some(c) = cheb.as_mut() {
                c.update(total, &mut incr, &mut active);
            } else {
                incr.iter_mut().for_each(|d| *d = d.max(0.0));
                total.iter_mut().zip(&incr).for_each(|(k, d)| *k += d);
                // Only a particle whose constraint is active this round feels
                // the walls: a drop sliding down the glass is not pressed
                // (after a Chebyshev solve fell back: one under pressure).
                if tracked {
                    active.par_iter_mut().zip(total.par_iter()).for_each(|(a, &k)| *a = k > 0.0);
                } else {
                    active.par_iter_mut().zip(incr.par_iter()).for_each(|(a, &k)| *a = k > 0.0);
                }
            }
            round(&incr, &active, total, v);
            iterations += 1;
        }
        self.incr = incr;
        self.walls = cache;
        iterations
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn after_a_fallback_only_compression_counts() {
        let after = Chebyshev::AFTER;
        // A warm Chebyshev solve: its plain rounds and its semi-iteration
        // count expansion.
        assert!((0..after).all(|it| counts_expansion(false, true, it, after)));
        assert!(counts_expansion(true, true, after + 3, after));
        // Fallen back (no semi-iteration, rounds past its start): not.
        assert!(!counts_expansion(false, true, after + 3, after));
        // The plain solve never does; a cold Chebyshev solve only in its
        // semi-iteration.
        assert!(!counts_expansion(false, false, 0, 0));
        assert!(counts_expansion(true, false, 0, 0));
    }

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
