//! Bubbles against known answers: terminal speeds (Stokes' law and the
//! quadratic drag law), contact restitution and equilibrium, the bursting
//! half-life, the gas balance.

mod common;

use common::tools;
use froth::bubbles::motion::{self, LiquidAt};
use froth::bubbles::Search;
use froth::bubbles::{radius, Bubbles, Liquid, Params};
use froth::validate::bubbles::{rise, Still, WATER};
use nalgebra::Vector3;

fn sphere_gas(r: f64) -> f64 {
    motion::volume(r)
}

#[test]
fn a_bubble_reaches_the_stokes_and_the_quadratic_terminal_speed() {
    let p = Params::default();
    let l = LiquidAt { velocity: Vector3::zeros(), density: WATER.density, viscosity: WATER.viscosity };
    // Stokes regime, the published figures: 25 um 1.356 mm/s, 50 um
    // 5.42 mm/s (2/9 (rho_l - rho_g) g r^2 / mu), at the liquid's step of
    // 1e-4 s, a thousand times the 25 um bubble's bare drag relaxation
    // time. The requirement: within 1% of the law that applies.
    for (r, table) in [(25e-6, 1.356e-3), (50e-6, 5.42e-3)] {
        let v = rise(r, 1e-4, 0.05, &p);
        let exact = motion::stokes_speed(r, 9.81, p.gas_density, &l);
        // The table leaves out the gas density and rounds to 4 and 3
        // digits: 0.1% apart, under 0.3%.
        assert!((exact / table - 1.0).abs() < 0.003, "table {table} vs formula {exact}");
        eprintln!("Stokes r = {r:e}: {v:.6e} m/s against {exact:.6e} ({:+.2e})", v / exact - 1.0);
        assert!((v / exact - 1.0).abs() < 0.01, "r = {r}: {v} against {exact}");
        assert!(motion::reynolds(r, v, &l) < 1.0);
    }
    // Quadratic law (Re > 1): sqrt(8 g r / (3 C_d)).
    for r in [0.2e-3, 0.5e-3, 2e-3] {
        let v = rise(r, 1e-4, 1.0, &p);
        let exact = (8.0 * 9.81 * r / (3.0 * motion::CD)).sqrt();
        eprintln!("quadratic r = {r:e}: {v:.6e} m/s against {exact:.6e} ({:+.2e})", v / exact - 1.0);
        assert!((v / exact - 1.0).abs() < 0.01, "r = {r}: {v} against {exact}");
        assert!(motion::reynolds(r, v, &l) > 1.0);
    }
}

#[test]
fn the_integrator_is_stable_at_any_step() {
    // A 25 um bubble at dt = 1e-2 s (10^5 relaxation times): no overshoot,
    // and Stokes' speed to the 1% asked of the terminal speeds.
    let p = Params::default();
    let v = rise(25e-6, 1e-2, 1.0, &p);
    assert!(v.is_finite() && (v / 1.356e-3 - 1.0).abs() < 0.01, "{v}");
}

/// Two bubbles of radius `r` approaching at `speed` each in a medium with no
/// drag or weight: the separation speed after the contact.
fn rebound(e: f64, r: f64, speed: f64) -> f64 {
    let p = Params { restitution: e, gravity: Vector3::zeros(), cohesion: 0.0, ..Params::default() };
    // Drag-free: no viscosity, no density (the added mass comes from the gas alone).
    let vacuum = Still { level: f64::INFINITY, ceiling: None, density: 0.0, viscosity: 0.0 };
    let mut b = Bubbles::default();
    b.push(Vector3::new(-1.5 * r, 0.0, 0.0), Vector3::new(speed, 0.0, 0.0), sphere_gas(r));
    b.push(Vector3::new(1.5 * r, 0.0, 0.0), Vector3::new(-speed, 0.0, 0.0), sphere_gas(r));
    let m = motion::effective_mass(r, p.gas_density, 0.0);
    let tc = froth::bubbles::contact::contact_time(p.stiffness, m / 2.0, e);
    let dt = tc / 400.0;
    let mut hash = Search::default();
    let mut s = 0;
    // Until they have met and parted again.
    while s < 1_000_000 && !(b.x[1].x - b.x[0].x > 2.0 * r + 1e-9 && b.v[1].x > b.v[0].x) {
        b.step(&vacuum, &p, dt, s, &mut hash);
        s += 1;
    }
    (b.v[1].x - b.v[0].x) / (2.0 * speed)
}

