//! Bubbles inside `froth simulate`: gas balance through nucleation and
//! growth, resume and thread independence, and the switch.

mod common;

use froth::stages::cache::bubbles_path;
use std::path::Path;

const SODA: &str = r#"
[scene]
name = "soda"
fps = 25
frames = 3

[solver]
spacing = 0.01

[bubbles]
nucleation_density = 2e6

[[fluid]]
name = "soda"
density = 1000.0
viscosity = 1.0e-3
gas_fraction = 0.15

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.06, 0.1]

[[solid]]
name = "tank"
min = [-0.03, -0.03, -0.03]
max = [0.13, 0.0, 0.13]
"#;

fn soda(sets: &[&str]) -> froth::scene::Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str("soda.toml", SODA, None, &sets).unwrap()
}

/// The `gas` header comment of a bubble frame and its vertex count.
fn ledger(p: &Path) -> ([f64; 4], usize) {
    let b = std::fs::read(p).unwrap();
    let end = b.windows(11).position(|w| w == b"end_header\n").unwrap();
    let h = String::from_utf8_lossy(&b[..end]).to_string();
    let g: Vec<f64> = h
        .lines()
        .find_map(|l| l.strip_prefix("comment gas "))
        .unwrap()
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    let n = h.lines().find_map(|l| l.strip_prefix("element vertex ")).unwrap().parse().unwrap();
    ([g[0], g[1], g[2], g[3]], n)
}

#[test]
fn gas_moves_from_the_liquid_into_bubbles_and_none_is_lost() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = soda(&[]);
    common::sim(&l, &common::opts(out, None));
    let (g1, n1) = ledger(&bubbles_path(out, 1));
    assert_eq!(n1, 0, "no bubbles in the initial state");
    let total = g1.iter().sum::<f64>();
    let particles =
        froth::formats::particles::read_particle_ply(&froth::stages::cache::particles_path(out, 1)).unwrap();
    assert!((total / (0.15 * particles.len() as f64 * 1e-6) - 1.0).abs() < 1e-12, "initial gas is 0.15 of the liquid");
    for f in 2..=3 {
        let (g, n) = ledger(&bubbles_path(out, f));
        let sum = g.iter().sum::<f64>();
        eprintln!("frame {f}: {n} bubbles, gas dissolved {:.4e} sites {:.4e} bubbles {:.4e}", g[0], g[1], g[2]);
        assert!((sum / total - 1.0).abs() < 1e-12, "frame {f}: gas {sum} against {total}");
        assert!(n > 0 && g[2] > 0.0, "frame {f}: the sites released bubbles");
    }
}

#[test]
fn a_resumed_run_and_two_threads_give_the_same_bytes() {
    resumed_and_threaded_alike(&[]);
}

#[test]
fn with_a_longest_bubble_step_a_resumed_run_and_two_threads_give_the_same_bytes() {
    // The bubbles step over several liquid steps, and at every frame's end.
    resumed_and_threaded_alike(&["bubbles.max_step=0.01"]);
}

fn resumed_and_threaded_alike(sets: &[&str]) {
    let (a, b, c) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let l = soda(sets);
    common::with_threads(2, || common::sim(&l, &common::opts(a.path(), None)));
    common::with_threads(1, || common::sim(&l, &common::opts(b.path(), None)));
    common::with_threads(2, || {
        common::sim(&l, &common::opts(c.path(), Some((1, 2))));
        common::sim(&l, &common::opts(c.path(), None));
    });
    for other in [b.path(), c.path()] {
        common::assert_same_frames(a.path(), other, 1..=3);
        for f in 1..=3 {
            assert_eq!(
                std::fs::read(bubbles_path(a.path(), f)).unwrap(),
                std::fs::read(bubbles_path(other, f)).unwrap()
            );
        }
    }
}

#[test]
fn a_scene_without_bubbles_writes_none_and_carries_no_gas() {
    let dir = tempfile::tempdir().unwrap();
    let l = common::dambreak(&["scene.frames=2"]);
    common::sim(&l, &common::opts(dir.path(), None));
    assert!(!bubbles_path(dir.path(), 1).exists());
    let p = froth::formats::particles::read_particle_ply(&froth::stages::cache::particles_path(dir.path(), 2)).unwrap();
    assert!(p.extra.iter().all(|(n, _)| n != "gas"));
}

