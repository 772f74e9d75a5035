fn main() {
    let a: Vec<String> = std::env::args().collect();
    let dx: f64 = a[1].parse().unwrap();
    let h: f64 = a[2].parse().unwrap();
    let settle: f64 = a[3].parse().unwrap();
    let text = froth::validate::hydrostatic::scene_text(dx, h, 0.1);
    let sc = froth::scene::load_str("h", &text, None, &a[4..]).unwrap().scene;
    let mut s = froth::sph::Solver::new(&sc, false).unwrap();
    let n = 20;
    for k in 1..=n {
        s.advance_to(settle * k as f64 / n as f64, 2, |_| {}).unwrap();
        println!("t={:.3} KE={:.3e} vmax={:.3}", s.time, s.kinetic_energy(), s.p.v.iter().map(|v| v.norm()).fold(0.0, f64::max));
    }
    s.compute_density();
    let nl = (h / dx).round() as usize + 1;
    let mut sum = vec![(0.0, 0.0, 0.0, 0usize); nl];
    for i in 0..s.p.len() {
        let l = ((s.p.x[i].y / dx).floor() as usize).min(nl - 1);
        sum[l].0 += s.pressure[i]; sum[l].1 += s.rho[i]; sum[l].2 += s.p.x[i].y; sum[l].3 += 1;
    }
    let ytop = s.p.x.iter().map(|x| x.y).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dx;
    let mut errs: Vec<(f64, usize)> = (0..s.p.len()).map(|i| ((s.pressure[i] - 1000.0 * 9.81 * (ytop - s.p.x[i].y)) / (1000.0 * 9.81 * h), i)).collect();
    errs.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    println!("ytop {ytop}");
    for (e, i) in errs.iter().take(8) { println!("err {e:+.3} at {:?} v {:.3} rho {:.2}", s.p.x[*i], s.p.v[*i].norm(), s.rho[*i]); }
    println!("p95 {:.4} p50 {:.4}", errs[errs.len() / 20].0, errs[errs.len() / 2].0);
    for (l, (p, r, y, c)) in sum.iter().enumerate() { if *c > 0 { let c = *c as f64; println!("layer {l} n={} y={:.4} p={:.1} ref={:.1} rho={:.2}", c, y / c, p / c, 1000.0 * 9.81 * (h - y / c), r / c); } }
}
#[allow(dead_code)]
fn unused() {}
