//! Accuracy against known answers (release mode; sizes that run in seconds).
use froth::validate::{dambreak, hydrostatic, momentum};

#[test]
fn hydrostatic_column_matches_the_weight_above() {
    let r = hydrostatic::run(0.01, 0.2, 0.1, 2.0, &[]).unwrap();
    assert!(r.pressure_error < 0.02, "pressure profile error {:.2}% of rho0 g H", r.pressure_error * 100.0);
    assert!(r.density_error < 0.001, "density error {:.3}% of rho0", r.density_error * 100.0);
    assert!(r.ke_late < r.ke_mid && r.ke_ratio < 0.05, "kinetic energy must decay: {r:?}");
}

#[test]
fn momentum_is_conserved_to_round_off() {
    let r = momentum::run(0.01, 0.1).unwrap();
    assert!(r.drift < 1e-12, "momentum drift {:.2e}", r.drift);
    assert!(r.steps > 100);
}

fn check_dambreak(dx: f64) {
    let r = dambreak::run(dx, &[]).unwrap();
    assert_eq!(r.points.len(), 9, "every Martin & Moyce point with T <= 6");
    assert!(r.rms < froth::validate::DAMBREAK_RMS, "dx {dx}: front RMS {:.2}% {:?}", r.rms * 100.0, r.points);
    // The front moves forward monotonically and stays in the channel.
    for w in r.points.windows(2) {
        assert!(w[1].1 > w[0].1);
    }
    assert!(r.points.last().unwrap().1 < 10.0);
}

#[test]
fn dambreak_front_matches_martin_and_moyce_at_10mm() {
    check_dambreak(0.01);
}

#[test]
fn dambreak_front_matches_martin_and_moyce_at_5mm() {
    check_dambreak(0.005);
}

/// Stability as the spacing shrinks (SPlisHSPlasH's DFSPH blows up here).
/// About 8 minutes on 2 cores: `cargo test --release -- --ignored`.
#[test]
#[ignore]
fn dambreak_stays_stable_and_accurate_at_2_5mm() {
    check_dambreak(0.0025);
}
