fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dx: f64 = a[1].parse().unwrap();
    let h: f64 = a[2].parse().unwrap();
    let settle: f64 = a[3].parse().unwrap();
    if a.len() > 4 && a[4] == "debug" {
        let text = froth::validate::hydrostatic::scene_text(dx, h, 0.1);
        let sc = froth::scene::load_str("h", &text, None, &[]).unwrap().scene;
        let mut s = froth::sph::Solver::new(&sc, false).unwrap();
        s.compute_density();
        println!("boundary {}", s.boundary.len());
        let mut worst: Vec<(f64, usize)> = (0..s.p.len()).map(|i| (s.rho[i], i)).collect();
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (r, i) in worst.iter().take(5).chain(worst.iter().rev().take(3)) { println!("rho {r:.2} at {:?}", s.p.x[*i]); }
        s.advance_to(settle, 2, |_| {}).unwrap();
        s.compute_density();
        let mut worst: Vec<(f64, usize)> = (0..s.p.len()).map(|i| (s.pressure[i], i)).collect();
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (r, i) in worst.iter().take(5) { println!("p {r:.2} at {:?} v {:?}", s.p.x[*i], s.p.v[*i]); }
        return;
    }
    let w: f64 = std::env::var("W").map(|v| v.parse().unwrap()).unwrap_or(0.1); let r = froth::validate::hydrostatic::run(dx, h, w, settle, &a[4..]).unwrap();
    println!("{r:?}");
}
