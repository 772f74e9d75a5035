//! The Laplace-pressure validation cases at one setting:
//! `cargo run --release --example laplace_case -- DX R SIGMA sphere|cube|inclusion SETTLE, or oscillation PERIODS [--set ...]`.
use froth::validate::laplace::{run, Start};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let num = |i: usize, d: f64| a.get(i).and_then(|v| v.parse().ok()).unwrap_or(d);
    let (dx, r, sigma) = (num(1, 0.001), num(2, 0.01), num(3, 0.0728));
    let kind = a.get(4).map(String::as_str).unwrap_or("sphere");
    let settle = num(5, 0.5);
    let start = if kind == "cube" { Start::Cube } else { Start::Sphere };
    let extra: Vec<String> = a.iter().skip(6).cloned().collect();
    if kind == "oscillation" {
        println!("{:?}", froth::validate::laplace::oscillation(dx, r, sigma, settle, &extra).unwrap());
        return;
    }
    let res = run(dx, r, sigma, start, kind == "inclusion", settle, &extra).unwrap();
    println!("{res:?}");
}
