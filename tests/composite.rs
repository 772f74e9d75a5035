//! `froth composite` as a stage: real POV-Ray layer renders of a small
//! scene (written here by hand, with a `Put` macro that shows an object in
//! its own layer and hides it with `no_image` in the others) put back
//! together through the id mask, checked against the beauty pass; missing
//! and broken inputs name their file; up-to-date frames are skipped.

mod common;

use common::tools;
use froth::render::composite::{id_at, LayerId, SHEET_GAP};
use froth::scene::Loaded;
use froth::stages::composite::{composite, composite_path, render_path, sheet_path, CompositeOptions};
use froth::stages::StageError;
use image::{Rgba, RgbaImage};
use std::path::Path;
use std::process::Command;

const W: u32 = 160;
const H: u32 = 120;

fn scene(frames: u32) -> Loaded {
    let text = format!(
        "[scene]\nname = \"comp\"\nframes = {frames}\n\n[[fluid]]\nname = \"water\"\ndensity = 1000.0\nviscosity = 1.0e-3\n\n[[fluid.box]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\n"
    );
    froth::scene::load_str("comp.toml", &text, None, &[]).unwrap()
}

fn opts(out: &Path) -> CompositeOptions {
    CompositeOptions { out: out.to_path_buf(), frames: None, force: false, quiet: true }
}

/// A glass box (open at the top, left), a blue liquid sphere (right) and
/// four small bubbles floating in front, above both, none overlapping
/// another in view. The floor belongs to the glass layer, as the templates'
/// `[render] floor` does; the camera looks nearly level so the sky above the
/// horizon is empty background (alpha 0 with `+UA`).
const POV: &str = r#"
#version 3.7;
#ifndef (Layer) #declare Layer = 0; #end
global_settings { assumed_gamma 1.0 max_trace_level 10 }
camera { location <0, 1.0, -4.5> look_at <0, 0.7, 0> angle 50 }
light_source { <-3, 6, -4> rgb 1 }
light_source { <4, 3, -2> rgb 0.4 }

// 0 beauty, 1 liquid, 2 bubbles, 3 glass, 9 id mask
#macro Put(Obj, Id)
  #if (Layer = 0) object { Obj }
  #elseif (Layer = 9) object { Obj texture { pigment { rgb <(Id=1),(Id=2),(Id=3)> }
                                            finish { ambient 0 diffuse 0 emission 1 } } }
  #elseif (Layer = Id) object { Obj }
  #else object { Obj no_image } #end
#end

#declare Floor = plane { y, 0
  pigment { checker rgb <0.8, 0.8, 0.75> rgb <0.3, 0.35, 0.4> scale 0.5 }
  finish { diffuse 0.8 }
}
#declare Glass = difference {
  box { <-0.45, 0, -0.45>, <0.45, 1.0, 0.45> }
  box { <-0.4, 0.05, -0.4>, <0.4, 1.1, 0.4> }
  pigment { rgbf <0.95, 1, 0.97, 0.92> }
  finish { specular 0.5 roughness 0.01 reflection { 0.05 } }
  interior { ior 1.5 }
  translate <-1.0, 0, 0.3>
}
#declare Liquid = sphere { <0.55, 0.6, 0>, 0.55
  pigment { rgbf <0.3, 0.5, 1.0, 0.6> }
  finish { specular 0.6 roughness 0.005 reflection { 0.02, 1 fresnel } conserve_energy }
  interior { ior 1.33 }
}
#declare Bubbles = union {
  sphere { <-0.2, 1.55, -0.5>, 0.12 }
  sphere { <0.25, 1.65, -0.6>, 0.09 }
  sphere { <0.6, 1.5, -0.8>, 0.1 }
  sphere { <1.25, 1.35, -0.5>, 0.08 }
  pigment { rgbf <0.9, 0.95, 1, 0.75> }
  finish { specular 0.8 roughness 0.003 reflection { 0.15 } }
  interior { ior 1.0 }
}
Put(Floor, 3)
Put(Glass, 3)
Put(Liquid, 1)
Put(Bubbles, 2)
"#;

/// Pixel (column, row) of a point in POV-Ray coordinates, for the camera
/// above: look_at turns the default camera (right <4/3,0,0>, up y,
/// direction scaled so `angle` spans the width) towards the target.
fn project(p: [f64; 3]) -> (u32, u32) {
    let loc = [0.0, 1.0, -4.5];
    let at = [0.0, 0.7, 0.0];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let unit = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        a.map(|c| c / l)
    };
    let f = unit(sub(at, loc));
    let r = unit(cross([0.0, 1.0, 0.0], f));
    let u = cross(f, r);
    let v = sub(p, loc);
    let (x, y, z) = (dot(v, r), dot(v, u), dot(v, f));
    let right = 4.0 / 3.0;
    let dir = 0.5 * right / (25f64.to_radians()).tan();
    let col = (0.5 + x / z * dir / right) * W as f64;
    let row = (0.5 - y / z * dir) * H as f64;
    (col as u32, row as u32)
}

