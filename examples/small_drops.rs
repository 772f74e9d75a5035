//! Volume of small lattice droplets and a box with and without smoothing:
//! `cargo run --release --example small_drops`.
use froth::surface::{self, mesh, Input, Params};

fn main() {
    let dx: f64 = 0.01;
    let run = |pts: Vec<[f64; 3]>, p: &Params| {
        let n = pts.len();
        let inp = Input {
            x: pts,
            v: vec![[0.0; 3]; n],
            spacing: dx,
            materials: vec!["polar".into()],
            share: vec![1.0; n],
            fluids: vec!["w".into()],
            fractions: vec![1.0; n],
        };
        let s = surface::reconstruct(&inp, p);
        let m = &s.meshes[0].1;
        mesh::volume(&m.pos, &m.tris) / (n as f64 * dx.powi(3)) - 1.0
    };
    for (label, sm, rho) in [("raw", 0, 3.0), ("mls 2x3dx", 2, 3.0), ("mls 3x3dx", 3, 3.0)] {
        let p = Params { cube: dx, radius: 2.0 * dx, threshold: 0.5, smoothing: sm, smoothing_radius: rho * dx };
        let mut line = format!("{label:10}");
        for r in [2.0, 3.0, 4.0, 6.0, 10.0] {
            let n = r as i32 + 1;
            let mut pts = Vec::new();
            for k in -n..=n {
                for j in -n..=n {
                    for i in -n..=n {
                        let q = [i as f64 * dx, j as f64 * dx, k as f64 * dx];
                        if (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt() <= r * dx {
                            pts.push(q);
                        }
                    }
                }
            }
            line += &format!(" R={r}: {:+.1}%", 100.0 * run(pts, &p));
        }
        let mut pts = Vec::new();
        for k in 0..12 {
            for j in 0..6 {
                for i in 0..20 {
                    pts.push([(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, (k as f64 + 0.5) * dx]);
                }
            }
        }
        line += &format!(" box 20x6x12: {:+.1}%", 100.0 * run(pts, &p));
        println!("{line}");
    }
}
