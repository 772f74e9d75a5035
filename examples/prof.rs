use std::time::Instant;
fn main() {
    let text = r#"
[scene]
name = "bench"
frames = 2
[solver]
spacing = 0.01
[[fluid]]
name = "water"
density = 1000.0
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.25, 0.2]
[[solid]]
name = "floor"
min = [-0.03, -0.03, -0.03]
max = [0.23, 0.0, 0.23]
"#;
    let scene = froth::scene::load_str("b.toml", text, None, &[]).unwrap().scene;
    let mut s = froth::sph::Solver::new(&scene, false).unwrap();
    s.reorder();
    s.compute_density();
    println!("pairs {} n {}", s.pair_count(), s.p.len());
    let t = Instant::now();
    for _ in 0..100 { s.compute_forces(); }
    println!("forces {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
    let t = Instant::now();
    for _ in 0..100 { s.compute_density(); }
    println!("density {:.3} ms", t.elapsed().as_secs_f64() * 10.0);
}