fn render(povray: &Path, dir: &Path, layer: u32, png: &Path) {
    std::fs::create_dir_all(png.parent().unwrap()).unwrap();
    let aa = if layer == 9 { "-A" } else { "+A0.3" };
    let o = Command::new(povray)
        .current_dir(dir)
        .arg("+Iscene.pov")
        .arg(format!("+O{}", png.display()))
        .args([&format!("+W{W}"), &format!("+H{H}"), "+UA", "+FN", "-D", "-GA", aa])
        .arg(format!("Declare=Layer={layer}"))
        .output()
        .unwrap();
    assert!(o.status.success(), "povray layer {layer}: {}", String::from_utf8_lossy(&o.stderr));
}

fn load(p: &Path) -> RgbaImage {
    image::open(p).unwrap().into_rgba8()
}

/// Points the pixel checks look at: the liquid sphere's centre, a bubble,
/// the glass box's front wall and the floor in front of it.
const PROBES: [[f64; 3]; 4] = [[0.55, 0.6, 0.0], [-0.2, 1.55, -0.5], [-1.0, 0.5, -0.15], [0.0, 0.0, -1.5]];

const LAYERS: [(&str, u32); 5] = [("beauty", 0), ("liquid", 1), ("bubbles", 2), ("glass", 3), ("id", 9)];

