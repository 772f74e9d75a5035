//! Two-slab flux continuity: `cargo run --release --example slabs_case -- RATIO CELLS [arithmetic]`.
use froth::validate::slabs::{run, Mean};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let ratio: f64 = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(10.0);
    let cells: usize = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(200);
    let mean = if a.get(3).map(String::as_str) == Some("arithmetic") { Mean::Arithmetic } else { Mean::Harmonic };
    println!("{:?}", run(ratio, cells, mean));
}
