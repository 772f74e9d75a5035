//! `froth volume` as a stage: per-frame .vdb files that OpenVDB itself
//! reads (`vdb_print`, `pyopenvdb`) with froth's values, level sets whose
//! zero crossing lies on `froth surface`'s mesh, skipping and forcing.

mod common;

use common::tools;
use froth::formats::vdb::{self, AnyGrid, GridClass};
use froth::scene::Loaded;
use froth::stages::surface::{surface, SurfaceOptions};
use froth::stages::volume::{volume, volume_path, VolumeOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Water beside a block of ink (miscible, polar) and an oil blob above
/// (non-polar): three densities, two level sets. 10 mm spacing, 2 frames.
const SCENE: &str = r#"
[scene]
name = "vol"
fps = 25
frames = 2

[solver]
spacing = 0.01

[volume]
velocity = true

[[fluid]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
polarity = 1
diffusion = 1.5

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.08, 0.08, 0.12]

[[fluid]]
name = "ink"
density = 1000.0
viscosity = 1.0e-3
polarity = 1
diffusion = 1.5

[[fluid.box]]
min = [0.08, 0.0, 0.0]
max = [0.16, 0.08, 0.12]

[[fluid]]
name = "oil"
density = 900.0
viscosity = 1.0e-3
polarity = -1

[[fluid.box]]
min = [0.05, 0.1, 0.03]
max = [0.11, 0.14, 0.09]
hydrostatic = false

[[solid]]
name = "tank"
min = [-0.03, -0.03, -0.03]
max = [0.19, 0.0, 0.15]
"#;

fn scene(sets: &[&str]) -> Loaded {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    froth::scene::load_str("vol.toml", SCENE, None, &sets).unwrap()
}

fn opts(out: &Path, force: bool) -> VolumeOptions {
    VolumeOptions { out: out.to_path_buf(), frames: None, force, quiet: true }
}

/// OpenVDB's `vdb_print` and a Python that imports `pyopenvdb`, or `None`
/// after reporting each one missing.
fn openvdb() -> Option<(PathBuf, PathBuf)> {
    let print = tools::program("vdb_print", "make deps installs libopenvdb-tools");
    let python = tools::python_with(&["pyopenvdb"], "make deps installs python3-openvdb");
    Some((print?, python?))
}

fn float<'a>(grids: &'a [AnyGrid], n: &str) -> &'a vdb::Grid<f32> {
    match grids.iter().find(|g| g.name() == n) {
        Some(AnyGrid::Float(g)) => g,
        _ => panic!("no float grid {n}"),
    }
}

#[test]
fn volume_writes_grids_openvdb_reads_with_froths_values() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene(&[]);
    common::sim(&l, &common::opts(dir.path(), None));
    let s = volume(&l, &opts(dir.path(), false)).unwrap();
    assert_eq!((s.frames_written, s.frames_skipped), (2, 0));
    let path = volume_path(dir.path(), &l.scene, 2);
    assert!(path.ends_with("volume/vol.0002.vdb"), "{}", path.display());
    let grids = vdb::read_file(&path).unwrap();
    let names: Vec<&str> = grids.iter().map(|g| g.name()).collect();
    assert_eq!(names, ["density_water", "density_ink", "density_oil", "velocity", "surface_polar", "surface_nonpolar"]);
    // Densities in 0..1, summing to the presence: 1 deep inside the water.
    let voxel = float(&grids, "density_water").voxel_size();
    let ijk = |p: [f64; 3]| p.map(|c| (c / voxel).round() as i32);
    let deep = ijk([0.03, 0.03, 0.06]);
    let sum: f32 =
        ["density_water", "density_ink", "density_oil"].iter().map(|n| float(&grids, n).get(deep).unwrap_or(0.0)).sum();
    // The presence there is the kernel sum of the settling liquid's
    // particles: 1 within a few percent, the spread of their density about
    // the rest density; 5% bounds it.
    assert!((sum - 1.0).abs() < 0.05, "presence deep in the water: {sum}");
    // Deep in the ink, 5 cm from the water, beyond the diffusion length
    // sqrt(2 (D / rho) t) = 1.1 cm at frame 2: ink alone, at the presence
    // (within the 5% above, and a margin for the diffusion's tail).
    let ink = float(&grids, "density_ink").get(ijk([0.13, 0.03, 0.06])).unwrap();
    assert!(ink > 0.9, "inside the ink: {ink}");
    // On the plane where two equal blocks meet, half and half by symmetry;
    // 0.2 for the particles' settling motion in two frames.
    let mixed = float(&grids, "density_ink").get(ijk([0.08, 0.03, 0.06])).unwrap();
    assert!((mixed - 0.5).abs() < 0.2, "where water and ink meet: {mixed}");
    for n in ["density_water", "density_ink", "density_oil"] {
        assert!(float(&grids, n).active().all(|(_, v)| v > 0.0 && v <= 1.0), "{n} out of 0..1");
    }
    let polar = float(&grids, "surface_polar");
    assert_eq!(polar.class(), GridClass::LevelSet);
    // The level sets' background is the band, 3 voxels (f32 round-off).
    let bg = polar.background();
    assert!((bg as f64 - 3.0 * voxel).abs() < 1e-6);
    if let Some((print, python)) = openvdb() {
        openvdb_agrees(&print, &python, &path, &grids, deep);
    }
}

