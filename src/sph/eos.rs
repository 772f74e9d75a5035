//! Equations of state.
//!
//! - Tait (Becker & Teschner 2007): `p = B ((rho / rho0)^gamma - 1)`,
//!   `B = rho0 c^2 / gamma`, with integer `gamma` evaluated by `powi` so the
//!   result is the same on every platform.
//! - Linear, as printed by Liu et al. (2011): `p = k (rho - rho0)`; its speed
//!   of sound is `sqrt(k)`.
//!
//! Negative pressures are clamped to zero (free-surface particles have a
//! truncated kernel and would otherwise pull together: tensile instability).
//!
//! (docs/method.md#wcsph)

use crate::scene::EosKind;

#[derive(Debug, Clone, Copy)]
pub struct Eos {
    pub kind: EosKind,
    pub rho0: f64,
    /// Tait `B`, or linear `k`.
    pub stiffness: f64,
    pub gamma: i32,
    /// Speed of sound at rest density.
    pub c0: f64,
}

impl Eos {
    pub fn tait(rho0: f64, c0: f64, gamma: u32) -> Eos {
        let g = gamma as i32;
        Eos { kind: EosKind::Tait, rho0, stiffness: rho0 * c0 * c0 / g as f64, gamma: g, c0 }
    }

    pub fn linear(rho0: f64, k: f64) -> Eos {
        Eos { kind: EosKind::Linear, rho0, stiffness: k, gamma: 1, c0: k.sqrt() }
    }

    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        let p = match self.kind {
            EosKind::Tait => self.stiffness * ((rho / self.rho0).powi(self.gamma) - 1.0),
            EosKind::Linear => self.stiffness * (rho - self.rho0),
        };
        p.max(0.0)
    }

    /// Density at pressure `p >= 0` (the inverse, for the hydrostatic check).
    pub fn density_at(&self, p: f64) -> f64 {
        match self.kind {
            EosKind::Tait => {
                // (1 + p/B)^(1/gamma) by Newton on x^gamma = 1 + p/B, avoiding powf.
                let t = 1.0 + p / self.stiffness;
                let mut x = 1.0 + (t - 1.0) / self.gamma as f64;
                for _ in 0..50 {
                    let fx = x.powi(self.gamma) - t;
                    let dfx = self.gamma as f64 * x.powi(self.gamma - 1);
                    let nx = x - fx / dfx;
                    if (nx - x).abs() < 1e-16 {
                        x = nx;
                        break;
                    }
                    x = nx;
                }
                self.rho0 * x
            }
            EosKind::Linear => self.rho0 + p / self.stiffness,
        }
    }

    /// Local speed of sound `sqrt(dp/drho)`.
    #[inline(always)]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        match self.kind {
            EosKind::Tait => {
                let r = (rho / self.rho0).max(1.0);
                self.c0 * r.powi(self.gamma - 1).sqrt()
            }
            EosKind::Linear => self.c0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tait_inverse_and_sound_speed() {
        let e = Eos::tait(1000.0, 20.0, 7);
        for p in [0.0, 10.0, 1000.0, 5e4] {
            let rho = e.density_at(p);
            assert!((e.pressure(rho) - p).abs() < 1e-9 * (1.0 + p), "p={p}");
        }
        // dp/drho at rest = c0^2.
        let d = 1e-6;
        let dp = (e.pressure(1000.0 + d) - e.pressure(1000.0)) / d;
        assert!((dp - 400.0).abs() < 1e-3, "{dp}");
        assert_eq!(e.pressure(990.0), 0.0);
        let l = Eos::linear(1000.0, 5.0);
        assert_eq!(l.pressure(1002.0), 10.0);
        assert_eq!(l.density_at(10.0), 1002.0);
    }
}
