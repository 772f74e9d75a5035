//! froth's readers on damaged input: every cache and output file froth reads
//! back (particle and bubble PLYs, state files, mesh PLYs, OBJ solids, VDB
//! files) and the scene loader, each fed a valid file froth wrote, cut at
//! every length up to a few hundred bytes and at spread-out points beyond,
//! and seeded mutants of it. A read returns a value or an error that names
//! the file; it never panics.

mod common;

use froth::formats::{bubbles, mesh, obj_mesh, particles, state, vdb};
use froth::stages::{cache, simulate, surface, volume};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Every cut from 0 bytes up to this length is read.
const EVERY_CUT: usize = 400;
/// Cut points spread evenly over the rest of a longer file.
const SPREAD_CUTS: usize = 64;
/// Seeded mutants per valid file.
const MUTANTS: usize = 600;

/// Two polar liquids that mix, surface tension and bubbles, at a spacing
/// coarse enough that its files are a few kilobytes.
fn scene_text() -> String {
    common::TwoLiquids {
        name: "damaged",
        frames: 2,
        spacing: 0.02,
        nucleation: 1e4,
        soda_top: 0.06,
        syrup_y: 0.08,
        syrup_gas: false,
        wall: 0.04,
    }
    .toml("\n[volume]\nvoxel_size = 0.02\n")
}

fn loaded() -> froth::scene::Loaded {
    froth::scene::load_str("damaged.toml", &scene_text(), None, &[]).unwrap()
}

/// The valid files, written once by froth's own stages: frames 1-2 of
/// [`scene_text`] simulated, surfaced and turned into volumes.
fn fixture() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::scratch("parsers");
        let _ = std::fs::remove_dir_all(&dir);
        let l = loaded();
        let o = simulate::SimulateOptions {
            out: dir.clone(),
            frames: None,
            force: false,
            restart_stale: false,
            strict: false,
            quiet: true,
        };
        simulate::simulate(&l, &o).unwrap();
        let so = surface::SurfaceOptions { out: dir.clone(), frames: None, force: false, quiet: true };
        surface::surface(&l, &so).unwrap();
        let vo = volume::VolumeOptions { out: dir.clone(), frames: None, force: false, quiet: true };
        volume::volume(&l, &vo).unwrap();
        dir
    })
}

/// splitmix64: a few lines of seeded, portable pseudo-random numbers.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn coin(&mut self) -> bool {
        self.next() >> 63 == 1
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Where the text header of `b` ends (after `end_header\n`), or 256 bytes
/// for a file without one: mutants aim at it half of the time, where the
/// counts and offsets are.
fn header_len(b: &[u8]) -> usize {
    b.windows(11).position(|w| w == b"end_header\n").map_or(256.min(b.len()), |p| p + 11)
}

/// Bytes TOML and PLY headers give meaning to.
const SIGNIFICANT: &[u8] = b"0123456789-+.eE[]{}=\"',#\n \tnaxyz_";

/// One seeded mutant of `b` and what was done to it.
fn mutant(rng: &mut Rng, b: &[u8]) -> (String, Vec<u8>) {
    let mut m = b.to_vec();
    let head = header_len(b);
    let at = |rng: &mut Rng, len: usize| if rng.coin() { rng.below(head) } else { rng.below(len) };
    let kind = rng.below(6);
    let what = match kind {
        0 => {
            let (i, bit) = (at(rng, m.len()), rng.below(8));
            m[i] ^= 1 << bit;
            format!("bit {bit} of byte {i} flipped")
        }
        1 => {
            let i = at(rng, m.len());
            m[i] = rng.next() as u8;
            format!("byte {i} set to {}", m[i])
        }
        2 => {
            let i = at(rng, m.len());
            m[i] = SIGNIFICANT[rng.below(SIGNIFICANT.len())];
            format!("byte {i} set to {:?}", m[i] as char)
        }
        3 => {
            let i = at(rng, m.len());
            m.remove(i);
            format!("byte {i} deleted")
        }
        4 => {
            let i = at(rng, m.len());
            m.insert(i, SIGNIFICANT[rng.below(SIGNIFICANT.len())]);
            format!("a byte inserted at {i}")
        }
        _ => {
            // Eight bytes of 0xff or 0x7f: huge counts, lengths, offsets.
            let i = at(rng, m.len().saturating_sub(8).max(1)).min(m.len().saturating_sub(8));
            let v = if rng.coin() { 0xff } else { 0x7f };
            for c in m.iter_mut().skip(i).take(8) {
                *c = v;
            }
            format!("8 bytes at {i} set to {v:#x}")
        }
    };
    (what, m)
}

/// One damaged variant of a valid file.
struct Variant {
    what: String,
    /// The length it was cut to, if it is a cut.
    cut: Option<usize>,
    bytes: Vec<u8>,
}

