//! The frame cache: files and their format, determinism across thread
//! counts, bit-exact resume, stale and damaged caches.
mod common;
use common::*;
use froth::formats::particles::read_particle_ply;
use froth::stages::simulate::simulate;

#[test]
fn frames_land_on_their_times_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let l = dambreak(&[]);
    let s = sim(&l, &opts(dir.path(), Some((1, 3))));
    assert_eq!(s.frames_written, 3);
    for f in 1..=3u32 {
        let pf = read_particle_ply(&frame_files(dir.path(), f)[0]).unwrap();
        assert_eq!(pf.frame, f);
        assert_eq!(pf.time, (f as f64 - 1.0) / 25.0, "frame {f} is time (f - 1) / fps exactly");
        assert_eq!(pf.spacing, 0.01);
        assert_eq!(pf.len(), 1000);
        assert_eq!(pf.scene_hash, l.scene.sim_hash());
        let mut ids = pf.id.clone();
        ids.sort();
        assert_eq!(ids, (0..1000).collect::<Vec<u32>>(), "ids are stable and complete");
        assert!(pf.density.iter().all(|&d| d > 500.0 && d < 1500.0));
        assert!(pf.pressure.iter().all(|&p| p >= 0.0));
    }
    // Frame 1 is the initial state: at rest, on the lattice.
    let f1 = read_particle_ply(&frame_files(dir.path(), 1)[0]).unwrap();
    assert!(f1.v.iter().all(|v| v.iter().all(|&c| c == 0.0)));
    let f3 = read_particle_ply(&frame_files(dir.path(), 3)[0]).unwrap();
    assert!(f3.v.iter().any(|v| v[0] > 0.1), "the column has started to collapse");
    // No temporary files are left behind.
    for kind in ["particles", "state"] {
        for e in std::fs::read_dir(dir.path().join(kind)).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().to_string();
            assert!(!n.starts_with('.'), "left over {n}");
        }
    }
}

#[test]
fn same_bytes_at_one_and_two_threads() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let l = dambreak(&[]);
    with_threads(1, || sim(&l, &opts(a.path(), Some((1, 4)))));
    with_threads(2, || sim(&l, &opts(b.path(), Some((1, 4)))));
    assert_same_frames(a.path(), b.path(), 1..=4);
}

#[test]
fn resume_gives_the_bytes_of_an_uninterrupted_run() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let l = dambreak(&[]);
    sim(&l, &opts(a.path(), Some((1, 5))));
    sim(&l, &opts(b.path(), Some((1, 2))));
    // A killed run leaves at most a temporary file and a state without its PLY.
    std::fs::write(b.path().join("particles/.fluid.0003.ply.tmp-1"), b"partial").unwrap();
    std::fs::copy(frame_files(a.path(), 3)[1].clone(), frame_files(b.path(), 3)[1].clone()).unwrap();
    let s = sim(&l, &opts(b.path(), Some((1, 5))));
    assert_eq!(s.first_simulated, Some(3), "resumed from frame 2, the last complete one");
    assert_same_frames(a.path(), b.path(), 1..=5);
    // Up to date: nothing is redone.
    let s = sim(&l, &opts(b.path(), Some((1, 5))));
    assert_eq!(s.frames_written, 0);
    // --force redoes everything, with the same bytes.
    let mut o = opts(b.path(), Some((1, 5)));
    o.force = true;
    assert_eq!(sim(&l, &o).frames_written, 5);
    assert_eq!(
        std::fs::read(&frame_files(a.path(), 5)[0]).unwrap(),
        std::fs::read(&frame_files(b.path(), 5)[0]).unwrap()
    );
}

#[test]
fn a_cache_from_another_scene_is_an_error_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    sim(&dambreak(&[]), &opts(dir.path(), Some((1, 2))));
    let other = dambreak(&["fluid.water.viscosity=0.002"]);
    let e = simulate(&other, &opts(dir.path(), Some((1, 3)))).unwrap_err().to_string();
    assert!(e.contains("fluid.0001.ply") && e.contains("different scene") && e.contains("--force"), "{e}");
    let mut o = opts(dir.path(), Some((1, 3)));
    o.force = true;
    assert_eq!(sim(&other, &o).frames_written, 3);
}

