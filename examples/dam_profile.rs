//! Where the dam break's time goes: `cargo run --release --example dam_profile -- 0.01`.
fn main() {
    let dx: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(0.01);
    let r = froth::validate::dambreak::run(dx, &[]).unwrap();
    println!(
        "dx {dx}: {} particles, {} steps, {} list rebuilds, {:.2} s, RMS {:.2}%",
        r.particles,
        r.steps,
        r.rebuilds,
        r.wall_seconds,
        r.rms * 100.0
    );
    println!("{:?}", r.timing);
}
