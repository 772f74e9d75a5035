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
//!
//! (docs/method.md#bubble-contacts)

/// The longest step a bubble's contacts are integrated over explicitly,
/// in radians of its springs. Symplectic Euler is stable below 2, but a
/// bubble packed in foam has a dozen springs, so the network's fastest mode
/// rings up to twice as fast as the sum of a bubble's springs on it alone
/// (the Gershgorin bound on the stiffness matrix), and the dashpot takes its
/// share. Past it the bubble's contacts are implicit (`implicit`); below
/// it the explicit step is the more accurate (backward Euler damps a
/// rebound by about `(omega dt)^2 / 2` a step).
pub const CONTACT_STEP: f64 = 0.5;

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

/// Stiffness of a contact now (N/m): the spring while the two overlap,
/// the cohesive spring of a bond that still holds, else none (the
/// derivative of [`normal_force`] in the overlap).
pub fn stiffness(overlap: f64, k: f64, cohesion: Option<(f64, f64)>) -> f64 {
    if overlap > 0.0 {
        return k;
    }
    match cohesion {
        Some((kc, breakage)) if -kc * overlap <= breakage => kc,
        _ => 0.0,
    }
}

/// Whether an explicit step `dt` resolves the contacts, of total
/// stiffness `k`, of a bubble of mass `m`: `sqrt(k / m) dt` within
/// [`CONTACT_STEP`]. A bubble that is not resolved has its contacts
/// integrated implicitly (`implicit`).
pub fn resolves(m: f64, k: f64, dt: f64) -> bool {
    k * dt * dt <= CONTACT_STEP * CONTACT_STEP * m
}

/// The weight `w` (kg) of a contact of stiffness `k` (from [`stiffness`])
/// and dashpot `c` in the implicit step `dt`: `dt` times the change of its
/// force per unit normal speed, `dt (c + dt k)` while the two overlap, and
/// `dt^2 k` for a bond in tension, which has no dashpot.
pub fn implicit_weight(overlap: f64, k: f64, c: f64, dt: f64) -> f64 {
    dt * (if overlap > 0.0 { c } else { 0.0 } + dt * k)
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