/// `vdb_print` lists every grid of the file at `path` with its class and
/// voxel count; pyopenvdb reads froth's values at every active voxel of two
/// grids and at points deep inside (`deep`) and far outside the water.
fn openvdb_agrees(print: &Path, python: &Path, path: &Path, grids: &[AnyGrid], deep: [i32; 3]) {
    let out = Command::new(print).args(["-l", "-m"]).arg(path).output().unwrap();
    assert!(out.status.success(), "vdb_print: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for g in grids {
        let class = match g.class() {
            GridClass::FogVolume => "fog volume",
            GridClass::LevelSet => "level set",
            GridClass::Unknown => "unknown",
        };
        let block = text.split("Name: ").find(|b| b.starts_with(g.name())).unwrap_or_else(|| panic!("{text}"));
        assert!(block.contains(&format!("class: {class}")), "{}: {block}", g.name());
        let count = g.active_voxels().to_string();
        assert!(
            block.contains(&count) || block.contains(&group_digits(g.active_voxels())),
            "{} {count}: {block}",
            g.name()
        );
    }
    let probe = format!(
        r#"
import pyopenvdb as vdb, sys
grids = {{g.name: g for g in vdb.readAll("{path}")[0]}}
for name in ["density_ink", "surface_polar"]:
    g = grids[name]
    acc = g.getConstAccessor()
    n = 0; s = 0.0
    for it in g.citerOnValues():
        if it.count != 1: continue
        n += 1; s += float(it.value)
    print(name, n, repr(s))
acc = grids["surface_polar"].getConstAccessor()
print("deep", repr(float(acc.getValue(({d0}, {d1}, {d2})))))
print("far", repr(float(acc.getValue((1000, 1000, 1000)))))
print("vel", grids["velocity"].activeVoxelCount())
"#,
        path = path.display(),
        d0 = deep[0],
        d1 = deep[1],
        d2 = deep[2]
    );
    let out = Command::new(python).args(["-c", &probe]).output().unwrap();
    assert!(out.status.success(), "pyopenvdb: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    eprintln!("pyopenvdb:\n{text}");
    for name in ["density_ink", "surface_polar"] {
        let line = text.lines().find(|l| l.starts_with(name)).unwrap();
        let mut w = line.split_whitespace().skip(1);
        let n: u64 = w.next().unwrap().parse().unwrap();
        let sum: f64 = w.next().unwrap().parse().unwrap();
        let g = float(grids, name);
        let ours: f64 = g.active().map(|(_, v)| v as f64).sum();
        assert_eq!(n, g.active_voxels(), "{name}: active voxels");
        // The same f32 values summed in f64 in another order: round-off.
        assert!((sum - ours).abs() <= 1e-9 * ours.abs().max(1.0), "{name}: sum {sum} against {ours}");
    }
    let value =
        |key: &str| -> f64 { text.lines().find(|l| l.starts_with(key)).unwrap()[key.len()..].trim().parse().unwrap() };
    let bg = float(grids, "surface_polar").background() as f64;
    assert_eq!(value("deep"), -bg, "inside the water, beyond the band: -background");
    assert_eq!(value("far"), bg, "far outside: +background");
    let vel = grids.iter().find(|g| g.name() == "velocity").unwrap();
    assert_eq!(value("vel") as u64, vel.active_voxels());
}

/// `vdb_print` may group digits ("12,345").
fn group_digits(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The level set `g` at world point `p`, trilinear between the voxel
/// centres around it; `None` where a corner is outside the narrow band.
fn trilinear(g: &vdb::Grid<f32>, p: [f64; 3]) -> Option<f64> {
    let h = g.voxel_size();
    let t = g.translation();
    let x: [f64; 3] = std::array::from_fn(|a| (p[a] - t[a]) / h);
    let i = x.map(|c| c.floor() as i32);
    let f: [f64; 3] = std::array::from_fn(|a| x[a] - i[a] as f64);
    let mut v = 0.0;
    for c in 0..8 {
        let o = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
        let w: f64 = (0..3).map(|a| if o[a] == 1 { f[a] } else { 1.0 - f[a] }).product();
        v += w * g.get([i[0] + o[0], i[1] + o[1], i[2] + o[2]])? as f64;
    }
    Some(v)
}

/// The level set's zero crossing against `froth surface`'s mesh: each
/// vertex, where the grid is interpolated trilinearly, reads within half a
/// voxel of zero (the requirement: a renderer given both sees them agree
/// to below the volume's resolution).
#[test]
fn level_set_zero_crossing_lies_on_the_surface_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene(&[]);
    common::sim(&l, &common::opts(dir.path(), None));
    volume(&l, &opts(dir.path(), false)).unwrap();
    surface(&l, &SurfaceOptions { out: dir.path().to_path_buf(), frames: None, force: false, quiet: true }).unwrap();
    let vdbf = volume_path(dir.path(), &l.scene, 2);
    let grids = vdb::read_file(&vdbf).unwrap();
    let ov = openvdb();
    for group in ["polar", "nonpolar"] {
        let obj = dir.path().join(format!("surface/{group}.0002.obj"));
        // froth's own reader first.
        let g = float(&grids, &format!("surface_{group}"));
        let h = g.voxel_size();
        let text = std::fs::read_to_string(&obj).unwrap();
        let vertices: Vec<[f64; 3]> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect();
        let values: Vec<f64> = vertices.iter().map(|p| trilinear(g, *p).expect("a mesh vertex in the band")).collect();
        let worst = tools::finite_max(values.iter().map(|v| v.abs() / h));
        eprintln!("{group}: {} mesh vertices, level set at most {worst:.3} voxels from zero", vertices.len());
        assert!(vertices.len() > 100, "{group}: {} vertices", vertices.len());
        assert!(worst < 0.5, "{group}: {worst} voxels");
        if let Some((_, python)) = &ov {
            let (n, worst) = openvdb_zero_crossing(python, &vdbf, &obj, group);
            assert_eq!(n, vertices.len(), "{group}: vertices read by the script");
            assert!(worst < 0.5, "{group}: {worst} voxels by pyopenvdb");
        }
    }
}

/// pyopenvdb's reading of the level set `surface_<group>` in `vdbf` at the
/// vertices of `obj`: their count and the largest |value| in voxels.
fn openvdb_zero_crossing(python: &Path, vdbf: &Path, obj: &Path, group: &str) -> (usize, f64) {
    let script = format!(
        r#"
import pyopenvdb as vdb, math
g = vdb.read("{vdbf}", "surface_{group}")
acc = g.getConstAccessor()
h = g.transform.voxelSize()[0]
worst = 0.0; n = 0
for line in open("{obj}"):
    if not line.startswith("v "): continue
    x, y, z = (float(c) / h for c in line.split()[1:4])
    i, j, k = math.floor(x), math.floor(y), math.floor(z)
    fx, fy, fz = x - i, y - j, z - k
    v = 0.0
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                w = (fx if a else 1 - fx) * (fy if b else 1 - fy) * (fz if c else 1 - fz)
                v += w * acc.getValue((i + a, j + b, k + c))
    worst = max(worst, abs(v) / h); n += 1
print(n, worst)
"#,
        vdbf = vdbf.display(),
        obj = obj.display()
    );
    let out = Command::new(python).args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "pyopenvdb: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let mut w = text.split_whitespace();
    let n: usize = w.next().unwrap().parse().unwrap();
    let worst: f64 = w.next().unwrap().parse().unwrap();
    assert!(worst.is_finite(), "{group}: pyopenvdb read {worst}");
    (n, worst)
}

#[test]
fn volume_skips_up_to_date_frames_and_forces_and_names_a_missing_cache() {
    let dir = tempfile::tempdir().unwrap();
    let l = scene(&["volume.surface=false"]);
    let err = volume(&l, &opts(dir.path(), false)).unwrap_err().to_string();
    assert!(err.contains("fluid.0001.ply") && err.contains("froth simulate"), "{err}");
    common::sim(&l, &common::opts(dir.path(), None));
    let first = volume(&l, &opts(dir.path(), false)).unwrap();
    assert_eq!(first.frames_written, 2);
    let bytes = std::fs::read(volume_path(dir.path(), &l.scene, 1)).unwrap();
    let again = volume(&l, &opts(dir.path(), false)).unwrap();
    assert_eq!((again.frames_written, again.frames_skipped), (0, 2));
    let forced = volume(&l, &opts(dir.path(), true)).unwrap();
    assert_eq!(forced.frames_written, 2);
    assert_eq!(std::fs::read(volume_path(dir.path(), &l.scene, 1)).unwrap(), bytes, "same bytes when redone");
    // Other settings: the frames are redone, not skipped.
    let half = scene(&["volume.surface=false", "volume.half=true"]);
    let redo = volume(&half, &opts(dir.path(), false)).unwrap();
    assert_eq!(redo.frames_written, 2);
    // Same bytes at one and two threads.
    let one = tempfile::tempdir().unwrap();
    common::sim(&l, &common::opts(one.path(), None));
    common::with_threads(1, || volume(&l, &opts(one.path(), false)).unwrap());
    assert_eq!(std::fs::read(volume_path(one.path(), &l.scene, 2)).unwrap(), {
        volume(&l, &opts(dir.path(), true)).unwrap();
        std::fs::read(volume_path(dir.path(), &l.scene, 2)).unwrap()
    });
}

#[test]
fn vdb_rs_reads_the_stages_float_grids() {
    // A Blender-style reader (vdb-rs 0.6: floats only, see tests/vdb.rs).
    let dir = tempfile::tempdir().unwrap();
    let l = scene(&["volume.velocity=false"]);
    common::sim(&l, &common::opts(dir.path(), Some((1, 1))));
    volume(&l, &VolumeOptions { out: dir.path().to_path_buf(), frames: Some((1, 1)), force: false, quiet: true })
        .unwrap();
    let path = volume_path(dir.path(), &l.scene, 1);
    let ours = vdb::read_file(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut r = vdb_rs::VdbReader::new(std::io::Cursor::new(&bytes[..])).unwrap();
    for g in &ours {
        let AnyGrid::Float(g) = g else { panic!("{} is not a float grid", g.name()) };
        let got = r.read_grid::<f32>(g.name()).unwrap();
        let mut n = 0u64;
        for n5 in &got.tree.root_nodes {
            for n4 in n5.nodes.values() {
                for leaf in n4.nodes.values() {
                    let o = [leaf.origin.x, leaf.origin.y, leaf.origin.z];
                    for s in 0..512 {
                        if leaf.value_mask[s] {
                            let p = [o[0] + (s as i32 >> 6), o[1] + ((s as i32 >> 3) & 7), o[2] + (s as i32 & 7)];
                            assert_eq!(Some(leaf.buffer[s]), g.get(p), "{} {p:?}", g.name());
                            n += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(n, g.active_voxels(), "{}", g.name());
    }
}

#[test]
fn two_drops_a_kilometre_apart_make_a_small_file() {
    // Unbounded scenes: only the 8^3 blocks the liquid reaches exist, so
    // two drops 1 km apart cost what two drops cost.
    let blob = |c: [f64; 3]| -> Vec<[f64; 3]> {
        let mut x = Vec::new();
        for i in -3..=3 {
            for j in -3..=3 {
                for k in -3..=3 {
                    x.push([c[0] + i as f64 * 0.01, c[1] + j as f64 * 0.01, c[2] + k as f64 * 0.01]);
                }
            }
        }
        x
    };
    let mut x = blob([0.0, 0.0, 0.0]);
    x.extend(blob([1000.0, -3.0, 500.0]));
    let n = x.len();
    let input = froth::surface::Input {
        x,
        v: vec![[0.0; 3]; n],
        spacing: 0.01,
        materials: vec!["polar".into()],
        share: vec![1.0; n],
        fluids: vec!["water".into()],
        fractions: vec![1.0; n],
        walls: Vec::new(),
    };
    let p = froth::volume::Params {
        voxel: 0.01,
        radius: 0.02,
        threshold: 0.5,
        smoothing: 0,
        smoothing_radius: 0.03,
        band: 3.0,
        cutoff: 1e-4,
        density: true,
        surface: true,
        velocity: true,
    };
    let grids = froth::volume::grids(&input, &[("polar".into(), vec![1.0; n])], &p);
    let one = froth::volume::grids(
        &froth::surface::Input { x: input.x[..n / 2].to_vec(), ..input.clone() },
        &[("polar".into(), vec![1.0; n / 2])],
        &p,
    );
    for (a, b) in grids.iter().zip(&one) {
        assert_eq!(a.active_voxels(), 2 * b.active_voxels(), "{}", a.name());
    }
    let mut file = std::io::Cursor::new(Vec::new());
    vdb::write(&mut file, &grids, &vdb::WriteOptions::default()).unwrap();
    let bytes = file.into_inner();
    // Most of it is the eight 4096^3 top nodes the drop at the origin
    // straddles (two 4 KB masks each); a dense grid would be 10^15 voxels.
    eprintln!("two drops 1 km apart: {} bytes", bytes.len());
    // Measured 300,937 bytes: what two drops cost, where a grid spanning
    // the kilometre would not fit on any disk.
    assert!(bytes.len() < 400_000, "{} bytes", bytes.len());
    assert_eq!(vdb::read(&bytes).unwrap().len(), grids.len());
}
