//! The periodic sine-decay diffusion case at one spacing:
//! `cargo run --release --example diffusion_case -- 0.005 cubic`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dx: f64 = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(0.01);
    let kernel = a.get(2).map(String::as_str).unwrap_or("cubic");
    println!("{:?}", froth::validate::diffusion::run(dx, kernel).unwrap());
}
