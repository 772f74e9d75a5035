//! `froth::surface`: closed meshes of known shapes, shared interfaces,
//! smoothing, determinism and snapshots.

mod common;

use froth::geometry::mesh::volume;
use froth::surface::{self, mesh, Input, Mesh, Params};
use std::collections::HashSet;

const DX: f64 = 0.01;

/// The settings a scene gets by default at spacing `DX`.
fn defaults() -> Params {
    let l = froth::scene::load_str(
        "t.toml",
        "[scene]\nname = \"t\"\nframes = 1\n[solver]\nspacing = 0.01\n[[fluid]]\nname = \"w\"\ndensity = 1000.0\nviscosity = 0.001\n[[fluid.box]]\nmin = [0, 0, 0]\nmax = [0.1, 0.1, 0.1]\n",
        None,
        &[],
    )
    .unwrap();
    froth::stages::surface::params(&l.scene)
}

/// Lattice points (spacing `DX`) with `inside(p)` true, and a material index.
fn lattice(n: i32, inside: impl Fn([f64; 3]) -> Option<usize>) -> Vec<([f64; 3], usize)> {
    let mut out = Vec::new();
    for k in -n..=n {
        for j in -n..=n {
            for i in -n..=n {
                let p = [i as f64 * DX, j as f64 * DX, k as f64 * DX];
                if let Some(m) = inside(p) {
                    out.push((p, m));
                }
            }
        }
    }
    out
}

fn input(parts: &[([f64; 3], usize)], materials: &[&str]) -> Input {
    let nm = materials.len();
    let n = parts.len();
    let mut share = vec![0.0; n * nm];
    for (i, (_, m)) in parts.iter().enumerate() {
        share[i * nm + m] = 1.0;
    }
    Input {
        x: parts.iter().map(|p| p.0).collect(),
        v: parts.iter().map(|p| [p.0[0] as f32, 0.0, 1.0]).collect(),
        spacing: DX,
        materials: materials.iter().map(|s| s.to_string()).collect(),
        share: share.clone(),
        fluids: materials.iter().map(|s| format!("f_{s}")).collect(),
        fractions: share,
        walls: Vec::new(),
    }
}

