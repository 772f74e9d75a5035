//! `froth preview` through the binary on the dam break's first frames at
//! 10 mm: the pictures and the GIF, skipping what is up to date and
//! `--force`, an attribute's colours following the attribute, errors for a
//! missing cache and a mistyped key, the MP4 where ffmpeg is, and the
//! preview against a POV-Ray render of the same frame at the same size.
//! (Every shipped scene's preview is drawn in `tests/shipped_scenes.rs`;
//! the same bytes at any thread count in `tests/threads.rs`.)

mod common;

use common::tools;
use froth::preview::color::PALETTE;
use froth::stages::preview::{movie_path, png_path};
use image::RgbImage;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const SCENE: &str = "pipeline/dambreak/scene.toml";
/// Frames simulated: the column at rest and two of collapse.
const FRAMES: u32 = 3;

/// `froth preview SCENE --variant preview --out OUT ARGS...` (with
/// `--frames 1-3` unless `args` give frames): success, stderr.
fn preview(out: &Path, args: &[&str]) -> (bool, String) {
    let frames = if args.contains(&"--frames") { vec![] } else { vec!["--frames", "1-3"] };
    let o = Command::new(env!("CARGO_BIN_EXE_froth"))
        .args(["preview", SCENE, "--variant", "preview", "--quiet", "--out"])
        .arg(out)
        .args(frames)
        .args(args)
        .output()
        .unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into())
}

/// The dam break's first frames at 10 mm, simulated once for every test.
fn cache() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::scratch("preview");
        let _ = std::fs::remove_dir_all(&dir);
        let l = froth::scene::load(Path::new(SCENE), Some("preview"), &[]).unwrap();
        common::sim(&l, &common::opts(&dir, Some((1, FRAMES))));
        dir
    })
}

/// A folder of its own holding a copy of the cache's particle files.
fn copy_of_cache(name: &str) -> PathBuf {
    let out = cache().join(name);
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(out.join("particles")).unwrap();
    for f in 1..=FRAMES {
        let p = froth::stages::cache::particles_path(cache(), f);
        std::fs::copy(&p, out.join("particles").join(p.file_name().unwrap())).unwrap();
    }
    out
}

fn picture(out: &Path, f: u32) -> RgbImage {
    image::open(png_path(out, f)).unwrap().into_rgb8()
}

fn modified(p: &Path) -> std::time::SystemTime {
    p.metadata().unwrap().modified().unwrap()
}

/// The GIF's frame count and size.
fn gif_frames(path: &Path) -> (usize, (u16, u16)) {
    let mut d = gif::DecodeOptions::new().read_info(std::fs::File::open(path).unwrap()).unwrap();
    let size = (d.width(), d.height());
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    (n, size)
}

#[test]
fn pictures_and_a_gif_of_the_frames_made_once() {
    let out = copy_of_cache("frames");
    let (ok, err) = preview(&out, &[]);
    assert!(ok && err.contains("wrote 3 frames") && err.contains("0 up to date"), "{err}");
    for f in 1..=FRAMES {
        let img = picture(&out, f);
        assert_eq!(img.dimensions(), (640, 360));
        let water = common::shaded_pixels(&img, PALETTE[0], 120);
        assert!(water > 200, "frame {f}: {water} pixels of water's colour");
    }
    assert_eq!(gif_frames(&movie_path(&out, "gif")), (FRAMES as usize, (640, 360)));
    let made = modified(&png_path(&out, 2));
    let (ok, err) = preview(&out, &[]);
    assert!(ok && err.contains("wrote 0 frames") && err.contains("3 up to date"), "{err}");
    assert_eq!(modified(&png_path(&out, 2)), made);
    // A newer particle file redoes its frame; other settings redo them all.
    std::thread::sleep(Duration::from_millis(20));
    let p2 = froth::stages::cache::particles_path(&out, 2);
    std::fs::File::options().append(true).open(&p2).unwrap().set_modified(std::time::SystemTime::now()).unwrap();
    let (ok, err) = preview(&out, &[]);
    assert!(ok && err.contains("wrote 1 frames") && err.contains("2 up to date"), "{err}");
    let (ok, err) = preview(&out, &["--set", "preview.splat=0.9"]);
    assert!(ok && err.contains("wrote 3 frames"), "{err}");
    let (ok, err) = preview(&out, &["--force", "--frames", "2-3", "--set", "preview.splat=0.9"]);
    assert!(ok && err.contains("wrote 2 frames") && err.contains("0 up to date"), "{err}");
    assert_eq!(gif_frames(&movie_path(&out, "gif")).0, 2, "the GIF holds the run's frames");
}