/// The corpus of `valid`: its cuts, then `MUTANTS` seeded mutants (none
/// equal to `valid`).
fn corpus(valid: &[u8], seed: u64) -> Vec<Variant> {
    let n = valid.len();
    let mut cuts: Vec<usize> = (0..=EVERY_CUT.min(n)).collect();
    if n > EVERY_CUT {
        cuts.extend((1..=SPREAD_CUTS).map(|k| EVERY_CUT + (n - EVERY_CUT) * k / (SPREAD_CUTS + 1)));
        cuts.push(n - 1);
    }
    let mut out: Vec<Variant> = cuts
        .into_iter()
        .map(|c| Variant { what: format!("cut at {c}"), cut: Some(c), bytes: valid[..c].to_vec() })
        .collect();
    let mut rng = Rng(seed);
    while out.len() < n.min(EVERY_CUT) + MUTANTS {
        let (what, bytes) = mutant(&mut rng, valid);
        if bytes != valid {
            out.push(Variant { what, cut: None, bytes });
        }
    }
    out
}

/// What feeding a corpus to a reader gave.
#[derive(Debug, Default)]
struct Tally {
    ok: usize,
    err: usize,
}

/// Write each variant of `valid` to `dir/name` and read it with `read`:
/// the valid file reads, no variant panics, every error names the file,
/// and every cut shorter than `needs` bytes (what the reader must see) is
/// an error.
fn feed<T>(
    dir: &Path,
    name: &str,
    (valid, needs): (&[u8], usize),
    seed: u64,
    read: impl Fn(&Path) -> Result<T, String>,
) -> Tally {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, valid).unwrap();
    if let Err(e) = read(&path) {
        panic!("the valid {name} does not read: {e}");
    }
    let mut tally = Tally::default();
    let mut panics = Vec::new();
    let mut unnamed = Vec::new();
    let mut short = Vec::new();
    for (k, Variant { what, cut, bytes }) in corpus(valid, seed).into_iter().enumerate() {
        // A new file each time: ext4 flushes a file rewritten in place to
        // disk on close, a new one it keeps in memory.
        let path = dir.join(format!("{k}.{name}"));
        std::fs::write(&path, &bytes).unwrap();
        let r = catch_unwind(AssertUnwindSafe(|| read(&path)));
        std::fs::remove_file(&path).unwrap();
        match r {
            Ok(Ok(_)) => {
                tally.ok += 1;
                if cut.is_some_and(|c| c < needs) {
                    short.push(what);
                }
            }
            Ok(Err(e)) => {
                tally.err += 1;
                if !e.contains(name) {
                    unnamed.push(format!("{what}: {e}"));
                }
            }
            Err(p) => {
                let msg =
                    p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
                panics.push(format!("{what}: {}", msg.unwrap_or_default()));
            }
        }
    }
    assert!(panics.is_empty(), "{name}: {} variants panicked, e.g. {:?}", panics.len(), &panics[..panics.len().min(5)]);
    assert!(unnamed.is_empty(), "{name}: errors without the file name, e.g. {:?}", &unnamed[..unnamed.len().min(5)]);
    assert!(short.is_empty(), "{name}: cuts short of {needs} bytes read as valid: {:?}", &short[..short.len().min(5)]);
    eprintln!("{name}: {} bytes, {tally:?}", valid.len());
    tally
}

fn scratch(test: &str) -> PathBuf {
    fixture().join("corpus").join(test)
}

#[test]
fn particle_cache_reader() {
    let valid = std::fs::read(cache::particles_path(fixture(), 2)).unwrap();
    let dir = scratch("particles");
    feed(&dir, "fluid.0002.ply", (&valid, valid.len()), 1, |p| {
        particles::read_particle_ply(p).map_err(|e| e.to_string())
    });
    feed(&dir, "fluid.0002.ply", (&valid, valid.len()), 2, |p| {
        particles::read_particle_header(p).map_err(|e| e.to_string())
    });
}

#[test]
fn bubble_cache_reader() {
    let valid = std::fs::read(cache::bubbles_path(fixture(), 2)).unwrap();
    let n = bubbles::read(&cache::bubbles_path(fixture(), 2)).unwrap().x.len();
    assert!(n > 0, "the valid bubble frame holds bubbles");
    feed(&scratch("bubbles"), "bubbles.0002.ply", (&valid, valid.len()), 3, |p| {
        bubbles::read(p).map_err(|e| e.to_string())
    });
}

#[test]
fn state_reader() {
    let valid = std::fs::read(cache::state_path(fixture(), 2)).unwrap();
    let t = feed(&scratch("state"), "state.0002.bin", (&valid, valid.len()), 4, |p| {
        state::read(p).map_err(|e| e.to_string())
    });
    // The checksum catches every change of a byte.
    assert_eq!(t.ok, 0, "{t:?}");
}