fn r(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

fn assert_closed(name: &str, m: &Mesh, p: &Params) {
    let rep = mesh::check(&m.pos, &m.tris, 1e-6 * p.cube * p.cube);
    assert!(rep.is_closed_manifold(), "{name}: {rep}");
    assert!(!m.tris.is_empty(), "{name}: empty");
}

/// (volume error, area error) of a mesh against the sphere of `n DX^3`.
fn sphere_errors(m: &Mesh, n: usize) -> (f64, f64) {
    let v0 = n as f64 * DX.powi(3);
    let r0 = (3.0 * v0 / (4.0 * std::f64::consts::PI)).cbrt();
    let a0 = 4.0 * std::f64::consts::PI * r0 * r0;
    (volume(&m.pos, &m.tris) / v0 - 1.0, mesh::area(&m.pos, &m.tris) / a0 - 1.0)
}

#[test]
fn a_lattice_sphere_keeps_its_volume_and_area_at_the_defaults() {
    // splashsurf's reference sphere: 33,377 particles; R = 20 DX here gives
    // 33,401.
    let parts = lattice(21, |p| (r(p) <= 20.0 * DX).then_some(0));
    let p = defaults();
    let s = surface::reconstruct(&input(&parts, &["polar"]), &p);
    let m = &s.meshes[0].1;
    assert_closed("sphere", m, &p);
    let (ev, ea) = sphere_errors(m, parts.len());
    eprintln!("lattice sphere, defaults {p:?}: volume {:+.3}%, area {:+.3}%", 100.0 * ev, 100.0 * ea);
    // A peer's figures on this sphere: splashsurf 0.14.1 at threshold 0.6
    // gives volume +0.5 to +0.9% and area +3.6 to +5.6% over cube sizes of
    // 0.35 to 1 r; froth stays within its best volume and under its best
    // area.
    assert!(ev.abs() < 0.005, "volume error {ev}");
    assert!(ea.abs() < 0.03, "area error {ea}");
    // Unsmoothed, the same bounds hold at half the cube size.
    let s = surface::reconstruct(&input(&parts, &["polar"]), &Params { smoothing: 0, cube: 0.5 * DX, ..p });
    let (ev, ea) = sphere_errors(&s.meshes[0].1, parts.len());
    eprintln!("lattice sphere, unsmoothed, cube 0.5 dx: volume {:+.3}%, area {:+.3}%", 100.0 * ev, 100.0 * ea);
    assert!(ev.abs() < 0.005 && ea.abs() < 0.03, "unsmoothed: {ev} {ea}");
}

/// A small deterministic generator (no dependency for one test's jitter).
fn jitter(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

/// RMS distance of a slab's upper surface vertices (normal within 25
/// degrees of `n`, inside the middle `half` in x and z) from their mean
/// plane `n . x = const`: the surface's roughness.
fn roughness(m: &Mesh, n: [f64; 3], half: f64) -> f64 {
    let ds: Vec<f64> = m
        .pos
        .iter()
        .zip(&m.normal)
        .filter(|(p, q)| {
            (q[0] as f64 * n[0] + q[1] as f64 * n[1] + q[2] as f64 * n[2]) > 0.9
                && p[0].abs() < half
                && p[2].abs() < half
        })
        .map(|(p, _)| p[0] * n[0] + p[1] * n[1] + p[2] * n[2])
        .collect();
    assert!(ds.len() > 100, "too few surface vertices");
    let mean = ds.iter().sum::<f64>() / ds.len() as f64;
    (ds.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / ds.len() as f64).sqrt()
}

#[test]
fn smoothing_flattens_particle_bumps_and_keeps_the_volume() {
    let p = defaults();
    let raw = Params { smoothing: 0, ..p };
    // A slab of particles displaced by up to +-0.2 DX, as a settled SPH
    // liquid is, and a lattice cut by a plane of slope 1/3 (terraces).
    let mut seed = 7u64;
    let slab: Vec<([f64; 3], usize)> = lattice(12, |p| (p[1].abs() <= 4.0 * DX).then_some(0))
        .into_iter()
        .map(|(p, m)| (p.map(|c| c + 0.4 * DX * jitter(&mut seed)), m))
        .collect();
    let tilt = lattice(12, |p| (p[1] <= p[0] / 3.0 + 1e-3 * DX && p[1] >= -6.0 * DX).then_some(0));
    let s10 = 10f64.sqrt();
    for (case, parts, n) in [("jittered", &slab, [0.0, 1.0, 0.0]), ("terraced", &tilt, [-1.0 / s10, 3.0 / s10, 0.0])] {
        let a = surface::reconstruct(&input(parts, &["polar"]), &raw);
        let b = surface::reconstruct(&input(parts, &["polar"]), &p);
        assert_closed(case, &a.meshes[0].1, &p);
        assert_closed(case, &b.meshes[0].1, &p);
        let (r0, r1) = (roughness(&a.meshes[0].1, n, 8.0 * DX), roughness(&b.meshes[0].1, n, 8.0 * DX));
        eprintln!("{case} flat surface roughness: raw {:.4} dx, smoothed {:.4} dx ({:.2}x)", r0 / DX, r1 / DX, r0 / r1);
        // The smoothing's purpose: at least halve the roughness.
        assert!(r1 < r0 / 2.0, "{case}: smoothing took the roughness from {r0} only to {r1}");
    }
    // A jittered sphere: smoothing removes area (bumps), and its curvature
    // correction brings the volume closer.
    let mut seed = 11u64;
    let parts: Vec<([f64; 3], usize)> = lattice(16, |p| (r(p) <= 14.0 * DX).then_some(0))
        .into_iter()
        .map(|(p, m)| (p.map(|c| c + 0.4 * DX * jitter(&mut seed)), m))
        .collect();
    let a = surface::reconstruct(&input(&parts, &["polar"]), &raw);
    let b = surface::reconstruct(&input(&parts, &["polar"]), &p);
    let (ev0, ea0) = sphere_errors(&a.meshes[0].1, parts.len());
    let (ev1, ea1) = sphere_errors(&b.meshes[0].1, parts.len());
    eprintln!(
        "jittered sphere: raw volume {:+.3}% area {:+.3}%, smoothed volume {:+.3}% area {:+.3}%",
        100.0 * ev0,
        100.0 * ea0,
        100.0 * ev1,
        100.0 * ea1
    );
    // At least half the bumps' area gone, and the volume closer than raw
    // and within the lattice sphere's 0.5% (splashsurf's best).
    assert!(ea1 < ea0 / 2.0, "smoothing left the area excess at {ea1} (raw {ea0})");
    assert!(ev1.abs() < ev0.abs() && ev1.abs() < 0.005, "volume error {ev0} raw, {ev1} smoothed");
}

/// Positions rounded to what a 6-decimal OBJ keeps, as a hashable key.
fn key(p: [f64; 3]) -> [i64; 3] {
    p.map(|c| (c * 1e6).round() as i64)
}

fn tri_keys(m: &Mesh) -> HashSet<[[i64; 3]; 3]> {
    m.tris
        .iter()
        .map(|t| {
            // Rotate so the smallest vertex is first: orientation kept.
            let k = t.map(|v| key(m.pos[v as usize]));
            let i = (0..3).min_by_key(|&i| k[i]).unwrap();
            [k[i], k[(i + 1) % 3], k[(i + 2) % 3]]
        })
        .collect()
}

fn reversed(t: &[[i64; 3]; 3]) -> [[i64; 3]; 3] {
    [t[0], t[2], t[1]]
}

#[test]
fn two_liquids_meet_on_one_shared_interface() {
    // An oil droplet held inside water (interface closed, no triple line)
    // and an oil lens floating at the water's surface (triple line).
    let inclusion = lattice(14, |p| {
        let inside = p.iter().all(|c| c.abs() <= 12.0 * DX);
        inside.then(|| if r(p) <= 6.0 * DX { 1 } else { 0 })
    });
    let lens = lattice(14, |p| {
        let water = p[1] <= 0.0 && p[0].abs() <= 12.0 * DX && p[2].abs() <= 12.0 * DX;
        let oil = p[1] > 0.0 && r([p[0], p[1] * 2.0, p[2]]) <= 7.0 * DX;
        if water {
            Some(0)
        } else if oil {
            Some(1)
        } else {
            None
        }
    });
    let p = defaults();
    for (case, parts) in [("inclusion", &inclusion), ("lens", &lens)] {
        let s = surface::reconstruct(&input(parts, &["polar", "nonpolar"]), &p);
        let (water, oil) = (&s.meshes[0].1, &s.meshes[1].1);
        assert_closed(&format!("{case} water"), water, &p);
        assert_closed(&format!("{case} oil"), oil, &p);
        let (w, o, i) = (tri_keys(water), tri_keys(oil), tri_keys(&s.interface));
        assert!(!i.is_empty(), "{case}: no interface");
        // Every interface triangle is in the water's mesh as it is and in
        // the oil's reversed: the two meshes meet without gaps or overlaps.
        for t in &i {
            assert!(w.contains(t), "{case}: interface triangle missing from water");
            let rt = reversed(t);
            let i0 = (0..3).min_by_key(|&k| rt[k]).unwrap();
            let rt = [rt[i0], rt[(i0 + 1) % 3], rt[(i0 + 2) % 3]];
            assert!(o.contains(&rt), "{case}: interface triangle missing from oil");
        }
        // The interface faces the oil: its volume integral is the oil's
        // when closed.
        let (vw, vo) = (volume(&water.pos, &water.tris), volume(&oil.pos, &oil.tris));
        let n_oil = parts.iter().filter(|p| p.1 == 1).count() as f64;
        let n_water = parts.len() as f64 - n_oil;
        eprintln!(
            "{case}: water volume {:+.2}%, oil volume {:+.2}% of their particles'",
            100.0 * (vw / (n_water * DX.powi(3)) - 1.0),
            100.0 * (vo / (n_oil * DX.powi(3)) - 1.0)
        );
        if case == "inclusion" {
            let ir = mesh::check(&s.interface.pos, &s.interface.tris, 0.0);
            assert!(ir.is_closed_manifold(), "a submerged droplet's interface is closed: {ir}");
            let vi = volume(&s.interface.pos, &s.interface.tris);
            // The same triangles reversed: equal and opposite to round-off.
            assert!((vi + vo).abs() < 1e-12 * vo.abs().max(1e-9) + 1e-9, "interface {vi} vs oil {vo}");
            // Oil: a lattice ball of radius 6 DX, within 3% (curvature at 6 spacings).
            assert!((vo / (n_oil * DX.powi(3)) - 1.0).abs() < 0.03, "oil volume {vo}");
        } else {
            // The lens's interface is open along its triple line.
            let ir = mesh::check(&s.interface.pos, &s.interface.tris, 0.0);
            assert!(ir.boundary_edges > 0, "a floating lens's interface ends at a triple line");
        }
    }
}

#[test]
fn meshes_are_byte_identical_at_one_and_two_threads() {
    let parts = lattice(8, |p| {
        if p[1] <= 0.0 && p.iter().all(|c| c.abs() <= 6.0 * DX) {
            Some(0)
        } else if r([p[0], p[1] - 2.5 * DX, p[2]]) <= 3.0 * DX {
            Some(1)
        } else {
            None
        }
    });
    let run = || {
        let s = surface::reconstruct(&input(&parts, &["polar", "nonpolar"]), &defaults());
        let mut bytes = Vec::new();
        for (n, m) in s.meshes.iter().map(|(n, m)| (n.as_str(), m)).chain([("interface", &s.interface)]) {
            bytes.extend(froth::formats::mesh::encode_obj(n, m).unwrap());
            let h = froth::formats::mesh::MeshHeader { name: n.into(), version: "t".into(), ..Default::default() };
            bytes.extend(froth::formats::mesh::encode_ply(&h, m).unwrap());
        }
        bytes
    };
    let one = common::with_threads(1, run);
    let two = common::with_threads(2, run);
    assert!(one == two, "1 and 2 threads differ");
}

/// A small fixed scene whose OBJ text is kept as a snapshot.
#[test]
fn snapshot_of_a_small_droplet_pair() {
    let parts = lattice(4, |p| {
        if r([p[0] + 1.5 * DX, p[1], p[2]]) <= 2.0 * DX {
            Some(0)
        } else if r([p[0] - 1.5 * DX, p[1], p[2]]) <= 2.0 * DX {
            Some(1)
        } else {
            None
        }
    });
    let p = Params { cube: 1.0 * DX, ..defaults() };
    let s = surface::reconstruct(&input(&parts, &["polar", "nonpolar"]), &p);
    let mut text = String::new();
    for (n, m) in s.meshes.iter().map(|(n, m)| (n.as_str(), m)).chain([("interface", &s.interface)]) {
        text.push_str(&String::from_utf8(froth::formats::mesh::encode_obj(n, m).unwrap()).unwrap());
    }
    insta::assert_snapshot!(text);
}

/// Vertices and triangles of an OBJ's text, at the rounded coordinates it
/// holds.
pub fn parse_obj(text: &str) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (mut v, mut t) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let c: Vec<f64> = w.map(|x| x.parse().unwrap()).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let i: Vec<u32> = w.map(|x| x.split('/').next().unwrap().parse::<u32>().unwrap() - 1).collect();
                t.push([i[0], i[1], i[2]]);
            }
            _ => {}
        }
    }
    (v, t)
}

