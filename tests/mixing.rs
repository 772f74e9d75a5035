//! LLSPH mixing against exact solutions, conservation, bounds, polarity.
mod common;

use froth::scene::load_str;
use froth::solver::Solver;
use froth::validate::{diffusion, CONSERVATION, DIFFUSION_DEFF, DIFFUSION_L2, SLAB_FLUX};

#[test]
fn periodic_sine_decays_at_the_exact_rate() {
    for dx in [0.01, 0.005] {
        let r = diffusion::run(dx, "cubic").unwrap();
        eprintln!("dx {dx}: L2 {:.4}, D_eff / D {:.4}", r.l2_error, r.d_eff_ratio);
        // The requirement: the field within 2% (L2) of the exact decay, the
        // rate within 2%, sum m C to round-off, C within [0, 1].
        assert!(r.l2_error < DIFFUSION_L2, "dx {dx}: L2 error {:.3}", r.l2_error);
        assert!((r.d_eff_ratio - 1.0).abs() < DIFFUSION_DEFF, "dx {dx}: D_eff / D = {:.4}", r.d_eff_ratio);
        assert!(r.conservation < CONSERVATION, "dx {dx}: sum m C drifted {:.2e}", r.conservation);
        assert!(r.c_min >= 0.0 && r.c_max <= 1.0, "dx {dx}: C in [{}, {}]", r.c_min, r.c_max);
    }
}

#[test]
fn the_paper_kernels_diffuse_about_five_percent_slow() {
    // The operator's known effective diffusivity with the spiky gradient:
    // D_eff / D about 0.95 at h/dx = 2 (measured on a periodic box, as
    // here); within 0.02, the bound of the exact-rate test above.
    let r = diffusion::run(0.005, "paper").unwrap();
    eprintln!("paper kernels: D_eff / D = {:.4}", r.d_eff_ratio);
    assert!((r.d_eff_ratio - 0.95).abs() < DIFFUSION_DEFF, "D_eff / D = {:.4}", r.d_eff_ratio);
}

