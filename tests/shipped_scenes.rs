//! Every scene shipped in `pipeline/*/scene.toml`, found by listing the
//! folder, simulates a few frames at a coarse spacing (and so does its
//! `preview` variant) and surfaces them: the frames are there, the caches
//! hold finite values, the particle counts are those the scene's shapes
//! and emitters hold. And every layer of a bubble scene, the bubbles' too,
//! renders in POV-Ray from what `froth scene` writes. `froth preview`
//! draws the first frames of each scene's `preview` variant.

mod common;

use common::tools;
use froth::formats::{bubbles, mesh, particles, state};
use froth::scene::{Loaded, Scene};
use froth::stages::{self, cache};
use std::path::{Path, PathBuf};

/// Frames simulated: the initial state and two of flow.
const FRAMES: u32 = 3;

/// The shipped scene files, by their folder's name.
fn shipped() -> Vec<(String, PathBuf)> {
    let mut out: Vec<(String, PathBuf)> = std::fs::read_dir("pipeline")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("scene.toml").is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), p.join("scene.toml")))
        .collect();
    out.sort();
    out
}

/// The spacing a scene runs at here: twice its preview's (or its own,
/// without a preview), finer for a pour so the narrowest stream is three
/// particles across, never finer than the preview's.
fn coarse(file: &Path) -> f64 {
    let base = froth::scene::load(file, None, &[]).unwrap();
    let preview = has_preview(&base).then(|| froth::scene::load(file, Some("preview"), &[]).unwrap());
    let dx = preview.as_ref().unwrap_or(&base).scene.solver.spacing;
    let stream =
        base.scene.fluids.iter().flat_map(|f| &f.emitters).map(|e| 2.0 * e.radius / 3.0).fold(f64::MAX, f64::min);
    // In tenths of a millimetre, as a scene file would say it.
    (dx.max((2.0 * dx).min(stream)) * 1e4).round() / 1e4
}

fn has_preview(l: &Loaded) -> bool {
    l.variants.iter().any(|v| v == "preview")
}

fn load(file: &Path, variant: Option<&str>, dx: f64) -> Loaded {
    let sets = vec![format!("solver.spacing={dx}")];
    froth::scene::load(file, variant, &sets).unwrap_or_else(|e| panic!("{}: {e}", file.display()))
}

/// Particles the scene's shapes hold at its spacing, and those its
/// emitters have let out by time `t` (a stream of at least one particle a
/// layer, one layer a spacing of flow).
fn expected_particles(s: &Scene, t: f64) -> f64 {
    let dx = s.solver.spacing;
    let pi = std::f64::consts::PI;
    let mut volume = 0.0;
    let mut emitted = 0.0;
    for f in &s.fluids {
        volume += f.boxes.iter().map(|b| (0..3).map(|a| b.max[a] - b.min[a]).product::<f64>()).sum::<f64>();
        volume += f.spheres.iter().map(|b| 4.0 / 3.0 * pi * b.radius.powi(3)).sum::<f64>();
        volume += f.cylinders.iter().map(|c| pi * c.radius * c.radius * c.height).sum::<f64>();
        for e in &f.emitters {
            let open = (t.min(e.stop.unwrap_or(f64::MAX)) - e.start).max(0.0);
            emitted += (pi * e.radius * e.radius / (dx * dx)).max(1.0) * e.speed * open / dx;
        }
    }
    volume / dx.powi(3) + emitted
}

/// Frame `f`'s particle cache: finite, and as many particles (with those
/// removed for leaving `solver.bounds`) as the scene's shapes and
/// emitters hold, to within half (coarse lattices gain or lose a layer on
/// each face of a shape a few particles across).
fn check_particles(l: &Loaded, out: &Path, f: u32) -> usize {
    let pf = particles::read_particle_ply(&cache::particles_path(out, f)).unwrap();
    assert_eq!(pf.frame, f);
    tools::finite_max(pf.x.iter().chain(&pf.v).flatten().map(|&c| c as f64));
    tools::finite_max(pf.density.iter().chain(&pf.pressure).map(|&c| c as f64));
    for (name, col) in &pf.extra {
        let (lo, hi) =
            (tools::finite_min(col.iter().map(|&c| c as f64)), tools::finite_max(col.iter().map(|&c| c as f64)));
        // A mass fraction, to single precision.
        assert!(!name.starts_with("c_") || (lo >= 0.0 && hi <= 1.0 + 1e-6), "{name}: {lo} to {hi}");
    }
    let removed: usize = pf.extra_comments.iter().find_map(|c| c.strip_prefix("removed ")).unwrap().parse().unwrap();
    let want = expected_particles(&l.scene, l.scene.frame_time(f));
    let n = pf.len() + removed;
    assert!(
        (n as f64) >= 0.5 * want && (n as f64) <= 1.5 * want + 2.0,
        "{}: frame {f}: {n} particles for {want:.0}",
        l.file
    );
    let st = state::read(&cache::state_path(out, f)).unwrap();
    assert_eq!(st.x.len(), pf.len());
    tools::finite_max(
        st.x.iter().chain(&st.v).flatten().copied().chain(st.c.iter().copied()).chain(st.gas.iter().copied()),
    );
    pf.len()
}

