//! The hydrostatic validation case at one spacing:
//! `cargo run --release --example hydro_case -- 0.01 [settle seconds]`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dx: f64 = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(0.01);
    let settle: f64 = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(2.0);
    let r = froth::validate::hydrostatic::run(dx, 0.2, 0.1, settle, &a[a.len().min(3)..]).unwrap();
    println!("{r:?}");
}