#[test]
fn bubble_settings_are_checked_by_key() {
    common::assert_sets_name_their_keys(
        "soda.toml",
        SODA,
        &[
            ("bubbles.collision_coefficient=1.5", "bubbles.collision_coefficient"),
            ("bubbles.nucleation_radius=[0.5e-3, 0.4e-3]", "bubbles.nucleation_radius"),
            ("bubbles.burst_half_life=-1", "bubbles.burst_half_life"),
            ("fluid.soda.gas_fraction=-0.1", "fluid.soda.gas_fraction"),
        ],
    );
    let e = common::load_error("soda.toml", &SODA.replace("[bubbles]\nnucleation_density = 2e6\n", ""), &[]);
    assert!(e.contains("gas_fraction") && e.contains("[bubbles]"), "{e}");
    let e = common::load_error("soda.toml", &SODA.replace("nucleation_density", "nucleaton_density"), &[]);
    assert!(e.contains("soda.toml:") && e.contains("nucleation_density"), "{e}");
}

#[test]
fn instance_writes_povray_spheres_and_icospheres_for_every_frame() {
    use froth::stages::instance::{icosphere, instance, InstanceOptions};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = soda(&["instance.obj=true", "scene.frames=2"]);
    let opts = InstanceOptions { out: out.to_path_buf(), frames: None, force: false, quiet: true };
    let e = instance(&l, &opts).unwrap_err().to_string();
    assert!(e.contains("bubbles.0001.ply") && e.contains("froth simulate"), "{e}");
    common::sim(&l, &common::opts(out, None));
    let s = instance(&l, &opts).unwrap();
    assert_eq!(s.frames_written, 2);
    assert_eq!(instance(&l, &opts).unwrap().frames_skipped, 2, "up to date");
    let bf = froth::formats::bubbles::read(&bubbles_path(out, 2)).unwrap();
    assert!(!bf.x.is_empty());
    let inc = std::fs::read_to_string(out.join("instance/bubbles.0002.inc")).unwrap();
    let count = |name: &str| -> usize {
        inc.lines()
            .find_map(|l| l.strip_prefix(&format!("#declare Bubbles_{name}_Count = ")))
            .unwrap()
            .trim_end_matches(';')
            .parse()
            .unwrap()
    };
    let (wet, dry) = (count("Wet"), count("Dry"));
    assert_eq!(wet + dry, bf.x.len());
    assert_eq!(wet, bf.dry.iter().filter(|d| !**d).count());
    assert_eq!(inc.matches("sphere {").count(), bf.x.len());
    // POV-Ray's frame: z negated.
    let i = bf.dry.iter().position(|d| !d).unwrap();
    let first = inc.lines().find(|l| l.trim_start().starts_with("sphere")).unwrap();
    assert!(first.contains(&format!("{:?}>", -bf.x[i][2])), "{first} vs {:?}", bf.x[i]);
    // Icospheres: 42 vertices and 80 closed triangles per bubble.
    let (uv, ut) = icosphere(1);
    assert_eq!((uv.len(), ut.len()), (42, 80));
    let r = froth::surface::mesh::check(&uv, &ut, 1e-9);
    assert!(r.is_closed_manifold() && froth::geometry::mesh::volume(&uv, &ut) > 0.0, "{r}");
    let obj = std::fs::read_to_string(out.join("instance/bubbles.0002.obj")).unwrap();
    assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 42 * bf.x.len());
    assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 80 * bf.x.len());
    // Both objects always exist (an empty one when no bubble is of its kind),
    // so a renderer's material assignment never loses its target.
    assert!(obj.contains("o bubbles_wet") && obj.contains("o bubbles_dry"));
    let max_index = obj
        .lines()
        .filter(|l| l.starts_with("f "))
        .flat_map(|l| l.split_whitespace().skip(1).map(|v| v.split('/').next().unwrap().parse::<usize>().unwrap()))
        .max()
        .unwrap();
    assert_eq!(max_index, 42 * bf.x.len(), "indices run over the whole file");
}

