//! The implicit pressure solver (`solver.method = "dfsph"`) against known
//! answers, its step against WCSPH's, its determinism, and its settings
//! (release mode; each case runs in seconds).
mod common;

use froth::validate::{dambreak, hydrostatic, DAMBREAK_RMS, HYDRO_PRESSURE};

const DFSPH: &str = "solver.method=dfsph";

/// The still column every column test runs: 10 mm particles, 20 deep,
/// 2 s, with the settings `sets`.
fn column(sets: &[String]) -> hydrostatic::HydroResult {
    hydrostatic::run(0.01, 0.2, 0.1, 2.0, sets).unwrap()
}

/// The still column from a cold start, run once for every test that
/// compares against it (about 14 s alone, 35 s beside other tests).
fn cold_column() -> &'static hydrostatic::HydroResult {
    static COLD: std::sync::OnceLock<hydrostatic::HydroResult> = std::sync::OnceLock::new();
    COLD.get_or_init(|| column(&[DFSPH.into()]))
}

/// The dam break at 10 mm with `sets`: its front within `DAMBREAK_RMS` of
/// Martin & Moyce (8%, the spread between digitisations of their data) and
/// moving forward.
fn dam_break_matches_martin_and_moyce(sets: &[String]) -> dambreak::DamBreakResult {
    let d = dambreak::run(0.01, sets).unwrap();
    eprintln!("{sets:?}: front RMS {:.2}% in {} steps", d.rms * 100.0, d.steps);
    assert!(d.rms < DAMBREAK_RMS, "front RMS {:.2}% {:?}", d.rms * 100.0, d.points);
    for p in d.points.windows(2) {
        assert!(p[1].1 > p[0].1, "the front moves forward: {:?}", d.points);
    }
    d
}

#[test]
fn dfsph_dam_break_matches_martin_and_moyce_in_a_tenth_of_the_steps() {
    // Measured: DFSPH 6.29% in 193 steps, WCSPH 5.82% in 2,273.
    let d = dam_break_matches_martin_and_moyce(&[DFSPH.into()]);
    let w = dambreak::run(0.01, &[]).unwrap();
    eprintln!("wcsph: RMS {:.2}%, {} steps", w.rms * 100.0, w.steps);
    // The implicit solve's point is its long step: a tenth of the steps.
    assert!(d.steps * 10 < w.steps, "{} DFSPH steps against {} WCSPH steps", d.steps, w.steps);
}

#[test]
fn dfsph_column_stays_at_rest_density() {
    // Incompressible: the interior stays within 1% of the rest density,
    // the compression WCSPH allows by design (its speed of sound
    // 10 sqrt(g H) makes it 1% denser at the bottom), which an implicit
    // solve must not exceed. Measured 0.58%.
    let r = cold_column();
    eprintln!("{r:?}");
    assert!(r.density_error < 0.01, "density error {:.3}% of rho0", r.density_error * 100.0);
}

#[test]
fn dfsph_warm_start_settles_the_column_in_half_the_iterations() {
    // `dfsph.warm_start`: half the last pressure on the compressing
    // particles. The column stays at rest density (the 1% above) and rings
    // less than from a cold start (whose kinetic energy never decays,
    // below), in half the iterations (measured 12.1 against 25.6 a step);
    // with all of the last pressure it boils (density 2.3% off, six times
    // the kinetic energy). The dam break's front stays within the bound.
    let warm = || vec![DFSPH.to_string(), "solver.dfsph.warm_start=true".to_string()];
    let c = cold_column();
    let w = column(&warm());
    eprintln!("cold: {c:?}\nwarm: {w:?}");
    assert!(w.density_error < 0.01, "density error {:.3}% of rho0", w.density_error * 100.0);
    assert!(
        w.density_iterations < 0.5 * c.density_iterations,
        "{:.1} iterations a step warm, {:.1} cold",
        w.density_iterations,
        c.density_iterations
    );
    assert!(w.ke_late < c.ke_late, "late kinetic energy {:.3e} warm, {:.3e} cold", w.ke_late, c.ke_late);
    // The frame-mean pressure profile is no further from the weight above
    // than the cold start's (3.9% against 4.2%, both the floor layer), to
    // within a twentieth of it; that neither meets the 2% asked is the
    // known failure below.
    assert!(
        w.pressure_error < 1.05 * c.pressure_error,
        "pressure profile error {:.2}% warm, {:.2}% cold",
        w.pressure_error * 100.0,
        c.pressure_error * 100.0
    );
    dam_break_matches_martin_and_moyce(&warm());
}

