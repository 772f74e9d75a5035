fn main() { let dx: f64 = std::env::args().nth(1).unwrap().parse().unwrap(); println!("{:?}", froth::validate::momentum::run(dx, 0.1).unwrap()); }