/// Frame `f`'s bubbles: finite, of positive radius below a centimetre
/// (the scenes release them at half a millimetre).
fn check_bubbles(out: &Path, f: u32) -> usize {
    let b = bubbles::read(&cache::bubbles_path(out, f)).unwrap();
    tools::finite_max(b.x.iter().chain(&b.v).flatten().map(|&c| c as f64));
    let (lo, hi) =
        (tools::finite_min(b.radius.iter().map(|&r| r as f64)), tools::finite_max(b.radius.iter().map(|&r| r as f64)));
    assert!(b.x.is_empty() || (lo > 0.0 && hi < 0.01), "frame {f}: radii {lo} to {hi}");
    b.x.len()
}

/// Frame `f`'s meshes: every one there, finite, and some surface where the
/// liquid is more than a stream.
fn check_meshes(l: &Loaded, out: &Path, f: u32, particles: usize) {
    let (mut names, iface) = cache::mesh_names(&l.scene);
    if iface {
        names.push("interface".into());
    }
    let mut triangles = 0;
    for n in &names {
        let path = out.join(format!("surface/{n}.{f:04}.ply"));
        let (h, m) = mesh::read_mesh_ply(&path).unwrap();
        assert_eq!((h.frame, h.name.as_str()), (f, n.as_str()));
        assert!(
            out.join(format!("surface/{n}.{f:04}.obj")).exists()
                && out.join(format!("surface/{n}.{f:04}.inc")).exists()
        );
        tools::finite_max(m.pos.iter().flatten().copied());
        triangles += m.tris.len();
    }
    // A hundred particles are a body of liquid, at the coarsest spacing.
    assert!(particles < 100 || triangles > 0, "{}: frame {f}: {particles} particles, no surface", l.file);
}

/// Simulate and surface `l`'s first frames into `out`.
fn run(l: &Loaded, out: &Path) {
    common::sim(l, &common::opts(out, Some((1, FRAMES))));
    let so = stages::surface::SurfaceOptions { out: out.into(), frames: Some((1, FRAMES)), force: false, quiet: true };
    stages::surface::surface(l, &so).unwrap_or_else(|e| panic!("{}: {e}", l.file));
}

/// Check every frame `run` wrote.
fn check(l: &Loaded, out: &Path) {
    let mut bubbles = 0;
    for f in 1..=FRAMES {
        let n = check_particles(l, out, f);
        check_meshes(l, out, f, n);
        if l.scene.bubbles.is_some() {
            bubbles += check_bubbles(out, f);
        }
    }
    eprintln!("{} at {}: {} bubbles", l.file, l.scene.solver.spacing, bubbles);
}

/// The bubble scene whose layers are rendered.
const RENDERED: &str = "pipeline/bubble_tank/scene.toml";

/// The coarse run of [`RENDERED`], made once for both tests.
fn rendered_run() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::scratch("shipped_scenes");
        let _ = std::fs::remove_dir_all(&dir);
        let file = Path::new(RENDERED);
        run(&load(file, None, coarse(file)), &dir);
        dir
    })
}

#[test]
fn every_shipped_scene_simulates_and_surfaces() {
    let scenes = shipped();
    let names: Vec<&str> = scenes.iter().map(|(n, _)| n.as_str()).collect();
    for known in ["dambreak", "ink", "immiscible", "three_fluids", "oil_spill", "bubble_tank", "beer_ale", "beer_stout"]
    {
        assert!(names.contains(&known), "{known} is among {names:?}");
    }
    let root = tempfile::tempdir().unwrap();
    for (name, file) in &scenes {
        let dx = coarse(file);
        let base = load(file, None, dx);
        let out = if file == Path::new(RENDERED) {
            rendered_run().to_path_buf()
        } else {
            let out = root.path().join(name);
            run(&base, &out);
            out
        };
        check(&base, &out);
        if !has_preview(&base) {
            check_preview(&base, &out);
            continue;
        }
        let preview = load(file, Some("preview"), dx);
        // A preview that differs in its spacing alone makes the same frames.
        if preview.scene.sim_hash() == base.scene.sim_hash() {
            eprintln!("{name}: the preview at {dx} is the scene itself");
            check_preview(&preview, &out);
        } else {
            let out = root.path().join(format!("{name}-preview"));
            run(&preview, &out);
            check(&preview, &out);
            check_preview(&preview, &out);
        }
    }
}

