//! The bubbles of a scene coupled to its SPH liquid (Cleary et al. 2007,
//! §3.4-3.6): dissolved gas diffusing through the liquid (eq. 8),
//! nucleation sites on the solids collecting it and releasing bubbles,
//! bubbles growing from it, and the bubble step of `mod.rs` against the
//! interpolated liquid.
//!
//! Gas is counted as the volume of free gas at ambient pressure, m^3: a
//! particle holds `G dx^3`, a site what it has collected, a bubble its
//! volume. Every transfer moves an amount from one holder to another, so
//! the total (with what burst) stays constant to round-off.
//!
//! A site or a bubble drinks like an SPH particle of the same size holding
//! no gas: particle `j` near it loses `G_j (1 - exp(-w dt))` of its gas, with
//! the weight `w = 2 D dx^3 |F| / rho_j` of eq. 8 (`F = r^2 f(r) / (r^2 +
//! eta^2)`, `f = W'(r) / r`), never more than it holds. A bubble's
//! `growth_law` may instead be a sphere's boundary layer (`sphere_clearance`).
//!
//! (docs/method.md#dissolved-gas, docs/method.md#nucleation, docs/method.md#bubble-growth)

mod gas;
mod liquid;
mod state;

pub use gas::{sphere_clearance, Sites};

use std::time::{Duration, Instant};

use nalgebra::Vector3;
use rayon::prelude::*;

use super::lattice::Corners;
use super::motion::LiquidAt;
use super::{radius, Bubbles, Liquid, Params, Search};
use crate::scene::{BubbleSettings, Scene};
use crate::solver::Solver;
use gas::{sample_sites, sink_integral};
use liquid::{liquid_lattice, View};

/// Steps between sortings of the bubbles into contact-cell order (they
/// move a fraction of a cell in that many steps); a sorting renumbers the
/// bubbles, so the contact lists are rebuilt after it.
const SORT_EVERY: u64 = 100;

/// How far below the lowest fixed solid a dry bubble bursts, in spacings.
const FLOOR_SPACINGS: f64 = 10.0;

/// The lowest point of the solids that do not move (`-inf` without any):
/// nothing the scene holds is below it.
fn floor_of(s: &Solver) -> f64 {
    let b = &s.boundary;
    let low = |lo: f64, x: &Vector3<f64>| lo.min(x.y);
    let y = if b.moving() {
        let fixed = b.base.iter().zip(&b.owner).filter(|(_, &o)| b.motions[o as usize].is_none());
        fixed.map(|(x, _)| x).fold(f64::INFINITY, low)
    } else {
        b.x.iter().fold(f64::INFINITY, low)
    };
    if y.is_finite() {
        y
    } else {
        f64::NEG_INFINITY
    }
}

/// Wall time spent in each part of the bubble step, summed over steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct BubbleTimes {
    pub grid: Duration,
    pub nucleation: Duration,
    pub growth: Duration,
    pub motion: Duration,
}

impl BubbleTimes {
    /// The whole bubble step (the liquid's list and density refreshes it
    /// may start with are the liquid's).
    pub fn total(&self) -> Duration {
        self.grid + self.nucleation + self.growth + self.motion
    }
}

/// Bubbles, sites and their settings for one scene.
pub struct System {
    pub timing: BubbleTimes,
    pub params: Params,
    pub settings: BubbleSettings,
    pub bubbles: Bubbles,
    pub sites: Sites,
    /// Steps taken (numbers the random draws).
    pub steps: u64,
    search: Search,
    /// The last lattice's storage, reused.
    spare: Vec<f64>,
    /// `2 D I dx^3` of the growth (see `grow`): divided by the rest density,
    /// the m^3 of liquid a bubble clears of gas per second.
    drink_rate: f64,
    volume: f64,
    eta2: f64,
    /// Liquid time since the bubbles' last step (with `max_step`).
    pending: f64,
}

impl System {
    /// Implicit contact rows solved and conjugate-gradient iterations
    /// taken, summed over the steps so far (a diagnostic for the log).
    pub fn implicit_contacts(&self) -> (u64, u64) {
        (self.search.implicit_rows, self.search.implicit_iterations)
    }

