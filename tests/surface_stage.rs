//! `froth surface` as a stage: files per frame from the particle cache,
//! closed meshes in real readers, skipping, forcing, and clear errors.

mod common;

use common::tools;
use froth::formats::mesh::{read_mesh_header, read_mesh_ply};
use froth::geometry::mesh::volume;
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
                assert!(volume(&m.pos, &m.tris) > 0.0, "outward orientation");
            }
            // Fractions follow the group: water's mesh is water (immiscible:
            // only vertices near the other group blend, under 1% of the
            // mean).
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
    assert!(files.iter().all(|f| f.exists()), "every OBJ and PLY is written");
    // meshio (Debian python3-meshio, `make deps`) reads every file; its own
    // edge count agrees that the group meshes are closed.
    if let Some(py) = tools::python_with(&["meshio", "numpy"], "make deps installs python3-meshio") {
        meshio_reads(&py, out, &files);
    }
}

/// `tests/tools/meshio_check.py` under `py` passes every one of `files` and
/// fails an open mesh written into `out`.
fn meshio_reads(py: &Path, out: &Path, files: &[std::path::PathBuf]) {
    let o = Command::new(py).arg("tests/tools/meshio_check.py").arg("water,oil").args(files).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "meshio check failed:\n{text}");
    assert_eq!(text.lines().filter(|l| l.ends_with(", ok")).count(), files.len(), "{text}");
    // The checker itself rejects an open mesh.
    let open = out.join("open.0001.obj");
    std::fs::write(&open, "o open\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n")
        .unwrap();
    let o = Command::new(py).arg("tests/tools/meshio_check.py").arg("water").arg(&open).output().unwrap();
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
    let inc = std::fs::read_to_string(mesh_file(out, "water", 3, "inc")).unwrap();
    assert!(inc.contains("#declare Surface_water = mesh2 {"), "per-fluid include names");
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
    let p = froth::stages::cache::particles_path(out, 2);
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
                volume(&m.pos, &m.tris),
                digest("obj"),
                digest("ply")
            );
        }
    }
    insta::assert_snapshot!(text);
}

/// The numbers of `key { n, <..>, .. }` in a mesh2 include: its count and
/// its vectors.
fn inc_block(text: &str, key: &str) -> (usize, Vec<[f64; 3]>) {
    let start = text.find(&format!("{key} {{")).unwrap_or_else(|| panic!("no {key}")) + key.len() + 2;
    let body = &text[start..start + text[start..].find('}').unwrap()];
    let (count, rest) = body.split_once(',').unwrap_or((body, ""));
    let vecs = rest
        .split('>')
        .filter_map(|v| v.trim().trim_start_matches(',').trim().strip_prefix('<'))
        .map(|v| {
            let c: Vec<f64> = v.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    (count.trim().parse().unwrap(), vecs)
}

/// Render `object { <name> }` from `inc` with `povray`, the camera in front
/// of `target` (POV-Ray coordinates) looking at it from `dist` away, 60
/// degrees wide.
fn render_inc(povray: &Path, dir: &Path, inc: &Path, name: &str, target: [f64; 3], dist: f64) -> image::RgbaImage {
    let pov = dir.join(format!("{name}.pov"));
    let png = dir.join(format!("{name}.png"));
    let [x, y, z] = target;
    std::fs::write(
        &pov,
        format!(
            "#version 3.7;\nglobal_settings {{ assumed_gamma 1.0 }}\n#include \"{}\"\n\
             camera {{ perspective location <{x}, {y}, {}> look_at <{x}, {y}, {z}> right x*64/48 angle 60 }}\n\
             light_source {{ <{}, {}, {}> color rgb 1 }}\n\
             object {{ {name} pigment {{ rgb <0.3, 0.5, 0.9> }} finish {{ specular 0.5 }} interior {{ ior 1.33 }} }}\n",
            inc.display(),
            z - dist,
            x + dist,
            y + 2.0 * dist,
            z - 2.0 * dist
        ),
    )
    .unwrap();
    let o = Command::new(povray)
        .args([format!("+I{}", pov.display()), format!("+O{}", png.display())])
        .args(["+W64", "+H48", "-D", "-GA", "+UA", "+FN"])
        .output()
        .unwrap();
    assert!(o.status.success(), "povray failed on {}:\n{}", inc.display(), String::from_utf8_lossy(&o.stderr));
    image::open(&png).unwrap().to_rgba8()
}

/// POV-Ray renders frame 3's water (`polar`) from the front of `target`,
/// opaque in the middle and empty in the corners, and frame 1's empty
/// interface (`empty`) as nothing.
fn povray_renders(povray: &Path, out: &Path, polar: &Path, empty: &Path, target: [f64; 3]) {
    let img = render_inc(povray, out, polar, "Surface_polar", target, 0.3);
    let opaque = img.pixels().filter(|p| p[3] > 0).count();
    assert_eq!(img.get_pixel(32, 24)[3], 255, "the water fills the middle of the picture");
    for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47)] {
        assert_eq!(img.get_pixel(x, y)[3], 0, "corner ({x}, {y}) shows nothing");
    }
    // The 0.2 m block at 0.3 m spans about 0.2 / (2 * 0.3 * tan 30) = 58 %
    // of the width: its share of the picture lies well inside 10-90%.
    assert!(opaque > 64 * 48 / 10 && opaque < 64 * 48 * 9 / 10, "{opaque} opaque pixels");
    // Lit from the front and above: most of the water's pixels are bright
    // in blue (above 40 of 255).
    let lit = img.pixels().filter(|p| p[3] > 0 && p[2] > 40).count();
    assert!(lit > opaque / 2, "lit by the light: {lit} of {opaque}");
    // Frame 1 has no interface: its include still parses and renders nothing.
    let img = render_inc(povray, out, empty, "Surface_interface", target, 0.3);
    assert!(img.pixels().all(|p| p[3] == 0), "the empty mesh renders nothing");
}