const TWO: &str = r#"
[scene]
name = "mix"
fps = 25
frames = 3
[solver]
spacing = 0.01
[[fluid]]
name = "ink"
density = 1000.0
diffusion = 1.5
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.05, 0.1, 0.1]
[[fluid]]
name = "water"
density = 1000.0
diffusion = 1.5
[[fluid.box]]
min = [0.05, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[[fluid]]
name = "oil"
density = 850.0
polarity = -1
diffusion = 1.5
[[fluid.box]]
min = [0.0, 0.1, 0.0]
max = [0.1, 0.15, 0.1]
[[solid]]
name = "floor"
min = [-0.1, -0.03, -0.1]
max = [0.2, 0.0, 0.2]
"#;

#[test]
fn miscible_fluids_mix_and_immiscible_ones_never_do() {
    let scene = load_str("mix.toml", TWO, None, &[]).unwrap().scene;
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let nf = s.p.nf;
    assert_eq!(nf, 3);
    let m0 = diffusion::fraction_mass(&s);
    s.advance_to(0.1, 2, |_| {}).unwrap();
    let m1 = diffusion::fraction_mass(&s);
    // Each fluid's mass is conserved to round-off; fractions stay in
    // [0, 1] to round-off and sum to 1.
    for k in 0..3 {
        assert!((m1[k] - m0[k]).abs() <= CONSERVATION * m0[k], "fluid {k}: {} -> {}", m0[k], m1[k]);
    }
    let mut mixed = 0;
    for (i, c) in s.p.c.chunks(nf).enumerate() {
        assert!(c.iter().all(|&v| (-1e-15..=1.0 + 1e-15).contains(&v)), "{c:?}");
        assert!((c.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        if s.p.fluid[i] == 2 {
            assert_eq!(c[..2], [0.0, 0.0], "a polar fraction in an oil particle");
        } else {
            assert_eq!(c[2], 0.0, "an oil fraction in a polar particle");
            if c[0] > 0.01 && c[1] > 0.01 {
                mixed += 1;
            }
        }
    }
    // The interface's two layers hold 200 particles; over a tenth of them
    // mixed says diffusion crossed it.
    assert!(mixed > 20, "ink and water mixed across their interface ({mixed} particles)");
}

#[test]
fn mixing_costs_nothing_when_unused() {
    let scene = load_str(
        "mix.toml",
        TWO,
        None,
        &["fluid.ink.diffusion=0".into(), "fluid.water.diffusion=0".into(), "fluid.oil.diffusion=0".into()],
    )
    .unwrap()
    .scene;
    let s = Solver::from_scene(&scene, false).unwrap();
    assert!(s.mix.is_none() && s.p.c.is_empty() && s.p.nf == 0);
}

#[test]
fn a_fixed_step_past_the_diffusion_limit_is_substepped_or_refused() {
    let sets = ["solver.dt=0.02".to_string(), "fluid.ink.diffusion=50".into(), "fluid.water.diffusion=50".into()];
    let scene = load_str("mix.toml", TWO, None, &sets).unwrap().scene;
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let rep = s.advance_to(0.04, 2, |_| {}).unwrap();
    assert!(rep.substepped > 0);
    assert!(s.p.c.iter().all(|c| c.is_finite() && (-1e-15..=1.0 + 1e-15).contains(c)));
    let mut s = Solver::from_scene(&scene, true).unwrap();
    let e = s.advance_to(0.04, 2, |_| {}).unwrap_err().to_string();
    assert!(e.contains("frame 2") && e.contains("limit"), "{e}");
}

#[test]
fn a_gaussian_spreads_at_the_exact_rate() {
    let g = diffusion::run_gaussian(0.006).unwrap();
    eprintln!("Gaussian: D_eff / D {:.4}, L2 {:.4}", g.d_eff_ratio, g.l2_error);
    // The sine's bounds: rate and field within 2% of the exact spread.
    assert!((g.d_eff_ratio - 1.0).abs() < DIFFUSION_DEFF, "Gaussian D_eff / D = {:.4}", g.d_eff_ratio);
    assert!(g.l2_error < DIFFUSION_L2, "Gaussian field L2 error {:.4}", g.l2_error);
}

#[test]
fn miscible_fluids_must_share_their_equation_of_state() {
    let e = load_str("mix.toml", TWO, None, &["fluid.water.gamma=3".into()]).unwrap_err().to_string();
    assert!(e.contains("fluid.water.eos") && e.contains("ink"), "{e}");
}

const POUR: &str = r#"
[scene]
name = "pour"
fps = 25
frames = 5
[solver]
spacing = 0.01
[[fluid]]
name = "water"
density = 1000.0
diffusion = 1.5
[[fluid.cylinder]]
center = [0.0, 0.0, 0.0]
radius = 0.05
height = 0.05
[[fluid]]
name = "ink"
density = 1000.0
diffusion = 1.5
[[fluid.emitter]]
position = [0.0, 0.15, 0.0]
direction = [0.0, -1.0, 0.0]
radius = 0.012
speed = 1.0
start = 0.02
stop = 0.1
[[solid]]
name = "glass"
shape = "glass"
center = [0.0, 0.0, 0.0]
radius = 0.06
height = 0.2
"#;

#[test]
fn an_emitter_pours_into_a_glass_conserving_every_fraction() {
    let scene = load_str("pour.toml", POUR, None, &[]).unwrap().scene;
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let n0 = s.p.len();
    let disk = s.emitters[0].disk.len();
    assert!(disk >= 5, "{disk}");
    s.advance_to(0.16, 2, |_| {}).unwrap();
    // Layers every dx / speed = 0.01 s from 0.02 to 0.1: 9 layers.
    assert_eq!(s.p.len(), n0 + 9 * disk);
    let mut ids = s.p.id.clone();
    ids.sort();
    assert_eq!(ids, (0..s.p.len() as u32).collect::<Vec<_>>());
    // Each fraction's mass is its particles' to round-off.
    let m = diffusion::fraction_mass(&s);
    let mass = s.fluids[0].mass;
    assert!((m[0] - mass * n0 as f64).abs() <= CONSERVATION * m[0]);
    assert!((m[1] - mass * (9 * disk) as f64).abs() <= CONSERVATION * m[1]);
    // Nothing leaks into the glass deeper than half a spacing (its walls
    // are a support radius, 2 cm, thick).
    for x in &s.p.x {
        assert!(x.y > -0.005 && (x.x * x.x + x.z * x.z).sqrt() < 0.065, "{x:?}");
    }
}

#[test]
fn an_emitter_inside_a_solid_is_an_error() {
    let e = Solver::from_scene(&load_str("pour.toml", POUR, None, &["fluid.ink.emitter=[{position = [0.0, -0.005, 0.0], direction = [0.0, -1.0, 0.0], radius = 0.01, speed = 1.0}]".into()]).unwrap().scene, false).err().unwrap().to_string();
    assert!(e.contains("fluid.ink.emitter 1") && e.contains("inside a solid"), "{e}");
}

#[test]
fn a_resumed_pour_gives_the_same_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let l = load_str("pour.toml", POUR, None, &[]).unwrap();
    let o = |d: &std::path::Path, last| froth::stages::simulate::SimulateOptions {
        out: d.to_path_buf(),
        frames: Some((1, last)),
        force: false,
        restart_stale: false,
        strict: false,
        quiet: true,
    };
    froth::stages::simulate::simulate(&l, &o(a.path(), 5)).unwrap();
    froth::stages::simulate::simulate(&l, &o(b.path(), 1)).unwrap();
    froth::stages::simulate::simulate(&l, &o(b.path(), 3)).unwrap();
    froth::stages::simulate::simulate(&l, &o(b.path(), 5)).unwrap();
    for f in 1..=5 {
        let pa = froth::stages::cache::particles_path(a.path(), f);
        let pb = froth::stages::cache::particles_path(b.path(), f);
        assert_eq!(std::fs::read(&pa).unwrap(), std::fs::read(&pb).unwrap(), "frame {f}");
    }
    let last =
        froth::formats::particles::read_particle_ply(&froth::stages::cache::particles_path(a.path(), 5)).unwrap();
    assert!(last.extra.iter().any(|(n, c)| n == "c_ink" && c.iter().any(|&v| v > 0.5)));
    assert!(last.extra_i8.iter().any(|(n, _)| n == "polarity"));
}

/// Water under a layer of oil (850 kg/m^3, the other polarity) in a tank,
/// settling from rest: no mixing across the interface, and the spurious
/// currents the interface drives stay small.
fn layers() -> String {
    format!(
        "{}{}",
        r#"
[scene]
name = "layers"
fps = 25
frames = 2
[solver]
spacing = 0.01
[[fluid]]
name = "water"
density = 1000.0
diffusion = 1.5
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[[fluid]]
name = "oil"
density = 850.0
polarity = -1
diffusion = 1.5
[[fluid.box]]
min = [0.0, 0.1, 0.0]
max = [0.1, 0.14, 0.1]
"#,
        common::tank_walls(0.1, 0.1, 0.3, "")
    )
}

#[test]
fn a_resting_oil_layer_stays_apart_with_small_spurious_currents() {
    let scene = load_str("layers.toml", &layers(), None, &[]).unwrap().scene;
    let mut s = Solver::from_scene(&scene, false).unwrap();
    let (mut late, mut peak) = (0.0f64, 0.0f64);
    for k in 1..=20 {
        s.advance_to(0.05 * k as f64, k + 1, |_| {}).unwrap();
        let vmax = common::tools::finite_max(s.p.v.iter().map(|v| v.norm()));
        peak = peak.max(vmax);
        if k > 15 {
            late = late.max(vmax);
        }
    }
    // Measured at 1 cm: the fastest particle peaks near 0.2 m/s at 0.3 s
    // and is back to 0.09-0.115 m/s by 0.8-1.0 s. No reference gives the
    // spurious currents of this interface; the bound is an eighth of the
    // flow's own speed scale sqrt(g H) = 1.2 m/s, and they must decay to
    // under three quarters of their peak.
    assert!(late < 0.15, "spurious currents {late} m/s after 0.75 s");
    assert!(late < 0.75 * peak, "the currents must decay: {late} of a peak {peak}");
    // Oil stays on top: none more than two spacings below the highest
    // water particle (the interface's own roughness at rest).
    let (fluid, x) = (&s.p.fluid, &s.p.x);
    let y_of = |f: u8| (0..x.len()).filter(move |&i| fluid[i] == f).map(move |i| x[i].y);
    let (top_water, low_oil) = (common::tools::finite_max(y_of(0)), common::tools::finite_min(y_of(1)));
    assert!(low_oil > top_water - 0.02, "oil sank: lowest oil {low_oil}, highest water {top_water}");
    for (i, c) in s.p.c.chunks(2).enumerate() {
        let own = s.p.fluid[i] as usize;
        assert_eq!(c[own], 1.0, "immiscible fractions never change");
    }
}

#[test]
fn a_density_ratio_of_1000_ends_cleanly() {
    let sets = ["fluid.oil.density=1.0".to_string(), "fluid.oil.speed_of_sound=50.0".into()];
    let scene = load_str("layers.toml", &layers(), None, &sets).unwrap().scene;
    let mut s = Solver::from_scene(&scene, false).unwrap();
    s.advance_to(0.1, 2, |_| {}).unwrap();
    assert!(s.p.x.iter().chain(s.p.v.iter()).all(|v| v.iter().all(|c| c.is_finite())));
    assert!(s.rho.iter().all(|r| r.is_finite() && *r > 0.0));
}

#[test]
fn flux_is_continuous_across_a_tenfold_and_hundredfold_jump_in_diffusivity() {
    use froth::validate::slabs::{run, Mean};
    for ratio in [10.0, 100.0] {
        let r = run(ratio, 400, Mean::Harmonic);
        eprintln!("{r:?}");
        // Against the exact solution of two bodies in contact: the matter
        // carried across and the interface value C* within the diffusion
        // cases' 2%; the profile within 1%, half of it, for the particles
        // are fixed and only the operator acts.
        assert!(r.flux_error.abs() < SLAB_FLUX, "ratio {ratio}: carried matter off by {:+.2}%", r.flux_error * 100.0);
        assert!(r.l2_error < 0.01, "ratio {ratio}: profile L2 {:.3}%", r.l2_error * 100.0);
        assert!(
            (r.c_star / r.c_star_expected - 1.0).abs() < SLAB_FLUX,
            "ratio {ratio}: C* {} vs {}",
            r.c_star,
            r.c_star_expected
        );
    }
    // The control: an arithmetic-mean coefficient overshoots the flux (by
    // 21%), and the same test catches it: beyond five times the bound.
    let r = run(100.0, 400, Mean::Arithmetic);
    assert!(r.flux_error > 5.0 * SLAB_FLUX, "{r:?}");
}