#[test]
fn a_collision_rebounds_with_the_collision_coefficient() {
    for e in [0.25, 0.5, 0.9] {
        let got = rebound(e, 0.5e-3, 0.01);
        eprintln!("restitution {e}: measured {got:.5}");
        // 1%: the terminal speeds' bound; the contact is resolved in 400
        // steps, whose discretisation is far below it.
        assert!((got / e - 1.0).abs() < 0.01, "restitution {e}: measured {got}");
    }
}

#[test]
fn a_bubble_under_a_ceiling_settles_at_the_spring_equilibrium() {
    // Buoyancy pushes it into the ceiling: the overlap is F_b / k.
    let r = 0.5e-3;
    let p = Params { stiffness: 0.05, ..Params::default() };
    let tank = Still { level: f64::INFINITY, ceiling: Some(0.0), density: 998.2, viscosity: 1.002e-3 };
    let mut b = Bubbles::default();
    b.push(Vector3::new(0.0, -2.0 * r, 0.0), Vector3::zeros(), sphere_gas(r));
    let mut hash = Search::default();
    for s in 0..20_000 {
        b.step(&tank, &p, 1e-4, s, &mut hash);
    }
    let overlap = r - (0.0 - b.x[0].y);
    let fb = motion::volume(r) * (998.2 - p.gas_density) * 9.81;
    eprintln!("ceiling overlap {overlap:.6e} m against F_b / k = {:.6e}", fb / p.stiffness);
    // 1% of the spring's equilibrium, the terminal speeds' bound; at rest
    // to a micron per second after 2 s.
    assert!((overlap / (fb / p.stiffness) - 1.0).abs() < 0.01, "overlap {overlap}, expected {}", fb / p.stiffness);
    assert!(b.v[0].norm() < 1e-6);
}

#[test]
fn dry_foam_bursts_with_its_half_life() {
    // 20,000 bubbles resting in the air (dry), no weight, no contacts.
    let half = 0.2;
    let p = Params { half_life: half, gravity: Vector3::zeros(), stiffness: 0.0, cohesion: 0.0, ..Params::default() };
    let air = Still { level: -1.0, ceiling: None, density: 998.2, viscosity: 1.002e-3 };
    let mut b = Bubbles::default();
    let n = 20_000;
    for i in 0..n {
        b.push(Vector3::new((i % 200) as f64 * 0.01, 0.0, (i / 200) as f64 * 0.01), Vector3::zeros(), 1e-12);
    }
    let g0 = b.gas_total();
    let mut hash = Search::default();
    let dt = 1e-3;
    let mut s = 0u64;
    for k in 1..=3 {
        while (s as f64) * dt < k as f64 * half - 1e-9 {
            b.step(&air, &p, dt, s, &mut hash);
            s += 1;
        }
        let expected = n as f64 * 0.5f64.powi(k);
        let sigma = (n as f64 * 0.5f64.powi(k) * (1.0 - 0.5f64.powi(k))).sqrt();
        let got = b.len() as f64;
        // A binomial draw: within 4 sigma, a false alarm once in 16,000 runs.
        eprintln!("after {k} half-lives: {got} of {n} (expected {expected}, sigma {sigma:.0})");
        assert!((got - expected).abs() < 4.0 * sigma, "after {k} half-lives: {got} bubbles, expected {expected}");
        // Gas only moves from bubbles to the burst count: round-off.
        assert!(((b.gas_total() + b.burst) / g0 - 1.0).abs() < 1e-12, "burst gas is counted");
    }
}

/// Whether each group of `size` bubbles (pushed one group after another)
/// is still whole: none of its bubbles merged.
fn whole_groups(b: &Bubbles, groups: usize, size: u32) -> usize {
    let mut left = vec![0u32; groups];
    for &id in &b.id {
        left[(id / size) as usize] += 1;
    }
    left.iter().filter(|&&n| n == size).count()
}