/// A pixel of a splat coloured through the map, left of the colour bar
/// and above the caption: coloured, where the background and the solids'
/// lines are grey.
fn mapped(x: u32, y: u32, p: &image::Rgb<u8>) -> bool {
    x < 400 && y < 320 && p.0.iter().max().unwrap() - p.0.iter().min().unwrap() >= 30
}

/// The mean colour of the liquid's pixels in rows `rows` of `img`.
fn mean_colour(img: &RgbImage, rows: std::ops::Range<u32>) -> [f64; 3] {
    let px: Vec<[u8; 3]> =
        img.enumerate_pixels().filter(|(x, y, p)| rows.contains(y) && mapped(*x, *y, p)).map(|(_, _, p)| p.0).collect();
    assert!(px.len() > 50, "{} liquid pixels in rows {rows:?}", px.len());
    [0, 1, 2].map(|k| px.iter().map(|p| p[k] as f64).sum::<f64>() / px.len() as f64)
}

/// The column at rest seen from the front, coloured by pressure: its
/// bottom, at the range's top, is yellow-green where its top is purple.
#[test]
fn colours_follow_the_attribute() {
    let out = copy_of_cache("pressure");
    let (ok, err) = preview(&out, &["--frames", "1", "--set", "preview.color_by=pressure", "--set", "preview.view=z"]);
    assert!(ok, "{err}");
    let img = picture(&out, 1);
    let liquid: Vec<u32> = img.enumerate_pixels().filter(|(x, y, p)| mapped(*x, *y, p)).map(|(_, y, _)| y).collect();
    let (top, bottom) = (*liquid.iter().min().unwrap(), *liquid.iter().max().unwrap());
    let third = (bottom - top) / 3;
    let (high, low) = (mean_colour(&img, top..top + third), mean_colour(&img, bottom - third..bottom));
    assert!(high[2] > high[1], "the top is purple-blue: {high:?}");
    assert!(low[1] > low[2] + 20.0, "the bottom is green-yellow: {low:?}");
    // The same frame by speed (0 everywhere at rest): one end of the map.
    let (ok, err) = preview(&out, &["--frames", "1", "--set", "preview.color_by=speed", "--set", "preview.view=z"]);
    assert!(ok, "{err}");
    let rest = mean_colour(&picture(&out, 1), top..bottom);
    assert!(rest[2] > rest[1] && rest[0] > rest[1], "at rest the speed is the map's purple: {rest:?}");
}

