//! The bubble step on a frame of a real run, the liquid held still: where
//! a dense head's time goes, which the synthetic benchmarks (bubbles spread
//! through the liquid) do not show.
//! `cargo run --release --example bubble_frame -- <scene.toml> <out> <frame> [steps] [key=value overrides]`
//! (`DT_SCALE=4` in the environment: bubble steps 4x the run's liquid step,
//! as `bubbles.max_step` gives them).
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (scene, out, frame) = (&args[1], &args[2], args[3].parse::<u32>().expect("frame"));
    let steps: u32 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(20);
    let sets: Vec<String> = args.iter().skip(5).cloned().collect();
    let loaded = froth::scene::load(Path::new(scene), None, &sets).expect("scene");
    let mut s = froth::solver::Solver::from_scene(&loaded.scene, false).expect("solver");
    let mut sys = froth::bubbles::system::System::new(&loaded.scene, &s).expect("bubbles");
    let path = froth::stages::cache::state_path(Path::new(out), frame);
    let st = froth::formats::state::read(&path).expect("state");
    froth::stages::simulate::restore(&mut s, Some(&mut sys), st, &path).expect("restore");
    // The run's own step; one tiny liquid step builds the lists and density.
    let dt = s.last_dt * std::env::var("DT_SCALE").ok().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    s.advance_to(s.time + 1e-7, frame, |_| {}).expect("a liquid step");
    let n = sys.bubbles.len();
    let dry = sys.bubbles.dry.iter().filter(|d| **d).count();
    sys.step(&mut s, dt);
    sys.timing = Default::default();
    let t = Instant::now();
    for _ in 0..steps {
        sys.step(&mut s, dt);
    }
    let per = t.elapsed().as_secs_f64() / steps as f64;
    // `DUMP=<file>`: the bubbles' ids, radii and positions after the steps
    // (little-endian u32, f64 and 3 f64 each), to compare two settings.
    if let Ok(dump) = std::env::var("DUMP") {
        let b = &sys.bubbles;
        let mut bytes = Vec::new();
        for i in 0..b.len() {
            bytes.extend_from_slice(&b.id[i].to_le_bytes());
            bytes.extend_from_slice(&froth::bubbles::radius(b.gas[i]).to_le_bytes());
            for a in 0..3 {
                bytes.extend_from_slice(&b.x[i][a].to_le_bytes());
            }
        }
        std::fs::write(dump, bytes).expect("dump");
    }
    let tm = sys.timing;
    let ms = |d: std::time::Duration| 1e3 * d.as_secs_f64() / steps as f64;
    let (rows, iterations) = sys.implicit_contacts();
    println!(
        "frame {frame}: {n} bubbles ({dry} dry), {} particles, dt {dt:.3e}: {:.1} ms a step ({:.2} us a bubble): grid {:.1}, nucleation {:.1}, growth {:.1}, motion {:.1} ms; implicit rows {} a step, {:.1} iterations",
        s.p.x.len(),
        per * 1e3,
        per * 1e6 / n.max(1) as f64,
        ms(tm.grid),
        ms(tm.nucleation),
        ms(tm.growth),
        ms(tm.motion),
        rows / (steps as u64 + 1),
        iterations as f64 / (steps as f64 + 1.0),
    );
}