#[test]
fn povray_parses_and_renders_the_mesh2_includes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    surface(&l, &opts(out, false)).unwrap();
    let inc = |name: &str, f: u32| froth::stages::surface::inc_path(out, name, f);
    assert_eq!(inc("polar", 3), mesh_file(out, "polar", 3, "inc"));
    // Every mesh's include holds its PLY's vertices with z negated, the
    // same triangles, and the declared triangle count.
    for f in 1..=3 {
        for name in ["polar", "nonpolar", "interface"] {
            let (_, m) = read_mesh_ply(&mesh_file(out, name, f, "ply")).unwrap();
            let text = std::fs::read_to_string(inc(name, f)).unwrap();
            let id = format!("Surface_{name}");
            assert!(text.starts_with("// froth ") && text.lines().next().unwrap().contains(&id), "{text:.200}");
            assert!(text.contains(&format!("#declare {id}_Triangles = {};\n", m.tris.len())));
            assert!(text.contains(&format!("#declare {id} = mesh2 {{")));
            if m.tris.is_empty() {
                continue;
            }
            let (n, v) = inc_block(&text, "vertex_vectors");
            assert_eq!((n, v.len()), (m.pos.len(), m.pos.len()));
            // The include has 8 decimals of the f64 positions, the PLY
            // their f32 rounding.
            let near = |a: f64, b: f64| (a - b).abs() <= 5e-9 + 1e-7 * a.abs();
            for (p, q) in m.pos.iter().zip(&v) {
                let ok = near(p[0], q[0]) && near(p[1], q[1]) && near(p[2], -q[2]);
                assert!(ok, "frame {f} {name}: {p:?} written as {q:?}");
            }
            let (n, nv) = inc_block(&text, "normal_vectors");
            assert_eq!(n, m.pos.len());
            // Normals: 6 decimals of the renormalised f32 normal, 1e-6.
            for (a, b) in m.normal.iter().zip(&nv) {
                assert!((a[0] as f64 - b[0]).abs() < 1e-5 && (a[2] as f64 + b[2]).abs() < 1e-5, "{a:?} {b:?}");
            }
            let (n, t) = inc_block(&text, "face_indices");
            assert_eq!((n, t.len()), (m.tris.len(), m.tris.len()));
            assert!(m.tris.iter().zip(&t).all(|(a, b)| a.map(f64::from) == *b));
        }
    }
    // POV-Ray parses and renders frame 3's water: the camera looks at the
    // middle of its vertices from the front (POV-Ray's -z, froth's +z),
    // where the picture is opaque; nothing covers the corners.
    let (_, m) = read_mesh_ply(&mesh_file(out, "polar", 3, "ply")).unwrap();
    let mut c = [0.0; 3];
    for p in &m.pos {
        for a in 0..3 {
            c[a] += p[a] / m.pos.len() as f64;
        }
    }
    let target = [c[0], c[1], -c[2]];
    if let Some(povray) = tools::povray() {
        povray_renders(&povray, out, &inc("polar", 3), &inc("interface", 1), target);
    }
    // A missing include has its frame redone.
    std::fs::remove_file(inc("nonpolar", 2)).unwrap();
    let s = surface(&l, &opts(out, false)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (1, 2));
    assert!(inc("nonpolar", 2).exists());
}

