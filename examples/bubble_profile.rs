//! Where the bubble step's time goes, on the benchmark's case (the 100k
//! block of carbonated water with 200k wet bubbles of 0.45 mm):
//! `cargo run --release --example bubble_profile -- [bubbles] [steps]`.
use std::time::Instant;

fn main() {
    let count: u32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200_000);
    let steps: u32 = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(5);
    let text = r#"
[scene]
name = "profile"
frames = 2
[solver]
spacing = 0.01
[[fluid]]
name = "water"
density = 1000.0
gas_fraction = 0.15
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.5, 0.4, 0.5]
[[solid]]
name = "floor"
min = [-0.03, -0.03, -0.03]
max = [0.53, 0.0, 0.53]
[bubbles]
nucleation_density = 0.0
"#;
    let scene = froth::scene::load_str("profile.toml", text, None, &[]).expect("scene").scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).expect("solver");
    s.reorder();
    s.advance_to(1e-5, 2, |_| {}).expect("step");
    let mut sys = froth::bubbles::system::System::new(&scene, &s).expect("bubbles");
    for k in 0..count {
        let u = |p: u64| froth::geometry::uniform(7, k, 0, p);
        let x = nalgebra::Vector3::new(0.02 + 0.46 * u(1), 0.02 + 0.36 * u(2), 0.02 + 0.46 * u(3));
        sys.bubbles.push(x, nalgebra::Vector3::zeros(), froth::bubbles::motion::volume(0.45e-3));
    }
    let t = Instant::now();
    for _ in 0..steps {
        let next = s.time + 1e-5;
        s.advance_to(next, 2, |_| {}).expect("step");
    }
    let liquid = t.elapsed() / steps;
    let t = Instant::now();
    for _ in 0..steps {
        sys.step(&mut s, 1e-5);
    }
    let bubbles = t.elapsed() / steps;
    let per = |d: std::time::Duration| d / steps;
    let b = sys.timing;
    println!(
        "{} particles, {} bubbles: liquid {:?}/step, bubbles {:?}/step",
        s.p.len(),
        sys.bubbles.len(),
        liquid,
        bubbles
    );
    println!(
        "lattice {:?}, nucleation {:?}, growth {:?}, motion {:?}",
        per(b.grid),
        per(b.nucleation),
        per(b.growth),
        per(b.motion)
    );
}