#[test]
fn povray_layers_composite_to_the_beauty_pass() {
    // Without POV-Ray: the projection the pixel checks below rely on puts
    // the camera's target at the middle of the picture and keeps every
    // probed point inside it, and the layers' render files are where the
    // stage looks for them.
    assert_eq!(project([0.0, 0.7, 0.0]), (W / 2, H / 2), "look_at is the picture's centre");
    for p in PROBES {
        let (x, y) = project(p);
        assert!(x < W && y < H, "{p:?} projects to ({x}, {y}), outside {W}x{H}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    assert!(render_path(&out, "bubbles", "comp", 1).ends_with("render/bubbles/comp.0001.png"));
    std::fs::write(tmp.path().join("scene.pov"), POV).unwrap();
    if let Some(povray) = tools::povray() {
        render_and_compare(&povray, tmp.path(), &out);
    }
}

/// The five renders of frame 1 and their composite.
struct Renders {
    beauty: RgbaImage,
    liquid: RgbaImage,
    bubbles: RgbaImage,
    glass: RgbaImage,
    id: RgbaImage,
    comp: RgbaImage,
}

impl Renders {
    /// An id-mask pixel with the same id all around is away from any edge.
    fn inner(&self, x: u32, y: u32) -> bool {
        let me = self.id.get_pixel(x, y);
        (x.saturating_sub(1)..=(x + 1).min(W - 1))
            .all(|i| (y.saturating_sub(1)..=(y + 1).min(H - 1)).all(|j| self.id.get_pixel(i, j) == me))
    }
}

fn at(im: &RgbaImage, (x, y): (u32, u32)) -> Rgba<u8> {
    *im.get_pixel(x, y)
}

const EMPTY: Rgba<u8> = Rgba([0, 0, 0, 0]);

/// Every layer of `POV` rendered by `povray` in `dir`, composited into
/// `out`, checked against the beauty pass and the contact sheet.
fn render_and_compare(povray: &Path, dir: &Path, out: &Path) {
    for (name, layer) in LAYERS {
        render(povray, dir, layer, &render_path(out, name, "comp", 1));
    }
    let s = composite(&scene(1), &["liquid", "bubbles", "glass"], &opts(out)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (1, 0));
    let img = |name: &str| load(&render_path(out, name, "comp", 1));
    let r = Renders {
        beauty: img("beauty"),
        liquid: img("liquid"),
        bubbles: img("bubbles"),
        glass: img("glass"),
        id: img("id"),
        comp: load(&composite_path(out, "comp", 1)),
    };
    assert_eq!(r.comp.dimensions(), (W, H));
    check_layers(&r);
    check_composite(&r);
    check_against_beauty(&r, s.worst.expect("a frame was written").difference);
    check_sheet_and_skipping(&r, out);
}

/// The id mask and each layer hold their objects where they are, and only
/// there; the sky is empty in every picture.
fn check_layers(r: &Renders) {
    let Renders { beauty, liquid, bubbles, glass, id, comp } = r;
    // The id mask is pure ids (rendered without antialiasing) or nothing.
    let pure = [EMPTY, Rgba([255, 0, 0, 255]), Rgba([0, 255, 0, 255]), Rgba([0, 0, 255, 255])];
    assert!(id.pixels().all(|p| pure.contains(p)), "the id mask has mixed colours");
    // Sky: nothing is hit in the top corners, in any picture; and wherever
    // the id mask is empty away from its edges, the beauty pass is too.
    for p in [(0, 0), (W - 1, 0), (W / 2, 0)] {
        for (name, im) in [("beauty", beauty), ("liquid", liquid), ("bubbles", bubbles), ("glass", glass), ("id", id)] {
            assert_eq!(at(im, p).0[3], 0, "{name} at {p:?}");
        }
        assert_eq!(at(comp, p), EMPTY, "composite at {p:?}");
    }
    for (x, y, p) in id.enumerate_pixels() {
        if p.0[3] == 0 && r.inner(x, y) {
            assert_eq!(beauty.get_pixel(x, y).0[3], 0, "beauty at {x},{y}");
        }
    }
    // Each layer where its objects are, and only there (the floor is glass).
    let [sphere, bubble, glass_wall, floor] = PROBES.map(project);
    assert_eq!(id_at(at(id, sphere)), Some(LayerId::Liquid), "sphere at {sphere:?}");
    assert_eq!(id_at(at(id, bubble)), Some(LayerId::Bubbles), "bubble at {bubble:?}");
    assert_eq!(id_at(at(id, glass_wall)), Some(LayerId::Glass), "glass at {glass_wall:?}");
    assert_eq!(id_at(at(id, floor)), Some(LayerId::Glass), "floor at {floor:?}");
    for (name, im, hit) in [
        ("liquid", liquid, [true, false, false, false]),
        ("bubbles", bubbles, [false, true, false, false]),
        ("glass", glass, [true, false, true, true]),
    ] {
        for (p, h) in [sphere, bubble, glass_wall, floor].into_iter().zip(hit) {
            assert_eq!(at(im, p).0[3] > 0, h, "{name} layer at {p:?}: {:?}", at(im, p));
        }
    }
    // The glass layer's floor runs on behind the hidden sphere; the glass
    // box and the floor are opaque where seen; a bubble against the sky is
    // mostly see-through, but hit (alpha above a fifth of full).
    assert_eq!(at(glass, sphere).0[3], 255);
    assert_eq!(at(glass, glass_wall).0[3], 255);
    assert!(at(bubbles, bubble).0[3] > 50);
    // `no_image` hides an object from rays through transparent objects too
    // (shadows and reflections keep it; render::composite's notes): at
    // the sphere's centre the beauty pass sees the floor through the liquid
    // (opaque) while the liquid layer sees empty sky through it: see-through
    // in part, not opaque (measured alpha 234; the bound only asks for
    // clearly more than the bubbles' and less than full).
    assert_eq!(at(beauty, sphere).0[3], 255);
    assert!(at(liquid, sphere).0[3] < 255 && at(liquid, sphere).0[3] > 200, "{:?}", at(liquid, sphere));
}

/// The composite lays the layers over each other, the id's in front: an
/// opaque front pixel is copied, and a pixel no layer covers stays
/// transparent.
fn check_composite(r: &Renders) {
    let Renders { liquid, bubbles, glass, id, comp, .. } = r;
    for (x, y, p) in comp.enumerate_pixels() {
        let front = match id_at(*id.get_pixel(x, y)) {
            Some(LayerId::Liquid) => Some(*liquid.get_pixel(x, y)),
            Some(LayerId::Bubbles) => Some(*bubbles.get_pixel(x, y)),
            Some(LayerId::Glass) => Some(*glass.get_pixel(x, y)),
            None => None,
        };
        if let Some(f) = front.filter(|f| f.0[3] == 255) {
            assert_eq!(*p, f, "composite at {x},{y}");
        }
        if [liquid, bubbles, glass].iter().all(|l| l.get_pixel(x, y).0[3] == 0) {
            assert_eq!(*p, EMPTY, "composite at {x},{y}");
        }
    }
}

/// The composite against the beauty pass, whole frame (`d`, the stage's own
/// figure) and per region.
fn check_against_beauty(r: &Renders, d: froth::render::composite::Difference) {
    // Measured (POV-Ray 3.7.0.10, this scene), with the layers laid over
    // each other in depth order:
    // - whole frame: mean 0.58 levels, max 49, 0.14% of pixels > 32
    //   (taking only the front layer per pixel gives 1.57, 190 and 1.24%,
    //   losing the floor seen through the liquid);
    // - outside the liquid: identical away from id edges, the rest on the
    //   silhouettes, where the id mask's single centre ray misses a pixel
    //   the antialiased beauty partly covers;
    // - inside the liquid: the floor behind it comes from the glass layer
    //   under it, unrefracted (the beauty bends it through the sphere).
    // No outside reference exists for a composite of these layers; the
    // bounds are the measured figures with room for another POV-Ray
    // build's antialiasing (under twice each), well below what the
    // front-layer-only composite gives.
    eprintln!("composite vs beauty, whole frame: {d:?}");
    assert!(d.mean < 1.0 && d.above < 0.005 && d.max < 64, "{d:?}");
    let (mut n, mut sum, mut above, mut liq_n, mut liq_sum, mut liq_max) = (0u64, 0u64, 0u64, 0u64, 0u64, 0u8);
    for (x, y, p) in r.comp.enumerate_pixels() {
        let b = r.beauty.get_pixel(x, y);
        let diff: Vec<u8> = (0..4).map(|c| p.0[c].abs_diff(b.0[c])).collect();
        let worst = *diff.iter().max().unwrap();
        let total: u64 = diff.iter().map(|&v| v as u64).sum();
        if id_at(*r.id.get_pixel(x, y)) == Some(LayerId::Liquid) {
            if r.inner(x, y) {
                (liq_n, liq_sum, liq_max) = (liq_n + 1, liq_sum + total, liq_max.max(worst));
            }
            continue;
        }
        if r.inner(x, y) {
            assert_eq!(p, b, "away from id edges, outside the liquid, at {x},{y}");
        }
        (n, sum, above) = (n + 1, sum + total, above + (worst > 32) as u64);
    }
    let (mean, frac) = (sum as f64 / (4 * n) as f64, above as f64 / n as f64);
    let liq_mean = liq_sum as f64 / (4 * liq_n) as f64;
    eprintln!(
        "outside the liquid: mean {mean:.2} levels, {:.2}% > 32; liquid: mean {liq_mean:.2} max {liq_max}",
        100.0 * frac
    );
    // Outside the liquid only silhouette pixels differ (measured: mean
    // 0.02 levels, 0.01% of pixels above 32); the bounds, a fifth of a
    // level and 0.2%, allow another build's antialiasing there.
    assert!(mean < 0.2 && frac < 0.002, "outside the liquid: mean {mean}, {frac} above 32");
    // Inside, the unrefracted floor over the sphere's 500 and more inner
    // pixels (measured: mean 8.0 levels, max 35; bounds 10 and 48).
    assert!(liq_n > 500 && liq_mean < 10.0 && liq_max < 48, "inside the liquid: mean {liq_mean}, max {liq_max}");
}

/// The contact sheet's tiles, and the stage skipping an up-to-date frame.
fn check_sheet_and_skipping(r: &Renders, out: &Path) {
    let [sphere, _, glass_wall, _] = PROBES.map(project);
    // The contact sheet: beauty, liquid, bubbles, glass, id, composite.
    let sheet = load(&sheet_path(out, "comp", 1));
    assert_eq!(sheet.dimensions(), (6 * W + 7 * SHEET_GAP, H + 2 * SHEET_GAP));
    assert!(sheet.pixels().all(|p| p.0[3] == 255));
    let tile = |i: u32, (x, y): (u32, u32)| *sheet.get_pixel(SHEET_GAP + i * (W + SHEET_GAP) + x, SHEET_GAP + y);
    assert_eq!(tile(0, glass_wall), at(&r.beauty, glass_wall), "opaque pixels as they are");
    assert_eq!(tile(4, sphere), Rgba([255, 0, 0, 255]));
    // The checkerboard behind transparent pixels is grey (its squares are
    // 102 and 153 of 255), lighter than the 40 of the gaps between tiles.
    let sky = tile(5, (2, 2));
    assert!(sky.0[0] == sky.0[1] && sky.0[1] == sky.0[2] && sky.0[0] > 60, "checkerboard behind the sky: {sky:?}");

    // Up to date: skipped; forced: written again.
    let again = composite(&scene(1), &["liquid", "bubbles", "glass"], &opts(out)).unwrap();
    assert_eq!((again.frames_written, again.frames_skipped), (0, 1));
    assert!(again.worst.is_none());
    let forced =
        composite(&scene(1), &["liquid", "bubbles", "glass"], &CompositeOptions { force: true, ..opts(out) }).unwrap();
    assert_eq!((forced.frames_written, forced.frames_skipped), (1, 0));
    assert_eq!(load(&composite_path(out, "comp", 1)), r.comp);
}

/// Synthetic renders of frames `1..=frames` for `layers` (plus beauty and
/// id): a 4x4 liquid square at the top left, nothing elsewhere.
fn fake_renders(out: &Path, layers: &[&str], frames: u32) {
    let lit = |x: u32, y: u32| x < 4 && y < 4;
    for f in 1..=frames {
        for name in ["beauty", "id"].iter().chain(layers) {
            let img = RgbaImage::from_fn(8, 6, |x, y| match (*name, lit(x, y)) {
                ("id", true) => Rgba([255, 0, 0, 255]),
                ("beauty" | "liquid", true) => Rgba([20, 40, 200, 255]),
                _ => Rgba([0, 0, 0, 0]),
            });
            let p = render_path(out, name, "comp", f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            img.save(&p).unwrap();
        }
    }
}

#[test]
fn missing_and_broken_renders_name_their_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path();
    fake_renders(out, &["liquid", "glass"], 2);

    // A scene without bubbles renders no bubbles layer: fine without it.
    let s = composite(&scene(2), &["liquid", "glass"], &opts(out)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (2, 0));
    assert_eq!(s.worst.unwrap().difference.mean, 0.0);
    // Asked for, it is missing.
    let e = composite(&scene(2), &["liquid", "bubbles", "glass"], &CompositeOptions { force: true, ..opts(out) })
        .unwrap_err();
    let bubbles = render_path(out, "bubbles", "comp", 1);
    assert!(matches!(&e, StageError::Missing { file, .. } if *file == bubbles), "{e}");
    assert!(e.to_string().contains("render/bubbles/comp.0001.png") && e.to_string().contains("povray"), "{e}");

    // A truncated PNG, and a layer of another size.
    let glass = render_path(out, "glass", "comp", 2);
    std::fs::write(&glass, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let two = CompositeOptions { frames: Some((2, 2)), force: true, ..opts(out) };
    let e = composite(&scene(2), &["liquid", "glass"], &two).unwrap_err().to_string();
    assert!(e.contains("render/glass/comp.0002.png") && e.contains("decode"), "{e}");
    RgbaImage::new(4, 4).save(&glass).unwrap();
    let e = composite(&scene(2), &["liquid", "glass"], &two).unwrap_err().to_string();
    assert!(e.contains("render/glass/comp.0002.png") && e.contains("4x4") && e.contains("8x6"), "{e}");

    // Not a layer.
    let e = composite(&scene(2), &["liquid", "foam"], &opts(out)).unwrap_err().to_string();
    assert!(e.contains("foam") && e.contains("render.layers"), "{e}");
}

#[test]
fn up_to_date_frames_are_skipped() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path();
    fake_renders(out, &["liquid"], 2);
    let first = composite(&scene(2), &["liquid"], &opts(out)).unwrap();
    assert_eq!((first.frames_written, first.frames_skipped), (2, 0));
    let c = load(&composite_path(out, "comp", 1));
    assert_eq!(*c.get_pixel(1, 1), Rgba([20, 40, 200, 255]));
    assert_eq!(*c.get_pixel(6, 5), Rgba([0, 0, 0, 0]));
    assert!(sheet_path(out, "comp", 2).exists());

    let again = composite(&scene(2), &["liquid"], &opts(out)).unwrap();
    assert_eq!((again.frames_written, again.frames_skipped), (0, 2));
    // A layer of frame 2 rendered again after its composite: only that
    // frame is made again (the outputs are dated back rather than the input
    // forward, so the new outputs are newer than every input).
    let earlier = std::time::SystemTime::now() - std::time::Duration::from_secs(60);
    for p in [composite_path(out, "comp", 2), sheet_path(out, "comp", 2)] {
        std::fs::File::options().append(true).open(p).unwrap().set_modified(earlier).unwrap();
    }
    let third = composite(&scene(2), &["liquid"], &opts(out)).unwrap();
    assert_eq!((third.frames_written, third.frames_skipped), (1, 1));
    assert_eq!(third.worst.unwrap().frame, 2);
    // A missing sheet makes its frame again too.
    std::fs::remove_file(sheet_path(out, "comp", 1)).unwrap();
    let fourth = composite(&scene(2), &["liquid"], &opts(out)).unwrap();
    assert_eq!((fourth.frames_written, fourth.frames_skipped), (1, 1));
}
