//! Advancing to a frame's time: the adaptive (or fixed, sub-stepped) step,
//! its limits, and what a frame reports.

use super::{view, SimError, Solver};
use crate::pressure::{Counts, StepHint};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Instant;

/// Settings of the time integration.
#[derive(Debug, Clone)]
pub struct StepSettings {
    pub cfl: f64,
    pub fixed_dt: Option<f64>,
    pub strict: bool,
    pub max_steps_per_frame: u64,
    pub bounds: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// What happened while advancing one frame.
#[derive(Debug, Clone, Default)]
pub struct FrameReport {
    pub steps: u64,
    pub min_dt: f64,
    pub max_dt: f64,
    /// Fixed steps that exceeded a stability limit and were sub-stepped.
    pub substepped: u64,
    pub limit_name: &'static str,
    pub removed: u64,
    /// An implicit scheme's solver iterations in this frame, solves that
    /// stopped at `max_iterations` and that fell back (`None` for an
    /// explicit scheme).
    pub solves: Option<Counts>,
    /// How many adaptive steps each limit set (in `Limits::NAMES` order),
    /// so a slow frame says why it is slow. A step cut to land on the
    /// frame's end counts for the limit it was cut from; fixed steps
    /// (`solver.dt`) count for none.
    pub limited_by: [u64; Limits::NAMES.len()],
}

impl FrameReport {
    /// The limits that set this frame's steps, most frequent first
    /// (`CFL 120, force 8`).
    pub fn limits_summary(&self) -> String {
        let mut v: Vec<(u64, &str)> =
            self.limited_by.iter().zip(Limits::NAMES.iter()).filter(|(n, _)| **n > 0).map(|(n, s)| (*n, *s)).collect();
        v.sort_by_key(|e| std::cmp::Reverse(e.0));
        v.iter().map(|(n, s)| format!("{s} {n}")).collect::<Vec<_>>().join(", ")
    }
}

/// The solver's time-step limits for the current state.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub cfl: f64,
    pub force: f64,
    pub viscous: f64,
    /// The LLSPH positivity bound (infinite without mixing).
    pub diffusion: f64,
    /// The capillary wave limit (infinite without tension).
    pub capillary: f64,
}

impl Limits {
    /// The limits for smoothing length `h`, Courant number `cfl`, a signal
    /// speed `c + v`, a top acceleration, a top kinematic viscosity and the
    /// diffusion bound: `cfl h / (c + v)`, `0.25 sqrt(h / a)`, `0.125 h^2 / nu`.
    pub fn new(cfl: f64, h: f64, speed: f64, accel: f64, nu: f64, diffusion: f64) -> Limits {
        Limits {
            cfl: cfl * h / speed.max(1e-300),
            force: if accel > 0.0 { 0.25 * (h / accel).sqrt() } else { f64::INFINITY },
            viscous: if nu > 0.0 { 0.125 * h * h / nu } else { f64::INFINITY },
            diffusion,
            capillary: f64::INFINITY,
        }
    }

    /// The limits' names, in the order `index` numbers them, then the
    /// emitter's one layer a step (`EMITTER`), which the step adds.
    pub const NAMES: [&'static str; 6] = ["CFL", "force", "viscous", "diffusion", "capillary", "emitter"];
    pub const EMITTER: usize = 5;

    /// The smallest limit and its index in `NAMES`.
    pub fn index(&self) -> (f64, usize) {
        let all = [self.cfl, self.force, self.viscous, self.diffusion, self.capillary];
        let mut best = (all[0], 0);
        for (k, &l) in all.iter().enumerate().skip(1) {
            if l < best.0 {
                best = (l, k);
            }
        }
        best
    }
}

impl Solver {
    fn check_finite(&self, frame: u32) -> Result<(), SimError> {
        let bad = |what: &'static str, v: &[Vector3<f64>]| -> Option<SimError> {
            v.par_iter()
                .position_first(|x| !(x.x.is_finite() && x.y.is_finite() && x.z.is_finite()))
                .map(|i| SimError::NonFinite { frame, step: self.step, id: self.p.id[i], what })
        };
        if let Some(e) = bad("position", &self.p.x).or_else(|| bad("velocity", &self.p.v)) {
            return Err(e);
        }
        Ok(())
    }

    /// Advance to exactly `t_end`, the time of `frame`; `on_step` runs
    /// after every step (the bubbles follow the liquid there).
    pub fn advance_to(
        &mut self,
        t_end: f64,
        frame: u32,
        mut on_step: impl FnMut(&mut Solver),
    ) -> Result<FrameReport, SimError> {
        let mut rep = FrameReport { min_dt: f64::INFINITY, ..Default::default() };
        let mut steps = 0u64;
        let counts0 = self.scheme.counts();
        self.scheme.begin_frame();
        while self.time < t_end {
            if self.p.is_empty() {
                self.wait_for_emitters(t_end);
                continue;
            }
            if steps == 0 {
                // Name the particle that brought a non-finite value in.
                self.check_finite(frame)?;
            }
            if self.boundary.moving() {
                // Moving solids: the boundary particles go where their
                // motion has them now, and every list is rebuilt.
                self.boundary.move_to(self.time);
                self.bgrid.build(&self.boundary.x);
                self.bgrid.mark_reach();
                self.lists_valid = false;
            }
            self.compute_density();
            self.before_forces();
            let limits = self.compute_forces();
            if let Some(i) = self.acc.iter().position(|a| !a.iter().all(|c| c.is_finite())) {
                let id = self.p.id[i];
                return Err(SimError::NonFinite { frame, step: self.step, id, what: "acceleration" });
            }
            let (dt, last) = self.choose_dt(&limits, t_end, frame, &mut rep)?;
            self.integrate(dt);
            self.time = if last { t_end } else { self.time + dt };
            self.step += 1;
            self.last_dt = dt;
            steps += 1;
            rep.min_dt = rep.min_dt.min(dt);
            rep.max_dt = rep.max_dt.max(dt);
            self.check_finite(frame)?;
            self.emit();
            self.remove_outside(&mut rep);
            on_step(self);
            if steps >= self.settings.max_steps_per_frame && self.time < t_end {
                return Err(SimError::TooManySteps { frame, max: self.settings.max_steps_per_frame, dt });
            }
        }
        rep.steps = steps;
        if steps == 0 {
            rep.min_dt = 0.0;
        }
        if let (Some(now), Some(before)) = (self.scheme.counts(), counts0) {
            rep.solves = Some(now.since(&before));
        }
        Ok(rep)
    }