#[test]
fn every_touching_pair_merges_at_the_coalescence_rate() {
    // Far-apart groups at rest in still water, no weight and no contact
    // forces: pairs (two touching bubbles) and stars (one bubble touching
    // six that do not touch each other). Each film ruptures at `c` per
    // second on its own, so a pair stays whole with probability
    // `exp(-c t)` and a star with `exp(-6 c t)`.
    let dt = 1e-3;
    let steps = 20;
    let t = steps as f64 * dt;
    let c = 1.0 / (6.0 * t);
    let p = Params { coalescence: c, gravity: Vector3::zeros(), stiffness: 0.0, cohesion: 0.0, ..Params::default() };
    let r = 2e-4;
    let d = 1.95 * r;
    let arms =
        [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
    let n = 3000;
    let at = |k: usize| Vector3::new((k % 60) as f64 * 3e-3, (k / 60 % 60) as f64 * 3e-3, (k / 3600) as f64 * 3e-3);
    for (size, expected) in [(2u32, (-c * t).exp()), (7, (-6.0 * c * t).exp())] {
        let mut b = Bubbles::default();
        for k in 0..n {
            let o = at(k);
            b.push(o, Vector3::zeros(), sphere_gas(r));
            for a in &arms[..size as usize - 1] {
                b.push(o + Vector3::new(a[0], a[1], a[2]) * d, Vector3::zeros(), sphere_gas(r));
            }
        }
        let mut search = Search::default();
        for s in 0..steps {
            b.step(&WATER, &p, dt, s, &mut search);
        }
        let whole = whole_groups(&b, n, size) as f64 / n as f64;
        // A binomial draw over the groups: within 4 sigma.
        let sigma = (expected * (1.0 - expected) / n as f64).sqrt();
        eprintln!("groups of {size}: {whole:.4} whole after {t} s, expected {expected:.4} (sigma {sigma:.4})");
        assert!((whole - expected).abs() < 4.0 * sigma, "groups of {size}: {whole} whole, expected {expected}");
    }
}

/// A cloud of touching bubbles, rising in water under a ceiling.
fn cloud() -> Bubbles {
    let mut b = Bubbles::default();
    for k in 0..10 {
        for j in 0..10 {
            for i in 0..10 {
                let r = 0.3e-3 + 0.02e-3 * ((i + j + k) % 5) as f64;
                b.push(
                    Vector3::new(i as f64 * 0.55e-3, j as f64 * 0.55e-3, k as f64 * 0.55e-3),
                    Vector3::zeros(),
                    sphere_gas(r),
                );
            }
        }
    }
    b
}

#[test]
fn gas_is_conserved_through_coalescence_splitting_and_bursting() {
    let p = Params { coalescence: 50.0, splitting: 5.0, half_life: 0.05, ..Params::default() };
    // The top of the cloud sticks out of the liquid (dry: it can burst).
    let tank = Still { level: 4e-3, ceiling: Some(6e-3), density: 998.2, viscosity: 1.002e-3 };
    let mut b = cloud();
    let g0 = b.gas_total();
    let mut hash = Search::default();
    for s in 0..2000 {
        b.step(&tank, &p, 1e-4, s, &mut hash);
        assert!(b.x.iter().chain(&b.v).all(|v| v.iter().all(|c| c.is_finite())));
    }
    assert!(b.merges > 0 && b.splits > 0 && b.bursts > 0, "{} {} {}", b.merges, b.splits, b.bursts);
    let total = b.gas_total() + b.burst;
    // The gas balance holds to round-off, as required.
    assert!((total / g0 - 1.0).abs() < 1e-12, "gas {total} against {g0}");
    assert!(b.gas.iter().all(|&g| g > 0.0 && radius(g).is_finite()));
}

#[test]
fn bubbles_are_the_same_at_one_and_two_threads() {
    let p = Params { coalescence: 50.0, splitting: 5.0, half_life: 0.05, ..Params::default() };
    let tank = Still { level: 4e-3, ceiling: Some(6e-3), density: 998.2, viscosity: 1.002e-3 };
    let run = || {
        let mut b = cloud();
        let mut hash = Search::default();
        for s in 0..500 {
            b.step(&tank, &p, 1e-4, s, &mut hash);
        }
        b
    };
    assert!(common::with_threads(1, run) == common::with_threads(2, run));
}

#[test]
fn contact_lists_kept_or_rebuilt_every_step_give_the_same_bubbles() {
    // What a resumed run does (fresh lists) must not change a bit: the
    // lists only ever narrow the search, the pairs within the reach are
    // summed in index order either way.
    let p = Params { coalescence: 50.0, splitting: 5.0, half_life: 0.05, ..Params::default() };
    let tank = Still { level: 4e-3, ceiling: Some(6e-3), density: 998.2, viscosity: 1.002e-3 };
    let run = |fresh: bool| {
        let mut b = cloud();
        let mut search = Search::default();
        for s in 0..500 {
            if fresh {
                search.pairs.clear();
            }
            b.step(&tank, &p, 1e-4, s, &mut search);
        }
        (b, search.pairs.builds)
    };
    let (kept, builds) = run(false);
    let (fresh, fresh_builds) = run(true);
    // Kept lists must save work: rebuilt in under half of the steps that a
    // fresh start rebuilds in (every one).
    assert!(builds < fresh_builds / 2, "the kept lists were rebuilt {builds} times in 500 steps");
    assert!(kept.merges > 0 && kept.splits > 0 && kept.bursts > 0);
    assert!(kept == fresh, "kept and fresh lists differ");
}

/// Still water below a surface at y = 0 whose presence falls from 1 to 0
/// over 2 mm (as the SPH colour does), air above.
struct Pool;

impl Liquid for Pool {
    fn at(&self, p: &Vector3<f64>) -> (LiquidAt, f64) {
        let l = LiquidAt { velocity: Vector3::zeros(), density: 998.2, viscosity: 1.002e-3 };
        (l, (0.5 - p.y / 2e-3).clamp(0.0, 1.0))
    }
    fn solid(&self, _: &Vector3<f64>, _within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        None
    }
}

/// A raft of three layers of 12 x 12 bubbles of radius `r`, `pitch` apart
/// across and `layer` apart in height, centred on the Pool's surface,
/// stepped `steps` times at `dt` with `p`. Returns the bubbles, the fastest
/// speed any reached, and the terminal rise of a wet one (the bound: no
/// contact may throw a bubble faster than buoyancy lifts it).
fn raft(p: &Params, r: f64, pitch: f64, layer: f64, dt: f64, steps: u64) -> (Bubbles, f64, f64) {
    let mut b = Bubbles::default();
    for k in 0..3 {
        for j in 0..12 {
            for i in 0..12 {
                let x = Vector3::new(i as f64 * pitch, (k as f64 - 1.0) * layer, j as f64 * pitch);
                b.push(x, Vector3::zeros(), sphere_gas(r));
            }
        }
    }
    let water = LiquidAt { velocity: Vector3::zeros(), density: 998.2, viscosity: 1.002e-3 };
    let rise = motion::quadratic_speed(r, 9.81, p.gas_density, &water);
    let mut search = Search::default();
    let mut fastest = 0.0f64;
    for s in 0..steps {
        b.step(&Pool, p, dt, s, &mut search);
        fastest = fastest.max(tools::finite_max(b.v.iter().map(|v| v.norm())));
    }
    (b, fastest, rise)
}

#[test]
fn a_foam_layer_on_the_surface_does_not_kick() {
    // Three layers of 0.4 mm bubbles packed at the surface, half in the
    // air: the wet ones float up, the dry ones, whose weight is the liquid
    // of their films, rest on them held by cohesion, and the raft spreads.
    // Contacts in the air must not kick: a dry bubble's own gas weighs
    // almost nothing, a 0.01 N/m spring on it alone rings at 5 kHz, and a
    // bond reaching far past the bubble ties it to a hundred others. No
    // bubble may move faster than a wet one rises at its terminal speed.
    let (b, fastest, rise) = raft(&Params::default(), 0.4e-3, 0.8e-3, 0.75e-3, 1e-4, 3000);
    let (lo, hi) = (tools::finite_min(b.x.iter().map(|x| x.y)), tools::finite_max(b.x.iter().map(|x| x.y)));
    let dry = b.dry.iter().filter(|d| **d).count();
    eprintln!("foam raft: fastest {fastest:.3} m/s (terminal rise {rise:.3}), y in [{lo:.2e}, {hi:.2e}], {dry} dry");
    // A dry layer forms on the surface (measured: all 432 float up into
    // it; over 100, most of a layer of 144, says it formed).
    assert!(dry > 100, "a layer stays dry: {dry}");
    assert!(fastest < rise, "a bubble reached {fastest} m/s");
    // The raft starts over y in [-0.75, 0.75] mm: it stays within a few
    // bubble diameters of the surface.
    assert!(lo > -2e-3 && hi < 3e-3, "the raft spread over y in [{lo}, {hi}]");
}

#[test]
fn a_fine_foam_stays_calm_at_an_implicit_solvers_step() {
    // The stout's foam: 0.25 mm bubbles, cohesion 0.03 N/m, bonds breaking
    // at 3e-6 N, stepped at 1 ms (DFSPH's step in the pour). A dry bubble
    // of that size with its films weighs 6.5e-9 kg, so its springs ring at
    // sqrt(0.04 / 6.5e-9) = 2,500 rad/s: an explicit step of 1 ms (2.5
    // radians) is unstable unless the contacts are mass-scaled.
    let p = Params { cohesion: 0.03, breakage: 3e-6, ..Params::default() };
    let (b, fastest, rise) = raft(&p, 0.25e-3, 0.5e-3, 0.45e-3, 1e-3, 300);
    let dry = b.dry.iter().filter(|d| **d).count();
    eprintln!("fine foam at 1 ms: fastest {fastest:.3} m/s (terminal rise {rise:.3}), {dry} dry");
    // A dry layer forms (measured: all 432; over 50 says it formed).
    assert!(dry > 50, "a layer stays dry: {dry}");
    assert!(fastest < rise, "a bubble reached {fastest} m/s");
}

#[test]
fn a_dry_bubble_that_falls_out_of_the_scene_bursts() {
    // A foam bubble knocked out of a glass falls (its film's liquid weighs
    // it down) and, below the scene's floor, bursts with its gas counted.
    let air = Still { level: f64::NEG_INFINITY, ceiling: None, density: 998.2, viscosity: 1.002e-3 };
    let p = Params { floor: -0.01, ..Params::default() };
    let mut b = Bubbles::default();
    b.push(Vector3::zeros(), Vector3::zeros(), sphere_gas(0.5e-3));
    b.push(Vector3::new(0.0, -0.02, 0.0), Vector3::zeros(), sphere_gas(0.5e-3));
    let g0 = b.gas_total();
    let mut search = Search::default();
    b.step(&air, &p, 1e-4, 0, &mut search);
    assert_eq!((b.len(), b.bursts), (1, 1), "the one below the floor bursts at once");
    let mut steps = 1;
    while !b.is_empty() && steps < 10_000 {
        assert!(b.v[0].y < 0.0, "it falls");
        b.step(&air, &p, 1e-4, steps, &mut search);
        steps += 1;
    }
    assert!(b.is_empty(), "still falling after {steps} steps");
    // All the gas is counted as burst, to round-off.
    assert!((b.burst / g0 - 1.0).abs() < 1e-12);
}

/// A flat ceiling coming down at `speed` (position at the time held in
/// `t`, in f64 bits), no liquid, no weight.
struct FallingCeiling {
    t: std::sync::atomic::AtomicU64,
    start: f64,
    speed: f64,
}

impl Liquid for FallingCeiling {
    fn at(&self, _: &Vector3<f64>) -> (LiquidAt, f64) {
        (LiquidAt { velocity: Vector3::zeros(), density: 0.0, viscosity: 0.0 }, 0.0)
    }
    fn solid(&self, p: &Vector3<f64>, _within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        let t = f64::from_bits(self.t.load(std::sync::atomic::Ordering::Relaxed));
        let y = self.start - self.speed * t;
        Some((y - p.y, Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, -self.speed, 0.0)))
    }
}

