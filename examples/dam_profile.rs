//! Where the dam break's time goes:
//! `cargo run --release --example dam_profile -- 0.01 [key=value overrides]`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dx: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.01);
    let r = froth::validate::dambreak::run(dx, &args[args.len().min(2)..]).unwrap();
    println!(
        "dx {dx}: {} particles, {} steps, {} list rebuilds, {:.2} s, RMS {:.2}%",
        r.particles,
        r.steps,
        r.rebuilds,
        r.wall_seconds,
        r.rms * 100.0
    );
    println!("{:?}", r.timing);
    for (t, z, ze) in &r.points {
        println!("T {t:.3} Z {z:.3} exp {ze:.3}");
    }
}
