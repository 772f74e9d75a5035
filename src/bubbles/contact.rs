//! Soft-sphere contacts (Cleary et al. 2007, §3.1 and §3.3, eq. 7).
//!
//! Along the line of centres, overlap `d = r_a + r_b - |x_a - x_b|`:
//! `F = k d - c v_n` (repulsive spring and dashpot, `v_n` the approach
//! speed's normal component, positive when closing) while `d > 0`. Between
//! dry foam bubbles, and dry bubbles and solids, the spring also pulls for
//! `d < 0` (cohesion, stiffness `k_c`) until its tension reaches the
//! breakage strength; wet bubbles have no cohesion.
//!
//! The paper's collision coefficient is a restitution `e`; for a linear
//! spring-dashpot with reduced mass `m*` the contact is a damped oscillator
//! whose rebound speed over approach speed is `exp(-pi zeta / sqrt(1 -
//! zeta^2))`, so `zeta = -ln e / sqrt(pi^2 + ln^2 e)` and `c = 2 zeta sqrt(k
//! m*)` gives exactly `e` (the standard relation, e.g. Tsuji et al. 1992).

/// Damping ratio giving restitution `e` (0 < e <= 1).
pub fn damping_ratio(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.max(1e-12).ln();
    -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
}

/// Dashpot coefficient for stiffness `k`, reduced mass `m` and damping
/// ratio `zeta` (from [`damping_ratio`] of the restitution).
pub fn dashpot(k: f64, m: f64, zeta: f64) -> f64 {
    2.0 * zeta * (k * m).sqrt()
}

/// Duration of one contact (half a damped period), for the step limit.
pub fn contact_time(k: f64, m: f64, e: f64) -> f64 {
    let z = damping_ratio(e);
    std::f64::consts::PI / ((k / m).sqrt() * (1.0 - z * z).sqrt())
}

/// Contact force magnitude along the normal (positive pushes apart).
/// `overlap` as above, `closing` the normal approach speed; `cohesion`:
/// `Some((k_c, breakage))` for a dry pair.
pub fn normal_force(overlap: f64, closing: f64, k: f64, c: f64, cohesion: Option<(f64, f64)>) -> f64 {
    if overlap > 0.0 {
        // Linear to the end of the contact (no clamp at zero force), the
        // model the restitution mapping is exact for.
        return k * overlap + c * closing;
    }
    match cohesion {
        Some((kc, breakage)) => {
            let pull = kc * overlap; // negative: attraction
            if -pull <= breakage {
                pull
            } else {
                0.0
            }
        }
        None => 0.0,
    }
}