/// Render `object { Bubbles_Wet }` from a frame's include with `povray`
/// (`make deps` installs it); the number of pixels the bubbles cover.
fn povray_pixels(povray: &Path, out: &Path, frame: u32) -> usize {
    let dir = out.join("render");
    std::fs::create_dir_all(&dir).unwrap();
    let pov = dir.join("bubbles.pov");
    let inc = out.join(format!("instance/bubbles.{frame:04}.inc"));
    std::fs::write(
        &pov,
        format!(
            "#include \"{}\"\ncamera {{ location <0.05, 0.06, 0.25> look_at <0.05, 0.02, -0.05> angle 45 }}\n\
             light_source {{ <1, 2, 3> color rgb 1 }}\n\
             #if (Bubbles_Wet_Count > 0) object {{ Bubbles_Wet pigment {{ rgb 1 }} }} #end\n",
            inc.display()
        ),
    )
    .unwrap();
    let png = dir.join(format!("bubbles.{frame:04}.png"));
    let o = std::process::Command::new(povray)
        .args([format!("+I{}", pov.display()), format!("+O{}", png.display())])
        .args(["+W64", "+H48", "+UA", "+FN", "-D", "-GA"])
        .output()
        .unwrap();
    assert!(o.status.success(), "povray failed: {}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    img.pixels().filter(|p| p[3] > 0).count()
}

/// The count a bubble include declares for its wet bubbles.
fn wet_count(out: &Path, frame: u32) -> usize {
    let inc = std::fs::read_to_string(out.join(format!("instance/bubbles.{frame:04}.inc"))).unwrap();
    let line = inc.lines().find_map(|l| l.strip_prefix("#declare Bubbles_Wet_Count = ")).expect("a wet count");
    line.trim_end_matches(';').parse().unwrap()
}

#[test]
fn povray_renders_the_bubble_includes() {
    use froth::stages::instance::{instance, InstanceOptions};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let l = soda(&["scene.frames=2"]);
    common::sim(&l, &common::opts(out, None));
    instance(&l, &InstanceOptions { out: out.to_path_buf(), frames: None, force: false, quiet: true }).unwrap();
    // Frame 1 has no bubbles: the include declares a count of 0; frame 2's
    // sites have released some.
    assert_eq!(wet_count(out, 1), 0);
    assert!(wet_count(out, 2) > 0);
    // POV-Ray parses both: frame 1's picture is empty (alpha 0 everywhere),
    // frame 2's bubbles show, over 20 of the 3,072 pixels.
    if let Some(povray) = common::tools::povray() {
        assert_eq!(povray_pixels(&povray, out, 1), 0);
        let n = povray_pixels(&povray, out, 2);
        eprintln!("frame 2: {n} pixels of {} wet bubbles", wet_count(out, 2));
        assert!(n > 20, "{n} pixels of bubbles");
    }
}

/// What one bubble at `at` drinks in one step of `dt`, by the lattice and
/// by the pairwise sink of eq. 8 summed over the particles around it.
fn drink_both_ways(
    s: &mut froth::solver::Solver,
    sys: &mut froth::bubbles::system::System,
    at: Vector3<f64>,
    dt: f64,
) -> (f64, f64) {
    s.compute_density();
    let d = sys.settings.gas_diffusion;
    let dx3 = s.spacing.powi(3);
    let eta2 = 0.01 * s.kernel.h * s.kernel.h;
    let mut pairwise = 0.0;
    s.for_each_near_point(&at, |j, r2| {
        let r = r2.sqrt();
        let f = -(r2 * s.kernel.f(r) / (r2 + eta2)).min(0.0);
        let w = 2.0 * d * dx3 * f / s.rho[j];
        pairwise += s.p.gas[j] * (1.0 - (-w * dt).exp()) * dx3;
    });
    sys.bubbles = Default::default();
    sys.bubbles.push(at, Vector3::zeros(), 1e-12);
    let before = sys.ledger(s);
    sys.step(s, dt);
    let after = sys.ledger(s);
    // The gas balance of this step holds too.
    let total = |l: [f64; 4]| l.iter().sum::<f64>();
    assert!((total(after) - total(before)).abs() <= 1e-12 * total(before));
    (sys.bubbles.gas[0] - 1e-12, pairwise)
}

use nalgebra::Vector3;

#[test]
fn a_bubble_drinks_through_the_lattice_what_the_pairwise_sink_gives() {
    // A bubble deep in still carbonated water: its uptake through the
    // lattice against the sum of eq. 8's sink over its particle neighbours,
    // at positions all over a cell of the particle lattice.
    let scene = soda(&["bubbles.nucleation_density=0", "scene.gravity=[0,0,0]", "solver.expected_speed=1"]).scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    let mut ratios = Vec::new();
    for k in 0..12u32 {
        let u = |p: u64| froth::geometry::uniform(5, k, 0, p);
        let at = Vector3::new(0.045 + 0.01 * u(1), 0.025 + 0.01 * u(2), 0.045 + 0.01 * u(3));
        let (lattice, pairwise) = drink_both_ways(&mut s, &mut sys, at, 1e-4);
        assert!(pairwise > 0.0);
        let ratio = lattice / pairwise;
        ratios.push(ratio);
    }
    let worst = common::tools::finite_max(ratios.iter().map(|r| (r - 1.0).abs()));
    eprintln!("lattice / pairwise uptake: {ratios:.4?}");
    // Both sit within 2.1% of each other here (the pairwise sum itself
    // varies with where the bubble sits among the particles). No reference
    // sets this: the lattice stands in for the pairwise sink, and the bound
    // is the measured spread with a margin.
    assert!(worst < 0.025, "worst {worst}");
}

#[test]
fn a_bubble_on_the_floor_is_in_the_liquid_and_one_above_the_surface_is_foam() {
    // The liquid's own presence falls to 1/2 at a wall as at the free
    // surface; the wall counts as filled, so only the second is dry.
    // The floor's top is put where the liquid alone reads 0.44 just above
    // it (the particle layers on the lattice's nodes).
    let sets = [
        "bubbles.nucleation_density=0",
        "scene.gravity=[0,0,0]",
        "solver.expected_speed=1",
        "fluid.soda.box.0.min=[0.0,0.005,0.0]",
        "fluid.soda.box.0.max=[0.1,0.065,0.1]",
        "solid.tank.max=[0.13,0.005,0.13]",
    ];
    let scene = soda(&sets).scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    let g = froth::bubbles::motion::volume(0.4e-3);
    for (at, dry) in [([0.05, 0.0055, 0.05], false), ([0.05, 0.04, 0.05], false), ([0.05, 0.073, 0.05], true)] {
        sys.bubbles = Default::default();
        sys.bubbles.push(Vector3::from(at), Vector3::zeros(), g);
        let presence = sys.presence_at(&s, &Vector3::from(at));
        if !dry {
            // Liquid and wall together fill it (to the lattice's 1/16).
            assert!((presence - 1.0).abs() <= 0.0625 + 1e-9, "presence {presence} at {at:?}");
        }
        sys.step(&mut s, 1e-5);
        assert_eq!(sys.bubbles.dry[0], dry, "bubble at {at:?}");
    }
}

/// Bubbles spread through the soda's liquid, stepped with it to time `t1`
/// and then `t2`: (bubbles, dry ones, how far the lowest bubble sits below
/// the highest liquid particle) at each.
fn drain(half_life: f64, t1: f64, t2: f64) -> [(usize, usize, f64); 2] {
    let hl = format!("bubbles.burst_half_life={half_life}");
    let scene = soda(&["bubbles.nucleation_density=0", "bubbles.growth=false", &hl]).scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    for k in 0..400u32 {
        let u = |p: u64| froth::geometry::uniform(3, k, 0, p);
        let at = Vector3::new(0.01 + 0.08 * u(1), 0.008 + 0.035 * u(2), 0.01 + 0.08 * u(3));
        sys.bubbles.push(at, Vector3::zeros(), froth::bubbles::motion::volume(0.45e-3));
    }
    let mut out = [(0, 0, 0.0); 2];
    for (k, t) in [t1, t2].into_iter().enumerate() {
        s.advance_to(t, 1, |s| {
            let dt = s.last_dt;
            sys.step(s, dt);
        })
        .unwrap();
        let top = common::tools::finite_max(s.p.x.iter().map(|x| x.y));
        let low = common::tools::finite_min(sys.bubbles.x.iter().map(|x| x.y));
        out[k] = (sys.bubbles.len(), sys.bubbles.dry.iter().filter(|d| **d).count(), top - low);
    }
    out
}

#[test]
fn a_bubble_layer_drains_to_the_surface_and_bursts_with_its_half_life() {
    // Without bursting: every bubble rises out of the liquid into a dry
    // layer at its surface, and none is lost.
    let [(n, dry, below), _] = drain(0.0, 0.4, 0.41);
    assert_eq!((n, dry), (400, 400), "drained by 0.4 s");
    // The layer rests on the surface: no bubble deeper than the top
    // particle layer (the spacing is 1 cm).
    assert!(below < 0.01, "a bubble sits {below} m below the top particles");
    // With a half-life of 0.2 s, once drained the count halves every 0.2 s:
    // 2^(-2) = 1/4 of the layer is left 0.4 s later, within 3 sigma of the
    // binomial draw.
    let [(n1, d1, _), (n2, _, _)] = drain(0.2, 0.4, 0.8);
    assert_eq!(d1, n1, "drained");
    let p = 0.25;
    let sigma = (n1 as f64 * p * (1.0 - p)).sqrt();
    let want = n1 as f64 * p;
    assert!((n2 as f64 - want).abs() < 3.0 * sigma, "{n2} left of {n1}, want {want:.1} +- {sigma:.1}");
}

#[test]
fn sites_on_a_moving_solid_ride_with_it_and_release_bubbles_there() {
    // A paddle in the soda moves 2 cm along x in 0.1 s; only it nucleates,
    // with small bubbles so that sites release within the run.
    let text = format!(
        "{SODA}\n[[solid]]\nname = \"paddle\"\nmin = [0.03, 0.015, 0.03]\nmax = [0.05, 0.035, 0.07]\nmotion = {{ path = [[0.0, 0.0, 0.0, 0.0], [0.1, 0.02, 0.0, 0.0]] }}\n"
    );
    let sets: Vec<String> =
        ["solid.tank.nucleation=false", "bubbles.nucleation_density=2e6", "bubbles.nucleation_radius=[3e-4, 3.5e-4]"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let scene = froth::scene::load_str("paddle.toml", &text, None, &sets).unwrap().scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    let sites0 = sys.sites.x.clone();
    assert!(sites0.len() > 50, "{} sites", sites0.len());
    assert!(sys.sites.owner.iter().all(|&o| o == 1), "only the paddle nucleates");
    s.advance_to(0.05, 1, |s| {
        let dt = s.last_dt;
        sys.step(s, dt);
    })
    .unwrap();
    // The solids move at the start of a step, so the sites (like the
    // boundary particles) stand where the paddle was then.
    let shift = s.boundary.offset[1];
    assert!((shift.x - 0.01).abs() <= 0.2 * s.last_dt * 1.001, "paddle offset {shift:?}");
    for (k, x) in sys.sites.x.iter().enumerate() {
        assert!((x - sites0[k] - shift).norm() < 1e-12, "site {k} at {x:?}, sampled at {:?}", sites0[k]);
        let (d, owner) = s.boundary.nearest(x).unwrap();
        assert_eq!(owner, 1);
        assert!((d - sys.sites.wall[k]).abs() < 1e-9, "site {k}: {d} from the paddle, sampled {}", sys.sites.wall[k]);
    }
    // Bubbles are born touching the paddle where it is at the time: the
    // young ones (under 2 ms, when the paddle moves 0.4 mm) are still at
    // it, not where it started.
    let young: Vec<_> = sys.bubbles.x.iter().zip(&sys.bubbles.age).filter(|(_, &a)| a < 2e-3).collect();
    assert!(young.len() > 5, "{} young bubbles of {}", young.len(), sys.bubbles.len());
    for (x, a) in young {
        let (d, owner) = s.boundary.nearest(x).unwrap();
        assert!(owner == 1 && (0.0..1e-3).contains(&d), "bubble at {x:?} (age {a} s) is {d} m from solid {owner}");
    }
}

/// Every site of `sys` is outside the solids, within `layer` of the
/// nearest, at the wall distance it records.
fn assert_sites_on_the_wall(s: &froth::solver::Solver, sys: &froth::bubbles::system::System, layer: f64) {
    for (k, x) in sys.sites.x.iter().enumerate() {
        let (d, _) = s.boundary.nearest(x).unwrap();
        let w = sys.sites.wall[k];
        assert!(d > 0.0 && d <= layer && (d - w).abs() < 1e-9, "site {k} at {x:?}: {d} from the nearest solid, {w}");
    }
}

#[test]
fn sites_fill_the_wall_region_of_the_set_depth_and_sit_on_the_wall() {
    // A block alone: its wall region `d` deep has the volume of Steiner's
    // formula, `S d + pi (a + b + c) d^2 + 4 pi d^3 / 3`, and holds
    // `density` sites per m^3 of it, one spacing deep by default and three
    // here; every site is moved onto the layer one spacing deep.
    let text = r#"
[scene]
name = "block"
frames = 1
[solver]
spacing = 0.01
[bubbles]
nucleation_density = 2e7
[[fluid]]
name = "soda"
density = 1000.0
gas_fraction = 0.15
[[fluid.box]]
min = [0.3, 0.3, 0.3]
max = [0.32, 0.32, 0.32]
[[solid]]
name = "block"
min = [0.03, 0.015, 0.03]
max = [0.05, 0.035, 0.07]
"#;
    let [a, b, c] = [0.02, 0.02, 0.04];
    let region = |d: f64| {
        let pi = std::f64::consts::PI;
        2.0 * (a * b + b * c + c * a) * d + pi * (a + b + c) * d * d + 4.0 * pi * d * d * d / 3.0
    };
    for (sets, depth) in [(vec![], 0.01), (vec!["bubbles.nucleation_depth=0.03".to_string()], 0.03)] {
        let scene = froth::scene::load_str("block.toml", text, None, &sets).unwrap().scene;
        let s = froth::solver::Solver::from_scene(&scene, false).unwrap();
        let sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
        let want = 2e7 * region(depth);
        let n = sys.sites.x.len() as f64;
        eprintln!("depth {depth}: {n} sites, want {want:.0} +- {:.0}", want.sqrt());
        assert!((n - want).abs() < 4.0 * want.sqrt(), "depth {depth}: {n} sites, want {want:.0} +- {:.0}", want.sqrt());
        assert_sites_on_the_wall(&s, &sys, 0.01 + 1e-12);
    }
}

#[test]
fn a_set_wall_region_gives_a_mesh_glass_the_same_sites_at_a_finer_spacing() {
    // The ale's glass (a mesh), its wall region 4 mm deep at 2e7 sites per
    // m^3: at 1.4 mm the distance grid reaches 5.6 mm, at 0.9 mm it would
    // reach only 3.6 mm were it not built to the region's depth, and the
    // sites drawn past it (a tenth) would be lost.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline/beer_ale/scene.toml");
    let sites = |dx: f64| {
        let sets = [format!("solver.spacing={dx}"), "bubbles.nucleation_density=2e7".to_string()];
        let scene = froth::scene::load(&path, None, &sets).unwrap().scene;
        let s = froth::solver::Solver::from_scene(&scene, false).unwrap();
        let sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
        assert_sites_on_the_wall(&s, &sys, dx + 1e-9);
        sys.sites.x.len() as f64
    };
    let (coarse, fine) = (sites(1.4e-3), sites(0.9e-3));
    let sigma = (coarse + fine).sqrt();
    eprintln!("sites: {coarse} at 1.4 mm, {fine} at 0.9 mm (sigma of the difference {sigma:.0})");
    assert!((coarse - fine).abs() < 4.0 * sigma, "{coarse} sites at 1.4 mm, {fine} at 0.9 mm");
}

/// One bubble of radius `r0` at the middle of the soda's still liquid,
/// growing by the sphere law with molecular diffusivity `dm` for `t`
/// seconds: its radius then, and the gas fraction left in the liquid.
fn grow_one(sets: &[&str], r0: f64, t: f64) -> (froth::solver::Solver, froth::bubbles::system::System, f64) {
    let mut all: Vec<String> =
        ["bubbles.nucleation_density=0", "bubbles.growth_law=\"sphere\"", "solver.expected_speed=1"]
            .map(String::from)
            .into();
    all.extend(sets.iter().map(|s| s.to_string()));
    // The soda's floor, walled in so the liquid stays still.
    let mut text = SODA.to_string();
    for (k, (min, max)) in [
        ("[-0.03, 0.0, -0.03]", "[0.0, 0.1, 0.13]"),
        ("[0.1, 0.0, -0.03]", "[0.13, 0.1, 0.13]"),
        ("[0.0, 0.0, -0.03]", "[0.1, 0.1, 0.0]"),
        ("[0.0, 0.0, 0.1]", "[0.1, 0.1, 0.13]"),
    ]
    .into_iter()
    .enumerate()
    {
        text += &format!("\n[[solid]]\nname = \"wall{k}\"\nmin = {min}\nmax = {max}\n");
    }
    let scene = froth::scene::load_str("soda.toml", &text, None, &all).unwrap().scene;
    let mut s = froth::solver::Solver::from_scene(&scene, false).unwrap();
    let mut sys = froth::bubbles::system::System::new(&scene, &s).unwrap();
    sys.bubbles.push(Vector3::new(0.052, 0.028, 0.047), Vector3::zeros(), froth::bubbles::motion::volume(r0));
    let total = |sys: &froth::bubbles::system::System, s: &froth::solver::Solver| sys.ledger(s).iter().sum::<f64>();
    let before = total(&sys, &s);
    s.advance_to(t, 1, |s| {
        let dt = s.last_dt;
        sys.follow(s, dt);
    })
    .unwrap();
    sys.catch_up(&mut s);
    let after = total(&sys, &s);
    assert!((after / before - 1.0).abs() < 1e-12, "gas {after} against {before}");
    let r = froth::bubbles::radius(sys.bubbles.gas[0]);
    (s, sys, r)
}

#[test]
fn a_still_bubble_grows_by_diffusion_to_a_sphere() {
    // Epstein and Plesset's quasi-steady growth in liquid holding the
    // gas fraction c: dV/dt = 4 pi r D_m c, so r^2 = r0^2 + 2 D_m c t. The
    // liquid's own diffusion (eq. 8, D / rho = 1e-3 m^2/s here) refills
    // the bubble's neighbourhood, so c stays the initial 0.15 around it
    // to within 0.1%.
    let (dm, c, r0, t) = (1e-6, 0.15, 1e-3, 1.0);
    let sets = ["scene.gravity=[0,0,0]", "bubbles.gas_diffusivity=1e-6", "bubbles.gas_diffusion=1.0"];
    let (_, sys, r) = grow_one(&sets, r0, t);
    let expect = (r0 * r0 + 2.0 * dm * c * t).sqrt();
    eprintln!("radius {:.5} mm against {:.5} mm (from {} mm)", r * 1e3, expect * 1e3, r0 * 1e3);
    assert!(sys.bubbles.v[0].norm() < 1e-6, "the bubble stays still: {}", sys.bubbles.v[0].norm());
    // The growth itself, r^2 - r0^2, within 1% of the law (the bound asked
    // of a bubble's terminal speed against its law).
    let growth = (r * r - r0 * r0) / (expect * expect - r0 * r0);
    assert!((growth - 1.0).abs() < 0.01, "growth {growth} of the law's");
}

#[test]
fn a_rising_bubble_takes_gas_at_the_ranz_marshall_rate_of_its_slip() {
    // Rising at its terminal speed (0.26 m/s at 0.5 mm by the quadratic
    // law with the paper's C_d = 0.2: Re about 260, and Sc = 1e-3 / (1000 *
    // 1e-8) = 100), the bubble's boundary layer thins: Sh = 2 + 0.6 Re^1/2
    // Sc^1/3 is about 46 against 2 at rest. Its uptake over one step is the
    // law's at its slip through the liquid.
    let sets = ["bubbles.gas_diffusivity=1e-8", "bubbles.gas_diffusion=1.0"];
    let (mut s, mut sys, r) = grow_one(&sets, 0.5e-3, 0.05);
    let v = sys.bubbles.v[0];
    eprintln!("at {:?} dry {} v {v:?}", sys.bubbles.x[0], sys.bubbles.dry[0]);
    assert!(v.y > 0.03, "the bubble rises: {v:?}");
    let dt = 1e-4;
    // The liquid's velocity at the bubble (Shepard's interpolation).
    let (mut vl, mut wsum) = (Vector3::zeros(), 0.0);
    s.for_each_near_point(&sys.bubbles.x[0], |j, r2| {
        let w = s.kernel.w2(r2);
        vl += s.p.v[j] * w;
        wsum += w;
    });
    vl /= wsum;
    let l = froth::bubbles::motion::LiquidAt { velocity: vl, density: 1000.0, viscosity: 1e-3 };
    let slip = (v - vl).norm();
    let expect = froth::bubbles::system::sphere_clearance(r, slip, &l, 1e-8) * 0.15 * dt;
    let still = froth::bubbles::system::sphere_clearance(r, 0.0, &l, 1e-8) * 0.15 * dt;
    let g0 = sys.bubbles.gas[0];
    sys.step(&mut s, dt);
    let got = sys.bubbles.gas[0] - g0;
    eprintln!("slip {slip:.4} m/s (liquid {:.2e}):", vl.norm());
    eprintln!(" took {got:.4e} m^3, the law {expect:.4e}, at rest {still:.4e}");
    // Sh 46 against 2 at rest: over twenty times the still uptake, and
    // the law's own uptake within 1% (as the growth above).
    assert!(got > 20.0 * still, "the slip's boundary layer");
    assert!((got / expect - 1.0).abs() < 0.01, "uptake {got} against {expect}");
}

#[test]
fn bubbles_stepped_over_four_liquid_steps_rise_and_grow_as_at_every_one() {
    // The rising bubble of the test above, from rest to 0.08 s (1.8 cm
    // up): stepped with each liquid step (about 4e-4 s here), and at most
    // once per 1.6e-3 s, about four of them. What differs is the start:
    // the long steps see the acceleration from rest, and the growth's
    // slip, more coarsely.
    let sets = ["bubbles.gas_diffusivity=1e-8", "bubbles.gas_diffusion=1.0"];
    let (_, a, ra) = grow_one(&sets, 0.5e-3, 0.08);
    let long = ["bubbles.gas_diffusivity=1e-8", "bubbles.gas_diffusion=1.0", "bubbles.max_step=1.6e-3"];
    let (_, b, rb) = grow_one(&long, 0.5e-3, 0.08);
    let (ya, yb) = (a.bubbles.x[0].y - 0.028, b.bubbles.x[0].y - 0.028);
    let (ga, gb) = (ra * ra - 0.25e-6, rb * rb - 0.25e-6);
    eprintln!(
        "{} against {} bubble steps: rose {ya:.5} m against {yb:.5} m; r^2 grew {ga:.4e} against {gb:.4e}",
        a.steps, b.steps
    );
    assert!(a.steps > 3 * b.steps && a.steps > 150, "{} against {} bubble steps", a.steps, b.steps);
    // The longer step changes the rise and the growth by under 1%, the
    // bound asked of the rise against its law.
    assert!((yb / ya - 1.0).abs() < 0.01, "rise {yb} against {ya}");
    assert!((gb / ga - 1.0).abs() < 0.01, "growth {gb} against {ga}");
}