#[test]
fn a_moving_wall_bats_a_bubble_away_at_one_plus_e_times_its_speed() {
    // A wall of infinite mass meeting a bubble at rest: the bubble leaves at
    // (1 + e) U, the wall's speed seen from the rebound.
    let (r, e, u) = (0.5e-3, 0.25, 0.01);
    let p = Params {
        restitution: e,
        gravity: Vector3::zeros(),
        cohesion: 0.0,
        air_density: 0.0,
        air_viscosity: 0.0,
        ..Params::default()
    };
    let wall = FallingCeiling { t: 0.into(), start: 2.0 * r, speed: u };
    let mut b = Bubbles::default();
    b.push(Vector3::zeros(), Vector3::zeros(), sphere_gas(r));
    let m = motion::effective_mass(r, p.gas_density, 0.0);
    let dt = froth::bubbles::contact::contact_time(p.stiffness, m, e) / 400.0;
    let mut hash = Search::default();
    let mut s = 0u64;
    loop {
        let t = s as f64 * dt;
        wall.t.store(t.to_bits(), std::sync::atomic::Ordering::Relaxed);
        b.step(&wall, &p, dt, s, &mut hash);
        s += 1;
        let gap = (wall.start - u * t) - (b.x[0].y + r);
        if (s > 10 && gap > 0.0 && b.v[0].y < -u) || s > 1_000_000 {
            break;
        }
    }
    let got = -b.v[0].y / u;
    eprintln!("moving wall: bubble leaves at {got:.5} U (1 + e = {})", 1.0 + e);
    // 1%, the restitution's bound between two bubbles.
    assert!((got / (1.0 + e) - 1.0).abs() < 0.01, "{got}");
}

