//! The `.vdb` writer checked against our own reader (randomized round trips),
//! vdb-rs 0.6 (float grids) and OpenVDB 10 itself (`vdb_print`, and
//! `pyopenvdb` in the tests' Python, which `make deps` installs), plus
//! truncated and foreign files and byte-for-byte determinism.

mod common;

use common::tools;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use froth::formats::vdb::{self, f16_to_f32, f32_to_f16, AnyGrid, Grid, GridClass, Value, VdbError, WriteOptions};

const ALL_OPTIONS: [WriteOptions; 4] = [
    WriteOptions { zip: true, half: false },
    WriteOptions { zip: false, half: false },
    WriteOptions { zip: true, half: true },
    WriteOptions { zip: false, half: true },
];

/// splitmix64: a small deterministic PRNG for the property tests.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % (hi - lo + 1) as u64) as i64
    }
    fn f32(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit() as f32
    }
}

fn to_bytes(grids: &[AnyGrid], opts: WriteOptions) -> Vec<u8> {
    let mut c = Cursor::new(Vec::new());
    vdb::write(&mut c, grids, &opts).unwrap();
    c.into_inner()
}

/// A cluster centre: near the origin, around ±1e6, or near the i32 limits
/// (per axis), so that grids have negative coordinates and several root
/// children far apart.
fn centre(rng: &mut Rng) -> [i64; 3] {
    [0; 3].map(|_: i64| match rng.range(0, 5) {
        0 | 1 => rng.range(-60, 60),
        2 => 1_000_000 + rng.range(-5000, 5000),
        3 => -1_000_000 + rng.range(-5000, 5000),
        4 => i32::MAX as i64 - rng.range(0, 300),
        _ => i32::MIN as i64 + rng.range(0, 300),
    })
}

fn random_voxels(rng: &mut Rng, mut f: impl FnMut([i32; 3], &mut Rng)) {
    for _ in 0..rng.range(1, 4) {
        let c = centre(rng);
        let spread = rng.range(1, 40);
        for _ in 0..rng.range(1, 400) {
            let p = c.map(|x| (x + rng.range(-spread, spread)).clamp(i32::MIN as i64, i32::MAX as i64) as i32);
            f(p, rng);
        }
    }
}

fn translation(rng: &mut Rng) -> [f64; 3] {
    if rng.range(0, 1) == 0 {
        [0.0; 3]
    } else {
        [rng.unit() - 0.5, 10.0 * rng.unit(), -3.0]
    }
}

/// A few grids of every kind, with random sparse voxels.
fn random_grids(seed: u64) -> Vec<AnyGrid> {
    let mut rng = Rng(seed);
    let dx = 0.01 + rng.unit() * 0.2;
    let mut fog = Grid::new("density", GridClass::FogVolume, dx, 0.0f32).with_translation(translation(&mut rng));
    random_voxels(&mut rng, |p, r| fog.set(p, r.f32(1e-4, 1.0)));
    let bg = 3.0 * dx as f32;
    let mut ls = Grid::new("surface", GridClass::LevelSet, dx, bg).with_translation(translation(&mut rng));
    random_voxels(&mut rng, |p, r| ls.set(p, r.f32(-bg, bg)));
    let vbg = [rng.f32(-1.0, 1.0), 0.0, 2.5];
    let mut vel = Grid::new("vel", GridClass::Unknown, dx, vbg);
    random_voxels(&mut rng, |p, r| vel.set(p, [r.f32(-5.0, 5.0), r.f32(-5.0, 5.0), r.f32(-1e-3, 1e-3)]));
    let mut vfog = Grid::new("vfog", GridClass::FogVolume, dx, [0.0f32; 3]);
    random_voxels(&mut rng, |p, r| vfog.set(p, [r.f32(0.0, 1.0); 3]));
    let empty = Grid::new("empty", GridClass::LevelSet, dx, 0.5f32);
    let mut single = Grid::new("single", GridClass::FogVolume, dx, 0.0f32);
    single.set([rng.range(-9, 9) as i32, -1, i32::MIN], 0.75);
    vec![fog.into(), ls.into(), vel.into(), vfog.into(), empty.into(), single.into()]
}