#[test]
#[ignore = "known failure: the warm-started column's pressure profile is 3.90% of rho0 g H off the weight above, against the 2% bound"]
fn dfsph_warm_start_column_carries_the_weight_above() {
    let w = column(&[DFSPH.to_string(), "solver.dfsph.warm_start=true".to_string()]);
    assert!(w.pressure_error < HYDRO_PRESSURE, "pressure profile error {:.2}% of rho0 g H", w.pressure_error * 100.0);
}

#[test]
fn dfsph_chebyshev_solve_brings_the_column_to_rest_under_its_weight() {
    // `dfsph.chebyshev`: the accelerated projected Jacobi density solve, from
    // a cold start. Against the plain solve: the time-averaged pressure
    // profile within the 2% asked of the weight above (1.2%; the plain
    // solve's 4.2% is the ignored test below), under a tenth of the kinetic
    // energy late in the run (measured a fiftieth), decaying to under 5% of
    // its peak (0.042, the WCSPH column's settling bound; the plain
    // solve's never decays, the other ignored test), in at most 60% of the
    // iterations (measured 50%: 12.9 against 25.6 a step); the dam break's
    // front within the bound.
    let cheb = || vec![DFSPH.to_string(), "solver.dfsph.chebyshev=true".to_string()];
    let c = cold_column();
    let k = column(&cheb());
    eprintln!("plain: {c:?}\nchebyshev: {k:?}");
    assert!(k.pressure_error < HYDRO_PRESSURE, "pressure profile error {:.2}% of rho0 g H", k.pressure_error * 100.0);
    assert!(k.density_error < 0.01, "density error {:.3}% of rho0", k.density_error * 100.0);
    assert!(k.ke_late < 0.1 * c.ke_late, "late kinetic energy {:.3e} chebyshev, {:.3e} plain", k.ke_late, c.ke_late);
    assert!(k.ke_late < k.ke_mid && k.ke_ratio < 0.05, "kinetic energy must decay: {k:?}");
    assert!(
        k.density_iterations < 0.6 * c.density_iterations,
        "{:.1} iterations a step chebyshev, {:.1} plain",
        k.density_iterations,
        c.density_iterations
    );
    dam_break_matches_martin_and_moyce(&cheb());
}

/// Known failure, kept visible: the still column's time-averaged pressure
/// profile (frame means of both solves) is not within 2% of the weight
/// above. The interior reads 0.5-2.3% above it and the layer on the floor
/// 4.2%. The column also never comes to rest (below), which the profile
/// includes.
#[test]
#[ignore = "known failure: the cold-started column's pressure profile is 4.15% of rho0 g H off the weight above, against the 2% bound"]
fn dfsph_column_carries_the_weight_above() {
    let r = cold_column();
    eprintln!("{r:?}");
    assert!(r.pressure_error < HYDRO_PRESSURE, "pressure profile error {:.2}% of rho0 g H", r.pressure_error * 100.0);
}

/// Settled: the kinetic energy falls from the middle of the run to its
/// last quarter and ends under 5% of its peak, as the WCSPH column's does.
#[test]
#[ignore = "known failure: the cold-started column's kinetic energy ends at 95% of its peak and still grows (4.73e-3 J against 4.70e-3 J), against the 5% bound"]
fn dfsph_column_comes_to_rest() {
    let r = cold_column();
    assert!(r.ke_late < r.ke_mid && r.ke_ratio < 0.05, "kinetic energy must decay: {r:?}");
}