#[test]
fn no_triangle_degenerates_in_the_six_decimal_obj() {
    // A sphere of 1 mm particles at a quarter-spacing cube: the hardest case
    // for a 1 um print precision.
    let parts = lattice(9, |p| (r(p) <= 8.0 * DX).then_some(0));
    let mut inp = input(&parts, &["polar"]);
    let scale = 0.1; // spacing 1 mm
    inp.x.iter_mut().for_each(|p| *p = p.map(|c| c * scale));
    inp.spacing = DX * scale;
    let d = defaults();
    let p =
        Params { cube: 0.25 * DX * scale, radius: d.radius * scale, smoothing_radius: d.smoothing_radius * scale, ..d };
    let s = surface::reconstruct(&inp, &p);
    let m = &s.meshes[0].1;
    let text = String::from_utf8(froth::formats::mesh::encode_obj("polar", m).unwrap()).unwrap();
    let (v, t) = parse_obj(&text);
    assert_eq!((v.len(), t.len()), (m.pos.len(), m.tris.len()));
    let mut min = f64::INFINITY;
    for (k, tri) in t.iter().enumerate() {
        let (a, b) = (mesh::area2(&v, *tri), mesh::area2(&m.pos, m.tris[k]));
        let area = 0.5 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        min = min.min(area);
        let q = m.tris[k].map(|i| m.pos[i as usize]);
        let side =
            |x: [f64; 3], y: [f64; 3]| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt();
        assert!(
            a[0] * b[0] + a[1] * b[1] + a[2] * b[2] > 0.0,
            "triangle {k} flipped or collapsed by rounding: sides {:e} {:e} {:e} area {:e}",
            side(q[0], q[1]),
            side(q[1], q[2]),
            side(q[2], q[0]),
            0.5 * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt()
        );
    }
    eprintln!("{} triangles, smallest {:.3e} m^2 = {:.2e} cube^2", t.len(), min, min / (p.cube * p.cube));
    assert!(mesh::check(&v, &t, 1e-6 * p.cube * p.cube).is_closed_manifold(), "the OBJ as printed");
    // Distinct vertices stay distinct after rounding.
    let keys: HashSet<[i64; 3]> = m.pos.iter().map(|q| key(*q)).collect();
    assert_eq!(keys.len(), m.pos.len(), "two vertices round to one point");
}