/// A state file with a valid checksum around a damaged body (a froth that
/// wrote it wrongly, or a crafted file): restoring it into the scene's
/// solver and bubbles is an error naming the file, or works, never a panic.
#[test]
fn restoring_a_checksummed_but_damaged_state() {
    let l = loaded();
    let sp = cache::state_path(fixture(), 2);
    let good = state::read(&sp).unwrap();
    assert!(!good.extra.is_empty(), "the state holds the bubbles' own state");
    let mut rng = Rng(5);
    let mut panics = Vec::new();
    for k in 0..300 {
        let mut s = good.clone();
        let what = match k % 5 {
            0 => {
                let i = rng.below(s.extra.len());
                s.extra[i] ^= 1 << rng.below(8);
                format!("bubble byte {i}")
            }
            1 => {
                let n = rng.below(s.extra.len());
                s.extra.truncate(n);
                format!("bubbles cut at {n}")
            }
            2 => {
                let i = rng.below(s.fluid.len());
                s.fluid[i] = rng.next() as u8;
                format!("fluid of particle {i}")
            }
            3 => {
                let n = rng.below(s.gas.len() + 2);
                s.gas.resize(n, 0.5);
                format!("{n} gas values")
            }
            _ => {
                let i = rng.below(s.c.len());
                s.c[i] = [f64::NAN, -1.0, 1e308, 0.0][rng.below(4)];
                format!("fraction {i}")
            }
        };
        let r = catch_unwind(AssertUnwindSafe(|| {
            let mut solver = froth::solver::Solver::from_scene(&l.scene, false).unwrap();
            let mut b = froth::bubbles::system::System::new(&l.scene, &solver);
            simulate::restore(&mut solver, b.as_mut(), s, &sp).map_err(|e| e.to_string())
        }));
        match r {
            Ok(Err(e)) => assert!(e.contains("state.0002.bin"), "{what}: {e}"),
            Ok(Ok(())) => {}
            Err(_) => panics.push(what),
        }
    }
    assert!(panics.is_empty(), "restoring panicked: {panics:?}");
}

#[test]
fn mesh_reader() {
    let ply = fixture().join("surface").join("soda.0002.ply");
    let valid = std::fs::read(&ply).unwrap();
    let dir = scratch("mesh");
    feed(&dir, "soda.0002.ply", (&valid, valid.len()), 6, |p| mesh::read_mesh_ply(p).map_err(|e| e.to_string()));
    feed(&dir, "soda.0002.ply", (&valid, header_len(&valid)), 7, |p| {
        mesh::read_mesh_header(p).map_err(|e| e.to_string())
    });
}

/// A small closed glass froth writes (the solid reader's own format).
fn glass_obj() -> Vec<u8> {
    let cup = [[0.0, -0.01], [0.03, -0.01], [0.03, 0.08], [0.025, 0.08], [0.025, 0.0], [0.0, 0.0]];
    let dir = scratch("obj-source");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("cup.obj");
    obj_mesh::write_obj(&froth::geometry::lathe(&cup, 6), &p).unwrap();
    std::fs::read(p).unwrap()
}

#[test]
fn obj_reader() {
    let dir = scratch("obj");
    // Only the last newline can go: every line before it is a vertex or
    // a face the closed surface needs.
    let cup = glass_obj();
    feed(&dir, "cup.obj", (&cup, cup.len() - 1), 8, froth::geometry::obj::read_obj);
    // The surface stage's OBJ, normals and all, read as a solid.
    let valid = std::fs::read(fixture().join("surface").join("soda.0002.obj")).unwrap();
    feed(&dir, "soda.0002.obj", (&valid, valid.len() - 1), 9, froth::geometry::obj::read_obj);
}

/// A damaged OBJ behind a scene's mesh solid: the loader's error names the
/// solid's key and the OBJ.
#[test]
fn a_scene_with_a_damaged_mesh_solid() {
    let dir = scratch("scene-obj");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scene.toml");
    let file = file.to_str().unwrap();
    let load = |obj: &Path| {
        let name = obj.file_name().unwrap().to_str().unwrap();
        let text = format!("{}\n[[solid]]\nname = \"cup\"\nshape = \"mesh\"\nfile = \"{name}\"\n", scene_text());
        froth::scene::load_str(file, &text, None, &[]).map(|_| ()).map_err(|e| e.to_string())
    };
    let valid = glass_obj();
    feed(&dir, "cup.obj", (&valid, valid.len() - 1), 10, load);
    std::fs::write(dir.join("cut.obj"), &valid[..valid.len() / 2]).unwrap();
    let e = load(&dir.join("cut.obj")).unwrap_err();
    assert!(e.contains("solid.cup.file") && e.contains("cut.obj"), "{e}");
}

