//! Terminal rise: one bubble released at rest in still water (20 C:
//! 998.2 kg/m^3, 1.002e-3 Pa s) rises under buoyancy and drag until the two
//! balance. Reference: the terminal speed of the drag law that applies
//! (docs/method.md#bubble-motion), with the buoyancy of the gas density
//! froth's bubbles carry (`Params::gas_density`):
//!
//! - Stokes (`Re < 1`): `6 pi mu r v = V g (rho_l - rho_g)`, so
//!   `v = 2/9 (rho_l - rho_g) g r^2 / mu`;
//! - quadratic (`Re >= 1`, `C_d = 0.2` on the liquid's density):
//!   `0.5 C_d rho_l pi r^2 v^2 = V g (rho_l - rho_g)`, so
//!   `v = sqrt(8 g r (rho_l - rho_g) / (3 C_d rho_l))`, which is
//!   `sqrt(8 g r / (3 C_d))` for a weightless gas.
//!
//! Metric: `|v / v_law - 1|` after the run.

use crate::bubbles::motion::{self, LiquidAt};
use crate::bubbles::{Bubbles, Liquid, Params, Search};
use nalgebra::Vector3;
use std::time::Instant;

/// Still liquid below `level`, air above, and an optional flat ceiling (a
/// solid above `ceiling`).
#[derive(Debug, Clone, Copy)]
pub struct Still {
    pub level: f64,
    pub ceiling: Option<f64>,
    pub density: f64,
    pub viscosity: f64,
}

/// Water at 20 C everywhere, no ceiling.
pub const WATER: Still = Still { level: f64::INFINITY, ceiling: None, density: 998.2, viscosity: 1.002e-3 };

impl Liquid for Still {
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64) {
        let l = LiquidAt { velocity: Vector3::zeros(), density: self.density, viscosity: self.viscosity };
        (l, if p.y < self.level { 1.0 } else { 0.0 })
    }
    fn solid(&self, p: &Vector3<f64>, _within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        self.ceiling.map(|c| (c - p.y, Vector3::new(0.0, -1.0, 0.0), Vector3::zeros()))
    }
}

/// Vertical speed of one bubble of radius `r` released at rest in `WATER`,
/// after `t` seconds at the step `dt`, with the settings `p`.
pub fn rise(r: f64, dt: f64, t: f64, p: &Params) -> f64 {
    let mut b = Bubbles::default();
    b.push(Vector3::zeros(), Vector3::zeros(), motion::volume(r));
    let mut search = Search::default();
    let steps = (t / dt).round() as u64;
    for s in 0..steps {
        b.step(&WATER, p, dt, s, &mut search);
    }
    b.v[0].y
}

/// The drag law a terminal speed follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    Stokes,
    Quadratic,
}

impl Law {
    pub fn name(self) -> &'static str {
        match self {
            Law::Stokes => "Stokes",
            Law::Quadratic => "quadratic",
        }
    }
}

/// The terminal speed of `law` for a bubble of radius `r` and gas density
/// `gas` in `WATER` under gravity `g` (written out here, independent of
/// the bubble system's own helpers).
pub fn terminal_speed(law: Law, r: f64, g: f64, gas: f64) -> f64 {
    let (rho, mu) = (WATER.density, WATER.viscosity);
    match law {
        Law::Stokes => 2.0 / 9.0 * (rho - gas) * g * r * r / mu,
        Law::Quadratic => (8.0 * g * r * (rho - gas) / (3.0 * 0.2 * rho)).sqrt(),
    }
}

/// The radii of the case and the law each one's Reynolds number puts it
/// under: 25 and 50 um below Re 1, 0.2, 0.5 and 2 mm above.
pub const RADII: [(f64, Law); 5] = [
    (25e-6, Law::Stokes),
    (50e-6, Law::Stokes),
    (0.2e-3, Law::Quadratic),
    (0.5e-3, Law::Quadratic),
    (2e-3, Law::Quadratic),
];

/// Time each bubble is given to reach its terminal speed: nearly forty
/// times the slowest drag relaxation time of these radii (the 2 mm
/// bubble's, `m_eff / beta` at its terminal speed, 26 ms), after which the
/// approach (`tanh` for the quadratic law) is complete to round-off.
pub const RISE_TIME: f64 = 1.0;

#[derive(Debug, Clone)]
pub struct TerminalResult {
    pub radius: f64,
    pub law: Law,
    pub dt: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    /// The speed reached, m/s.
    pub speed: f64,
    /// The law's terminal speed, m/s.
    pub expected: f64,
    /// `speed / expected - 1`.
    pub error: f64,
    /// The Reynolds number at the speed reached.
    pub reynolds: f64,
}

/// One bubble of radius `r` risen for `RISE_TIME` at the step `dt` with
/// the default bubble settings, against the terminal speed of `law`.
pub fn terminal(r: f64, law: Law, dt: f64) -> TerminalResult {
    let p = Params::default();
    let t0 = Instant::now();
    let speed = rise(r, dt, RISE_TIME, &p);
    let wall_seconds = t0.elapsed().as_secs_f64();
    let expected = terminal_speed(law, r, p.gravity.norm(), p.gas_density);
    let l = LiquidAt { velocity: Vector3::zeros(), density: WATER.density, viscosity: WATER.viscosity };
    TerminalResult {
        radius: r,
        law,
        dt,
        steps: (RISE_TIME / dt).round() as u64,
        wall_seconds,
        speed,
        expected,
        error: speed / expected - 1.0,
        reynolds: motion::reynolds(r, speed, &l),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_laws_terminal_speeds_are_the_published_ones() {
        // The published Stokes figures, which leave out the gas density and
        // round to 4 and 3 digits: 25 um 1.356 mm/s, 50 um 5.42 mm/s; the
        // gas's 1.8 kg/m^3 is 0.18% of the water's, so within 0.3%.
        for (r, published) in [(25e-6, 1.356e-3), (50e-6, 5.42e-3)] {
            let v = terminal_speed(Law::Stokes, r, 9.81, 1.8);
            assert!((v / published - 1.0).abs() < 0.003, "r = {r}: {v} against {published}");
        }
        // A weightless gas: the quadratic law's `sqrt(8 g r / (3 C_d))`
        // to round-off.
        let v = terminal_speed(Law::Quadratic, 1e-3, 9.81, 0.0);
        assert!((v / (8.0 * 9.81 * 1e-3 / 0.6f64).sqrt() - 1.0).abs() < 1e-12, "{v}");
    }

    #[test]
    fn each_radius_is_under_the_law_its_reynolds_number_gives() {
        // The case's own premise: Re < 1 for the Stokes radii, above it for
        // the quadratic ones, at the law's terminal speed.
        let l = LiquidAt { velocity: Vector3::zeros(), density: WATER.density, viscosity: WATER.viscosity };
        for (r, law) in RADII {
            let re = motion::reynolds(r, terminal_speed(law, r, 9.81, 1.8), &l);
            assert_eq!(re < 1.0, law == Law::Stokes, "r = {r}: Re {re}");
        }
    }

    #[test]
    fn every_bubble_reaches_its_laws_speed_at_the_longest_step() {
        // 1e-2 s, 1e5 drag relaxation times of the 25 um bubble: the
        // requirement's 1% holds at any step.
        for (r, law) in RADII {
            let t = terminal(r, law, 1e-2);
            assert!(t.error.abs() < crate::validate::TERMINAL_SPEED, "r = {r}: {} against {}", t.speed, t.expected);
        }
    }
}