#[test]
fn a_big_bubble_and_a_small_one_push_each_other_equally() {
    // One 3 mm bubble among 300 of 0.3 mm: the hash's reach follows the small
    // ones, so the big one finds its touching partner by its own search and
    // hands it the opposite force. Momentum change must balance.
    let p = Params { gravity: Vector3::zeros(), ..Params::default() };
    let mut b = Bubbles::default();
    b.push(Vector3::zeros(), Vector3::zeros(), sphere_gas(3e-3));
    b.push(Vector3::new(3.2e-3, 0.0, 0.0), Vector3::zeros(), sphere_gas(0.3e-3));
    for k in 0..300 {
        b.push(Vector3::new(1.0 + 0.01 * k as f64, 0.0, 0.0), Vector3::zeros(), sphere_gas(0.3e-3));
    }
    let mut hash = Search::default();
    b.step(&WATER, &p, 1e-7, 0, &mut hash);
    assert!(hash.reach() < 3.2e-3, "the reach ({}) must not cover the pair", hash.reach());
    // The force each felt, from the exact drag relaxation it went through:
    // v = (F / beta) (1 - exp(-beta dt / m)).
    let l = LiquidAt { velocity: Vector3::zeros(), density: WATER.density, viscosity: WATER.viscosity };
    let force = |r: f64, v: f64| {
        let m = motion::effective_mass(r, p.gas_density, WATER.density);
        let beta = motion::drag_beta(r, v.abs(), &l);
        beta * v / (1.0 - (-beta * 1e-7 / m).exp())
    };
    let (fb, fs) = (force(3e-3, b.v[0].x), force(0.3e-3, b.v[1].x));
    assert!(fs > 0.0 && fb < 0.0, "they push apart: {fb} {fs}");
    // Equal and opposite: what is left is the recovery of the force from
    // the relaxation's exponential at dt = 1e-7 s, under 1e-9 of it.
    assert!((fb + fs).abs() < 1e-9 * fs.abs(), "forces {fb} + {fs}");
}

