//! Emitters: a nozzle (a disk of lattice points perpendicular to its
//! direction) releases one layer of particles every `dx / speed` seconds
//! between its start and stop times, moving at `speed`.
//!
//! Layer `k` is due at `t_k = start + k dx / speed`; a step ending at `t`
//! releases every layer with `t_k < t`, each already advanced by
//! `speed (t - t_k)`.
//! The number of layers released is a function of the time alone, so a run
//! resumed from a frame's state releases exactly what an uninterrupted run
//! does, and new particles take the next ids in order.

use crate::scene::Fluid;
use nalgebra::Vector3;

#[derive(Debug, Clone)]
pub struct Emitter {
    pub fluid: u8,
    pub position: Vector3<f64>,
    pub direction: Vector3<f64>,
    pub speed: f64,
    pub start: f64,
    pub stop: f64,
    pub spacing: f64,
    /// Lattice offsets of one layer, in the nozzle plane.
    pub disk: Vec<Vector3<f64>>,
    /// Layers released so far.
    pub released: u64,
}

impl Emitter {
    /// The emitters of `fluids` (the scene's `[[fluid]]`, each
    /// `emitter` in order), their nozzles sampled at spacing `dx`.
    pub fn for_fluids(fluids: &[Fluid], dx: f64) -> Vec<Emitter> {
        let mut out = Vec::new();
        for (fi, f) in fluids.iter().enumerate() {
            for e in &f.emitters {
                let dir = Vector3::from(e.direction).normalize();
                // An orthonormal basis of the nozzle plane.
                let helper = if dir.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                let u = dir.cross(&helper).normalize();
                let w = dir.cross(&u);
                let n = (e.radius / dx).ceil() as i64;
                let mut disk = Vec::new();
                for i in -n..=n {
                    for j in -n..=n {
                        let o = u * (i as f64 * dx) + w * (j as f64 * dx);
                        if o.norm() <= e.radius + 1e-9 * dx {
                            disk.push(o);
                        }
                    }
                }
                out.push(Emitter {
                    fluid: fi as u8,
                    position: Vector3::from(e.position),
                    direction: dir,
                    speed: e.speed,
                    start: e.start,
                    stop: e.stop.unwrap_or(f64::INFINITY),
                    spacing: dx,
                    disk,
                    released: 0,
                });
            }
        }
        out
    }

    /// Layers due by time `t`: those with `t_k < t` and `t_k <= stop`
    /// (strictly before `t`, so the state at a frame time, before any
    /// release at that instant, is the same whether resumed or not).
    pub fn due(&self, t: f64) -> u64 {
        if t <= self.start {
            return 0;
        }
        let rate = self.speed / self.spacing;
        let before = ((t - self.start) * rate).ceil() as u64;
        if self.stop.is_finite() {
            before.min(((self.stop - self.start) * rate).floor() as u64 + 1)
        } else {
            before
        }
    }

    /// The particles of the layers due by `t` and not yet released:
    /// positions and the common velocity. Advances `released`.
    pub fn release(&mut self, t: f64, out: &mut Vec<Vector3<f64>>) -> Vector3<f64> {
        let due = self.due(t);
        for k in self.released..due {
            let tk = self.start + k as f64 * self.spacing / self.speed;
            let centre = self.position + self.direction * (self.speed * (t - tk));
            out.extend(self.disk.iter().map(|o| centre + o));
        }
        self.released = self.released.max(due);
        self.direction * self.speed
    }
}