#[test]
fn small_droplets_keep_their_volume() {
    // A thresholded colour field puts the surface of a drop of radius R
    // about sigma^2 / R inside it (sigma^2 = 0.3 h^2): a drop of 3 spacings
    // loses 14% of its volume raw. The smoothing's curvature correction
    // gives it back.
    let p = defaults();
    for (r, raw_loss) in [(3.0, 0.10), (4.0, 0.06), (6.0, 0.025)] {
        let parts = lattice(r as i32 + 1, |q| (self::r(q) <= r * DX).then_some(0));
        let v0 = parts.len() as f64 * DX.powi(3);
        let vol = |p: &Params| {
            let s = surface::reconstruct(&input(&parts, &["polar"]), p);
            let m = &s.meshes[0].1;
            assert_closed("drop", m, p);
            volume(&m.pos, &m.tris) / v0 - 1.0
        };
        let (raw, smooth) = (vol(&Params { smoothing: 0, ..p }), vol(&p));
        eprintln!("drop of R = {r} spacings: raw {:+.2}%, smoothed {:+.2}%", 100.0 * raw, 100.0 * smooth);
        assert!(raw < -raw_loss, "the raw surface's curvature bias is the known one: {raw}");
        // Smoothed, within 2% at every size: under the raw bias even of
        // the largest drop here (3.4% at 6 spacings).
        assert!(smooth.abs() < 0.02, "R = {r}: {smooth}");
    }
}
