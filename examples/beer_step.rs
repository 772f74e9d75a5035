//! One step of `pipeline/beer_ale` near the end of its pour, liquid and
//! bubbles timed apart: the glass filled to 12 cm (about 180,000 particles
//! at the full 1.4 mm) and as many bubbles as the paper's end state (200,000
//! at full resolution) spread through its top 4 cm, a third of them in a
//! head above the liquid.
//! `cargo run --release --example beer_step -- [full|preview][-pour] [steps] [key=value overrides]`
//! (`-pour`: the stream runs, and the timed steps start once it has
//! reached the liquid, as in the late pour).
use nalgebra::Vector3;
use std::time::Instant;

fn main() {
    let arg = std::env::args().nth(1).unwrap_or_else(|| "preview".into());
    let pour = arg.ends_with("-pour");
    let res = arg.trim_end_matches("-pour").to_string();
    let steps: u32 = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(5);
    let variant = (res == "preview").then_some("preview");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline/beer_ale/scene.toml");
    let mut sets: Vec<String> = if pour {
        Vec::new()
    } else {
        ["fluid.ale.emitter.0.start=100.0", "fluid.ale.emitter.0.stop=101.0"].iter().map(|s| s.to_string()).collect()
    };
    sets.extend(std::env::args().skip(3));
    let mut scene = froth::scene::load(&path, variant, &sets).expect("beer_ale").scene;
    scene.fluids[0].boxes.push(toml::from_str("min = [-0.046, 0.0, -0.046]\nmax = [0.046, 0.12, 0.046]").expect("box"));
    let mut s = froth::solver::Solver::from_scene(&scene, false).expect("solver");
    // Keep the liquid inside the glass: 3 cm at the floor to 4.3 cm at 15 cm.
    let inner = |y: f64| 0.03 + 0.013 * y / 0.15;
    let keep: Vec<bool> = s.p.x.iter().map(|x| (x.x * x.x + x.z * x.z).sqrt() < inner(x.y) - 0.5 * s.spacing).collect();
    s.p.retain(&keep);
    s.reorder();
    s.advance_to(1e-5, 2, |_| {}).expect("first step");
    if pour {
        // The stream from 17 cm reaches the liquid at 12 cm in about 45 ms.
        s.advance_to(0.06, 2, |_| {}).expect("the stream falls");
    }
    let mut sys = froth::bubbles::system::System::new(&scene, &s).expect("bubbles");
    let count = if res == "preview" { 6_000 } else { 200_000 };
    for k in 0..count {
        let u = |p: u64| froth::geometry::uniform(11, k, 0, p);
        let y = 0.08 + 0.06 * u(2);
        let (rho, phi) = (inner(y.min(0.12)) * 0.95 * u(1).sqrt(), 2.0 * std::f64::consts::PI * u(3));
        let x = Vector3::new(rho * phi.cos(), y, rho * phi.sin());
        sys.bubbles.push(x, Vector3::zeros(), froth::bubbles::motion::volume(0.45e-3));
    }
    // WCSPH: `steps` steps of its own dt; DFSPH: its own steps through as
    // much simulated time as 20 WCSPH steps at the pour's 2.5 m/s would take
    // (they are the ones that cost, so the time per step is averaged).
    s.timing = Default::default();
    let t = Instant::now();
    let step0 = s.step;
    if s.scheme.counts().is_some() {
        let end = s.time + 20.0 * 0.4 * s.kernel.h / 27.5;
        s.advance_to(end, 2, |_| {}).expect("steps");
    } else {
        for _ in 0..steps {
            let next = s.time + s.last_dt.max(1e-6);
            s.advance_to(next, 2, |_| {}).expect("step");
        }
    }
    let steps = (s.step - step0) as u32;
    let liquid = t.elapsed() / steps;
    let lt = s.timing.clone();
    println!(
        "liquid per step: lists {:?}, density {:?}, walls {:?}, forces {:?}, tension {:?}, pressure solve {:?}",
        lt.lists / steps,
        lt.density / steps,
        lt.boundary_pressure / steps,
        lt.forces / steps,
        lt.tension / steps,
        lt.pressure_solve / steps
    );
    let iterations = s.scheme.counts().map(|c| (c.density, c.divergence));
    // Two bubble steps untimed: the first sorts the bubbles placed at
    // random and builds their contact lists, which a running pour does
    // only now and then.
    for _ in 0..2 {
        let dt = s.last_dt;
        sys.step(&mut s, dt);
    }
    sys.timing = Default::default();
    let t = Instant::now();
    for _ in 0..steps {
        let dt = s.last_dt;
        sys.step(&mut s, dt);
    }
    let bubbles = t.elapsed() / steps;
    let b = sys.timing;
    println!("dt {:.2e} s, DFSPH iterations (density, divergence) so far {iterations:?}", s.last_dt);
    let (rows, cg) = sys.implicit_contacts();
    println!("implicit bubble contacts so far: {rows} rows, {cg} iterations");
    println!(
        "{res}: {} particles, {} boundary, {} bubbles ({} dry): liquid {:?}/step, bubbles {:?}/step (lattice {:?}, nucleation {:?}, growth {:?}, motion {:?})",
        s.p.len(),
        s.boundary.len(),
        sys.bubbles.len(),
        sys.bubbles.dry.iter().filter(|d| **d).count(),
        liquid,
        bubbles,
        b.grid / steps,
        b.nucleation / steps,
        b.growth / steps,
        b.motion / steps
    );
}
