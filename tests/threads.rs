//! Every stage writes the same bytes at 1, 2, 3, 4 and 8 threads
//! (`froth --threads N`): simulate, surface, volume, instance, scene,
//! preview and composite, on one small scene with two liquids that mix, surface tension
//! and bubbles. Composite runs on layer renders the test paints itself, as
//! it needs no POV-Ray to put them together.

mod common;

use froth::formats::particles::read_particle_ply;
use froth::stages::cache;
use image::{Rgba, RgbaImage};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Soda under a block of syrup, touching so they mix from the first step;
/// surface tension on both; bubbles from the tank's floor. One mesh per
/// fluid and their interface, velocity grids, icosphere OBJs.
fn scene_text() -> String {
    common::TwoLiquids {
        name: "threads",
        frames: 3,
        spacing: 0.01,
        nucleation: 5e4,
        soda_top: 0.05,
        syrup_y: 0.05,
        syrup_gas: true,
        wall: 0.03,
    }
    .toml("walls = true\n\n[volume]\nvelocity = true\n\n[instance]\nobj = true\n\n[render]\nwidth = 32\nheight = 24\n\n[preview]\nwidth = 64\nheight = 48\nmp4 = false\n")
}

const FRAMES: u32 = 3;
const THREADS: [usize; 5] = [1, 2, 3, 4, 8];
const STAGES: [&str; 6] = ["simulate", "surface", "volume", "instance", "scene", "preview"];

fn froth(threads: usize, stage: &str, scene: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_froth"))
        .args(["--threads", &threads.to_string(), stage])
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{stage} at {threads} threads: {}", String::from_utf8_lossy(&o.stderr));
}

/// The layer renders of frame `f`, painted: an id mask of the three layers
/// in bands with an empty corner, each layer a pattern of its own with
/// partial alpha, a beauty pass.
fn paint_renders(out: &Path, f: u32) {
    let (w, h) = (32, 24);
    let id = RgbaImage::from_fn(w, h, |x, y| match (x + f) / 8 {
        _ if y < 4 && x < 4 => Rgba([0, 0, 0, 0]),
        0 => Rgba([255, 0, 0, 255]),
        1 => Rgba([0, 255, 0, 255]),
        2 => Rgba([0, 0, 255, 255]),
        _ => Rgba([255, 255, 0, 255]),
    });
    let layer = |k: u32| {
        RgbaImage::from_fn(w, h, move |x, y| {
            let v = ((x * 7 + y * 13 + k * 31 + f * 5) % 256) as u8;
            Rgba([v, 255 - v, (k * 80) as u8, (64 + (x + y + k) * 6 % 192) as u8])
        })
    };
    let renders = [("beauty", layer(0)), ("liquid", layer(1)), ("bubbles", layer(2)), ("glass", layer(3)), ("id", id)];
    for (name, img) in renders {
        let p = froth::stages::composite::render_path(out, name, "threads", f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        img.save(&p).unwrap();
    }
}

/// Every file under `dir`, by its path relative to `dir`, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The scene does what it is here for: the liquids mixed, bubbles rose,
/// the two liquids meet in an interface mesh.
fn assert_the_scene_mixes_and_bubbles(out: &Path) {
    let pf = read_particle_ply(&cache::particles_path(out, FRAMES)).unwrap();
    let c = &pf.extra.iter().find(|(n, _)| n == "c_soda").unwrap().1;
    let mixed = c.iter().filter(|&&c| c > 0.01 && c < 0.99).count();
    assert!(mixed > 10, "particles holding both liquids: {mixed}");
    let bubbles = froth::formats::bubbles::read(&cache::bubbles_path(out, FRAMES)).unwrap();
    assert!(bubbles.x.len() > 10, "bubbles: {}", bubbles.x.len());
    let (_, iface) =
        froth::formats::mesh::read_mesh_ply(&out.join(format!("surface/interface.{FRAMES:04}.ply"))).unwrap();
    assert!(!iface.tris.is_empty(), "the liquids meet");
}

/// Every stage in order at `n` threads into `out`.
fn pipeline(n: usize, scene: &Path, out: &Path) {
    for stage in STAGES {
        froth(n, stage, scene, out);
    }
    for f in 1..=FRAMES {
        paint_renders(out, f);
    }
    froth(n, "composite", scene, out);
}

#[test]
fn every_stage_writes_the_same_bytes_at_any_thread_count() {
    let root = tempfile::tempdir().unwrap();
    let scene = root.path().join("threads.toml");
    std::fs::write(&scene, scene_text()).unwrap();
    let outs: Vec<PathBuf> = THREADS.iter().map(|n| root.path().join(format!("t{n}"))).collect();
    // Two runs at a time: they are independent, and a run at one thread
    // leaves the second core idle.
    let scene = &scene;
    let runs: Vec<(usize, &PathBuf)> = THREADS.iter().copied().zip(&outs).collect();
    for pair in runs.chunks(2) {
        std::thread::scope(|s| {
            for &(n, out) in pair {
                s.spawn(move || pipeline(n, scene, out));
            }
        });
    }
    assert_the_scene_mixes_and_bubbles(&outs[0]);
    let reference = files(&outs[0]);
    for kind in ["particles", "state", "bubbles", "surface", "volume", "instance", "povray", "preview", "composite"] {
        let n = reference.iter().filter(|p| p.starts_with(kind)).count();
        assert!(n >= FRAMES as usize, "{kind}: {n} files");
    }
    for (&n, out) in THREADS.iter().zip(&outs).skip(1) {
        assert_eq!(files(out), reference, "the files at {n} threads");
        for rel in &reference {
            let (a, b) = (std::fs::read(outs[0].join(rel)).unwrap(), std::fs::read(out.join(rel)).unwrap());
            assert!(a == b, "{} differs between 1 and {n} threads", rel.display());
        }
    }
}
