//! `froth surface` as a stage: files per frame from the particle cache,
//! closed meshes in real readers, skipping, forcing, and clear errors.

mod common;

use froth::formats::mesh::{read_mesh_header, read_mesh_ply};
use froth::scene::Loaded;
use froth::stages::surface::{surface, SurfaceOptions};
use froth::surface::mesh;
use std::path::Path;
use std::process::Command;

/// A water block and an oil blob dropped on it, 10 mm spacing, 3 frames.
const SCENE: &str = r#"
[scene]
name = "drop"
fps = 25
frames = 3

[solver]
spacing = 0.01

[interface]
tension = 0.03

[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
polarity = 1

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.06, 0.12]

[[fluid]]
name = "oil"
density = 900.0
viscosity = 1.0e-3
polarity = -1

[[fluid.box]]
min = [0.06, 0.085, 0.03]
max = [0.12, 0.125, 0.09]
hydrostatic = false

[[solid]]
name = "tank"
min = [-0.03, -0.03, -0.03]
max = [0.23, 0.0, 0.15]
"#;

fn scene(sets: &[&str]) -> Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str("drop.toml", SCENE, None, &sets).unwrap()
}

fn opts(out: &Path, force: bool) -> SurfaceOptions {
    SurfaceOptions { out: out.to_path_buf(), frames: None, force, quiet: true }
}

fn mesh_file(out: &Path, name: &str, f: u32, ext: &str) -> std::path::PathBuf {
    froth::stages::frames::frame_path(out, "surface", name, f, ext)
}

#[test]
fn every_frame_gets_closed_meshes_with_attributes_that_real_readers_load() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    let s = surface(&l, &opts(out, false)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (3, 0));
    assert!(s.open.is_empty(), "{:?}", s.open);
    let mut files = Vec::new();
    for f in 1..=3 {
        for name in ["polar", "nonpolar", "interface"] {
            let (h, m) = read_mesh_ply(&mesh_file(out, name, f, "ply")).unwrap();
            assert_eq!((h.frame, h.name.as_str()), (f, name));
            assert_eq!(m.fractions.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["water", "oil"]);
            if name != "interface" {
                let rep = mesh::check(&m.pos, &m.tris, 0.0);
                assert!(rep.is_closed_manifold(), "frame {f} {name}: {rep}");
                assert!(mesh::volume(&m.pos, &m.tris) > 0.0, "outward orientation");
            }
            // Fractions follow the group: water's mesh is water.
            let own = if name == "nonpolar" { &m.fractions[1].1 } else { &m.fractions[0].1 };
            if name != "interface" && !m.pos.is_empty() {
                let mean = own.iter().sum::<f32>() / own.len() as f32;
                assert!(mean > 0.99, "frame {f} {name}: mean own fraction {mean}");
            }
            files.push(mesh_file(out, name, f, "obj"));
            files.push(mesh_file(out, name, f, "ply"));
        }
    }
    // The oil falls 2.5 cm onto the water: no interface in frame 1, one in frame 3.
    assert!(read_mesh_ply(&mesh_file(out, "interface", 1, "ply")).unwrap().1.tris.is_empty());
    assert!(!read_mesh_ply(&mesh_file(out, "interface", 3, "ply")).unwrap().1.tris.is_empty());
    // meshio (Debian python3-meshio, `make deps`) reads every file; its own
    // edge count agrees that the group meshes are closed.
    let o = Command::new("/usr/bin/python3")
        .arg("tests/tools/meshio_check.py")
        .arg("water,oil")
        .args(&files)
        .output()
        .expect("/usr/bin/python3 runs (make deps installs python3-meshio)");
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "meshio check failed (make deps installs python3-meshio):\n{text}");
    assert_eq!(text.lines().filter(|l| l.ends_with(", ok")).count(), files.len(), "{text}");
    // The checker itself rejects an open mesh.
    let open = out.join("open.0001.obj");
    std::fs::write(&open, "o open\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n")
        .unwrap();
    let o =
        Command::new("/usr/bin/python3").arg("tests/tools/meshio_check.py").arg("water").arg(&open).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stdout).contains("edges not used twice"));
}

