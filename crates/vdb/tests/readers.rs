//! What the crate writes, read back by other readers: its own reader, the
//! Rust crate `vdb-rs` 0.6 (float grids only) and OpenVDB's `vdb_print`
//! when it is on `PATH`. A missing `vdb_print` prints `skipped: vdb_print
//! not found`, and the test goes on with the other checks; with
//! `FROTH_REQUIRE_TOOLS=1` (as `make test` sets it) it fails instead.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;

use froth_vdb::{AnyGrid, Grid, GridClass, WriteOptions};

const ALL_OPTIONS: [WriteOptions; 4] = [
    WriteOptions { zip: true, half: false },
    WriteOptions { zip: false, half: false },
    WriteOptions { zip: true, half: true },
    WriteOptions { zip: false, half: true },
];

/// A fog ball, a level-set ball (3-voxel band, two root children apart),
/// and a vector field with a translation.
fn sample() -> Vec<AnyGrid> {
    let dx = 0.05;
    let mut fog = Grid::new("density", GridClass::FogVolume, dx, 0.0f32);
    let mut sdf = Grid::new("surface", GridClass::LevelSet, dx, 3.0 * dx as f32);
    let mut vel = Grid::new("vel", GridClass::Unknown, dx, [0.0f32; 3]).with_translation([0.5, -1.0, 2.0]);
    for i in -12..=12 {
        for j in -12..=12 {
            for k in -12..=12 {
                let r = ((i * i + j * j + k * k) as f64).sqrt();
                if r < 10.0 {
                    fog.set([i, j, k], (1.0 - r / 10.0) as f32);
                    vel.set([i, j, k], [-j as f32, i as f32, 0.25]);
                }
                let d = (r - 8.0) * dx;
                if d.abs() < 3.0 * dx {
                    sdf.set([i, j, k], d as f32);
                    sdf.set([i + 5000, j, k], d as f32);
                }
            }
        }
    }
    vec![fog.into(), sdf.into(), vel.into()]
}

fn bytes(grids: &[AnyGrid], opts: WriteOptions) -> Vec<u8> {
    let mut c = Cursor::new(Vec::new());
    froth_vdb::write(&mut c, grids, &opts).unwrap();
    c.into_inner()
}

fn half(g: &Grid<f32>) -> Grid<f32> {
    let h = |v: f32| froth_vdb::f16_to_f32(froth_vdb::f32_to_f16(v));
    let mut out = Grid::new(g.name(), g.class(), g.voxel_size(), h(g.background())).with_translation(g.translation());
    g.active().for_each(|(p, v)| out.set(p, h(v)));
    out
}

#[test]
fn own_reader_reads_back_every_option() {
    let grids = sample();
    for opts in ALL_OPTIONS {
        let back = froth_vdb::read(&bytes(&grids, opts)).unwrap();
        assert_eq!(back.len(), grids.len());
        for (a, b) in grids.iter().zip(&back) {
            assert_eq!((a.name(), a.class(), a.active_voxels()), (b.name(), b.class(), b.active_voxels()));
        }
        if !opts.half {
            assert_eq!(back, grids, "{opts:?}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.vdb");
    froth_vdb::write_file_with(&path, &grids, &WriteOptions::default(), "me 1", &[("frame", "7")]).unwrap();
    let meta = froth_vdb::read_file_metadata(&path).unwrap();
    assert_eq!(meta, [("creator".to_string(), "me 1".to_string()), ("frame".to_string(), "7".to_string())]);
    assert_eq!(froth_vdb::read_file(&path).unwrap(), grids);
}

#[test]
fn vdb_rs_reads_the_float_grids() {
    let grids: Vec<AnyGrid> = sample().into_iter().filter(|g| matches!(g, AnyGrid::Float(_))).collect();
    for opts in ALL_OPTIONS {
        let b = bytes(&grids, opts);
        let mut r = vdb_rs::VdbReader::new(Cursor::new(&b[..])).unwrap();
        for g in &grids {
            let AnyGrid::Float(g) = g else { unreachable!() };
            let want = if opts.half { half(g) } else { g.clone() };
            let got = r.read_grid::<f32>(g.name()).unwrap();
            assert_eq!(got.descriptor.voxel_count().unwrap(), g.active_voxels() as i64, "{opts:?}");
            let mut n = 0;
            for n5 in &got.tree.root_nodes {
                for n4 in n5.nodes.values() {
                    for leaf in n4.nodes.values() {
                        let o = [leaf.origin.x, leaf.origin.y, leaf.origin.z];
                        for s in (0..512).filter(|&s| leaf.value_mask[s]) {
                            let p = [o[0] + (s as i32 >> 6), o[1] + ((s as i32 >> 3) & 7), o[2] + (s as i32 & 7)];
                            assert_eq!(Some(leaf.buffer[s]), want.get(p), "{} {p:?} {opts:?}", g.name());
                            n += 1;
                        }
                    }
                }
            }
            assert_eq!(n, g.active_voxels());
        }
    }
}

/// `name` on `PATH`; `None` after printing `skipped: ...`, or a failure
/// under `FROTH_REQUIRE_TOOLS=1`.
fn program(name: &str, hint: &str) -> Option<PathBuf> {
    let found =
        std::env::var_os("PATH").and_then(|p| std::env::split_paths(&p).map(|d| d.join(name)).find(|p| p.is_file()));
    if found.is_none() {
        let required = std::env::var("FROTH_REQUIRE_TOOLS").is_ok_and(|v| v == "1");
        assert!(!required, "{name} not found ({hint}); FROTH_REQUIRE_TOOLS=1 requires it");
        eprintln!("skipped: {name} not found ({hint})");
    }
    found
}

fn vdb_print(program: &Path, path: &Path) -> String {
    let out = Command::new(program).args(["-l", "-m"]).arg(path).output().unwrap();
    assert!(out.status.success(), "vdb_print: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn vdb_print_reads_every_grid() {
    let grids = sample();
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<(PathBuf, WriteOptions)> = ALL_OPTIONS
        .iter()
        .enumerate()
        .map(|(i, opts)| {
            let path = dir.path().join(format!("sample.{i}.vdb"));
            froth_vdb::write_file(&path, &grids, opts).unwrap();
            (path, *opts)
        })
        .collect();
    // The files are written and read back whether or not vdb_print is there.
    for (path, opts) in &files {
        assert_eq!(froth_vdb::read_file(path).unwrap().len(), grids.len(), "{opts:?}");
    }
    if let Some(print) = program("vdb_print", "OpenVDB's tools, Debian's libopenvdb-tools") {
        for (path, opts) in &files {
            check_vdb_print(&vdb_print(&print, path), &grids, *opts);
        }
    }
}

fn check_vdb_print(out: &str, grids: &[AnyGrid], opts: WriteOptions) {
    assert!(out.starts_with("VDB version: 10.0/224"), "{out}");
    for g in grids {
        let start = out.find(&format!("Name: {}\n", g.name())).unwrap_or_else(|| panic!("{opts:?}: {out}"));
        let section = &out[start..];
        let count = section.lines().find_map(|l| l.trim().strip_prefix("Number of active voxels:")).unwrap();
        assert_eq!(count.trim().replace(',', "").parse::<u64>().unwrap(), g.active_voxels(), "{section}");
    }
}
