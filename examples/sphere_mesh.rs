//! Lattice-sphere accuracy of `froth::surface` over cube size, threshold and
//! smoothing: `cargo run --release --example sphere_mesh`.
use froth::surface::{self, mesh, Input, Params};
use std::time::Instant;

fn main() {
    let dx: f64 = 0.01;
    let r = 20.0 * dx;
    let n = (r / dx).ceil() as i32 + 1;
    let mut x = Vec::new();
    for k in -n..=n {
        for j in -n..=n {
            for i in -n..=n {
                let p = [i as f64 * dx, j as f64 * dx, k as f64 * dx];
                if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= r {
                    x.push(p);
                }
            }
        }
    }
    let np = x.len();
    let v0 = np as f64 * dx.powi(3);
    let r0 = (3.0 * v0 / (4.0 * std::f64::consts::PI)).cbrt();
    let a0 = 4.0 * std::f64::consts::PI * r0 * r0;
    println!("{np} particles");
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let radius = args.first().copied().unwrap_or(2.0);
    for cube in [0.5, 0.75, 1.0] {
        for th in [0.5] {
            for (sm, rho) in [(0, 3.0), (1, 3.0), (2, 2.0), (2, 2.5), (2, 3.0), (3, 2.0)] {
                let input = Input {
                    x: x.clone(),
                    v: vec![[0.0; 3]; np],
                    spacing: dx,
                    materials: vec!["polar".into()],
                    share: vec![1.0; np],
                    fluids: vec!["water".into()],
                    fractions: vec![1.0; np],
                };
                let t = Instant::now();
                let s = surface::reconstruct(
                    &input,
                    &Params {
                        cube: cube * dx,
                        radius: radius * dx,
                        threshold: th,
                        smoothing: sm,
                        smoothing_radius: rho * dx,
                    },
                );
                let el = t.elapsed().as_secs_f64();
                let m = &s.meshes[0].1;
                let rep = mesh::check(&m.pos, &m.tris, 1e-6 * (cube * dx).powi(2));
                println!(
                    "cube {cube:.2} th {th:.2} smooth {sm:2} rho {rho}: vol {:+.3}% area {:+.3}% tris {} {:.3}s closed {}",
                    100.0 * (mesh::volume(&m.pos, &m.tris) / v0 - 1.0),
                    100.0 * (mesh::area(&m.pos, &m.tris) / a0 - 1.0),
                    m.tris.len(),
                    el,
                    if rep.is_closed_manifold() { "yes".to_string() } else { rep.to_string() }
                );
            }
        }
    }
}