#[test]
fn a_missing_cache_and_a_mistyped_key_are_errors_naming_them() {
    let empty = cache().join("empty");
    let _ = std::fs::remove_dir_all(&empty);
    let (ok, err) = preview(&empty, &[]);
    assert!(!ok && err.starts_with("error: ") && err.contains("particles/fluid.0001.ply"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let out = copy_of_cache("missing");
    std::fs::remove_file(froth::stages::cache::particles_path(&out, 3)).unwrap();
    let (ok, err) = preview(&out, &[]);
    assert!(!ok && err.contains("fluid.0003.ply: missing") && err.contains("froth simulate"), "{err}");
    let (ok, err) = preview(&out, &["--set", "preview.colr_by=speed"]);
    assert!(!ok && err.contains("did you mean `color_by`"), "{err}");
    let (ok, err) = preview(&out, &["--set", "preview.color_by=fraction:watr"]);
    assert!(!ok && err.contains("did you mean `fraction:water`"), "{err}");
}

/// With ffmpeg on `PATH`, the run's frames as an MP4 too.
#[test]
fn an_mp4_where_ffmpeg_is() {
    let out = copy_of_cache("mp4");
    let (ok, err) = preview(&out, &["--set", "preview.gif=false"]);
    assert!(ok, "{err}");
    assert!(!movie_path(&out, "gif").exists());
    let mp4 = movie_path(&out, "mp4");
    if tools::on_path("ffmpeg").is_none() {
        assert!(!mp4.exists() && err.contains("ffmpeg is not on PATH"), "{err}");
        // A failure with FROTH_REQUIRE_TOOLS=1 (`make test`), a note otherwise.
        tools::missing("ffmpeg", "Debian's ffmpeg; froth preview writes no MP4 without it");
        return;
    }
    let bytes = std::fs::read(&mp4).unwrap();
    assert!(bytes.len() > 1000 && &bytes[4..8] == b"ftyp", "{}: not an MP4", mp4.display());
}

/// The render the preview stands in for: frame 3 at the same small size
/// through POV-Ray (the beauty pass of `froth scene`'s make rules), timed
/// once, against the preview of the frame, the fastest of three runs.
#[test]
fn a_preview_is_at_least_20_times_faster_than_a_povray_render() {
    let (w, h) = (320, 180);
    let out = copy_of_cache("speed");
    let size = [format!("render.width={w}"), format!("render.height={h}")];
    let size_p = [format!("preview.width={w}"), format!("preview.height={h}")];
    let sets: Vec<String> = size.iter().chain(&size_p).cloned().collect();
    let l = froth::scene::load(Path::new(SCENE), Some("preview"), &sets).unwrap();
    let frames = Some((FRAMES, FRAMES));
    let so = froth::stages::surface::SurfaceOptions { out: out.clone(), frames, force: false, quiet: true };
    froth::stages::surface::surface(&l, &so).unwrap();
    let sc = froth::stages::scene::SceneOptions { out: out.clone(), frames, quiet: true };
    froth::stages::scene::scene(&l, &sc).unwrap();
    let args: Vec<String> = sets.iter().flat_map(|s| ["--set".to_string(), s.clone()]).collect();
    let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
    args.extend(["--frames", "3", "--force", "--set", "preview.gif=false", "--set", "preview.mp4=false"]);
    let fastest = (0..3)
        .map(|_| {
            let t = Instant::now();
            let (ok, err) = preview(&out, &args);
            assert!(ok, "{err}");
            t.elapsed().as_secs_f64()
        })
        .fold(f64::MAX, f64::min);
    assert_eq!(picture(&out, FRAMES).dimensions(), (w, h));
    let (Some(povray), Some(make)) = (tools::povray(), tools::program("make", "Debian's make")) else { return };
    let target = format!("render/beauty/dambreak.{FRAMES:04}.png");
    let t = Instant::now();
    let o = Command::new(make)
        .args(["-C", out.to_str().unwrap(), "-f", "povray/dambreak.mk", &target])
        .arg(format!("POVRAY={}", povray.display()))
        .output()
        .unwrap();
    let render = t.elapsed().as_secs_f64();
    assert!(o.status.success(), "make: {}", String::from_utf8_lossy(&o.stderr));
    let ratio = render / fastest;
    eprintln!("{w}x{h}: POV-Ray {render:.2} s, preview {:.1} ms: {ratio:.0} times faster", 1e3 * fastest);
    assert!(ratio >= 20.0, "the preview takes {fastest:.3} s, POV-Ray {render:.3} s: only {ratio:.1} times faster");
}
