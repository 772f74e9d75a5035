//! Solids from OBJ meshes: a lathed glass holds water as the analytic
//! glass of the same size does, and bad mesh files are clear errors.

mod common;

use froth::formats::obj_mesh::write_obj;
use froth::geometry::lathe;
use froth::solver::Solver;
use std::path::Path;

/// A glass of inside radius 4 cm and height 10 cm, walls and floor 1 cm.
fn glass_obj(dir: &Path) -> String {
    let profile = [[0.0, -0.01], [0.05, -0.01], [0.05, 0.1], [0.04, 0.1], [0.04, 0.0], [0.0, 0.0]];
    let p = dir.join("glass.obj");
    write_obj(&lathe(&profile, 96), &p).unwrap();
    p.display().to_string()
}

fn scene(solid: &str) -> String {
    format!(
        r#"
[scene]
name = "cup"
fps = 50
frames = 2
[solver]
spacing = 0.005
[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[fluid.box]]
min = [-0.025, 0.0, -0.025]
max = [0.025, 0.05, 0.025]
[[solid]]
name = "glass"
{solid}
"#
    )
}

/// Particles of a scene after `t` seconds, and its boundary particle count.
fn settle(text: &str, t: f64) -> (Vec<nalgebra::Vector3<f64>>, usize) {
    let l = froth::scene::load_str("cup.toml", text, None, &[]).unwrap();
    let mut s = Solver::from_scene(&l.scene, false).unwrap();
    s.advance_to(t, 2, |_| {}).unwrap();
    (s.p.x.clone(), s.boundary.len())
}

#[test]
fn a_mesh_glass_holds_water_like_the_analytic_glass() {
    let dir = tempfile::tempdir().unwrap();
    let obj = glass_obj(dir.path());
    let mesh = scene(&format!("shape = \"mesh\"\nfile = \"{obj}\""));
    let analytic = scene("shape = \"glass\"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.04\nheight = 0.1\nthickness = 0.01");
    let (xm, bm) = settle(&mesh, 0.15);
    let (xa, ba) = settle(&analytic, 0.15);
    // The same wall, sampled from a 96-gon against the circle: the
    // perimeters differ by 2e-4, and the two samplings round the wall's
    // lattice differently; 2% says the shells are the same shell.
    let rel = (bm as f64 - ba as f64).abs() / ba as f64;
    assert!(rel < 0.02, "boundary particles {bm} against {ba}");
    // Nothing leaks: every particle inside the glass's inner wall, to half
    // a spacing (2.5 mm).
    for x in &xm {
        let r = (x.x * x.x + x.z * x.z).sqrt();
        assert!(r < 0.04 + 0.0025 && x.y > -0.0025, "a particle left the mesh glass at {x:?}");
    }
    // And the water spreads over the floor as in the analytic glass: its
    // mean height the same within 2% (and 0.1 mm, a fiftieth of the
    // spacing).
    let mean = |x: &[nalgebra::Vector3<f64>]| x.iter().map(|p| p.y).sum::<f64>() / x.len() as f64;
    assert!((mean(&xm) - mean(&xa)).abs() < 0.02 * mean(&xa) + 1e-4, "{} against {}", mean(&xm), mean(&xa));
}

#[test]
fn mesh_files_that_cannot_be_used_are_errors_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothere.obj").display().to_string();
    let e = common::load_error("cup.toml", &scene(&format!("shape = \"mesh\"\nfile = \"{missing}\"")), &[]);
    assert!(e.contains("solid.glass.file") && e.contains("nothere.obj"), "{e}");
    let open = dir.path().join("open.obj");
    std::fs::write(&open, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = common::load_error("cup.toml", &scene(&format!("shape = \"mesh\"\nfile = \"{}\"", open.display())), &[]);
    assert!(e.contains("solid.glass.file") && e.contains("not a closed"), "{e}");
    let e = common::load_error("cup.toml", &scene("shape = \"mesh\""), &[]);
    assert!(e.contains("needs `file`"), "{e}");
    let e =
        common::load_error("cup.toml", &scene("min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\nfile = \"a.obj\""), &[]);
    assert!(e.contains("solid.glass.file") && e.contains("not used"), "{e}");
    let obj = glass_obj(dir.path());
    let e = common::load_error("cup.toml", &scene(&format!("shape = \"mesh\"\nfile = \"{obj}\"\nscale = -1.0")), &[]);
    assert!(e.contains("solid.glass.scale"), "{e}");
}

#[test]
fn the_simulation_hash_follows_the_mesh_file() {
    let dir = tempfile::tempdir().unwrap();
    let obj = glass_obj(dir.path());
    let text = scene(&format!("shape = \"mesh\"\nfile = \"{obj}\""));
    let h1 = froth::scene::load_str("cup.toml", &text, None, &[]).unwrap().scene.sim_hash();
    let profile = [[0.0, -0.01], [0.05, -0.01], [0.05, 0.12], [0.04, 0.12], [0.04, 0.0], [0.0, 0.0]];
    write_obj(&lathe(&profile, 96), Path::new(&obj)).unwrap();
    let h2 = froth::scene::load_str("cup.toml", &text, None, &[]).unwrap().scene.sim_hash();
    assert_ne!(h1, h2);
}