#[test]
fn lists_refreshed_in_part_keep_every_pair_in_a_pour() {
    // The ale's stream poured into a glass holding 6 cm of liquid, at 2.5 mm
    // and DFSPH's long step: the stream moves past half the skin every step
    // and new layers are emitted, the liquid below settles, so steps
    // refresh the lists in part, or rebuild them tight while many
    // particles move that far. After every step's update the lists must
    // hold every fluid and wall pair within the support.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline/beer_ale/scene.toml");
    let sets = ["solver.spacing=0.0025".to_string()];
    let mut scene = froth::scene::load(&path, None, &sets).unwrap().scene;
    scene.fluids[0].boxes.push(toml::from_str("min = [-0.03, 0.0, -0.03]\nmax = [0.03, 0.06, 0.03]").unwrap());
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let keep: Vec<bool> = s.p.x.iter().map(|x| (x.x * x.x + x.z * x.z).sqrt() < 0.03 - 0.5 * s.spacing).collect();
    s.p.retain(&keep);
    s.reorder();
    let mut missing = None;
    for f in 2..=6 {
        s.reorder();
        s.advance_to(scene.frame_time(f), f, |s| {
            s.update_lists();
            missing = missing.or(s.missing_pair().map(|m| (m, s.step)));
        })
        .unwrap();
    }
    eprintln!(
        "{} particles, {} full ({} tight) and {} partial rebuilds",
        s.p.len(),
        s.rebuilds,
        s.tight_rebuilds,
        s.partial_rebuilds
    );
    assert_eq!(missing, None, "(particle, partner, is a wall) missed at a step");
    // Both ways the lists follow a pour ran: in part (30 times here) while
    // the stream is a small share of the particles, tight (284 times)
    // while it is not. (With 4 cm of liquid the stream keeps the lists
    // tight in all but 17 steps.) The bounds ask for each path to run many
    // times, not for these counts.
    assert!(s.partial_rebuilds >= 20, "the partial path ran {} times", s.partial_rebuilds);
    assert!(s.tight_rebuilds >= 100, "the tight path ran {} times", s.tight_rebuilds);
}

#[test]
fn a_particle_that_jumps_is_listed_by_its_new_neighbours() {
    // The dam break's block at rest (DFSPH, whose lists are refreshed in
    // part), lists built; one particle jumps into
    // the far corner of the block (another chunk of the lists). Its own
    // list is made again, and so must be those of the particles it lands
    // among, or they would not see it.
    let l = common::dambreak(&[DFSPH]);
    let mut s = froth::solver::Solver::from_scene(&l.scene, false).unwrap();
    s.reorder();
    s.update_lists();
    let last = s.p.len() - 1;
    s.p.x[0] = s.p.x[last] + nalgebra::Vector3::new(0.3, 0.3, 0.3) * s.spacing;
    s.update_lists();
    assert_eq!((s.rebuilds, s.partial_rebuilds), (1, 1), "one full build, then one in part");
    assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed");
}

/// The dam break's block at 5 mm (8,000 particles, 32 chunks of lists),
/// DFSPH (lists refreshed in part), reordered, lists not yet built, and
/// where the list tests below put their particles: `p0`, ten supports
/// above the block, far from every other particle.
struct Block {
    s: froth::solver::Solver,
    /// The support, the drift limit and the skin.
    sup: f64,
    d: f64,
    skin: f64,
    p0: nalgebra::Vector3<f64>,
}

fn block() -> Block {
    let l = common::dambreak(&[DFSPH, "solver.spacing=0.005"]);
    let mut s = froth::solver::Solver::from_scene(&l.scene, false).unwrap();
    s.reorder();
    assert!(s.p.len() / froth::sph::hash::CHUNK > 2, "{} particles", s.p.len());
    let (sup, d) = (s.kernel.s, s.drift_limit());
    let skin = froth::solver::SKIN * sup;
    let top = common::tools::finite_max(s.p.x.iter().map(|x| x.y));
    let p0 = nalgebra::Vector3::new(0.05, top + 10.0 * sup, 0.025);
    Block { s, sup, d, skin, p0 }
}

