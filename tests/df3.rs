//! POV-Ray `df3` density files and the dye media `froth volume` writes
//! with them: the format's header, byte order, values and size limits; the
//! stage writing a df3 and include for a dye and not for clear water, on
//! the VDB's voxels, kept and redone like the VDB; and POV-Ray reading the
//! files, the dye dark and blue where it is and clear beside it.

mod common;

use common::tools;
use froth::formats::df3::{self, Df3};
use froth::formats::vdb::{self, AnyGrid};
use froth::scene::Loaded;
use froth::stages::volume::{media_paths, volume, volume_path, VolumeOptions};
use std::path::Path;
use std::process::Command;

/// Water with two blocks of ink (polar, miscible) on a floor, 1 cm
/// spacing, 320 particles, in the box [0, 0.1] x [0, 0.04] x [0, 0.08]:
/// ink block A at x 0.06-0.1, z 0-0.03 and block B at x 0-0.03 over every
/// z, an L seen from above, so a mirrored or swapped axis shows.
const SCENE: &str = r#"
[scene]
name = "dye"
fps = 25
frames = 1

[solver]
spacing = 0.01

[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
polarity = 1
diffusion = 1.5

[[fluid.box]]
min = [0.03, 0.0, 0.03]
max = [0.1, 0.04, 0.08]

[[fluid.box]]
min = [0.03, 0.0, 0.0]
max = [0.06, 0.04, 0.03]

[[fluid]]
name = "ink"
density = 1000.0
viscosity = 1.0e-3
polarity = 1
diffusion = 1.5

[[fluid.box]]
min = [0.06, 0.0, 0.0]
max = [0.1, 0.04, 0.03]

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.03, 0.04, 0.08]

[[solid]]
name = "floor"
min = [-0.03, -0.03, -0.03]
max = [0.13, 0.0, 0.11]
"#;

fn scene(sets: &[&str]) -> Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str("dye.toml", SCENE, None, &sets).unwrap()
}

fn opts(out: &Path, force: bool) -> VolumeOptions {
    VolumeOptions { out: out.to_path_buf(), frames: None, force, quiet: true }
}

#[test]
fn header_and_voxels_are_big_endian_x_fastest() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.df3");
    // Voxel (i, j, k) holds (i + 10 j + 100 k) / 1000.
    let size = [3, 2, 4];
    let mut values = Vec::new();
    for k in 0..4 {
        for j in 0..2 {
            for i in 0..3 {
                values.push((i + 10 * j + 100 * k) as f32 / 1000.0);
            }
        }
    }
    df3::write_file(&path, &Df3 { size, values: values.clone() }).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..6], &[0, 3, 0, 2, 0, 4], "three big-endian u16 sizes");
    assert_eq!(bytes.len(), 6 + 2 * 24, "16-bit voxels");
    // Voxel (1, 1, 2), the 1 + 3 (1 + 2 * 2) = 16th, big-endian.
    let n = round16(0.211);
    assert_eq!(&bytes[6 + 2 * 16..6 + 2 * 17], &n.to_be_bytes());
    let r = df3::read_file(&path).unwrap();
    assert_eq!((r.size, r.width), (size, 2));
    for k in 0..4 {
        for j in 0..2 {
            for i in 0..3 {
                let v = values[(k * 2 + j) * 3 + i] as f64;
                // Within half a 16-bit step (and f32 round-off).
                assert!((r.value(i, j, k) - v).abs() <= 0.5 / 65535.0 + 1e-7, "({i}, {j}, {k})");
            }
        }
    }
}

fn round16(v: f64) -> u16 {
    (v * 65535.0).round() as u16
}

#[test]
fn a_voxels_value_round_trips_and_out_of_range_values_clamp() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.df3");
    let values = vec![0.0, 1.0, 0.123_456_7, 0.5, -3.0, 7.0, f32::NAN, 1.0 / 65535.0];
    df3::write_file(&path, &Df3 { size: [2, 2, 2], values: values.clone() }).unwrap();
    let r = df3::read_file(&path).unwrap();
    let got: Vec<f64> = (0..8).map(|n| r.value(n % 2, (n / 2) % 2, n / 4)).collect();
    assert_eq!((got[0], got[1]), (0.0, 1.0));
    assert!((got[2] - 0.123_456_7).abs() <= 0.5 / 65535.0 + 1e-7, "{}", got[2]);
    assert_eq!(r.raw[3], 32768);
    assert_eq!((got[4], got[5], got[6]), (0.0, 1.0, 0.0), "clamped to 0..1, NaN as 0");
    assert_eq!(r.raw[7], 1, "one 16-bit step");
}

