//! DFSPH's two solves, the divergence of the velocities and the density
//! after the step, as one Jacobi iteration (optionally Chebyshev's
//! semi-iteration for the density).

use super::walls::WallWeights;
use super::{delta0, Dfsph};
use crate::pressure::pairs::PairCache;
use crate::pressure::View;
use crate::sph::hash::CHUNK;
use nalgebra::Vector3;
use rayon::prelude::*;

/// A solve also iterates until no particle is off by more than this many
/// tolerances (a mean alone lets a few particles at a wall sink into it).
const WORST: f64 = 10.0;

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

impl Dfsph {
    /// Make the velocity field divergence-free where it compresses. `dt`
    /// scales the tolerance (a rate times the coming step).
    pub(super) fn divergence<const K: u8>(&mut self, view: &View, v: &mut [Vector3<f64>], dt: f64) {
        let n = v.len();
        self.fit(n);
        // Half the last step's impulse: the divergence changes faster than
        // the density, and a full warm start overshoots.
        self.kappa_v.iter_mut().for_each(|k| *k *= 0.5);
        let mut total = std::mem::take(&mut self.kappa_v);
        let it = self.solve::<K>(view, v, &mut total, None, dt, |view, grads, v, i, alpha, full| {
            let s = if full { view.rate(grads, v, i).max(0.0) } else { 0.0 };
            (s * alpha, dt * s / delta0(&view.local[i]))
        });
        self.impulse.iter_mut().zip(&total).for_each(|(s, k)| *s += k);
        self.kappa_v = total;
        self.counts.divergence += it as u64;
    }

    /// Correct the predicted velocities `v*` so the density after a step of
    /// `dt` stays at rest where it would compress.
    pub(super) fn density<const K: u8>(&mut self, view: &View, v: &mut [Vector3<f64>], dt: f64, gravity: Vector3<f64>) {
        let n = v.len();
        self.fit(n);
        let inv_dt2 = 1.0 / (dt * dt);
        // The compression already there is taken out over `relax_time`, not
        // in one step: removing it at once gives the particles `error h / dt`
        // of speed that nothing takes back (the solve pushes, never pulls),
        // so a smaller step would inject more energy (measured: a pour with
        // surface tension blew up, the faster the smaller the step).
        let beta = (dt / self.relax_time).min(1.0);
        let predicted = move |view: &View, grads: &PairCache, v: &[Vector3<f64>], i: usize| {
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
        let it = self.solve::<K>(view, v, &mut total, Some(gravity * dt), dt, |view, grads, v, i, alpha, _| {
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
        dt: f64,
        residual: impl Fn(&View, &PairCache, &[Vector3<f64>], usize, f64, bool) -> (f64, f64) + Sync,
    ) -> u32 {
        let n = v.len();
        let eta = if hydro.is_some() { self.settings.density_error } else { self.settings.divergence_error };
        let mut incr = std::mem::take(&mut self.incr);
        incr.clear();
        incr.extend_from_slice(total);
        let mut err = vec![0.0; n];
        // The warm start first, walls included: in the divergence solve on
        // every particle, in the density solve on those it starts with
        // pressure (only a particle whose constraint acts feels the walls).
        let mut active: Vec<bool> =
            if hydro.is_some() { total.iter().map(|&k| k > 0.0).collect() } else { vec![true; n] };
        let tracked = hydro.is_some() && self.settings.chebyshev;
        let mut cache = std::mem::take(&mut self.walls);
        view.wall_weights::<K>(hydro, dt, &mut cache);
        let grads = &self.grads;
        let mut rounds = Rounds::new(view, grads, &cache, tracked, n);
        let warm = incr.iter().any(|&k| k != 0.0);
        if warm {
            rounds.apply(&incr, &active, total, v);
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
                fall_back(&start, &mut incr, total, &mut active);
            } else if let Some(c) = cheb.as_mut() {
                c.update(total, &mut incr, &mut active);
            } else {
                plain_update(&mut incr, total, &mut active, tracked);
            }
            rounds.apply(&incr, &active, total, v);
            iterations += 1;
        }
        self.incr = incr;
        self.walls = cache;
        iterations
    }
}

/// The plain projected Jacobi round: only the positive increments are
/// added. Only a particle whose constraint is active this round feels the
/// walls: a drop sliding down the glass is not pressed (after a Chebyshev
/// solve fell back, `tracked`: one under pressure).
fn plain_update(incr: &mut [f64], total: &mut [f64], active: &mut [bool], tracked: bool) {
    incr.iter_mut().for_each(|d| *d = d.max(0.0));
    total.iter_mut().zip(incr.iter()).for_each(|(k, d)| *k += d);
    if tracked {
        active.par_iter_mut().zip(total.par_iter()).for_each(|(a, &k)| *a = k > 0.0);
    } else {
        active.par_iter_mut().zip(incr.par_iter()).for_each(|(a, &k)| *a = k > 0.0);
    }
}

/// Back to the impulses `start` a diverging Chebyshev solve began from:
/// the increments that take `total` there.
fn fall_back(start: &[f64], incr: &mut [f64], total: &mut [f64], active: &mut [bool]) {
    incr.iter_mut().zip(total.iter_mut()).zip(start).zip(active.iter_mut()).for_each(|(((d, t), s), a)| {
        *d = s - *t;
        *t = *s;
        *a = *s > 0.0;
    });
}

/// A solve's rounds: each applies the particles' impulse increments and
/// the walls' impulses extrapolated from the fluid's totals.
///
/// With the Chebyshev solve (`tracked`) a particle's pressure may fall and
/// rise again, so what each particle feels of the walls is tracked
/// (`felt`): it always holds the walls' latest impulses if it is under
/// pressure, none otherwise. The plain solve's impulses only rise, and a
/// particle takes each round's rise of the walls while its constraint acts.
struct Rounds<'a, 'v> {
    view: &'a View<'v>,
    grads: &'a PairCache,
    cache: &'a WallWeights,
    tracked: bool,
    walls: Vec<f64>,
    wall_step: Vec<f64>,
    by_wall: Vec<f64>,
    by_wall_old: Vec<f64>,
    felt: Vec<bool>,
}

impl<'a, 'v> Rounds<'a, 'v> {
    fn new(view: &'a View<'v>, grads: &'a PairCache, cache: &'a WallWeights, tracked: bool, n: usize) -> Self {
        let (na, nb) = (view.bactive.len(), view.boundary.len());
        Rounds {
            view,
            grads,
            cache,
            tracked,
            walls: vec![0.0; na],
            wall_step: vec![0.0; na],
            by_wall: vec![0.0; nb],
            by_wall_old: vec![0.0; nb],
            felt: vec![false; if tracked { n } else { 0 }],
        }
    }

    fn apply(&mut self, incr: &[f64], active: &[bool], total: &[f64], v: &mut [Vector3<f64>]) {
        let (view, grads) = (self.view, self.grads);
        view.walls(total, self.cache, &mut self.wall_step);
        if self.tracked {
            let old = Some((&self.walls[..], &self.felt[..]));
            view.kick(grads, incr, &self.wall_step, old, active, &mut self.by_wall, &mut self.by_wall_old, v);
            self.walls.copy_from_slice(&self.wall_step);
            self.felt.copy_from_slice(active);
        } else {
            self.wall_step.iter_mut().zip(self.walls.iter_mut()).for_each(|(new, old)| {
                let d = *new - *old;
                *old = *new;
                *new = d;
            });
            view.kick(grads, incr, &self.wall_step, None, active, &mut self.by_wall, &mut self.by_wall_old, v);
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
}
