//! Writing .vdb files: froth's writer against OpenVDB's own, in one run.
//!
//! `cargo bench --bench vdb`: a 256^3-equivalent sparse grid, the narrow
//! band (3 voxels) of a sphere of radius 120 voxels centred in a 256^3 box
//! (about 1.1 million active voxels), written with froth's writer (zip, and
//! uncompressed) and, as the baseline, the same sphere made by
//! `pyopenvdb.createLevelSetSphere` and written by `pyopenvdb.write`
//! (OpenVDB 10's default compression), both timed to a file in the same run.
//! Each time is the fastest of 5 writes; MB/s is file bytes per second.
//! The Python is found as the tests find it (tests/common/tools.rs:
//! `FROTH_PYTHON`, default Debian's). The times also go to
//! `target/bench/vdb.json`, from which `make bench` writes the ratios into
//! docs/performance.md.

#[allow(dead_code)]
#[path = "../tests/common/tools.rs"]
mod tools;

use froth::formats::vdb::{self, AnyGrid, Grid, GridClass, WriteOptions};
use std::process::Command;
use std::time::{Duration, Instant};

/// Where the times go for benches/ratios.py.
const RESULTS: &str = "target/bench/vdb.json";

const N: i32 = 256;
const RADIUS: f64 = 120.0;
const HALF_WIDTH: f64 = 3.0;
const VOXEL: f64 = 0.01;
const REPEAT: usize = 5;

fn sphere() -> Grid<f32> {
    let bg = (HALF_WIDTH * VOXEL) as f32;
    let mut g = Grid::new("surface", GridClass::LevelSet, VOXEL, bg);
    let c = N as f64 / 2.0;
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let r = ((i as f64 - c).powi(2) + (j as f64 - c).powi(2) + (k as f64 - c).powi(2)).sqrt();
                let d = (r - RADIUS) * VOXEL;
                if d.abs() < HALF_WIDTH * VOXEL {
                    g.set([i, j, k], d as f32);
                }
            }
        }
    }
    g
}

fn best(mut f: impl FnMut()) -> Duration {
    (0..REPEAT)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .expect("REPEAT > 0")
}

fn main() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let grid = sphere();
    let voxels = grid.active_voxels();
    let grids = vec![AnyGrid::from(grid)];
    println!("sphere narrow band in a {N}^3 box: {voxels} active voxels");
    println!("| writer | time | file | MB/s | million voxels/s |");
    println!("|---|---|---|---|---|");
    let mut ours = Vec::new();
    for (name, zip) in [("froth, zip", true), ("froth, uncompressed", false)] {
        let path = dir.path().join(format!("froth_{zip}.vdb"));
        let opts = WriteOptions { zip, half: false };
        let t = best(|| vdb::write_file(&path, &grids, &opts).expect("write"));
        let bytes = std::fs::metadata(&path).expect("written").len();
        report(name, t, bytes, voxels);
        ours.push((t.as_secs_f64(), bytes));
    }
    // The baseline: OpenVDB itself, timed inside Python around the write
    // only (the sphere is made before the clock starts).
    let path = dir.path().join("openvdb.vdb");
    let script = format!(
        r#"
import pyopenvdb as vdb, time
c = {n} / 2.0 * {voxel}
g = vdb.createLevelSetSphere(radius={radius} * {voxel}, center=(c, c, c), voxelSize={voxel}, halfWidth={hw})
g.name = "surface"
best = 1e9
for _ in range({repeat}):
    t = time.perf_counter()
    vdb.write("{path}", grids=[g])
    best = min(best, time.perf_counter() - t)
print(best, g.activeVoxelCount())
"#,
        n = N,
        voxel = VOXEL,
        radius = RADIUS,
        hw = HALF_WIDTH,
        repeat = REPEAT,
        path = path.display()
    );
    let baseline = tools::python_with(&["pyopenvdb"], "make deps installs python3-openvdb").and_then(|py| {
        let out = Command::new(py).args(["-c", &script]).output().ok().filter(|o| o.status.success())?;
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let mut w = text.split_whitespace();
        let secs: f64 = w.next()?.parse().ok()?;
        let theirs: u64 = w.next()?.parse().ok()?;
        Some((secs, theirs, std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0)))
    });
    match baseline {
        Some((secs, theirs, bytes)) => {
            report("OpenVDB 10 (pyopenvdb.write)", Duration::from_secs_f64(secs), bytes, theirs);
            println!();
            println!(
                "froth zip / OpenVDB time: {:.2}; uncompressed: {:.2} (OpenVDB's sphere has {theirs} voxels)",
                ours[0].0 / secs,
                ours[1].0 / secs
            );
            write_results(voxels, &ours, Some((secs, bytes, theirs)));
        }
        None => {
            println!("(no OpenVDB baseline: pyopenvdb did not run)");
            write_results(voxels, &ours, None);
        }
    }
}

/// The times as JSON for benches/ratios.py: seconds and bytes per writer.
fn write_results(voxels: u64, ours: &[(f64, u64)], openvdb: Option<(f64, u64, u64)>) {
    let entry = |name: &str, secs: f64, bytes: u64, n: u64| {
        format!("    \"{name}\": {{\"seconds\": {secs:e}, \"bytes\": {bytes}, \"voxels\": {n}}}")
    };
    let mut entries =
        vec![entry("froth_zip", ours[0].0, ours[0].1, voxels), entry("froth_raw", ours[1].0, ours[1].1, voxels)];
    if let Some((secs, bytes, n)) = openvdb {
        entries.push(entry("openvdb", secs, bytes, n));
    }
    let json = format!("{{\n{}\n}}\n", entries.join(",\n"));
    let path = std::path::Path::new(RESULTS);
    let written = std::fs::create_dir_all(path.parent().expect("a folder")).and_then(|()| std::fs::write(path, json));
    match written {
        Ok(()) => println!("times written to {RESULTS}"),
        Err(e) => println!("cannot write {RESULTS}: {e}"),
    }
}

fn report(name: &str, t: Duration, bytes: u64, voxels: u64) {
    let s = t.as_secs_f64();
    println!(
        "| {name} | {:.1} ms | {:.2} MB | {:.0} | {:.1} |",
        s * 1e3,
        bytes as f64 / 1e6,
        bytes as f64 / 1e6 / s,
        voxels as f64 / 1e6 / s
    );
}