#[test]
fn up_to_date_frames_are_skipped_and_settings_changes_redo_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    surface(&l, &opts(out, false)).unwrap();
    let before = std::fs::read(mesh_file(out, "polar", 2, "obj")).unwrap();
    let s = surface(&l, &opts(out, false)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (0, 3));
    let s = surface(&l, &opts(out, true)).unwrap();
    assert_eq!(s.frames_written, 3);
    assert_eq!(std::fs::read(mesh_file(out, "polar", 2, "obj")).unwrap(), before, "same bytes when redone");
    // Other surface settings: redone, and the simulation's cache stays valid.
    let l2 = scene(&["surface.threshold=0.6"]);
    let s = surface(&l2, &opts(out, false)).unwrap();
    assert_eq!(s.frames_written, 3);
    let h = read_mesh_header(&mesh_file(out, "polar", 1, "ply")).unwrap();
    assert_ne!(std::fs::read(mesh_file(out, "polar", 2, "obj")).unwrap(), before);
    assert_eq!(h.frame, 1);
    // --frames limits the range.
    let s = surface(&l, &SurfaceOptions { frames: Some((2, 3)), ..opts(out, false) }).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (2, 0));
    // A per-fluid split names the meshes by fluid.
    let l3 = scene(&["surface.groups=\"fluid\""]);
    surface(&l3, &opts(out, false)).unwrap();
    assert!(mesh_file(out, "water", 3, "ply").exists() && mesh_file(out, "oil", 3, "obj").exists());
}

#[test]
fn a_missing_truncated_or_foreign_cache_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    let e = surface(&l, &opts(out, false)).unwrap_err().to_string();
    assert!(e.contains("fluid.0001.ply") && e.contains("froth simulate"), "{e}");
    common::sim(&l, &common::opts(out, Some((1, 2))));
    let e = surface(&l, &opts(out, false)).unwrap_err().to_string();
    assert!(e.contains("fluid.0003.ply"), "{e}");
    // Frames 1-2 were written before the error and stay.
    assert!(mesh_file(out, "polar", 2, "ply").exists());
    let p = froth::stages::simulate::particles_path(out, 2);
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = surface(&l, &SurfaceOptions { frames: Some((2, 2)), ..opts(out, true) }).unwrap_err().to_string();
    assert!(e.contains("fluid.0002.ply"), "{e}");
    let other = scene(&["fluid.water.viscosity=0.002"]);
    let e = surface(&other, &SurfaceOptions { frames: Some((1, 1)), ..opts(out, true) }).unwrap_err().to_string();
    assert!(e.contains("fluid.0001.ply") && e.contains("different scene"), "{e}");
    // A truncated mesh PLY is an error from the mesh reader, not a panic.
    let m = mesh_file(out, "polar", 1, "ply");
    let bytes = std::fs::read(&m).unwrap();
    std::fs::write(&m, &bytes[..bytes.len() - 7]).unwrap();
    let e = read_mesh_ply(&m).unwrap_err().to_string();
    assert!(e.contains("polar.0001.ply") && e.contains("truncated"), "{e}");
}

#[test]
fn surface_settings_are_checked_by_key() {
    common::assert_sets_name_their_keys(
        "drop.toml",
        SCENE,
        &[
            ("surface.threshold=1.5", "surface.threshold"),
            ("surface.cube=-1", "surface.cube"),
            ("surface.radius=0.005", "surface.radius"),
            ("surface.smoothing=50", "surface.smoothing"),
        ],
    );
    let text = SCENE.replace("[interface]", "[surface]\nthreshhold = 0.5\n\n[interface]");
    let e = common::load_error("drop.toml", &text, &[]);
    assert!(e.contains("drop.toml:") && e.contains("threshold"), "{e}");
}

/// What the stage makes of the fixed drop scene, kept as a snapshot: mesh
/// sizes, volumes and a digest of every file's bytes.
#[test]
fn snapshot_of_the_drop_scene_meshes() {
    use sha2::{Digest, Sha256};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    surface(&l, &opts(out, false)).unwrap();
    let mut text = String::new();
    for f in [1, 3] {
        for name in ["polar", "nonpolar", "interface"] {
            let (_, m) = read_mesh_ply(&mesh_file(out, name, f, "ply")).unwrap();
            let digest = |ext: &str| {
                let h = Sha256::digest(std::fs::read(mesh_file(out, name, f, ext)).unwrap());
                h.iter().take(8).map(|b| format!("{b:02x}")).collect::<String>()
            };
            text += &format!(
                "frame {f} {name}: {} vertices, {} triangles, volume {:.6e} m^3, obj {}, ply {}\n",
                m.pos.len(),
                m.tris.len(),
                mesh::volume(&m.pos, &m.tris),
                digest("obj"),
                digest("ply")
            );
        }
    }
    insta::assert_snapshot!(text);
}