fn half<T: Value>(v: T) -> T {
    T::from_comps(|i| f16_to_f32(f32_to_f16(v.comps()[i])))
}

/// What reading back a half file must give: every value and the non-fog
/// background rounded to half, the rest unchanged.
fn halved<T: Value>(g: &Grid<T>) -> Grid<T> {
    let bg = if g.class() == GridClass::FogVolume { T::ZERO } else { half(g.background()) };
    let mut h = Grid::new(g.name(), g.class(), g.voxel_size(), bg).with_translation(g.translation());
    for (p, v) in g.active() {
        h.set(p, half(v));
    }
    h
}

fn close_in_half<T: Value>(a: &Grid<T>, b: &Grid<T>) {
    let bv: Vec<_> = b.active().collect();
    let av: Vec<_> = a.active().collect();
    assert_eq!(av.len(), bv.len());
    for ((pa, va), (pb, vb)) in av.iter().zip(&bv) {
        assert_eq!(pa, pb);
        for (x, y) in va.comps().iter().zip(vb.comps()) {
            assert!((x - y).abs() <= x.abs() * 2f32.powi(-11) + 2f32.powi(-25), "{pa:?}: {x} -> {y}");
        }
    }
}

#[test]
fn random_grids_round_trip_through_our_reader() {
    for seed in 0..24 {
        let grids = random_grids(seed);
        for opts in ALL_OPTIONS {
            let bytes = to_bytes(&grids, opts);
            let back = vdb::read(&bytes).unwrap();
            assert_eq!(back.len(), grids.len());
            if !opts.half {
                assert_eq!(back, grids, "seed {seed} {opts:?}");
                continue;
            }
            for (g, b) in grids.iter().zip(&back) {
                match (g, b) {
                    (AnyGrid::Float(g), AnyGrid::Float(b)) => {
                        assert_eq!(&halved(g), b, "seed {seed} {opts:?} {}", g.name());
                        close_in_half(g, b);
                    }
                    (AnyGrid::Vec3(g), AnyGrid::Vec3(b)) => {
                        assert_eq!(&halved(g), b, "seed {seed} {opts:?} {}", g.name());
                        close_in_half(g, b);
                    }
                    _ => panic!("grid kind changed"),
                }
            }
        }
    }
}

#[test]
fn files_are_deterministic() {
    let grids = random_grids(7);
    for opts in ALL_OPTIONS {
        assert_eq!(to_bytes(&grids, opts), to_bytes(&grids, opts));
    }
    // The same voxels set in another order give the same bytes.
    let AnyGrid::Float(fog) = &grids[0] else { panic!() };
    let mut rev = Grid::new(fog.name(), fog.class(), fog.voxel_size(), 0.0f32).with_translation(fog.translation());
    let voxels: Vec<_> = fog.active().collect();
    voxels.iter().rev().for_each(|&(p, v)| rev.set(p, v));
    let opts = WriteOptions::default();
    assert_eq!(to_bytes(&[fog.clone().into()], opts), to_bytes(&[rev.clone().into()], opts));
    // Different content, different UUID (bytes 21..57).
    rev.set([1, 2, 3], 0.5);
    let (a, b) = (to_bytes(&[fog.clone().into()], opts), to_bytes(&[rev.into()], opts));
    assert_ne!(a[21..57], b[21..57]);
    assert!(a[21..57].iter().all(|c| c.is_ascii_hexdigit() || *c == b'-'));
    // write_file: same bytes as write, read back by read_file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("density.0001.vdb");
    vdb::write_file(&path, &grids, &opts).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), to_bytes(&grids, opts));
    assert_eq!(vdb::read_file(&path).unwrap(), grids);
    // Extra file metadata: read back from the header alone, part of the UUID.
    let meta = [("froth_volume_hash", "abc123"), ("froth_frame", "7")];
    let p2 = dir.path().join("density.0002.vdb");
    vdb::write_file_with(&p2, &grids, &opts, &meta).unwrap();
    let got = vdb::read_file_metadata(&p2).unwrap();
    let creator = format!("froth {}", env!("CARGO_PKG_VERSION"));
    let want: Vec<(String, String)> =
        [("creator", creator.as_str()), ("froth_frame", "7"), ("froth_volume_hash", "abc123")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    assert_eq!(got, want);
    assert_eq!(vdb::read_file(&p2).unwrap(), grids);
    assert_ne!(std::fs::read(&p2).unwrap()[21..57], std::fs::read(&path).unwrap()[21..57]);
    for bad in [[("creator", "x")], [("", "x")]] {
        assert!(vdb::write_file_with(&p2, &grids, &opts, &bad).is_err());
    }
    assert!(vdb::read_file_metadata(&dir.path().join("none.vdb")).is_err());
    let missing = vdb::read_file(&dir.path().join("none.vdb")).unwrap_err();
    assert!(matches!(missing, VdbError::Io { .. }) && missing.to_string().contains("none.vdb"), "{missing}");
}