#[test]
fn damaged_cache_files_are_named_errors() {
    let dir = tempfile::tempdir().unwrap();
    let l = dambreak(&[]);
    sim(&l, &opts(dir.path(), Some((1, 3))));
    // A truncated frame.
    let ply = frame_files(dir.path(), 2)[0].clone();
    let bytes = std::fs::read(&ply).unwrap();
    std::fs::write(&ply, &bytes[..bytes.len() / 2]).unwrap();
    let e = simulate(&l, &opts(dir.path(), Some((1, 3)))).unwrap_err().to_string();
    assert!(e.contains("fluid.0002.ply"), "{e}");
    // A foreign file.
    std::fs::write(&ply, b"not a ply file at all").unwrap();
    let e = simulate(&l, &opts(dir.path(), Some((1, 3)))).unwrap_err().to_string();
    assert!(e.contains("fluid.0002.ply"), "{e}");
    // A truncated state, resumed from.
    std::fs::write(&ply, &bytes).unwrap();
    let st = frame_files(dir.path(), 3)[1].clone();
    let sb = std::fs::read(&st).unwrap();
    std::fs::write(&st, &sb[..sb.len() - 40]).unwrap();
    let e = simulate(&l, &opts(dir.path(), Some((1, 4)))).unwrap_err().to_string();
    assert!(e.contains("state.0003.bin") && e.contains("truncated"), "{e}");
    // A state holding NaN (a checksum-valid file from a broken run).
    let mut s = froth::formats::state::read(&frame_files(dir.path(), 2)[1]).unwrap();
    s.frame = 3;
    s.x[17][1] = f64::NAN;
    froth::formats::state::write(&st, &s).unwrap();
    let e = simulate(&l, &opts(dir.path(), Some((1, 4)))).unwrap_err().to_string();
    assert!(e.contains("state.0003.bin") && e.contains("non-finite"), "{e}");
    // Nothing already written was lost.
    assert!(frame_files(dir.path(), 1)[0].exists() && frame_files(dir.path(), 2)[0].exists());
}

#[test]
fn restart_stale_replaces_a_cache_from_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    sim(&dambreak(&[]), &opts(dir.path(), Some((1, 2))));
    let other = dambreak(&["fluid.water.viscosity=0.002"]);
    let mut o = opts(dir.path(), Some((1, 2)));
    o.restart_stale = true;
    assert_eq!(sim(&other, &o).frames_written, 2);
    let pf = read_particle_ply(&frame_files(dir.path(), 2)[0]).unwrap();
    assert_eq!(pf.scene_hash, other.scene.sim_hash());
}

/// An independent reader: meshio (Debian's python3-meshio, installed by
/// `make deps`; it loads in the Python of `tools::python_with`) reads every
/// property.
#[test]
fn meshio_reads_the_particle_cache() {
    let dir = tempfile::tempdir().unwrap();
    let l = dambreak(&[]);
    sim(&l, &opts(dir.path(), Some((1, 2))));
    let ply = frame_files(dir.path(), 2)[0].clone();
    // froth's own reader: the figures meshio must find too.
    let pf = read_particle_ply(&ply).unwrap();
    assert_eq!(pf.len(), 1000);
    let c_water = pf.extra.iter().find(|(n, _)| n == "c_water").expect("a c_water property");
    let c_min = tools::finite_min(c_water.1.iter().map(|&c| c as f64));
    let polarity = pf.extra_i8.iter().find(|(n, _)| n == "polarity").expect("a polarity property");
    let p_max = polarity.1.iter().copied().max().unwrap();
    // One fluid: all of every particle is water, and water is polar.
    assert_eq!((c_min, p_max), (1.0, 1));
    if let Some(py) = tools::python_with(&["meshio"], "make deps installs python3-meshio") {
        let script = format!(
            "import meshio\nm = meshio.read({:?})\nprint(len(m.points))\nprint(' '.join(sorted(m.point_data)))\nprint(float(m.point_data['c_water'].min()), int(m.point_data['polarity'].max()))",
            ply.to_str().unwrap()
        );
        let o = std::process::Command::new(py).args(["-c", &script]).output().unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "meshio failed: {}", String::from_utf8_lossy(&o.stderr));
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], pf.len().to_string());
        for prop in ["vx", "vy", "vz", "density", "pressure", "id", "fluid", "c_water", "polarity"] {
            assert!(lines[1].split(' ').any(|p| p == prop), "meshio lacks {prop}: {}", lines[1]);
        }
        assert_eq!(lines[2], format!("{c_min:?} {p_max}"));
    }
}
