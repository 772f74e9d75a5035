fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dx: f64 = args[1].parse().unwrap();
    let extra: Vec<String> = args[2..].to_vec();
    let r = froth::validate::dambreak::run(dx, &extra).unwrap();
    for (t, z, ze) in &r.points {
        println!("T={t:.3} Z={z:.3} exp={ze:.3} err={:+.1}%", (z - ze) / ze * 100.0);
    }
    println!("dx={} n={} steps={} wall={:.1}s RMS={:.2}%", r.spacing, r.particles, r.steps, r.wall_seconds, r.rms * 100.0);
}
