#![allow(dead_code)]
pub mod tools;
use froth::scene::Loaded;
use froth::stages::simulate::{simulate, SimulateOptions, SimulateSummary};
use std::path::{Path, PathBuf};

pub const DAMBREAK: &str = include_str!("../../pipeline/dambreak/scene.toml");

/// The dam break at 10 mm spacing (1,000 particles), with extra overrides.
pub fn dambreak(extra: &[&str]) -> Loaded {
    let mut sets = vec!["solver.spacing=0.01".to_string()];
    sets.extend(extra.iter().map(|s| s.to_string()));
    froth::scene::load_str("pipeline/dambreak/scene.toml", DAMBREAK, None, &sets).unwrap()
}

pub fn opts(out: &Path, frames: Option<(u32, u32)>) -> SimulateOptions {
    SimulateOptions { out: out.to_path_buf(), frames, force: false, restart_stale: false, strict: false, quiet: true }
}

/// Run `f` on a rayon pool of `n` threads.
pub fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(f)
}

pub fn sim(l: &Loaded, o: &SimulateOptions) -> SimulateSummary {
    simulate(l, o).unwrap()
}

pub fn frame_files(out: &Path, f: u32) -> [PathBuf; 2] {
    [froth::stages::cache::particles_path(out, f), froth::stages::cache::state_path(out, f)]
}

/// Both caches hold byte-identical particle and state files for `frames`.
pub fn assert_same_frames(a: &Path, b: &Path, frames: std::ops::RangeInclusive<u32>) {
    for f in frames {
        for (pa, pb) in frame_files(a, f).iter().zip(frame_files(b, f).iter()) {
            assert_eq!(std::fs::read(pa).unwrap(), std::fs::read(pb).unwrap(), "{}", pa.display());
        }
    }
}

/// Scene text of a tank around `[0, x] x [0, z]`: a floor below y = 0 and
/// four walls up to `top`, all 3 cm thick boxes named floor, x0, x1, z0, z1,
/// each followed by the lines `extra` (a `motion`, say).
pub fn tank_walls(x: f64, z: f64, top: f64, extra: &str) -> String {
    let w = 0.03;
    let boxes = [
        ("floor", [-w, -w, -w], [x + w, 0.0, z + w]),
        ("x0", [-w, -w, -w], [0.0, top, z + w]),
        ("x1", [x, -w, -w], [x + w, top, z + w]),
        ("z0", [-w, -w, -w], [x + w, top, 0.0]),
        ("z1", [-w, -w, z], [x + w, top, z + w]),
    ];
    // Six decimals: the corners are the decimal numbers written, not sums
    // with a rounding error in the last bit.
    let v = |p: [f64; 3]| format!("[{:.6}, {:.6}, {:.6}]", p[0], p[1], p[2]);
    boxes
        .iter()
        .map(|(name, min, max)| {
            format!("[[solid]]\nname = \"{name}\"\nmin = {}\nmax = {}\n{extra}\n", v(*min), v(*max))
        })
        .collect()
}

/// The one-line error of loading `text` (as `file`) with `sets`.
pub fn load_error(file: &str, text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str(file, text, None, &sets).expect_err("the scene should be refused").to_string()
}

/// Each `--set` of `cases` is refused with an error naming its key.
pub fn assert_sets_name_their_keys(file: &str, text: &str, cases: &[(&str, &str)]) {
    for (set, key) in cases {
        let e = load_error(file, text, &[set]);
        assert!(e.contains(key), "{set}: {e}");
    }
}

/// A scratch folder of this test process under cargo's target tmp folder,
/// `<name>-<pid>`, kept after the run for a look; folders of the same name
/// older than an hour are removed.
pub fn scratch(name: &str) -> PathBuf {
    let base = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let hour = std::time::Duration::from_secs(3600);
    for e in std::fs::read_dir(base).into_iter().flatten().flatten() {
        let stale = e.metadata().and_then(|m| m.modified()).is_ok_and(|t| t.elapsed().is_ok_and(|a| a > hour));
        if stale && e.file_name().to_string_lossy().starts_with(&format!("{name}-")) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
    base.join(format!("{name}-{}", std::process::id()))
}

/// The layout of a scene of two polar liquids that mix, with surface
/// tension and bubbles: soda (15% gas) filling `[0, 0.1]^2` in x and z up
/// to `soda_top`, a block of syrup (10% gas with `syrup_gas`) over
/// `[0.02, 0.08]` in x and z from `syrup_y` to `syrup_y + 0.04`, in a tank
/// floor `wall` thick; every file a frame can have, for the tests of
/// resume, thread counts and damaged files. `tail` is appended (more
/// tables or keys of `[surface]`, the last table).
pub struct TwoLiquids {
    pub name: &'static str,
    pub frames: u32,
    pub spacing: f64,
    pub nucleation: f64,
    pub soda_top: f64,
    pub syrup_y: f64,
    pub syrup_gas: bool,
    pub wall: f64,
}

impl TwoLiquids {
    pub fn toml(&self, tail: &str) -> String {
        let s = self;
        let gas = if s.syrup_gas { "gas_fraction = 0.1\n" } else { "" };
        // Six decimals: the corners are the decimal numbers meant, not sums
        // with a rounding error in the last bit.
        let (lo, hi) = (format!("{:.6}", -s.wall), format!("{:.6}", 0.1 + s.wall));
        format!(
            "[scene]\nname = \"{}\"\nfps = 25\nframes = {}\n\n[solver]\nspacing = {}\n\n\
             [bubbles]\nnucleation_density = {:e}\n\n\
             [[fluid]]\nname = \"soda\"\ndensity = 1000.0\nviscosity = 1.0e-3\nsurface_tension = 0.0728\n\
             diffusion = 1.5\ngas_fraction = 0.15\n\n\
             [[fluid.box]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, {}, 0.1]\n\n\
             [[fluid]]\nname = \"syrup\"\ndensity = 1200.0\nviscosity = 2.0e-3\nsurface_tension = 0.06\n\
             diffusion = 1.5\n{gas}\n\
             [[fluid.box]]\nmin = [0.02, {:.6}, 0.02]\nmax = [0.08, {:.6}, 0.08]\nhydrostatic = false\n\n\
             [[solid]]\nname = \"tank\"\nmin = [{lo}, {lo}, {lo}]\nmax = [{hi}, 0.0, {hi}]\n\n\
             [surface]\ngroups = \"fluid\"\n{tail}",
            s.name,
            s.frames,
            s.spacing,
            s.nucleation,
            s.soda_top,
            s.syrup_y,
            s.syrup_y + 0.04,
        )
    }
}

/// Pixels of a preview picture showing the colour `rgb` shaded (a multiple
/// of it from 0.15 to 1.05, each channel within 10 levels), outside its
/// top-left `corner` x `corner` pixels, where the legend's swatches stand.
pub fn shaded_pixels(img: &image::RgbImage, rgb: [u8; 3], corner: u32) -> usize {
    let c = rgb.map(|v| v as f64);
    let cc: f64 = c.iter().map(|v| v * v).sum();
    img.enumerate_pixels()
        .filter(|(x, y, _)| *x >= corner || *y >= corner)
        .filter(|(_, _, p)| {
            let p = p.0.map(|v| v as f64);
            let s = (0..3).map(|k| p[k] * c[k]).sum::<f64>() / cc;
            (0.15..=1.05).contains(&s) && (0..3).all(|k| (p[k] - s * c[k]).abs() <= 10.0)
        })
        .count()
}