/// Water streaming at 2 m/s into a wall filling x > 0.
struct Stream;

impl Liquid for Stream {
    fn at(&self, _: &Vector3<f64>) -> (LiquidAt, f64) {
        (LiquidAt { velocity: Vector3::new(2.0, 0.0, 0.0), density: 998.2, viscosity: 1.002e-3 }, 1.0)
    }
    fn solid(&self, p: &Vector3<f64>, _within: f64) -> Option<(f64, Vector3<f64>, Vector3<f64>)> {
        Some((-p.x, Vector3::new(-1.0, 0.0, 0.0), Vector3::zeros()))
    }
}

#[test]
fn a_pour_cannot_push_a_bubble_through_a_wall() {
    // The drag of a 2 m/s stream (3e-4 N on 0.5 mm) would need 3 cm of
    // overlap from the paper's 0.01 N/m spring; the centre stays out.
    let p = Params { gravity: Vector3::zeros(), ..Params::default() };
    let mut b = Bubbles::default();
    b.push(Vector3::new(-0.01, 0.0, 0.0), Vector3::zeros(), sphere_gas(0.5e-3));
    let mut hash = Search::default();
    let mut deepest = b.x[0].x;
    for s in 0..20_000 {
        b.step(&Stream, &p, 1e-5, s, &mut hash);
        deepest = tools::finite_max([deepest, b.x[0].x]);
    }
    // The wall at x = 0: the centre never crosses it (1e-12 m of round-off).
    assert!(deepest <= 1e-12, "the centre went {deepest} m into the wall");
    // And it is pressed on: overlapping the wall (centre within a radius).
    assert!(b.x[0].x > -0.5e-3, "it is pressed against the wall: {}", b.x[0].x);
}