    /// The scene's bubble system, `None` without `[bubbles]`.
    pub fn new(scene: &Scene, s: &Solver) -> Option<System> {
        let b = scene.bubbles.clone()?;
        let params = Params {
            gravity: Vector3::from(scene.scene.gravity),
            // The films are of the densest carbonated liquid (of any, if
            // none starts with gas).
            film: super::film_density(b.foam_liquid_fraction, {
                let densest = |gassy: bool| {
                    let d = scene.fluids.iter().filter(|f| !gassy || f.gas_fraction > 0.0).map(|f| f.density);
                    d.fold(f64::NAN, f64::max)
                };
                let d = densest(true);
                if d.is_nan() {
                    densest(false)
                } else {
                    d
                }
            }),
            floor: floor_of(s) - FLOOR_SPACINGS * s.spacing,
            ..Params::from_settings(&b)
        };
        let dx = s.spacing;
        let nucleates: Vec<bool> = scene.solids.iter().map(|sd| sd.nucleation).collect();
        let sites = sample_sites(s, b.nucleation_density, b.nucleation_depth.unwrap_or(dx), b.seed, &nucleates);
        let eta2 = 0.01 * s.kernel.h * s.kernel.h;
        // A particle of volume dx^3 gives `w = 2 D dx^3 |F| / rho` of its gas
        // per second to a sink; a full neighbourhood holding the fraction `c`
        // gives `c dx^3 sum_j w_j`, with `dx^3 sum_j |F_j|` the integral `I`.
        let drink_rate = 2.0 * b.gas_diffusion * sink_integral(s, eta2) * dx * dx * dx;
        Some(System {
            timing: BubbleTimes::default(),
            params,
            settings: b,
            bubbles: Bubbles::default(),
            sites,
            steps: 0,
            search: Search::default(),
            spare: Vec::new(),
            volume: dx * dx * dx,
            drink_rate,
            eta2,
            pending: 0.0,
        })
    }

    /// The presence a bubble at `p` sees (liquid, with solids counted as
    /// filled; 1/2 and above is wet): for diagnostics and tests, it builds
    /// the lattice.
    pub fn presence_at(&self, s: &Solver, p: &Vector3<f64>) -> f64 {
        let lattice = liquid_lattice(s, self.volume, Vec::new());
        View { s, lattice: &lattice }.at(p).1
    }

    /// Gas (m^3 of free gas): dissolved, held by sites, in bubbles, burst.
    pub fn ledger(&self, s: &Solver) -> [f64; 4] {
        [
            s.p.gas.iter().sum::<f64>() * self.volume,
            self.sites.held.iter().sum(),
            self.bubbles.gas_total(),
            self.bubbles.burst,
        ]
    }

    /// Follow a liquid step of `dt`: step the bubbles with it, or with
    /// `max_step` set, once the next liquid step of about this one's length
    /// would take them past it.
    pub fn follow(&mut self, s: &mut Solver, dt: f64) {
        let Some(max) = self.settings.max_step else {
            return self.step(s, dt);
        };
        self.pending += dt;
        if self.pending + dt > max {
            self.catch_up(s);
        }
    }

    /// Step the bubbles over the liquid time since their last step (at a
    /// frame's end, so every frame's bubbles are at its time, and a resumed
    /// run steps them as an uninterrupted one).
    pub fn catch_up(&mut self, s: &mut Solver) {
        let dt = std::mem::take(&mut self.pending);
        if dt > 0.0 {
            self.step(s, dt);
        }
    }

    /// One step of `dt` after the solver's (which diffuses the gas, eq. 8, in
    /// its force loop): nucleation, growth,
    /// then the bubbles' own step.
    pub fn step(&mut self, s: &mut Solver, dt: f64) {
        if dt <= 0.0 || s.p.is_empty() {
            return;
        }
        s.update_lists();
        if s.rho.len() < s.p.len() {
            s.compute_density();
        }
        let t1 = Instant::now();
        self.nucleate(s, dt);
        let t2 = Instant::now();
        self.timing.nucleation += t2 - t1;
        if self.bubbles.is_empty() {
            self.steps += 1;
            return;
        }
        if self.steps.is_multiple_of(SORT_EVERY) {
            // The contact hash's cells (twice the reach): a bubble's
            // neighbours then sit next to it in memory.
            if self.bubbles.sort_by_cell(2.0 * self.bubbles.contact_reach(&self.params).0) {
                self.search.pairs.clear();
            }
        }
        let lattice = liquid_lattice(s, self.volume, std::mem::take(&mut self.spare));
        let view = View { s, lattice: &lattice };
        // Each bubble's lattice corners, found once for the liquid it sees
        // and for its growth.
        let corners: Vec<Corners> = self.bubbles.x.par_iter().map(|x| lattice.corners(x)).collect();
        let at: Vec<(LiquidAt, f64)> =
            self.bubbles.x.par_iter().zip(&corners).map(|(x, c)| view.at_corners(x, c)).collect();
        let t3 = Instant::now();
        self.timing.grid += t3 - t2;
        if self.settings.growth {
            self.grow(s, &lattice, &at, &corners, dt);
        }
        let t4 = Instant::now();
        self.timing.growth += t4 - t3;
        let view = View { s, lattice: &lattice };
        self.bubbles.step_in(&at, &view, &self.params, dt, self.steps, &mut self.search);
        self.timing.motion += t4.elapsed();
        self.spare = lattice.values;
        self.steps += 1;
    }

    /// Bubble radii, for caches.
    pub fn radii(&self) -> Vec<f64> {
        self.bubbles.gas.iter().map(|&g| radius(g)).collect()
    }
}
