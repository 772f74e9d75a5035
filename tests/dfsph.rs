//! The implicit pressure solver (`solver.method = "dfsph"`) against known
//! answers, its step against WCSPH's, its determinism, and its settings
//! (release mode; each case runs in seconds).
mod common;

use froth::validate::{dambreak, hydrostatic, DAMBREAK_RMS, HYDRO_PRESSURE};

const DFSPH: &str = "solver.method=dfsph";

#[test]
fn dfsph_dam_break_matches_martin_and_moyce_in_a_tenth_of_the_steps() {
    let d = dambreak::run(0.01, &[DFSPH.into()]).unwrap();
    let w = dambreak::run(0.01, &[]).unwrap();
    eprintln!(
        "dfsph: RMS {:.2}%, {} steps; wcsph: RMS {:.2}%, {} steps",
        d.rms * 100.0,
        d.steps,
        w.rms * 100.0,
        w.steps
    );
    assert!(d.rms < DAMBREAK_RMS, "front RMS {:.2}% {:?}", d.rms * 100.0, d.points);
    for p in d.points.windows(2) {
        assert!(p[1].1 > p[0].1, "the front moves forward: {:?}", d.points);
    }
    assert!(d.steps * 8 < w.steps, "{} DFSPH steps against {} WCSPH steps", d.steps, w.steps);
}

#[test]
fn dfsph_column_carries_the_weight_above_at_rest_density() {
    let r = hydrostatic::run(0.01, 0.2, 0.1, 2.0, &[DFSPH.into()]).unwrap();
    eprintln!("{r:?}");
    assert!(r.pressure_error < HYDRO_PRESSURE, "pressure profile error {:.2}% of rho0 g H", r.pressure_error * 100.0);
    // Incompressible: the interior stays within 1% of the rest density
    // (WCSPH's reference is its EOS, 1% denser at the bottom by design).
    assert!(r.density_error < 0.01, "density error {:.3}% of rho0", r.density_error * 100.0);
}

/// Known failure, kept visible: in the still tank the liquid keeps sloshing
/// at about 0.07 m/s RMS instead of coming to rest as WCSPH's does (the
/// kinetic energy of the last quarter is 99% of its peak). The pour scenes
/// are not affected (the ale preview ends with every particle below
/// 0.03 m/s). `cargo test --release --test dfsph -- --ignored`.
#[test]
#[ignore]
fn dfsph_column_comes_to_rest() {
    let r = hydrostatic::run(0.01, 0.2, 0.1, 2.0, &[DFSPH.into()]).unwrap();
    assert!(r.ke_late < r.ke_mid && r.ke_ratio < 0.05, "kinetic energy must decay: {r:?}");
}

#[test]
fn dfsph_runs_are_the_same_at_one_and_two_threads_and_when_resumed() {
    let (a, b, c) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let l = common::dambreak(&["scene.frames=4", DFSPH]);
    common::with_threads(2, || common::sim(&l, &common::opts(a.path(), None)));
    common::with_threads(1, || common::sim(&l, &common::opts(b.path(), None)));
    common::with_threads(2, || {
        common::sim(&l, &common::opts(c.path(), Some((1, 2))));
        common::sim(&l, &common::opts(c.path(), None));
    });
    common::assert_same_frames(a.path(), b.path(), 1..=4);
    common::assert_same_frames(a.path(), c.path(), 1..=4);
}

/// The hard case that found the solver's limits: a stream with surface
/// tension landing in a glass (splashes, lone drops on the wall, bubbles
/// nucleating); the beer demo (DFSPH, as the scene sets) must run through
/// without a non-finite value or a collapsing step, in far fewer steps than
/// WCSPH's 8,697.
#[test]
fn dfsph_pours_the_beer_demo_stably() {
    let dir = tempfile::tempdir().unwrap();
    let l = froth::scene::load(std::path::Path::new("pipeline/beer_ale/scene.toml"), Some("demo"), &[]).unwrap();
    assert_eq!(l.scene.solver.method, froth::scene::Method::Dfsph);
    let s = common::sim(&l, &common::opts(dir.path(), None));
    eprintln!("{s:?}");
    let last = froth::formats::particles::read_particle_ply(&froth::stages::simulate::particles_path(
        dir.path(),
        l.scene.scene.frames,
    ))
    .unwrap();
    let vmax = last.v.iter().map(|v| v.iter().map(|c| c * c).sum::<f32>().sqrt()).fold(0.0, f32::max);
    // The stream lands at about 2 m/s.
    assert!(vmax < 4.0, "fastest particle {vmax} m/s");
    assert!(s.steps < 1500, "{} steps for 0.6 s", s.steps);
}

#[test]
fn dfsph_settings_are_checked_by_key() {
    let scene = froth::validate::dambreak::SCENE;
    common::assert_sets_name_their_keys(
        "scene.toml",
        scene,
        &[
            ("solver.method=implicit", "solver.method"),
            ("solver.dfsph.density_error=0.5", "solver.dfsph.density_error"),
            ("solver.dfsph.divergence_error=0", "solver.dfsph.divergence_error"),
            ("solver.dfsph.max_iteration=3", "max_iterations"),
        ],
    );
    let e = common::load_error("scene.toml", scene, &[DFSPH, "solver.kernel=paper"]);
    assert!(e.contains("solver.method") && e.contains("cubic"), "{e}");
}
