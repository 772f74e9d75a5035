//! One solver step (neighbour search, density, forces, integration) on a
//! water block settling in a tank, at about 10k and 100k particles; the
//! step's parts on their own at 10k; and pairs of benchmarks whose ratio
//! measures one feature (mixing, tension, bubbles, list hashes, pressure
//! solvers). `make bench` writes the ratios into docs/performance.md
//! (benches/ratios.py); compare ratios within one run, since the shared
//! machine's speed varies between runs.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use froth::solver::Solver;
use std::time::Duration;

fn tank(n_side: [u32; 3]) -> froth::scene::Scene {
    let dx = 0.01;
    let ext: Vec<f64> = n_side.iter().map(|&n| n as f64 * dx).collect();
    let text = format!(
        r#"
[scene]
name = "bench"
frames = 2
[solver]
spacing = {dx}
[[fluid]]
name = "water"
density = 1000.0
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [{}, {}, {}]
[[solid]]
name = "floor"
min = [-0.03, -0.03, -0.03]
max = [{}, 0.0, {}]
"#,
        ext[0],
        ext[1],
        ext[2],
        ext[0] + 0.03,
        ext[2] + 0.03
    );
    froth::scene::load_str("bench.toml", &text, None, &[]).expect("bench scene").scene
}

fn two_fluid_tank(n_side: [u32; 3], diffusion: f64) -> froth::scene::Scene {
    let mut scene = tank(n_side);
    let mut ink = scene.fluids[0].clone();
    let half = 0.5 * n_side[0] as f64 * 0.01;
    scene.fluids[0].boxes[0].max[0] = half;
    scene.fluids[0].diffusion = diffusion;
    ink.name = "ink".into();
    ink.diffusion = diffusion;
    ink.boxes[0].min[0] = half;
    scene.fluids.push(ink);
    scene
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    for (label, n) in [("10k", [20, 25, 20]), ("100k", [50, 40, 50])] {
        let scene = tank(n);
        let mut s = Solver::from_scene(&scene, false).unwrap();
        s.reorder();
        let particles = s.p.len();
        g.bench_with_input(BenchmarkId::new("full", format!("{label}:{particles}")), &(), |b, _| {
            b.iter(|| {
                let t = s.time + 1e-5;
                s.advance_to(t, 2, |_| {}).unwrap();
            })
        });
    }
    let scene = tank([20, 25, 20]);
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.reorder();
    g.bench_function("density_10k", |b| b.iter(|| s.compute_density()));
    g.bench_function("forces_10k", |b| b.iter(|| s.compute_forces()));
    g.finish();

    // LLSPH mixing on and off on the same 100k block split between two
    // miscible fluids: the overhead of mixing as a ratio.
    let mut g = c.benchmark_group("mixing");
    g.sample_size(10);
    for (label, d) in [("off", 0.0), ("on", 1.5)] {
        let s = Solver::from_scene(&two_fluid_tank([50, 40, 50], d), false).unwrap();
        assert_eq!(s.mix.is_some(), d > 0.0);
        step_bench(&mut g, &format!("step_100k_{label}"), s);
    }
    g.finish();

    // Surface tension (pairwise, water's 0.0728 N/m) on and off on the 100k
    // block: the overhead of tension as a ratio.
    let mut g = c.benchmark_group("tension");
    g.sample_size(10);
    for (label, sigma) in [("off", 0.0), ("on", 0.0728)] {
        let mut scene = tank([50, 40, 50]);
        scene.fluids[0].surface_tension = sigma;
        let s = Solver::from_scene(&scene, false).unwrap();
        assert_eq!(s.tension.is_some(), sigma > 0.0);
        step_bench(&mut g, &format!("step_100k_{label}"), s);
    }
    g.finish();

    // Bubbles: 200k wet bubbles of 0.45 mm growing in the 100k block of
    // carbonated water (no nucleation, so the count stays), the bubble
    // system's step against the liquid's own.
    let mut g = c.benchmark_group("bubbles");
    g.sample_size(10);
    let mut scene = tank([50, 40, 50]);
    scene.fluids[0].gas_fraction = 0.15;
    scene.bubbles =
        Some(toml::from_str::<froth::scene::BubbleSettings>("nucleation_density = 0.0").expect("bubble settings"));
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.reorder();
    s.advance_to(1e-5, 2, |_| {}).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    for k in 0..200_000u32 {
        let u = |p: u64| froth::geometry::uniform(7, k, 0, p);
        let x = nalgebra::Vector3::new(0.02 + 0.46 * u(1), 0.02 + 0.36 * u(2), 0.02 + 0.46 * u(3));
        sys.bubbles.push(x, nalgebra::Vector3::zeros(), froth::bubbles::motion::volume(0.45e-3));
    }
    step_bench(&mut g, "liquid_step_100k", Solver::from_scene(&scene, false).unwrap());
    g.bench_function("bubble_step_200k", |b| b.iter(|| sys.step(&mut s, 1e-5)));
    g.finish();

    // Neighbour lists: every list of the 100k block built afresh (the hash
    // and the lists, sorted as DFSPH keeps them), the work a step of a pour
    // repeats for every particle that moved.
    let mut g = c.benchmark_group("lists");
    g.sample_size(10);
    let mut s = Solver::from_scene(&tank([50, 40, 50]), false).unwrap();
    s.reorder();
    let reach = s.kernel.s * (1.0 + froth::solver::SKIN);
    let scattered = froth::sph::hash::SpatialHash::new(reach);
    for (name, mut grid) in [
        ("build_100k", scattered.clone()),
        ("build_100k_rows", scattered.clone().rows()),
        ("build_100k_fine", scattered.fine()),
    ] {
        let mut lists = froth::sph::hash::NeighborLists::new(true);
        g.bench_function(name, |b| {
            b.iter(|| {
                grid.build(&s.p.x);
                lists.build(&grid, &s.p.x);
            })
        });
    }
    g.finish();

    // Pressure solvers: the 10 mm dam break (1000 particles) advanced by
    // 0.05 s from t = 0.1 s (T = 1.4, the surge running along the floor),
    // WCSPH's many explicit steps against DFSPH's few implicit ones. The
    // front error of each is in `froth validate dambreak dambreak-dfsph`.
    let mut g = c.benchmark_group("pressure");
    g.sample_size(10);
    // Each iteration is a run of 0.05-0.1 s of simulated time after a fresh
    // start: one iteration a sample.
    g.sampling_mode(SamplingMode::Flat);
    for (name, sets) in
        [("wcsph_dambreak_50ms", vec![]), ("dfsph_dambreak_50ms", vec!["solver.method=dfsph".to_string()])]
    {
        let mut sets = sets;
        sets.push("solver.spacing=0.01".into());
        let loaded = froth::validate::dambreak::load(&sets).unwrap();
        advance_bench(&mut g, name, &loaded.scene, 0.1, 0.15);
    }
    // The density solve's warm start on a still column 20 particles deep
    // (2,000 particles), advanced by 0.1 s after settling for 0.5 s; its
    // accuracy is in `tests/dfsph.rs`.
    // And the Chebyshev-accelerated density solve from a cold start, and
    // from the warm start (two plain rounds first, as `beer_ale` runs it).
    for (name, warm, cheb) in [
        ("dfsph_column_100ms_cold", "false", "false"),
        ("dfsph_column_100ms_warm", "true", "false"),
        ("dfsph_column_100ms_chebyshev", "false", "true"),
        ("dfsph_column_100ms_warm_chebyshev", "true", "true"),
    ] {
        let sets = vec![
            "solver.method=dfsph".to_string(),
            format!("solver.dfsph.warm_start={warm}"),
            format!("solver.dfsph.chebyshev={cheb}"),
        ];
        let text = froth::validate::hydrostatic::scene_text(0.01, 0.2, 0.1);
        let loaded = froth::scene::load_str("column.toml", &text, None, &sets).unwrap();
        advance_bench(&mut g, name, &loaded.scene, 0.5, 0.6);
    }
    g.finish();
}

/// Advancing `scene` from `from` to `to` (in frames 2 and 3), as benchmark
/// `name`; each sample starts from a fresh run to `from`, reordered.
fn advance_bench(
    g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    name: &str,
    scene: &froth::scene::Scene,
    from: f64,
    to: f64,
) {
    let start = || {
        let mut s = Solver::from_scene(scene, false).unwrap();
        s.advance_to(from, 2, |_| {}).unwrap();
        s.reorder();
        s
    };
    g.bench_function(name, |b| {
        b.iter_batched(start, |mut s| s.advance_to(to, 3, |_| {}).unwrap(), criterion::BatchSize::LargeInput)
    });
}

/// One solver step of `s` (reordered first), as benchmark `name`.
fn step_bench(g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>, name: &str, mut s: Solver) {
    s.reorder();
    g.bench_function(name, |b| {
        b.iter(|| {
            let t = s.time + 1e-5;
            s.advance_to(t, 2, |_| {}).unwrap();
        })
    });
}

// Ten samples after one second of warm-up, three seconds of measurement:
// `make bench` runs every benchmark in a few minutes on 2 cores.
criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