/// Frames previewed of each scene.
const PREVIEWED: u32 = 2;

/// `froth preview` of `l`'s first frames from the cache in `out`: pictures
/// of the picture size showing the fluids' colours wherever the frame has
/// particles, and a GIF of as many frames.
fn check_preview(l: &Loaded, out: &Path) {
    let po =
        stages::preview::PreviewOptions { out: out.into(), frames: Some((1, PREVIEWED)), force: false, quiet: true };
    let s = stages::preview::preview(l, &po).unwrap_or_else(|e| panic!("{}: {e}", l.file));
    assert_eq!(s.frames_written, PREVIEWED);
    let size = (l.scene.preview.width, l.scene.preview.height);
    for f in 1..=PREVIEWED {
        let img = image::open(stages::preview::png_path(out, f)).unwrap().into_rgb8();
        assert_eq!(img.dimensions(), size, "{}: frame {f}", l.file);
        let n = particles::read_particle_ply(&cache::particles_path(out, f)).unwrap().len();
        let shown: usize = (0..l.scene.fluids.len())
            .map(|k| common::shaded_pixels(&img, froth::preview::color::PALETTE[k % 8], size.0.min(size.1) / 3))
            .sum();
        assert!(n == 0 || shown > 10, "{}: frame {f}: {n} particles, {shown} pixels of their colours", l.file);
    }
    let gif = stages::preview::movie_path(out, "gif");
    let mut d = gif::DecodeOptions::new().read_info(std::fs::File::open(&gif).unwrap()).unwrap();
    let mut frames = 0;
    while d.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, PREVIEWED, "{}", gif.display());
}

/// Distinct pixel values of a PNG, after checking its size.
fn colours(png: &Path, size: (u32, u32)) -> usize {
    let img = image::open(png).unwrap_or_else(|e| panic!("{}: {e}", png.display())).into_rgba8();
    assert_eq!(img.dimensions(), size, "{}", png.display());
    let mut px: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    px.sort_unstable();
    px.dedup();
    px.len()
}

/// bubble_tank's frame 2 (thousands of bubbles just off the floor) through
/// every stage to POV-Ray: each layer's render, the bubbles' among them, is
/// a picture, not one flat colour.
#[test]
fn every_layer_of_the_bubble_tank_renders() {
    let file = Path::new(RENDERED);
    let out = rendered_run();
    let (w, h) = (64, 48);
    let sets = [format!("solver.spacing={}", coarse(file)), format!("render.width={w}"), format!("render.height={h}")];
    let mut sets = sets.to_vec();
    sets.push("render.antialias=0".into());
    let l = froth::scene::load(file, None, &sets).unwrap();
    assert!(check_bubbles(out, 2) > 100, "bubbles to render");
    let frames = Some((2, 2));
    let io = stages::instance::InstanceOptions { out: out.into(), frames, force: false, quiet: true };
    stages::instance::instance(&l, &io).unwrap();
    let s = stages::scene::scene(&l, &stages::scene::SceneOptions { out: out.into(), frames, quiet: true }).unwrap();
    assert_eq!(s.layers, ["liquid", "bubbles", "glass"]);
    let mut layers = vec!["beauty".to_string()];
    layers.extend(s.layers);
    layers.push("id".into());
    let mk = std::fs::read_to_string(out.join("povray/bubble_tank.mk")).unwrap();
    for layer in &layers {
        assert!(mk.contains(&format!("render/{layer}/bubble_tank.0002.png:")), "{layer} has a make rule");
    }
    if let (Some(povray), Some(make)) = (tools::povray(), tools::program("make", "Debian's make")) {
        let o = std::process::Command::new(make)
            .args(["-C", out.to_str().unwrap(), "-f", "povray/bubble_tank.mk", "all"])
            .arg(format!("POVRAY={}", povray.display()))
            .output()
            .unwrap();
        assert!(o.status.success(), "make: {}", String::from_utf8_lossy(&o.stderr));
        for layer in &layers {
            let png = stages::composite::render_path(out, layer, "bubble_tank", 2);
            let n = colours(&png, (w, h));
            eprintln!("{layer}: {n} colours");
            assert!(n > 1, "{}: one colour", png.display());
        }
    }
}