#[test]
fn sizes_out_of_range_and_broken_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.df3");
    let e = df3::write_file(&path, &Df3 { size: [65536, 1, 1], values: vec![0.0; 65536] }).unwrap_err().to_string();
    assert!(e.contains("big.df3") && e.contains("65536 voxels along x") && e.contains("65535"), "{e}");
    assert!(!path.exists(), "nothing written");
    let e = df3::write_file(&path, &Df3 { size: [1, 0, 1], values: vec![] }).unwrap_err().to_string();
    assert!(e.contains("big.df3") && e.contains("0 voxels along y"), "{e}");
    let e = df3::write_file(&path, &Df3 { size: [2, 1, 1], values: vec![0.0] }).unwrap_err().to_string();
    assert!(e.contains("1 values for 2 voxels"), "{e}");
    // A file of the largest size writes.
    df3::write_file(&path, &Df3 { size: [65535, 1, 1], values: vec![0.5; 65535] }).unwrap();
    assert_eq!(df3::read_file(&path).unwrap().size, [65535, 1, 1]);
    // Truncated: no whole number of voxels of any width.
    let cut = dir.path().join("cut.df3");
    std::fs::write(&cut, [0, 2, 0, 2, 0, 2, 1, 2, 3]).unwrap();
    let e = df3::read_file(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.df3") && e.contains("9 bytes"), "{e}");
    std::fs::write(&cut, [0, 2]).unwrap();
    assert!(df3::read_file(&cut).unwrap_err().to_string().contains("cut.df3"));
    let e = df3::read_file(&dir.path().join("none.df3")).unwrap_err().to_string();
    assert!(e.contains("none.df3"), "{e}");
}

/// `Media_ink_<key>` of the include: `<a, b, c>` as numbers.
fn declared(inc: &str, key: &str) -> [f64; 3] {
    let line = inc.lines().find(|l| l.starts_with(&format!("#declare Media_ink_{key} = "))).unwrap();
    vector(line)
}

fn vector(line: &str) -> [f64; 3] {
    let v = &line[line.find('<').unwrap() + 1..line.find('>').unwrap()];
    let n: Vec<f64> = v.split(',').map(|s| s.trim().parse().unwrap()).collect();
    [n[0], n[1], n[2]]
}

fn density_ink(out: &Path, l: &Loaded) -> vdb::Grid<f32> {
    let grids = vdb::read_file(&volume_path(out, &l.scene, 1)).unwrap();
    match grids.into_iter().find(|g| g.name() == "density_ink") {
        Some(AnyGrid::Float(g)) => g,
        _ => panic!("no density_ink"),
    }
}

/// Every df3 node holds the VDB's `density_ink` at the voxel the include's
/// box puts it on (POV-Ray's frame, z negated), and every active voxel has
/// a node.
fn assert_df3_is_the_vdbs_density(out: &Path, l: &Loaded) {
    let (grid_path, inc_path) = media_paths(out, "ink", 1);
    let inc = std::fs::read_to_string(&inc_path).unwrap();
    let g = density_ink(out, l);
    let voxel = g.voxel_size();
    let d = df3::read_file(&grid_path).unwrap();
    let min = declared(&inc, "Min");
    let max = declared(&inc, "Max");
    for a in 0..3 {
        assert!((max[a] - min[a] - d.size[a] as f64 * voxel).abs() < 1e-9, "the box is the df3's nodes long");
    }
    let mut seen = 0;
    for k in 0..d.size[2] {
        for j in 0..d.size[1] {
            for i in 0..d.size[0] {
                let p = [min[0] + i as f64 * voxel, min[1] + j as f64 * voxel, min[2] + k as f64 * voxel];
                let ijk = [p[0], p[1], -p[2]].map(|c| (c / voxel).round() as i32);
                let want = g.get(ijk).unwrap_or(0.0) as f64;
                seen += g.get(ijk).is_some() as u64;
                assert!((d.value(i, j, k) - want).abs() <= 0.5 / 65535.0 + 1e-7, "node ({i}, {j}, {k}) {ijk:?}");
            }
        }
    }
    assert_eq!(seen, g.active_voxels(), "every active voxel is in the df3");
    assert!(seen > 100, "{seen} active voxels");
}