/// Water standing in a glass (8 mm spacing), 4 frames: the surface's
/// radial offsets from the glass's inner wall at mid height, without and
/// with `[surface] walls`.
fn wall_offsets() -> [(f64, f64, f64); 2] {
    const GLASS: &str = r#"
[scene]
name = "glass"
fps = 25
frames = 4

[solver]
spacing = 0.008

[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3

[[fluid.cylinder]]
center = [0.0, 0.0, 0.0]
radius = 0.06
height = 0.06

[[solid]]
name = "glass"
shape = "glass"
center = [0.0, 0.0, 0.0]
radius = 0.06
height = 0.1
"#;
    let dir = tempfile::tempdir().unwrap();
    let mut out = [(0.0, 0.0, 0.0); 2];
    for (k, walls) in [false, true].into_iter().enumerate() {
        let sets = vec![format!("surface.walls={walls}"), "surface.smoothing=0".to_string()];
        let l = froth::scene::load_str("glass.toml", GLASS, None, &sets).unwrap();
        if k == 0 {
            common::sim(&l, &common::opts(dir.path(), None));
        }
        surface(&l, &opts(dir.path(), false)).unwrap();
        let (_, m) = read_mesh_ply(&mesh_file(dir.path(), "polar", 4, "ply")).unwrap();
        let dx = 0.008;
        let mut off: Vec<f64> = m
            .pos
            .iter()
            .filter(|p| p[1] > 0.015 && p[1] < 0.035)
            .map(|p| ((p[0] * p[0] + p[2] * p[2]).sqrt() - 0.06) / dx)
            .filter(|o| *o > -0.75)
            .collect();
        off.sort_by(f64::total_cmp);
        assert!(off.len() > 100, "{} vertices at the wall", off.len());
        out[k] = (off[0], off[off.len() / 2], off[off.len() - 1]);
    }
    out
}

#[test]
fn with_walls_the_surface_meets_the_glass_without_a_gap() {
    // In spacings from the inner wall (negative: short of it, a gap of air).
    let [plain, walls] = wall_offsets();
    eprintln!(
        "plain: min {:.3} median {:.3} max {:.3}; walls: min {:.3} median {:.3} max {:.3}",
        plain.0, plain.1, plain.2, walls.0, walls.1, walls.2
    );
    // Measured: plain -0.38 to +0.19 spacings (median -0.015); with walls
    // -0.087 to +0.95 (median +0.37): the worst gap a quarter of the plain
    // one, left where the marching's diagonal edges cut the round wall. The
    // requirement: with walls no gap wider than a tenth of a spacing, and
    // into the glass by less than a cube (hidden in its wall); the plain
    // field's gap of over 0.3 spacings is the control.
    assert!(plain.0 < -0.3, "the plain field falls well short of the wall somewhere: {plain:?}");
    assert!(walls.0 > -0.1, "with walls the surface reaches the wall: {walls:?}");
    assert!(walls.1 > 0.0 && walls.2 < 1.0, "into the glass, by less than a cube: {walls:?}");
}
