//! `froth scene` and the renders it sets up: the generated POV-Ray text
//! (snapshot), errors before POV-Ray runs, and POV-Ray rendering every layer
//! of a frame through the written make rules, composited.

mod common;

use common::tools;
use froth::scene::Loaded;
use froth::stages::composite::{composite, composite_path, CompositeOptions};
use froth::stages::scene::{scene, SceneOptions};
use froth::stages::surface::{surface, SurfaceOptions};
use std::path::Path;
use std::process::Command;

/// A water block and an oil blob in an open box tank, 10 mm spacing, 2
/// frames, a small picture from a fixed camera.
const SCENE: &str = r#"
[scene]
name = "render"
fps = 25
frames = 2

[solver]
spacing = 0.01

[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
polarity = 1

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.12, 0.05, 0.1]

[[fluid]]
name = "oil"
density = 900.0
viscosity = 1.0e-3
polarity = -1

[[fluid.box]]
min = [0.03, 0.08, 0.03]
max = [0.08, 0.11, 0.07]
hydrostatic = false

[[solid]]
name = "tank"
min = [-0.03, -0.03, -0.03]
max = [0.15, 0.0, 0.13]

[render]
width = 96
height = 64
antialias = 0.0
camera = [0.06, 0.2, 0.45]
look_at = [0.06, 0.04, 0.05]
"#;

fn scene_with(sets: &[&str]) -> Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str("render.toml", SCENE, None, &sets).unwrap()
}

fn prepare(out: &Path, l: &Loaded) {
    common::sim(l, &common::opts(out, None));
    surface(l, &SurfaceOptions { out: out.to_path_buf(), frames: None, force: false, quiet: true }).unwrap();
}

#[test]
fn snapshot_of_the_generated_povray_scene() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene_with(&[]);
    prepare(dir.path(), &l);
    let s = scene(&l, &SceneOptions { out: dir.path().to_path_buf(), frames: None, quiet: true }).unwrap();
    assert_eq!((s.frames_written, s.layers.clone()), (2, vec!["liquid".to_string(), "glass".to_string()]));
    let pov = std::fs::read_to_string(dir.path().join("povray/render.0002.pov")).unwrap();
    let ini = std::fs::read_to_string(dir.path().join("povray/render.ini")).unwrap();
    let mk = std::fs::read_to_string(dir.path().join("povray/render.mk")).unwrap();
    insta::assert_snapshot!(format!("{pov}\n==== render.ini\n{ini}\n==== render.mk\n{mk}"));
    for f in ["froth.inc", "materials.inc", "solids/tank.inc"] {
        assert!(dir.path().join("povray").join(f).exists(), "{f}");
    }
}

#[test]
fn a_missing_include_is_an_error_before_povray_runs() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene_with(&[]);
    prepare(dir.path(), &l);
    std::fs::remove_file(dir.path().join("surface/nonpolar.0002.inc")).unwrap();
    let err =
        scene(&l, &SceneOptions { out: dir.path().to_path_buf(), frames: None, quiet: true }).unwrap_err().to_string();
    assert!(err.contains("nonpolar.0002.inc") && err.contains("froth surface"), "{err}");
    // An unknown material or layer is a scene error naming the key.
    let sets = vec!["render.materials.polar=watr".to_string()];
    let e = froth::scene::load_str("render.toml", SCENE, None, &sets).unwrap_err().to_string();
    assert!(e.contains("render.materials.polar") && e.contains("water"), "{e}");
    let sets = vec!["render.layers=[\"liquid\", \"bubles\"]".to_string()];
    let e = froth::scene::load_str("render.toml", SCENE, None, &sets).unwrap_err().to_string();
    assert!(e.contains("render.layers") && e.contains("bubbles"), "{e}");
}

fn load_png(p: &Path) -> image::RgbaImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba8()
}

#[test]
fn povray_renders_every_layer_of_a_generated_frame_and_they_composite() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene_with(&[]);
    prepare(dir.path(), &l);
    scene(&l, &SceneOptions { out: dir.path().to_path_buf(), frames: Some((2, 2)), quiet: true }).unwrap();
    // Without POV-Ray: the make rules render frame 2's four layers through
    // `$(POVRAY)`, each from the frame's scene file.
    let mk = std::fs::read_to_string(dir.path().join("povray/render.mk")).unwrap();
    assert!(mk.contains("POVRAY ?= povray"), "{mk}");
    for layer in ["beauty", "liquid", "glass", "id"] {
        assert!(mk.contains(&format!("render/{layer}/render.0002.png:")), "no rule for {layer}: {mk}");
    }
    assert!(dir.path().join("povray/render.0002.pov").exists());
    let make = tools::program("make", "Debian's make");
    if let (Some(make), Some(povray)) = (make, tools::povray()) {
        render_and_composite(&make, &povray, dir.path(), &l);
    }
}

/// Frame 2 rendered by `make` with `povray` through the written rules,
/// each layer checked against the id mask, then composited.
fn render_and_composite(make: &Path, povray: &Path, dir: &Path, l: &Loaded) {
    let run = Command::new(make)
        .arg("-C")
        .arg(dir)
        .args(["-f", "povray/render.mk", "-j2", "all"])
        .arg(format!("POVRAY={}", povray.display()))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "make: {}\n{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    let png = |layer: &str| load_png(&dir.join(format!("render/{layer}/render.0002.png")));
    let (beauty, liquid, glass, id) = (png("beauty"), png("liquid"), png("glass"), png("id"));
    assert_eq!(beauty.dimensions(), (96, 64));
    // Nothing above the horizon of this camera but sky: alpha 0.
    for img in [&beauty, &liquid, &glass, &id] {
        assert_eq!(img.get_pixel(1, 1).0[3], 0, "top-left corner");
    }
    // Each layer has its objects where the id mask says so.
    let (mut red, mut blue) = (0, 0);
    for (x, y, p) in id.enumerate_pixels() {
        let [r, _, b, a] = p.0;
        if a == 255 && r == 255 {
            red += 1;
            assert!(liquid.get_pixel(x, y).0[3] > 0, "liquid layer empty at a liquid id pixel {x},{y}");
        }
        if a == 255 && b == 255 {
            blue += 1;
            assert!(glass.get_pixel(x, y).0[3] > 0, "glass layer empty at a glass id pixel {x},{y}");
        }
        if a == 0 {
            assert_eq!(liquid.get_pixel(x, y).0[3], 0, "liquid where the id is empty {x},{y}");
        }
    }
    eprintln!("id pixels: {red} liquid, {blue} tank of {}", 96 * 64);
    // The liquid and the tank each fill over a thousand of the 6,144
    // pixels from this camera (1,049 and 1,060); 200 says both are in view.
    assert!(red > 200 && blue > 200, "id pixels: {red} liquid, {blue} tank");
    let s = composite(
        l,
        &["liquid", "glass"],
        &CompositeOptions { out: dir.to_path_buf(), frames: Some((2, 2)), force: false, quiet: true },
    )
    .unwrap();
    assert!(composite_path(dir, "render", 2).exists());
    let d = s.worst.unwrap().difference;
    eprintln!("generated frame, composite vs beauty: {d:?}");
    // Measured: mean 2.47 levels, 2.9% of pixels off by more than 32. What
    // differs is the liquid seen through the other liquid and the tank's
    // glass, unrefracted in the composite, and the id mask's edges. No
    // outside reference exists; the bounds are the measured figures with
    // room for another POV-Ray build (under 1.5 and 1.7 times them).
    assert!(d.mean < 3.5 && d.above < 0.05, "{d:?}");
}
