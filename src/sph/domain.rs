//! The simulation domain: unbounded by default, optionally periodic per
//! axis. Every pair displacement goes through `delta`, which takes the
//! minimum image across periodic axes (a no-op without them).

use crate::scene::Periodic;
use nalgebra::Vector3;

#[derive(Debug, Clone, Copy, Default)]
pub struct Domain {
    pub periodic: bool,
    pub axes: [bool; 3],
    pub min: [f64; 3],
    pub len: [f64; 3],
}

impl Domain {
    pub fn new(p: Option<&Periodic>) -> Domain {
        match p {
            Some(p) if p.axes.iter().any(|&a| a) => {
                Domain { periodic: true, axes: p.axes, min: p.min, len: [0, 1, 2].map(|a| p.max[a] - p.min[a]) }
            }
            _ => Domain::default(),
        }
    }

    /// `a - b`, by the minimum image on periodic axes.
    #[inline(always)]
    pub fn delta(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
        let mut d = a - b;
        if self.periodic {
            for k in 0..3 {
                if self.axes[k] {
                    d[k] -= self.len[k] * (d[k] / self.len[k]).round();
                }
            }
        }
        d
    }

    /// Bring a position back into `[min, max)` on periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vector3<f64>) {
        if self.periodic {
            for k in 0..3 {
                if self.axes[k] {
                    let mut t = (x[k] - self.min[k]).rem_euclid(self.len[k]);
                    if t >= self.len[k] {
                        t = 0.0;
                    }
                    x[k] = self.min[k] + t;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_and_wrap() {
        let d = Domain::new(Some(&Periodic { min: [0.0; 3], max: [1.0, 2.0, 1.0], axes: [true, false, true] }));
        let a = Vector3::new(0.05, 0.0, 0.5);
        let b = Vector3::new(0.95, 1.9, 0.5);
        let r = d.delta(&a, &b);
        assert!((r.x - 0.1).abs() < 1e-12 && (r.y + 1.9).abs() < 1e-12 && r.z == 0.0);
        let mut x = Vector3::new(-0.25, 3.0, 1.25);
        d.wrap(&mut x);
        assert!((x.x - 0.75).abs() < 1e-12 && x.y == 3.0 && (x.z - 0.25).abs() < 1e-12);
        let u = Domain::new(None);
        assert_eq!(u.delta(&a, &b), a - b);
    }
}
