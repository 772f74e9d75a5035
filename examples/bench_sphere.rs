//! Writes the surface benchmark's particle cache: a lattice sphere of about
//! 100,000 particles (spacing 10 mm, radius 28.8 spacings) with every
//! particle displaced by up to +-0.2 spacings, as a settled SPH liquid is,
//! so its exact volume `N dx^3` is known.
//!
//! `cargo run --release --example bench_sphere -- OUT` writes
//! `OUT/particles/fluid.0001.ply` for `benches/surface/sphere.toml`.
use froth::formats::particles::{write_particle_ply, ParticleFrame};

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/bench_sphere".into()));
    let scene = froth::scene::load(std::path::Path::new("benches/surface/sphere.toml"), None, &[]).unwrap().scene;
    let dx = scene.solver.spacing;
    let r = 28.8 * dx;
    let n = (r / dx).ceil() as i32 + 1;
    let mut seed = 12345u64;
    let mut jitter = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5) * 0.4 * dx
    };
    let mut x = Vec::new();
    for k in -n..=n {
        for j in -n..=n {
            for i in -n..=n {
                let p = [i as f64 * dx, j as f64 * dx, k as f64 * dx];
                if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= r {
                    x.push([(p[0] + jitter()) as f32, (p[1] + jitter()) as f32, (p[2] + jitter()) as f32]);
                }
            }
        }
    }
    let len = x.len();
    let frame = ParticleFrame {
        version: env!("CARGO_PKG_VERSION").into(),
        frame: 1,
        time: 0.0,
        spacing: dx,
        scene_hash: scene.sim_hash(),
        x,
        v: vec![[0.0; 3]; len],
        density: vec![1000.0; len],
        pressure: vec![0.0; len],
        id: (0..len as u32).collect(),
        fluid: vec![0; len],
        extra: vec![("c_water".into(), vec![1.0; len])],
        extra_i8: vec![("polarity".into(), vec![1; len])],
        ..Default::default()
    };
    let path = out.join("particles").join("fluid.0001.ply");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    write_particle_ply(&path, &frame).unwrap();
    println!("{}: {len} particles, volume {:.6} m^3", path.display(), len as f64 * dx.powi(3));
}
