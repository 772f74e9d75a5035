//! Moving solids: the kinematics, Galilean invariance of a tank carried at
//! constant velocity, and a paddle pushed through water without leaks.

mod common;

use froth::scene::{Motion, Sine};
use froth::solver::Solver;
use nalgebra::Vector3;

#[test]
fn paths_and_sines_give_offset_velocity_and_acceleration() {
    let m = Motion {
        path: vec![[0.0, 0.0, 0.0, 0.0], [1.0, 0.3, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0]],
        sine: Some(Sine { amplitude: [0.0, 0.01, 0.0], period: 0.5, phase: 0.3 }),
    };
    // Keyframes: exact to round-off.
    let (x, v, _) = m.at(0.5);
    assert!((x[0] - 0.15).abs() < 1e-12 && (v[0] - 0.3).abs() < 1e-12);
    let (x, v, _) = m.at(1.5);
    assert!((x[0] - 0.15).abs() < 1e-12 && (v[0] + 0.3).abs() < 1e-12);
    assert_eq!(m.at(3.0).0[0], 0.0);
    // The sine's velocity and acceleration are its derivatives: central
    // differences at h = 1e-6 s, whose round-off (about eps |x| / h and
    // eps |x| / h^2, 1e-12 m/s and 1e-6 m/s^2) the bounds sit above, far
    // below the sine's own 0.13 m/s and 1.6 m/s^2.
    let (t, h) = (0.37, 1e-6);
    let d = |t: f64| m.at(t).0[1];
    let (_, v, a) = m.at(t);
    assert!((v[1] - (d(t + h) - d(t - h)) / (2.0 * h)).abs() < 1e-6);
    assert!((a[1] - (d(t + h) - 2.0 * d(t) + d(t - h)) / (h * h)).abs() < 1e-3);
}

fn tank_scene(extra: &str) -> String {
    format!(
        r#"
[scene]
name = "carried"
fps = 25
frames = 6
[solver]
spacing = 0.01
expected_speed = 1.0
{dt}
[[fluid]]
name = "water"
density = 1000.0
viscosity = 1e-3
{extra}
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.06, 0.06]
{walls}"#,
        dt = if extra.contains("fixed") { "dt = 5e-5" } else { "" },
        extra = if extra.contains("moving") { "velocity = [0.5, 0.0, 0.0]" } else { "" },
        walls = common::tank_walls(
            0.1,
            0.06,
            0.1,
            if extra.contains("moving") {
                "motion = { path = [[0.0, 0.0, 0.0, 0.0], [10.0, 5.0, 0.0, 0.0]] }"
            } else {
                ""
            },
        ),
    )
}

fn run(text: &str, t: f64) -> Solver {
    let l = froth::scene::load_str("carried.toml", text, None, &[]).unwrap();
    let mut s = Solver::from_scene(&l.scene, false).unwrap();
    s.advance_to(t, 2, |_| {}).unwrap();
    s
}

#[test]
fn a_tank_carried_at_constant_velocity_holds_its_water_as_a_still_one_does() {
    // Galilean invariance: the same tank and water, one at rest, one (water
    // and walls) moving at 0.5 m/s; relative to its tank, each particle
    // must settle the same way.
    let t = 0.2;
    // A fixed step, so both runs take the same steps (the adaptive one
    // would follow the moving run's larger speeds).
    let still = run(&tank_scene("fixed"), t);
    let moving = run(&tank_scene("fixed moving"), t);
    assert_eq!(still.p.len(), moving.p.len());
    let shift = Vector3::new(0.5 * t, 0.0, 0.0);
    let mut by_id: Vec<(u32, Vector3<f64>, Vector3<f64>)> =
        still.p.id.iter().zip(&still.p.x).zip(&still.p.v).map(|((i, x), v)| (*i, *x, *v)).collect();
    by_id.sort_by_key(|e| e.0);
    let mut m: Vec<(u32, Vector3<f64>, Vector3<f64>)> =
        moving.p.id.iter().zip(&moving.p.x).zip(&moving.p.v).map(|((i, x), v)| (*i, *x, *v)).collect();
    m.sort_by_key(|e| e.0);
    let worst = common::tools::finite_max(by_id.iter().zip(&m).map(|(a, b)| (b.1 - shift - a.1).norm()));
    let carried = Vector3::new(0.5, 0.0, 0.0);
    let vworst = common::tools::finite_max(by_id.iter().zip(&m).map(|(a, b)| (b.2 - carried - a.2).norm()));
    eprintln!("largest relative difference: position {worst:.3e} m, velocity {vworst:.3e} m/s");
    // The same flow: within a thousandth of the spacing and 1 mm/s, where
    // only the round-off of coordinates 0.1 m larger separates the runs
    // (measured 5.5e-13 m and 1.3e-10 m/s).
    assert!(worst < 1e-3 * 0.01, "position differs by {worst} m");
    assert!(vworst < 1e-3, "velocity differs by {vworst} m/s");
}

#[test]
fn a_paddle_pushed_through_water_and_back_leaks_nothing() {
    let text = format!(
        r#"
[scene]
name = "paddle"
fps = 25
frames = 2
[solver]
spacing = 0.01
expected_speed = 1.5
[[fluid]]
name = "water"
density = 1000.0
viscosity = 1e-3
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.08, 0.1]
{walls}[[solid]]
name = "paddle"
min = [0.04, 0.02, -0.01]
max = [0.08, 0.4, 0.11]
motion = {{ path = [[0.0, 0.0, 0.0, 0.0], [0.2, 0.1, 0.0, 0.0], [0.4, 0.0, 0.0, 0.0]] }}
"#,
        walls = common::tank_walls(0.3, 0.1, 0.4, "")
    );
    let l = froth::scene::load_str("paddle.toml", &text, None, &[]).unwrap();
    let mut s = Solver::from_scene(&l.scene, false).unwrap();
    let n0 = s.p.len();
    for k in 1..=8 {
        s.advance_to(0.05 * k as f64, 2, |_| {}).unwrap();
        let paddle = &s.boundary.shapes[5];
        let off = s.boundary.offset[5];
        let deepest = common::tools::finite_min(s.p.x.iter().map(|x| paddle.distance(&(*x - off))));
        eprintln!("t = {:.2}: deepest particle {:.4} spacings from the paddle's face", s.time, deepest / 0.01);
        assert!(deepest > -0.5 * 0.01, "t = {}: a particle {deepest} m inside the moving paddle", s.time);
        // Out of the tank by more than half a spacing (into or through a wall).
        let e = 0.005;
        let out = s.p.x.iter().filter(|x| x.x < -e || x.x > 0.3 + e || x.z < -e || x.z > 0.1 + e || x.y < -e).count();
        assert_eq!(out, 0, "t = {}: {out} particles left the tank", s.time);
        assert!(s.p.x.iter().chain(&s.p.v).all(|v| v.iter().all(|c| c.is_finite())));
    }
    assert_eq!(s.p.len(), n0);
    // It did push the water: the surface ahead of the paddle rose above
    // the water's starting 8 cm.
    let ymax = common::tools::finite_max(s.p.x.iter().map(|x| x.y));
    assert!(ymax > 0.08, "highest particle at {ymax} m");
}