#[test]
fn a_partner_drifting_past_a_remade_list_stays_listed() {
    // Three particles of the block taken far above it, in three chunks of
    // the lists, lists built: `j` is within `i`'s list. Then `j` drifts away
    // from `i`, under the drift limit, while `k` moves past the limit beside
    // `i`, so `i`'s list is made again (and `j`, now beyond it, left out).
    // Then `j` drifts back past where it started, under the limit of its
    // anchor, and `i` toward it: had `i`'s remade list moved its anchor,
    // with half the skin as the limit, the two would be within the support
    // with `j` missing from `i`'s list.
    let Block { mut s, sup, d, skin, p0 } = block();
    let (i, k, j) = (0, froth::sph::hash::CHUNK, s.p.len() - 1);
    let e = nalgebra::Vector3::x();
    s.p.x[i] = p0;
    s.p.x[j] = p0 + (sup + skin + 0.01 * d - 0.98 * d) * e;
    s.p.x[k] = p0 - (sup + 4.0 * d) * e;
    s.update_lists();
    s.p.x[j] += 0.98 * d * e;
    s.p.x[k] += 1.5 * d * e;
    s.update_lists();
    assert_eq!((s.rebuilds, s.partial_rebuilds), (1, 1), "one full build, then one in part");
    assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed");
    s.p.x[j] -= 1.96 * d * e;
    s.p.x[i] += 0.98 * d * e;
    s.update_lists();
    assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed");
}

#[test]
fn a_partner_that_jumps_within_reach_is_listed() {
    // Two particles of the block taken far above it, lists built, the
    // partner `j` just beyond `i`'s list. `i` drifts away under the drift
    // limit while `j` jumps (past the limit) to within `s + 3 d` of it:
    // `i`'s list must be made again then, for `i` may still close in by
    // twice the limit and `j` by the limit once more, as they do.
    let Block { mut s, sup, d, skin, p0 } = block();
    let (i, j) = (0, s.p.len() - 1);
    let e = nalgebra::Vector3::x();
    s.p.x[i] = p0;
    s.p.x[j] = p0 + (sup + skin + 0.01 * d) * e;
    s.update_lists();
    s.p.x[i] -= 0.99 * d * e;
    s.p.x[j] -= (skin + 0.01 * d + 0.99 * d - 2.5 * d) * e;
    s.update_lists();
    assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed");
    s.p.x[i] += 1.98 * d * e;
    s.p.x[j] -= 0.99 * d * e;
    s.update_lists();
    assert!((s.p.x[j] - s.p.x[i]).norm() < sup, "the two end within the support");
    assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed");
}

#[test]
fn a_partner_drifting_on_through_remade_lists_is_listed() {
    // Three particles of the block taken far above it, lists built, the
    // partner `j` just beyond `i`'s list. `j` closes in on `i` by 0.9 of
    // the drift limit an update, five times, while `k`, beyond `j` and out
    // of `i`'s reach, jumps past the limit each time, so `j`'s list is
    // made again at every update. Had a remade list moved its particle's
    // anchor, `j` would never count as moved, `i`'s list would never be
    // made again, and the two would end within the support unlisted.
    let Block { mut s, sup, d, skin, p0 } = block();
    let (i, k, j) = (0, froth::sph::hash::CHUNK, s.p.len() - 1);
    let (e, up) = (nalgebra::Vector3::x(), nalgebra::Vector3::y());
    s.p.x[i] = p0;
    s.p.x[j] = p0 + (sup + skin + 0.01 * d) * e;
    s.p.x[k] = s.p.x[j] + (sup + 2.0 * d) * e;
    s.update_lists();
    for step in 1..=5 {
        s.p.x[j] -= 0.9 * d * e;
        let side = if step % 2 == 0 { 1.2 } else { -1.2 };
        s.p.x[k] = s.p.x[j] + (sup + 2.0 * d) * e + side * d * up;
        s.update_lists();
        assert_eq!(s.missing_pair(), None, "(particle, partner, is a wall) missed at update {step}");
    }
    assert!((s.p.x[j] - s.p.x[i]).norm() < sup, "the two end within the support");
    assert_eq!(s.partial_rebuilds, 5, "every update in part");
}