    /// With no particles, nothing steps until an emitter starts: the time
    /// moves on to its next layer.
    fn wait_for_emitters(&mut self, t_end: f64) {
        let next = self.emitters.iter().map(|e| e.start).filter(|&t| t <= t_end).fold(f64::INFINITY, f64::min);
        if !next.is_finite() {
            self.time = t_end;
            return;
        }
        if next > self.time {
            self.time = next;
        } else {
            // A layer is due strictly after its time: step to the
            // next one (nothing else moves while the scene is empty).
            let gap = self.emitters.iter().map(|e| e.spacing / e.speed).fold(f64::INFINITY, f64::min);
            self.time = (self.time + gap).min(t_end);
        }
        self.emit();
    }

    /// The step: the smallest limit (and at most one emitted layer a
    /// step), or the fixed `solver.dt` (sub-stepped past a limit, an error
    /// with `--strict`), cut to land on `t_end` (and never leaving less than
    /// half a step to it). Also whether it is the frame's last.
    fn choose_dt(
        &self,
        limits: &Limits,
        t_end: f64,
        frame: u32,
        rep: &mut FrameReport,
    ) -> Result<(f64, bool), SimError> {
        let (mut limit, mut which) = limits.index();
        for e in &self.emitters {
            if e.stop > self.time && e.spacing / e.speed < limit {
                limit = e.spacing / e.speed;
                which = Limits::EMITTER;
            }
        }
        let name = Limits::NAMES[which];
        let mut dt = match self.settings.fixed_dt {
            Some(fixed) => {
                if fixed > limit {
                    if self.settings.strict {
                        return Err(SimError::StepLimit { frame, dt: fixed, limit, limit_name: name });
                    }
                    rep.substepped += 1;
                    rep.limit_name = name;
                    fixed / (fixed / limit).ceil()
                } else {
                    fixed
                }
            }
            None => limit,
        };
        if dt == limit {
            rep.limited_by[which] += 1;
        }
        let remaining = t_end - self.time;
        let last = dt >= remaining * (1.0 - 1e-12);
        if last {
            dt = remaining;
        } else if dt > 0.5 * remaining {
            dt = 0.5 * remaining;
        }
        Ok((dt, last))
    }

    /// `v += dt a`, the scheme's correction of the velocities, `x += dt v`
    /// (wrapped into a periodic domain), and the fractions' and the gas's
    /// diffusion.
    fn integrate(&mut self, dt: f64) {
        let dom = self.forces.domain;
        self.p.v.par_iter_mut().zip(self.acc.par_iter()).for_each(|(v, a)| *v += a * dt);
        self.correct(dt);
        self.p.v.par_iter().zip(self.p.x.par_iter_mut()).for_each(|(v, x)| {
            *x += *v * dt;
            dom.wrap(x);
        });
        if let Some(m) = &self.mix {
            m.integrate(dt, &self.p.fluid, &mut self.p.c);
        }
        if !self.dgdt.is_empty() {
            self.p.gas.par_iter_mut().zip(self.dgdt.par_iter()).for_each(|(g, r)| *g += dt * r);
        }
    }

    /// Particles that left `solver.bounds` are removed.
    fn remove_outside(&mut self, rep: &mut FrameReport) {
        let Some((lo, hi)) = self.settings.bounds else { return };
        let inside = |x: &Vector3<f64>| (0..3).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
        let gone = self.p.x.iter().filter(|x| !inside(x)).count() as u64;
        if gone > 0 {
            let keep: Vec<bool> = self.p.x.iter().map(inside).collect();
            self.p.retain(&keep);
            self.lists_valid = false;
            self.scheme.retain(&keep);
            self.removed += gone;
            rep.removed += gone;
        }
    }

    /// The scheme's work after the density, before the forces (DFSPH's
    /// divergence solve); the force pass then sees the velocities it left.
    fn before_forces(&mut self) {
        let t0 = Instant::now();
        let hint = StepHint { cfl: self.settings.cfl, fixed_dt: self.settings.fixed_dt, gravity: self.forces.gravity };
        let mut v = std::mem::take(&mut self.p.v);
        let ran = self.scheme.before_forces(&view!(self), &mut v, &hint);
        if ran {
            self.local.par_iter_mut().zip(v.par_iter()).for_each(|(l, v)| l.v = *v);
            self.pairs_fresh = true;
        }
        self.p.v = v;
        self.timing.pressure_solve += t0.elapsed();
    }

    /// The scheme's correction of the predicted velocities over the step
    /// `dt` (DFSPH's density solve), and the pressure it reports.
    fn correct(&mut self, dt: f64) {
        let t0 = Instant::now();
        let mut v = std::mem::take(&mut self.p.v);
        let g = self.forces.gravity;
        self.scheme.correct(&view!(self), &mut v, dt, g, &mut self.pressure);
        self.p.v = v;
        self.timing.pressure_solve += t0.elapsed();
    }
}
