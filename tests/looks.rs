//! The fluids' looks reach the picture: three_fluids' first frame, rendered
//! by POV-Ray from what `froth scene` writes, shows its three liquids in
//! three colours (white, red, green), and ink's plume renders unlike the
//! water it spreads in (docs/rendering.md#looks).

mod common;
use common::tools;
use froth::scene::Loaded;
use froth::stages;
use std::path::{Path, PathBuf};

/// Small pictures: the colour tests need no detail.
const SIZE: (u32, u32) = (120, 68);

fn load(file: &str, sets: &[String]) -> Loaded {
    let mut all =
        vec![format!("render.width={}", SIZE.0), format!("render.height={}", SIZE.1), "render.antialias=0".into()];
    all.extend(sets.iter().cloned());
    froth::scene::load(Path::new(file), Some("preview"), &all).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Simulate and surface frames 1 to `f` of `l` into `out`, write frame
/// `f`'s volumes (a dye's media) and POV-Ray scene and render its beauty layer; the PNG's pixels in
/// 0-1, or `None` without POV-Ray (an error with FROTH_REQUIRE_TOOLS=1).
fn beauty(l: &Loaded, out: &Path, f: u32) -> Option<Vec<[f64; 3]>> {
    let (povray, make) = (tools::povray()?, tools::program("make", "Debian's make")?);
    common::sim(l, &common::opts(out, Some((1, f))));
    let so = stages::surface::SurfaceOptions { out: out.into(), frames: Some((f, f)), force: true, quiet: true };
    stages::surface::surface(l, &so).unwrap();
    // The volume stage writes a dye's media, which the scene puts inside.
    let vo = stages::volume::VolumeOptions { out: out.into(), frames: Some((f, f)), force: true, quiet: true };
    stages::volume::volume(l, &vo).unwrap();
    let sc = stages::scene::SceneOptions { out: out.into(), frames: Some((f, f)), quiet: true };
    stages::scene::scene(l, &sc).unwrap();
    let name = &l.scene.scene.name;
    let png = stages::composite::render_path(out, "beauty", name, f);
    let _ = std::fs::remove_file(&png);
    let target: PathBuf = png.strip_prefix(out).unwrap().into();
    let o = std::process::Command::new(make)
        .args(["-C", out.to_str().unwrap(), "-f", &format!("povray/{name}.mk"), target.to_str().unwrap()])
        .arg(format!("POVRAY={}", povray.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "make: {}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap().into_rgba8();
    assert_eq!(img.dimensions(), SIZE);
    // Over a white backdrop: the picture as a compositor shows it.
    Some(
        img.pixels()
            .map(|p| {
                let a = p.0[3] as f64 / 255.0;
                [0, 1, 2].map(|c| p.0[c] as f64 / 255.0 * a + (1.0 - a))
            })
            .collect(),
    )
}

fn red(p: &[f64; 3]) -> bool {
    p[0] > p[1] + 0.25 && p[0] > p[2] + 0.25
}

fn green(p: &[f64; 3]) -> bool {
    p[1] > p[0] + 0.15 && p[1] > p[2] + 0.15
}

/// Light and grey: within 0.08 of each other and above 0.6.
fn white(p: &[f64; 3]) -> bool {
    let (lo, hi) = (p.iter().copied().fold(1.0, f64::min), p.iter().copied().fold(0.0, f64::max));
    hi - lo < 0.08 && lo > 0.6
}

#[test]
fn three_fluids_shows_three_colours() {
    let out = common::scratch("looks_three_fluids");
    let _ = std::fs::remove_dir_all(&out);
    let l = load("pipeline/three_fluids/scene.toml", &[]);
    let Some(px) = beauty(&l, &out, 1) else { return };
    let count = |f: fn(&[f64; 3]) -> bool| px.iter().filter(|p| f(p)).count();
    let (r, g, w) = (count(red), count(green), count(white));
    eprintln!("red {r}, green {g}, white {w} of {}", px.len());
    // Each liquid covers at least 1% of the picture in its colour.
    let floor = px.len() / 100;
    assert!(r > floor && g > floor && w > floor, "red {r}, green {g}, white {w} pixels");
}

#[test]
fn the_ink_plume_renders_unlike_the_water() {
    let out = common::scratch("looks_ink");
    let _ = std::fs::remove_dir_all(&out);
    // Frame 8: the stream has poured 0.28 s into the glass.
    let f = 8;
    let inked = load("pipeline/ink/scene.toml", &[]);
    let Some(a) = beauty(&inked, &out, f) else { return };
    // The same cache with the ink dressed as water.
    let plain = load("pipeline/ink/scene.toml", &["fluid.ink.look.preset=water".into()]);
    let b = beauty(&plain, &out, f).expect("rendered once already");
    let changed: Vec<(usize, f64)> = a
        .iter()
        .zip(&b)
        .enumerate()
        .map(|(i, (p, q))| (i, (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f64::max)))
        .filter(|(_, d)| *d > 0.1)
        .collect();
    // Where they differ, the ink is bluer: the dye absorbs red most
    // (its look's absorption colour is <0.02, 0.06, 0.45>), so blue over red
    // rises against the water's on most changed pixels.
    let shift = |p: &[f64; 3]| p[2] - p[0];
    let bluer = changed.iter().filter(|&&(i, _)| shift(&a[i]) > shift(&b[i])).count();
    eprintln!("{} of {} pixels differ by more than 0.1, {bluer} of them bluer", changed.len(), a.len());
    assert!(changed.len() > a.len() / 100, "the ink changes {} pixels", changed.len());
    assert!(bluer * 4 >= changed.len() * 3, "{bluer} of the {} changed pixels are bluer", changed.len());
}