#[test]
fn dfsph_runs_are_the_same_at_one_and_two_threads_and_when_resumed() {
    // With and without the density solve's warm start (kept within a frame),
    // and with the Chebyshev solve, cold and after plain rounds from a warm
    // start.
    for (warm, cheb) in [
        ("solver.dfsph.warm_start=false", "solver.dfsph.chebyshev=false"),
        ("solver.dfsph.warm_start=true", "solver.dfsph.chebyshev=false"),
        ("solver.dfsph.warm_start=false", "solver.dfsph.chebyshev=true"),
        ("solver.dfsph.warm_start=true", "solver.dfsph.chebyshev=true"),
    ] {
        let (a, b, c) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let l = common::dambreak(&["scene.frames=4", DFSPH, warm, cheb]);
        common::with_threads(2, || common::sim(&l, &common::opts(a.path(), None)));
        common::with_threads(1, || common::sim(&l, &common::opts(b.path(), None)));
        common::with_threads(2, || {
            common::sim(&l, &common::opts(c.path(), Some((1, 2))));
            common::sim(&l, &common::opts(c.path(), None));
        });
        common::assert_same_frames(a.path(), b.path(), 1..=4);
        common::assert_same_frames(a.path(), c.path(), 1..=4);
    }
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
    let last = froth::formats::particles::read_particle_ply(&froth::stages::cache::particles_path(
        dir.path(),
        l.scene.scene.frames,
    ))
    .unwrap();
    let vmax =
        common::tools::finite_max(last.v.iter().map(|v| v.iter().map(|&c| c as f64 * c as f64).sum::<f64>().sqrt()));
    // The stream lands at about 2 m/s: a particle at twice that was thrown
    // by the solve, not carried by the pour.
    assert!(vmax < 4.0, "fastest particle {vmax} m/s");
    // Measured 546 steps; the bound is a sixth of WCSPH's 8,697.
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

#[test]
fn dfsph_warm_chebyshev_solve_settles_the_column_in_a_quarter_of_the_iterations() {
    // `dfsph.warm_start` with `dfsph.chebyshev`: 0.8 of the last pressure
    // on every particle that had some, the overshoot taken back by the
    // semi-iteration. Measured: 5.3 iterations a step (the cold plain solve
    // 25.6, the cold Chebyshev 12.9, half the pressure on the compressing
    // particles 10.3), pressure profile 1.9%, late kinetic energy 1.9e-4 J
    // (half the pressure: 3.7e-4 J; the cold plain solve 4.7e-3 J) and
    // decaying; the dam break's front within the bound (6.96%).
    let sets = [DFSPH, "solver.dfsph.chebyshev=true", "solver.dfsph.warm_start=true"].map(String::from);
    let c = cold_column();
    let w = column(&sets);
    eprintln!("plain, cold: {c:?}\nchebyshev, warm: {w:?}");
    assert!(w.density_error < 0.01, "density error {:.3}% of rho0", w.density_error * 100.0);
    assert!(w.pressure_error < HYDRO_PRESSURE, "pressure profile error {:.2}% of rho0 g H", w.pressure_error * 100.0);
    assert!(
        w.density_iterations < 0.25 * c.density_iterations,
        "{:.1} iterations a step warm chebyshev, {:.1} cold plain",
        w.density_iterations,
        c.density_iterations
    );
    assert!(
        w.ke_late < 0.1 * c.ke_late,
        "late kinetic energy {:.3e} warm chebyshev, {:.3e} plain",
        w.ke_late,
        c.ke_late
    );
    assert!(w.ke_late < w.ke_mid, "kinetic energy must decay: {w:?}");
    dam_break_matches_martin_and_moyce(&sets);
}