// ---------------------------------------------------------------- foreign and broken files

fn find(hay: &[u8], needle: &[u8]) -> usize {
    hay.windows(needle.len()).position(|w| w == needle).unwrap()
}

#[test]
fn truncated_and_foreign_files_give_errors() {
    let mut fog = Grid::new("density", GridClass::FogVolume, 0.1, 0.0f32);
    let mut ls = Grid::new("surface", GridClass::LevelSet, 0.1, 0.3f32);
    let mut vel = Grid::new("vel", GridClass::Unknown, 0.1, [0.0f32; 3]);
    for i in -10..10 {
        fog.set([i, 2 * i, 5000 - i], 0.5);
        ls.set([i * 300, 0, -i], i as f32 * 0.01);
        vel.set([0, i, 0], [i as f32, 1.0, 2.0]);
    }
    let grids: Vec<AnyGrid> = vec![fog.into(), ls.into(), vel.into()];
    for opts in ALL_OPTIONS {
        let bytes = to_bytes(&grids, opts);
        assert_eq!(vdb::read(&bytes).unwrap().len(), 3);
        // Every cut point in the first 4 KB (header, descriptor, metadata,
        // transform, root, first node masks) and the last 2 KB (leaf
        // buffers, end), and a spread of offsets between.
        let len = bytes.len();
        let cuts: Vec<usize> =
            (0..4096).chain((4096..len - 2048).step_by(61.max(len / 300))).chain(len - 2048..len).collect();
        for n in cuts {
            let e = vdb::read(&bytes[..n]).expect_err("a truncated file was read");
            assert!(
                matches!(e, VdbError::Truncated { .. } | VdbError::OffsetPastEnd { .. } | VdbError::NotVdb),
                "cut at {n}: {e}"
            );
        }
        // Bytes flipped anywhere: errors or (lucky) grids, never a panic.
        let mut rng = Rng(opts.zip as u64 * 2 + opts.half as u64);
        for _ in 0..if opts.zip { 1000 } else { 200 } {
            let mut b = bytes.clone();
            for _ in 0..rng.range(1, 4) {
                let i = rng.range(0, b.len() as i64 - 1) as usize;
                b[i] ^= 1 << rng.range(0, 7);
            }
            let _ = vdb::read(&b);
        }
    }
    let bytes = to_bytes(&grids, WriteOptions::default());
    let not_vdb = |b: &[u8]| matches!(vdb::read(b), Err(VdbError::NotVdb));
    assert!(not_vdb(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10\0\0\0\x10\x08\x06\0\0\0"));
    assert!(not_vdb(b""));
    assert!(not_vdb(b"ply\nformat binary_little_endian 1.0\n"));
    assert_eq!(VdbError::NotVdb.to_string(), "not a .vdb file (wrong magic number)");
    let mut rng = Rng(99);
    for len in 0..2000 {
        let mut b: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        let _ = vdb::read(&b);
        // And random bytes behind a genuine header.
        if len > 60 {
            b[..57].copy_from_slice(&bytes[..57]);
            assert!(vdb::read(&b).is_err());
        }
    }
    for version in [219u32, 221, 225] {
        let mut b = bytes.clone();
        b[8..12].copy_from_slice(&version.to_le_bytes());
        let e = vdb::read(&b).unwrap_err();
        assert!(matches!(e, VdbError::UnsupportedVersion(v) if v == version), "{e}");
        assert!(e.to_string().contains(&version.to_string()));
    }
    // Blosc in the first grid's compression flags (at grid_pos, right after
    // the type name, the empty parent and the three offsets).
    let t = find(&bytes, b"Tree_float_5_4_3") + 16 + 4;
    let grid_pos = i64::from_le_bytes(bytes[t..t + 8].try_into().unwrap()) as usize;
    let mut b = bytes.clone();
    b[grid_pos] = 0x6;
    let e = vdb::read(&b).unwrap_err();
    assert_eq!(e.to_string(), "grid `density` is compressed with blosc, which froth does not read");
    // A grid type froth does not know.
    let mut b = bytes.clone();
    b[t - 20..t - 4].copy_from_slice(b"Tree_int32_5_4_3");
    let e = vdb::read(&b).unwrap_err();
    assert!(matches!(&e, VdbError::UnknownGridType { grid_type, .. } if grid_type == "Tree_int32_5_4_3"), "{e}");
    // Offsets past the end.
    let mut b = bytes.clone();
    b[t + 16..t + 24].copy_from_slice(&(bytes.len() as i64 + 1).to_le_bytes());
    assert!(matches!(vdb::read(&b), Err(VdbError::OffsetPastEnd { .. })));
    // read_file names the file.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("image.vdb");
    std::fs::write(&p, b"\x89PNG\r\n\x1a\n").unwrap();
    let e = vdb::read_file(&p).unwrap_err();
    assert!(e.to_string().ends_with("image.vdb: not a .vdb file (wrong magic number)"), "{e}");
}

// ---------------------------------------------------------------- vdb-rs

/// vdb-rs 0.6 reads float grids only: it reads the root background and root
/// tiles as 4 bytes whatever the value type, so a vec3s grid is misparsed
/// (checked: with a zero background it comes out empty, with another one
/// `read_grid` fails with an I/O error). It also reads half values only for
/// f32 grids.
/// Its `Grid::iter` yields f32 positions, which cannot hold coordinates near
/// the i32 limits, so this walks its tree.
#[test]
fn vdb_rs_reads_every_float_grid() {
    for seed in 0..6 {
        let grids: Vec<AnyGrid> = random_grids(seed).into_iter().filter(|g| matches!(g, AnyGrid::Float(_))).collect();
        for opts in ALL_OPTIONS {
            let bytes = to_bytes(&grids, opts);
            let mut r = vdb_rs::VdbReader::new(Cursor::new(&bytes[..])).unwrap();
            let mut names = r.available_grids();
            names.sort();
            let mut want: Vec<String> = grids.iter().map(|g| g.name().to_string()).collect();
            want.sort();
            assert_eq!(names, want);
            for g in &grids {
                let AnyGrid::Float(g) = g else { unreachable!() };
                let expect = if opts.half { halved(g) } else { g.clone() };
                let got = r.read_grid::<f32>(g.name()).unwrap();
                let d = &got.descriptor;
                assert_eq!(d.voxel_count().unwrap(), g.active_voxels() as i64);
                if let Some((lo, hi)) = g.bbox() {
                    let (a, b) = (d.aabb_min().unwrap(), d.aabb_max().unwrap());
                    assert_eq!(([a.x, a.y, a.z], [b.x, b.y, b.z]), (lo, hi));
                }
                let bg = expect.background();
                let mut n = 0u64;
                for n5 in &got.tree.root_nodes {
                    for n4 in n5.nodes.values() {
                        for leaf in n4.nodes.values() {
                            let o = [leaf.origin.x, leaf.origin.y, leaf.origin.z];
                            for s in 0..512 {
                                let p = [o[0] + (s as i32 >> 6), o[1] + ((s as i32 >> 3) & 7), o[2] + (s as i32 & 7)];
                                let v = leaf.buffer[s];
                                if leaf.value_mask[s] {
                                    n += 1;
                                    assert_eq!(Some(v), expect.get(p), "seed {seed} {opts:?} {p:?}");
                                } else if g.class() == GridClass::LevelSet {
                                    assert!(v == bg || v == -bg, "{p:?}: inactive {v}, bg {bg}");
                                } else {
                                    assert_eq!(v, 0.0);
                                }
                            }
                        }
                    }
                }
                assert_eq!(n, g.active_voxels(), "seed {seed} {opts:?} {}", g.name());
            }
        }
    }
}

// ---------------------------------------------------------------- OpenVDB

/// Prints each grid's header, compares every level set with OpenVDB's own
/// signedFloodFill of a copy (so our sign fill must be OpenVDB's), then
/// answers `name i j k` probes from stdin with `active value...`.
const PROBE: &str = r#"
import sys
import pyopenvdb as vdb
grids, meta = vdb.readAll(sys.argv[1])
by = {g.name: g for g in grids}
print("creator", meta.get("creator"))
for g in grids:
    t = g.transform.indexToWorld((0, 0, 0))
    print("grid", g.name, g.gridClass.replace(" ", "_"), g.valueTypeName, g.activeVoxelCount(),
          g.transform.voxelSize()[0], *t, flush=True)
    if g.gridClass == "level set":
        c = g.deepCopy()
        c.signedFloodFill()
        acc = g.getConstAccessor()
        n = bad = roots = 0
        for it in c.citerAllValues():
            n += 1
            roots += it.depth == 0
            if acc.getValue(it.min) != it.value:
                bad += 1
                if bad < 5:
                    print("fill mismatch", g.name, it.min, it.depth, acc.getValue(it.min), it.value)
        print("fill", g.name, n, bad, roots)
for line in sys.stdin:
    name, i, j, k = line.split()
    v, on = by[name].getConstAccessor().probeValue((int(i), int(j), int(k)))
    vs = v if isinstance(v, tuple) else (v,)
    print("probe", name, i, j, k, int(on), *[repr(float(x)) for x in vs])
"#;

/// OpenVDB's own tools: `vdb_print` and a Python that imports `pyopenvdb`.
struct OpenVdb {
    print: PathBuf,
    python: PathBuf,
}

/// Both tools, or `None` after reporting each one missing.
fn openvdb() -> Option<OpenVdb> {
    let print = tools::program("vdb_print", "make deps installs libopenvdb-tools");
    let python = tools::python_with(&["pyopenvdb"], "make deps installs python3-openvdb");
    Some(OpenVdb { print: print?, python: python? })
}

/// The file at `path` reads back through froth's reader as `grids`, with
/// every value and the non-fog backgrounds rounded to half in a half file.
fn reads_back(path: &Path, grids: &[AnyGrid], opts: WriteOptions) {
    let want: Vec<AnyGrid> = if opts.half {
        grids
            .iter()
            .map(|g| match g {
                AnyGrid::Float(g) => halved(g).into(),
                AnyGrid::Vec3(g) => halved(g).into(),
            })
            .collect()
    } else {
        grids.to_vec()
    };
    assert!(vdb::read_file(path).unwrap() == want, "{} read back differs ({opts:?})", path.display());
}

/// A probe: grid name, voxel, expected active flag and value components.
struct Probe {
    grid: String,
    p: [i32; 3],
    active: bool,
    value: Vec<f32>,
}

fn run_probe(python: &Path, path: &Path, probes: &[Probe]) -> Vec<String> {
    let mut child = Command::new(python)
        .args(["-c", PROBE])
        .arg(path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = String::new();
    for q in probes {
        input += &format!("{} {} {} {}\n", q.grid, q.p[0], q.p[1], q.p[2]);
    }
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(out.status.success(), "pyopenvdb: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(str::to_string).collect()
}

/// Check pyopenvdb's output: headers, flood-fill agreement, probe values.
fn check_openvdb(python: &Path, path: &Path, grids: &[AnyGrid], probes: &[Probe]) -> Vec<String> {
    let lines = run_probe(python, path, probes);
    assert_eq!(lines[0], format!("creator froth {}", env!("CARGO_PKG_VERSION")));
    for g in grids {
        let head = lines.iter().find(|l| l.starts_with(&format!("grid {} ", g.name()))).unwrap();
        let f: Vec<&str> = head.split(' ').collect();
        let (class, ty) = match g {
            AnyGrid::Float(_) => (g.class(), "float"),
            AnyGrid::Vec3(_) => (g.class(), "vec3s"),
        };
        let class = match class {
            GridClass::FogVolume => "fog_volume",
            GridClass::LevelSet => "level_set",
            GridClass::Unknown => "unknown",
        };
        assert_eq!((f[2], f[3], f[4].parse::<u64>().unwrap()), (class, ty, g.active_voxels()), "{head}");
        let (dx, t) = match g {
            AnyGrid::Float(g) => (g.voxel_size(), g.translation()),
            AnyGrid::Vec3(g) => (g.voxel_size(), g.translation()),
        };
        let nums: Vec<f64> = f[5..9].iter().map(|x| x.parse().unwrap()).collect();
        assert_eq!(nums, [dx, t[0], t[1], t[2]], "{head}");
        if g.class() == GridClass::LevelSet {
            let fill = lines.iter().find(|l| l.starts_with(&format!("fill {} ", g.name()))).unwrap();
            let mismatches = fill.split(' ').nth(3).unwrap();
            assert_eq!(mismatches, "0", "our sign fill differs from OpenVDB's: {fill}\n{}", lines.join("\n"));
        }
    }
    let got: Vec<&String> = lines.iter().filter(|l| l.starts_with("probe ")).collect();
    assert_eq!(got.len(), probes.len());
    for (q, l) in probes.iter().zip(got) {
        let f: Vec<&str> = l.split(' ').collect();
        let active = f[5] == "1";
        let vals: Vec<f32> = f[6..].iter().map(|x| x.parse::<f64>().unwrap() as f32).collect();
        assert_eq!((active, &vals), (q.active, &q.value), "{} {:?}: {l}", q.grid, q.p);
    }
    lines
}

fn vdb_print(program: &Path, path: &Path) -> String {
    let out = Command::new(program).args(["-l", "-m"]).arg(path).output().unwrap();
    assert!(out.status.success(), "vdb_print: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// vdb_print's section for one grid.
fn section<'a>(print: &'a str, name: &str) -> &'a str {
    let start = print.find(&format!("Name: {name}\n")).unwrap_or_else(|| panic!("no grid {name}:\n{print}"));
    let rest = &print[start + 1..];
    &print[start..start + 1 + rest.find("\nName: ").unwrap_or(rest.len())]
}

fn check_vdb_print(print: &str, grids: &[AnyGrid]) {
    assert!(print.starts_with("VDB version: 10.0/224"), "{print}");
    for g in grids {
        let s = section(print, g.name());
        let count = s.lines().find_map(|l| l.trim().strip_prefix("Number of active voxels:")).unwrap();
        assert_eq!(count.trim().replace(',', "").parse::<u64>().unwrap(), g.active_voxels(), "{s}");
        let bbox = match g {
            AnyGrid::Float(g) => g.bbox(),
            AnyGrid::Vec3(g) => g.bbox(),
        };
        if let Some((lo, hi)) = bbox {
            let want = format!(
                "Bounding box of active voxels: [{}, {}, {}] -> [{}, {}, {}]",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            );
            assert!(s.contains(&want), "{want}\n{s}");
        }
        let class = match g.class() {
            GridClass::FogVolume => "class: fog volume",
            GridClass::LevelSet => "class: level set",
            GridClass::Unknown => "class: unknown",
        };
        assert!(s.contains(class), "{s}");
        if let AnyGrid::Vec3(_) = g {
            assert!(s.contains("vector_type: invariant") && s.contains("Tree_vec3s_5_4_3"), "{s}");
        }
    }
}

/// The grids of the sample file: a fog sphere, a level-set sphere of radius
/// 20 voxels with a 3-voxel band (its centre must read −bg), a rotating
/// velocity field and a level set far from the origin with a translation.
fn sample_grids() -> Vec<AnyGrid> {
    let dx = 0.1;
    let mut fog = Grid::new("density", GridClass::FogVolume, dx, 0.0f32);
    let bg = 0.3f32;
    let mut ls = Grid::new("surface", GridClass::LevelSet, dx, bg);
    let mut vel = Grid::new("vel", GridClass::Unknown, dx, [0.0f32; 3]);
    for i in -24..24 {
        for j in -24..24 {
            for k in -24..24 {
                let r = ((i * i + j * j + k * k) as f32).sqrt();
                if r < 15.0 {
                    fog.set([i, j, k], 1.0 - r / 15.0 + 0.01);
                    vel.set([i, j, k], [-j as f32 * 0.1, i as f32 * 0.1, 0.5]);
                }
                let d = r - 20.0;
                if d.abs() < 3.0 {
                    ls.set([i, j, k], d * dx as f32);
                }
            }
        }
    }
    let mut far = Grid::new("far", GridClass::LevelSet, 0.05, 0.15f32).with_translation([1.0, 2.0, 3.0]);
    for (ci, c) in [[1_000_000i32, -1_000_000, 4000], [i32::MAX - 20, i32::MIN + 20, 0]].iter().enumerate() {
        for i in -12..12 {
            for j in -12..12 {
                for k in -12..12 {
                    let d = ((i * i + j * j + k * k) as f32).sqrt() - 8.0 - ci as f32;
                    if d.abs() < 3.0 {
                        far.set([c[0] + i, c[1] + j, c[2] + k], d * 0.05);
                    }
                }
            }
        }
    }
    vec![fog.into(), ls.into(), vel.into(), far.into()]
}

/// Active voxels (every 7th) and inactive points with their expected values.
fn probes(grids: &[AnyGrid], opts: WriteOptions, rng: &mut Rng) -> Vec<Probe> {
    fn of<T: Value>(g: &Grid<T>, opts: WriteOptions, rng: &mut Rng, out: &mut Vec<Probe>) {
        let stored = if opts.half { halved(g) } else { g.clone() };
        for (i, (p, v)) in stored.active().enumerate() {
            if i % 7 == 0 {
                out.push(Probe { grid: g.name().into(), p, active: true, value: v.comps().to_vec() });
            }
        }
        let Some((lo, hi)) = g.bbox() else { return };
        for _ in 0..300 {
            let p: [i32; 3] = std::array::from_fn(|a| {
                rng.range(lo[a] as i64 - 30, hi[a] as i64 + 30).clamp(i32::MIN as i64, i32::MAX as i64) as i32
            });
            if stored.get(p).is_some() {
                continue;
            }
            out.push(Probe { grid: g.name().into(), p, active: false, value: inactive(&stored, p).comps().to_vec() });
        }
    }
    let mut out = Vec::new();
    for g in grids {
        match g {
            AnyGrid::Float(g) => of(g, opts, rng, &mut out),
            AnyGrid::Vec3(g) => of(g, opts, rng, &mut out),
        }
    }
    out
}

/// Expected inactive value: the background, signed by the sphere's inside
/// for the level sets of `sample_grids`.
fn inactive<T: Value>(g: &Grid<T>, p: [i32; 3]) -> T {
    let bg = g.background();
    if g.class() != GridClass::LevelSet {
        return bg;
    }
    let (c, r) = match g.name() {
        "surface" => ([0i64; 3], 20.0),
        _ if p[0] > 0 => ([1_000_000, -1_000_000, 4000], 8.0),
        _ => ([i32::MAX as i64 - 20, i32::MIN as i64 + 20, 0], 9.0),
    };
    let d2: i64 = (0..3).map(|a| (p[a] as i64 - c[a]).pow(2)).sum();
    if ((d2 as f64).sqrt()) < r {
        T::from_comps(|i| -bg.comps()[i])
    } else {
        bg
    }
}

#[test]
fn openvdb_reads_the_sample_file() {
    let dir = tempfile::tempdir().unwrap();
    let grids = sample_grids();
    let mut rng = Rng(5);
    let ov = openvdb();
    for opts in ALL_OPTIONS {
        let path = dir.path().join(format!("sample_{}_{}.vdb", opts.zip, opts.half));
        vdb::write_file(&path, &grids, &opts).unwrap();
        reads_back(&path, &grids, opts);
        if let Some(ov) = &ov {
            openvdb_checks_the_sample(ov, &path, &grids, opts, &mut rng);
        }
    }
}

/// `vdb_print` and pyopenvdb on the sample file at `path`, written with
/// `opts`: headers, OpenVDB's sign fill, probes of active and inactive
/// voxels.
fn openvdb_checks_the_sample(ov: &OpenVdb, path: &Path, grids: &[AnyGrid], opts: WriteOptions, rng: &mut Rng) {
    let print = vdb_print(&ov.print, path);
    check_vdb_print(&print, grids);
    let mut probes = probes(grids, opts, rng);
    // The level set's centre is inside: −bg after the sign fill.
    let bg = if opts.half { f16_to_f32(f32_to_f16(0.3)) } else { 0.3 };
    probes.push(Probe { grid: "surface".into(), p: [0, 0, 0], active: false, value: vec![-bg] });
    probes.push(Probe { grid: "surface".into(), p: [0, 0, 100], active: false, value: vec![bg] });
    let far_bg = if opts.half { f16_to_f32(f32_to_f16(0.15)) } else { 0.15 };
    for p in [[1_000_000, -1_000_000, 4000], [i32::MAX - 20, i32::MIN + 20, 0]] {
        probes.push(Probe { grid: "far".into(), p, active: false, value: vec![-far_bg] });
    }
    let lines = check_openvdb(&ov.python, path, grids, &probes);
    if opts == WriteOptions::default() {
        eprintln!("{}\n{}", section(&print, "surface"), section(&print, "vel"));
        eprintln!("{}", lines.iter().filter(|l| !l.starts_with("probe")).cloned().collect::<Vec<_>>().join("\n"));
        eprintln!("{} probes matched; file {} bytes", probes.len(), std::fs::metadata(path).unwrap().len());
    }
}

/// Random grids (random signs in the level sets, so the sign fill meets
/// every case, including root tiles between far node5s): OpenVDB agrees on
/// every active voxel and its own flood fill changes nothing.
#[test]
fn openvdb_reads_random_grids() {
    let dir = tempfile::tempdir().unwrap();
    let ov = openvdb();
    for seed in 0..4 {
        let mut grids = random_grids(100 + seed);
        // Root tiles: two inside node5s on one z line with a gap.
        let AnyGrid::Float(ls) = &mut grids[1] else { panic!() };
        ls.set([4096 * 3, -4096, 4096 * 2], -0.01);
        ls.set([4096 * 3, -4096, 4096 * 6 + 5], -0.02);
        let opts = ALL_OPTIONS[seed as usize];
        let path = dir.path().join(format!("random_{seed}.vdb"));
        vdb::write_file(&path, &grids, &opts).unwrap();
        reads_back(&path, &grids, opts);
        if let Some(ov) = &ov {
            check_vdb_print(&vdb_print(&ov.print, &path), &grids);
            let mut rng = Rng(seed);
            // Inactive probes of random level sets have no analytic sign:
            // only active probes here; the flood-fill comparison covers the
            // rest.
            let probes: Vec<Probe> =
                probes(&grids, opts, &mut rng).into_iter().filter(|q| q.active || q.grid != "surface").collect();
            let lines = check_openvdb(&ov.python, &path, &grids, &probes);
            // The root holds the three −bg tiles between the two node5s.
            let fill = lines.iter().find(|l| l.starts_with("fill surface ")).unwrap();
            assert!(fill.split(' ').nth(4).unwrap().parse::<u32>().unwrap() >= 3, "{fill}");
        }
    }
}