#[test]
fn vdb_reader() {
    let path = volume::volume_path(fixture(), &loaded().scene, 2);
    let zipped = std::fs::read(&path).unwrap();
    let meta = vdb::read_file_metadata(&path).unwrap();
    let hash = meta.iter().find(|(k, _)| k == volume::HASH_KEY).map(|(_, v)| v.clone()).unwrap();
    // The smallest grid as froth writes it unzipped, in halves.
    let mut grids = vdb::read_file(&path).unwrap();
    grids.sort_by_key(|g| g.active_voxels());
    grids.truncate(1);
    let dir = scratch("vdb");
    std::fs::create_dir_all(&dir).unwrap();
    let raw_path = dir.join("raw.vdb");
    let pairs: Vec<(&str, &str)> =
        meta.iter().filter(|(k, _)| k != "creator").map(|(k, v)| (k.as_str(), v.as_str())).collect();
    vdb::write_file_with(&raw_path, &grids, &vdb::WriteOptions { zip: false, half: true }, &pairs).unwrap();
    let raw = std::fs::read(&raw_path).unwrap();
    for (k, valid) in [&zipped, &raw].into_iter().enumerate() {
        let name = format!("damaged.{k}.vdb");
        feed(&dir, &name, (valid.as_slice(), valid.len()), 11 + k as u64, |p| {
            vdb::read_file(p).map_err(|e| e.to_string())
        });
        // The up-to-date check reads the file's metadata alone, which ends
        // after the settings hash.
        let hash_end = valid.windows(64).position(|w| w == hash.as_bytes()).expect("the hash is in the metadata") + 64;
        feed(&dir, &name, (valid.as_slice(), hash_end), 13 + k as u64, |p| {
            vdb::read_file_metadata(p).map_err(|e| e.to_string())
        });
    }
}

/// Scene texts: a shipped scene as written, and one as `froth check`
/// resolves it, cut and mutated; each loads or is an error naming the file.
#[test]
fn scene_loader() {
    let ink = std::fs::read("pipeline/ink/scene.toml").unwrap();
    let resolved = loaded().scene.to_toml().into_bytes();
    let dir = scratch("scene");
    for (k, valid) in [ink, resolved].iter().enumerate() {
        let name = format!("scene{k}.toml");
        // Before its first `[[fluid]]` a scene has no liquid.
        let needs = valid.windows(9).position(|w| w == b"[[fluid]]").expect("a fluid") + 9;
        let t = feed(&dir, &name, (valid.as_slice(), needs), 20 + k as u64, |p| {
            froth::scene::load(p, None, &[]).map(|_| ()).map_err(|e| e.to_string())
        });
        assert!(t.ok > 0, "some mutants are harmless: {t:?}");
    }
}

/// `--set` with every key of the resolved scene and hostile values: each
/// loads or is an error naming the `--set`.
#[test]
fn scene_overrides() {
    let table: toml::Table = toml::from_str(&loaded().scene.to_toml()).unwrap();
    let mut keys = Vec::new();
    flatten("", &toml::Value::Table(table), &mut keys);
    keys.extend(
        ["solver.nope", "fluid.nobody.density", "fluid.5.density", "solid.tank.min.9", "scene..name", "."]
            .map(String::from),
    );
    let text = scene_text();
    let values = [
        "0",
        "-1",
        "1e308",
        "-1e308",
        "1e-300",
        "nan",
        "inf",
        "-inf",
        "18446744073709551616",
        "-9223372036854775808",
        "\"x\"",
        "[]",
        "[1, 2]",
        "[nan, 0, 0]",
        "{ a = 1 }",
        "",
        "true",
        "\"\"",
        "[[1]]",
    ];
    let mut panics = Vec::new();
    for key in &keys {
        for v in values {
            let set = format!("{key}={v}");
            let r = catch_unwind(|| froth::scene::load_str("damaged.toml", &text, None, std::slice::from_ref(&set)));
            match r {
                Ok(Err(e)) => {
                    let e = e.to_string();
                    assert!(e.contains("--set") || e.contains("damaged.toml"), "{set}: {e}");
                }
                Ok(Ok(_)) => {}
                Err(_) => panics.push(set),
            }
        }
    }
    assert!(panics.is_empty(), "loading panicked: {panics:?}");
    assert!(keys.len() > 40, "the resolved scene has its keys: {}", keys.len());
}

fn flatten(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(toml::Value::is_table) => {
            for (i, v) in a.iter().enumerate() {
                let sel = v.get("name").and_then(|n| n.as_str()).map_or(i.to_string(), str::to_string);
                flatten(&format!("{prefix}.{sel}"), v, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}
