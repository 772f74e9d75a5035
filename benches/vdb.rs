//! Writing .vdb files: froth's writer against OpenVDB's own, in one run.
//!
//! `cargo bench --bench vdb`: a 256^3-equivalent sparse grid, the narrow
//! band (3 voxels) of a sphere of radius 120 voxels centred in a 256^3 box
//! (about 1.1 million active voxels), written with froth's writer (zip, and
//! uncompressed) and, as the baseline, the same sphere made by
//! `pyopenvdb.createLevelSetSphere` and written by `pyopenvdb.write`
//! (OpenVDB 10's default compression), both timed to a file in the same run.
//! Each time is the fastest of 5 writes; MB/s is file bytes per second.

use froth::formats::vdb::{self, AnyGrid, Grid, GridClass, WriteOptions};
use std::process::Command;
use std::time::{Duration, Instant};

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
        ours.push(t);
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
    match Command::new("/usr/bin/python3").args(["-c", &script]).output() {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            let mut w = text.split_whitespace();
            let secs: f64 = w.next().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
            let theirs: u64 = w.next().and_then(|s| s.parse().ok()).unwrap_or(0);
            let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            let t = Duration::from_secs_f64(secs);
            report("OpenVDB 10 (pyopenvdb.write)", t, bytes, theirs);
            println!();
            println!(
                "froth zip / OpenVDB time: {:.2}; uncompressed: {:.2} (OpenVDB's sphere has {theirs} voxels)",
                ours[0].as_secs_f64() / secs,
                ours[1].as_secs_f64() / secs
            );
        }
        _ => println!("(pyopenvdb missing: `make deps` installs python3-openvdb; no baseline)"),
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