#[test]
fn the_volume_stage_writes_media_for_the_dye_only_and_keeps_it_up_to_date() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    let s = volume(&l, &opts(out, false)).unwrap();
    assert_eq!((s.frames_written, s.media_files), (1, 1));
    let (grid_path, inc_path) = media_paths(out, "ink", 1);
    assert!(grid_path.ends_with("volume/ink.0001.df3"), "{}", grid_path.display());
    assert!(grid_path.exists() && inc_path.exists());
    let (water_df3, water_inc) = media_paths(out, "water", 1);
    assert!(!water_df3.exists() && !water_inc.exists(), "water is no dye");
    let inc = std::fs::read_to_string(&inc_path).unwrap();
    assert!(inc.contains("density_file df3 \"../volume/ink.0001.df3\" interpolate 1"), "{inc}");
    assert!(inc.contains("method 3 intervals 1"), "{inc}");
    // The ink preset: white light is <0.02, 0.06, 0.45> after 1 cm of it.
    let sigma = vector(inc.lines().find(|l| l.trim_start().starts_with("absorption")).unwrap());
    for (s, a) in sigma.iter().zip([0.02, 0.06, 0.45]) {
        assert!(((-s * 0.01).exp() - a).abs() < 1e-9, "{sigma:?}");
    }
    assert_df3_is_the_vdbs_density(out, &l);
    let vdb_bytes = std::fs::read(volume_path(out, &l.scene, 1)).unwrap();
    let df3_bytes = std::fs::read(&grid_path).unwrap();
    let again = volume(&l, &opts(out, false)).unwrap();
    assert_eq!((again.frames_written, again.frames_skipped), (0, 1));
    // A missing df3, or another absorption, redoes the frame.
    std::fs::remove_file(&grid_path).unwrap();
    assert_eq!(volume(&l, &opts(out, false)).unwrap().frames_written, 1);
    assert_eq!(std::fs::read(&grid_path).unwrap(), df3_bytes, "same bytes when redone");
    let darker = scene(&["fluid.ink.look.distance=0.005"]);
    assert_eq!(volume(&darker, &opts(out, false)).unwrap().frames_written, 1);
    assert_eq!(std::fs::read(volume_path(out, &l.scene, 1)).unwrap(), vdb_bytes, "the look is not in the VDB");
    let inc2 = std::fs::read_to_string(&inc_path).unwrap();
    assert_ne!(inc2, inc);
    // Without densities in the VDB the dye still gets its grid; without
    // `media` the ink gets none.
    let bare = tempfile::tempdir().unwrap();
    common::sim(&l, &common::opts(bare.path(), None));
    volume(&scene(&["volume.density=false", "fluid.ink.look.media=false"]), &opts(bare.path(), false)).unwrap();
    assert!(!media_paths(bare.path(), "ink", 1).0.exists(), "media = false: no df3");
    volume(&scene(&["volume.density=false"]), &opts(bare.path(), true)).unwrap();
    let names: Vec<String> =
        vdb::read_file(&volume_path(bare.path(), &l.scene, 1)).unwrap().iter().map(|g| g.name().to_string()).collect();
    assert!(names.iter().all(|n| !n.starts_with("density_")), "{names:?}");
    assert_eq!(std::fs::read(media_paths(bare.path(), "ink", 1).0).unwrap(), df3_bytes);
}

/// The test's POV-Ray scene: an orthographic camera looking down on the
/// liquid (image right +x, image up POV-Ray's +z, froth's -z), a white
/// background and a clear box over all of the liquid holding the media.
const TOP_VIEW: &str = r#"#version 3.7;
global_settings { assumed_gamma 1.0 }
background { rgb 1 }
camera { orthographic location <0.05, 1, -0.04> direction <0, -1, 0> right <0.16, 0, 0> up <0, 0, 0.12> }
#include "../volume/ink.0001.inc"
box { <-0.04, -0.02, -0.11>, <0.14, 0.06, 0.03> hollow pigment { rgbt 1 } interior { media { Media_ink } } }
"#;

#[test]
fn povray_reads_the_media_dark_and_blue_where_the_ink_is() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = scene(&[]);
    common::sim(&l, &common::opts(out, None));
    volume(&l, &opts(out, false)).unwrap();
    let Some(povray) = tools::povray() else { return };
    let pov = out.join("povray");
    std::fs::create_dir_all(&pov).unwrap();
    std::fs::write(pov.join("top.pov"), TOP_VIEW).unwrap();
    let run = Command::new(povray)
        .current_dir(&pov)
        .args(["+Itop.pov", "+Otop.png", "+W64", "+H48", "-D", "-A", "+FN", "-GA"])
        .output()
        .unwrap();
    assert!(run.status.success(), "povray: {}", String::from_utf8_lossy(&run.stderr));
    let img = image::open(pov.join("top.png")).unwrap().to_rgb8();
    // The mean colour (0..1) of the 3x3 pixels seen at froth's (x, z).
    let at = |x: f64, z: f64| -> [f64; 3] {
        let col = ((x + 0.03) / 0.16 * 64.0) as i64;
        let row = ((z + 0.02) / 0.12 * 48.0) as i64;
        let mut sum = [0.0; 3];
        for r in row - 1..=row + 1 {
            for c in col - 1..=col + 1 {
                let p = img.get_pixel(c as u32, r as u32);
                for a in 0..3 {
                    sum[a] += p[a] as f64 / 255.0 / 9.0;
                }
            }
        }
        sum
    };
    let luma = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let (a, b) = (at(0.08, 0.012), at(0.012, 0.045));
    let (water, air) = (at(0.08, 0.065), at(0.115, 0.095));
    eprintln!("ink A {a:?}, ink B {b:?}, water {water:?}, beside the liquid {air:?}");
    for c in [water, air] {
        assert!(c.iter().all(|&v| v > 0.97), "clear beside the dye: {c:?}");
    }
    for ink in [a, b] {
        // 4 cm of ink looked through, as the ink look's <0.02, 0.06, 0.45>
        // per cm says: red and green all but gone, some blue left
        // (measured <0, 0, 0.19> in sRGB). Margins: darker than the water
        // beside it by at least 0.5 of 1 in luminance, and blue above red
        // by at least 0.1.
        assert!(luma(ink) < luma(water) - 0.5, "dark: {ink:?} against {water:?}");
        assert!(ink[2] > ink[0] + 0.1, "blue: {ink:?}");
    }
}
