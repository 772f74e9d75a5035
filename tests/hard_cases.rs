//! Hard cases end cleanly: an automatic sub-step or an error naming the
//! frame and the cause; never a panic, never NaN in a cache.
mod common;
use common::*;
use froth::scene::load_str;
use froth::solver::{SimError, Solver};
use nalgebra::Vector3;

fn blob(n: usize, extra: &[&str]) -> froth::scene::Scene {
    let side = n as f64 * 0.01;
    let text = format!(
        r#"
[scene]
name = "blob"
frames = 3
[solver]
spacing = 0.01
[[fluid]]
name = "water"
density = 1000.0
speed_of_sound = 20.0
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [{side}, {side}, {side}]
hydrostatic = false
"#
    );
    let sets: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    load_str("blob.toml", &text, None, &sets).unwrap().scene
}

#[test]
fn a_lone_particle_falls_freely() {
    let scene = blob(1, &[]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    assert_eq!(s.p.len(), 1);
    let y0 = s.p.x[0].y;
    s.advance_to(0.2, 2, |_| {}).unwrap();
    let fall = y0 - s.p.x[0].y;
    let exact = 0.5 * 9.81 * 0.2 * 0.2;
    // The step's first-order error in position, about g t dt / 2, is far
    // under 1%; the velocity under constant gravity is exact to round-off.
    assert!((fall - exact).abs() < 0.01 * exact, "fell {fall} m, free fall {exact} m");
    assert!((s.p.v[0].y + 9.81 * 0.2).abs() < 1e-9);
}

#[test]
fn two_particles_at_one_position_end_cleanly() {
    // r = 0 makes every pair term's direction undefined; the kernels' guards
    // (the paper's spiky gradient is singular there) keep it finite.
    for kernel in ["cubic", "wendland", "paper"] {
        let scene = blob(2, &[&format!("solver.kernel=\"{kernel}\"")]);
        let mut s = Solver::from_scene(&scene, false).unwrap();
        s.p.x[1] = s.p.x[0];
        s.advance_to(0.05, 2, |_| {}).unwrap();
        assert!(s.p.x.iter().chain(s.p.v.iter()).all(|v| v.iter().all(|c| c.is_finite())), "{kernel}");
        assert!(s.rho.iter().all(|r| r.is_finite() && *r > 0.0), "{kernel}");
    }
}

#[test]
fn a_particle_thrown_far_away_is_carried_on() {
    let scene = blob(3, &[]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.p.x[5] = Vector3::new(3.0e7, -1.0e6, 42.0);
    s.p.v[5] = Vector3::new(30.0, 0.0, 0.0);
    s.advance_to(0.04, 2, |_| {}).unwrap();
    // Carried at 30 m/s: exact to the round-off of 3e7 m in f64 (4e-9 m
    // per step).
    assert!((s.p.x[5].x - (3.0e7 + 30.0 * 0.04)).abs() < 1e-6);
    assert!(s.p.x.iter().all(|v| v.iter().all(|c| c.is_finite())));
}

#[test]
fn a_stiff_equation_of_state_is_stepped_stably() {
    // Real water's speed of sound: 1500 m/s, a 75x smaller step.
    let scene = blob(5, &["fluid.water.speed_of_sound=1500.0", "scene.fps=100"]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let rep = s.advance_to(0.01, 2, |_| {}).unwrap();
    // The CFL limit 0.4 h / c (h = 0.01 m) is 2.7e-6 s: over 3,000
    // steps for 0.01 s, none longer than the limit (to its last digits),
    // and the blob at rest stays slow (an unstable step throws particles
    // at the speed of sound).
    assert!(rep.steps > 3000, "{} steps", rep.steps);
    assert!(rep.max_dt <= 0.4 * 0.01 / 1500.0 * 1.0001);
    assert!(s.p.v.iter().all(|v| v.norm() < 1.0));
}

#[test]
fn a_fixed_step_above_the_limit_is_substepped_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let l = dambreak(&["solver.dt=0.002"]);
    let s = sim(&l, &opts(dir.path(), Some((1, 2))));
    assert!(s.substepped > 0, "{s:?}");
    assert!(s.warnings.iter().any(|w| w.contains("frame 2") && w.contains("CFL")), "{:?}", s.warnings);
    // A fixed step within the limits is taken as it is.
    let dir = tempfile::tempdir().unwrap();
    let s = sim(&dambreak(&["solver.dt=0.0001"]), &opts(dir.path(), Some((1, 2))));
    assert_eq!(s.substepped, 0);
    assert_eq!(s.steps, 400);
}

#[test]
fn strict_makes_the_limit_an_error_naming_frame_and_limit() {
    let dir = tempfile::tempdir().unwrap();
    let l = dambreak(&["solver.dt=0.002"]);
    let mut o = opts(dir.path(), Some((1, 3)));
    o.strict = true;
    let e = froth::stages::simulate::simulate(&l, &o).unwrap_err().to_string();
    assert!(e.contains("frame 2") && e.contains("CFL") && e.contains("solver.dt = 0.002"), "{e}");
    assert!(frame_files(dir.path(), 1)[0].exists(), "frame 1 stays");
    assert!(!frame_files(dir.path(), 2)[0].exists(), "no frame 2 was written");
}

#[test]
fn nan_stops_the_run_naming_frame_step_and_particle() {
    let scene = blob(3, &[]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.p.v[4].y = f64::NAN;
    let id = s.p.id[4];
    match s.advance_to(0.04, 7, |_| {}) {
        Err(e @ SimError::NonFinite { frame: 7, .. }) => {
            let m = e.to_string();
            assert!(m.contains("frame 7") && m.contains(&format!("particle id {id}")) && m.contains("step"), "{m}");
        }
        other => panic!("expected a NonFinite error, got {other:?}"),
    }
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.p.x[2].x = f64::INFINITY;
    assert!(matches!(s.advance_to(0.04, 2, |_| {}), Err(SimError::NonFinite { .. })));
}

#[test]
fn a_runaway_step_count_is_an_error() {
    let scene = blob(3, &["solver.max_steps_per_frame=10"]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let e = s.advance_to(0.04, 2, |_| {}).unwrap_err().to_string();
    assert!(e.contains("frame 2") && e.contains("max_steps_per_frame"), "{e}");
}

#[test]
fn particles_leaving_the_bounds_are_removed_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    // The column collapses out of a box that ends at x = 0.15.
    let l = dambreak(&["solver.bounds={min = [-1.0, -1.0, -1.0], max = [0.15, 1.0, 1.0]}"]);
    let s = sim(&l, &opts(dir.path(), Some((1, 8))));
    assert!(s.removed > 0 && s.particles as u64 + s.removed == 1000, "{s:?}");
    assert!(s.warnings.iter().any(|w| w.contains("solver.bounds")));
    let last = froth::formats::particles::read_particle_ply(&frame_files(dir.path(), 8)[0]).unwrap();
    assert!(last.x.iter().all(|p| p[0] <= 0.15));
    assert_eq!(last.len(), s.particles);
}

#[test]
fn a_scene_that_starts_empty_and_only_pours_runs() {
    // Only an emitter starting at t = 0: its first layer is due just after
    // 0, where an empty scene's loop must not wait for ever.
    let text = r#"
[scene]
name = "pour"
frames = 3
[solver]
spacing = 0.01
[[fluid]]
name = "w"
density = 1000.0
viscosity = 1e-3
[[fluid.emitter]]
position = [0.0, 0.2, 0.0]
direction = [0.0, -1.0, 0.0]
radius = 0.02
speed = 1.0
[[solid]]
name = "floor"
min = [-0.1, -0.03, -0.1]
max = [0.1, 0.0, 0.1]
"#;
    let l = froth::scene::load_str("pour.toml", text, None, &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let s = common::sim(&l, &common::opts(dir.path(), None));
    assert_eq!(s.frames_written, 3);
    // Several layers of the 2 cm disk (about a dozen particles each) by
    // 0.08 s.
    assert!(s.particles > 50, "{} particles", s.particles);
}
