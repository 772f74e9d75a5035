//! The particle cache files: round trips, exact header and body bytes,
//! and truncated, foreign and invalid frames refused with errors naming the
//! file.

use super::*;
use crate::formats::ply::ErrorKind;
use std::fs;
use std::path::PathBuf;

const HASH: &str = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

fn sample() -> ParticleFrame {
    ParticleFrame {
        version: "0.1.0".into(),
        frame: 7,
        time: 0.1 + 0.2,
        spacing: 0.02,
        scene_hash: HASH.into(),
        extra_comments: vec!["solver wcsph".into(), "note hello world".into()],
        x: vec![[0.0, 1.0, 2.0], [-1.5, 2.25, 1e-7], [3.0, 4.0, 5.0]],
        v: vec![[0.1, 0.2, 0.3], [0.0, -0.0, 9.5], [1.0, 1.0, 1.0]],
        density: vec![1000.0, 999.5, 1001.25],
        pressure: vec![0.0, 12.5, -3.0],
        id: vec![0, 1, u32::MAX],
        fluid: vec![0, 1, 255],
        extra: vec![("c_ink".into(), vec![0.0, 0.5, 1.0]), ("temp".into(), vec![20.0, 21.0, 22.0])],
        extra_i8: vec![("polarity".into(), vec![-1, 0, 127])],
    }
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("froth-ply-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// Read must fail with an error naming the path, without panicking.
fn assert_read_fails(path: &Path, bytes: &[u8]) -> String {
    fs::write(path, bytes).unwrap();
    let r = std::panic::catch_unwind(|| read_particle_ply(path));
    let e = r.expect("reader panicked").expect_err("reader accepted bad file");
    let msg = e.to_string();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    msg
}

#[test]
fn round_trip_with_extras_and_empty() {
    let d = tmpdir("rt");
    let p = d.join(frame_file_name(7));
    assert!(p.ends_with("fluid.0007.ply"));
    let f = sample();
    write_particle_ply(&p, &f).unwrap();
    assert_eq!(read_particle_ply(&p).unwrap(), f);
    // no temp file left behind
    assert_eq!(fs::read_dir(&d).unwrap().count(), 1);

    let mut empty = sample();
    for c in [&mut empty.x, &mut empty.v] {
        c.clear();
    }
    empty.density.clear();
    empty.pressure.clear();
    empty.id.clear();
    empty.fluid.clear();
    empty.extra.clear();
    empty.extra_i8 = vec![("polarity".into(), vec![])];
    empty.extra_comments.clear();
    write_particle_ply(&p, &empty).unwrap();
    assert_eq!(read_particle_ply(&p).unwrap(), empty);
    fs::remove_dir_all(d).unwrap();
}

#[test]
fn bytes_are_deterministic() {
    let a = encode_particle_ply(&sample()).unwrap();
    let b = encode_particle_ply(&sample().clone()).unwrap();
    assert_eq!(a, b);
    let d = tmpdir("det");
    let p = d.join("fluid.0001.ply");
    write_particle_ply(&p, &sample()).unwrap();
    assert_eq!(fs::read(&p).unwrap(), a);
    fs::remove_dir_all(d).unwrap();
}

/// Tiny independent header parser: (header lines, header byte length).
fn hand_header(bytes: &[u8]) -> (Vec<String>, usize) {
    let end = b"end_header\n";
    let at = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let text = std::str::from_utf8(&bytes[..at]).unwrap();
    (text.lines().map(str::to_string).collect(), at)
}

#[test]
fn header_is_exactly_as_specified_and_body_decodes() {
    let f = sample();
    let bytes = encode_particle_ply(&f).unwrap();
    let (lines, hlen) = hand_header(&bytes);
    let mut want = vec![
        "ply".to_string(),
        "format binary_little_endian 1.0".into(),
        "comment froth 0.1.0".into(),
        "comment frame 7".into(),
        "comment time 0.30000000000000004".into(),
        "comment spacing 0.02".into(),
        format!("comment scene_hash {HASH}"),
        "comment solver wcsph".into(),
        "comment note hello world".into(),
        "element vertex 3".into(),
    ];
    for p in ["x", "y", "z", "vx", "vy", "vz", "density", "pressure"] {
        want.push(format!("property float {p}"));
    }
    want.extend(["property uint id", "property uchar fluid"].map(String::from));
    want.extend(["property float c_ink", "property float temp", "property int8 polarity"].map(String::from));
    want.push("end_header".into());
    assert_eq!(lines, want);
    // time comment round-trips exactly
    let t: f64 = lines[4].rsplit(' ').next().unwrap().parse().unwrap();
    assert_eq!(t.to_bits(), f.time.to_bits());

    // decode the body by hand: 8*4 + 4 + 1 + 2*4 + 1 = 46 bytes per vertex
    let body = &bytes[hlen..];
    assert_eq!(body.len(), 3 * 46);
    let f32_at = |o: usize| f32::from_le_bytes(body[o..o + 4].try_into().unwrap());
    for i in 0..3 {
        let r = i * 46;
        assert_eq!([f32_at(r), f32_at(r + 4), f32_at(r + 8)], f.x[i]);
        assert_eq!(f32_at(r + 28), f.pressure[i]);
        assert_eq!(u32::from_le_bytes(body[r + 32..r + 36].try_into().unwrap()), f.id[i]);
        assert_eq!(body[r + 36], f.fluid[i]);
        assert_eq!(f32_at(r + 37), f.extra[0].1[i]);
        assert_eq!(body[r + 45] as i8, f.extra_i8[0].1[i]);
    }
}

#[test]
fn truncated_files_error_without_panic() {
    let d = tmpdir("trunc");
    let p = d.join("fluid.0002.ply");
    let bytes = encode_particle_ply(&sample()).unwrap();
    let (_, hlen) = hand_header(&bytes);
    for cut in [0, 1, 3, 4, 20, 60, hlen - 11, hlen - 1, hlen, hlen + 1, hlen + 46, bytes.len() - 1] {
        let msg = assert_read_fails(&p, &bytes[..cut]);
        if cut >= hlen {
            assert!(msg.contains("truncated"), "{cut}: {msg}");
        }
    }
    // header claims more vertices than the body holds
    let s = String::from_utf8_lossy(&bytes[..hlen]).replace("element vertex 3", "element vertex 4");
    let mut more = s.into_bytes();
    more.extend_from_slice(&bytes[hlen..]);
    assert!(assert_read_fails(&p, &more).contains("truncated"));
    // a count past u64, and one whose body size overflows
    let s =
        String::from_utf8_lossy(&bytes[..hlen]).replace("element vertex 3", "element vertex 99999999999999999999999");
    assert!(assert_read_fails(&p, s.as_bytes()).contains("vertex count"));
    let s = String::from_utf8_lossy(&bytes[..hlen]).replace("element vertex 3", "element vertex 400000000000000000");
    assert_read_fails(&p, s.as_bytes());
    // trailing garbage
    let mut long = bytes.clone();
    long.push(0);
    assert!(assert_read_fails(&p, &long).contains("trailing"));
    // missing file
    let e = read_particle_ply(&d.join("nope.ply")).unwrap_err();
    assert!(e.to_string().contains("nope.ply"));
    fs::remove_dir_all(d).unwrap();
}

#[test]
fn foreign_files_error() {
    let d = tmpdir("foreign");
    let p = d.join("fluid.0003.ply");
    // pseudo-random bytes, with and without a ply magic line
    let mut s: u64 = 0x9e3779b97f4a7c15;
    let rnd: Vec<u8> = (0..4096)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 56) as u8
        })
        .collect();
    assert_read_fails(&p, &rnd);
    let mut magic = b"ply\n".to_vec();
    magic.extend_from_slice(&rnd);
    assert_read_fails(&p, &magic);
    assert_read_fails(&p, b"ply\nformat binary_little_endian 1.0\nend_header");
    // ASCII PLY with other properties
    let ascii = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n1 2\n3 4\n2 0 1\n";
    assert!(assert_read_fails(&p, ascii.as_bytes()).contains("format"));

    let good = encode_particle_ply(&sample()).unwrap();
    let (_, hlen) = hand_header(&good);
    let head = String::from_utf8_lossy(&good[..hlen]).to_string();
    let body = &good[hlen..];
    let with = |h: String| [h.as_bytes(), body].concat();
    // wrong type for a required property (same size, so only the schema check catches it)
    let m = assert_read_fails(&p, &with(head.replace("property uint id", "property float id")));
    assert!(m.contains("`id`"), "{m}");
    // missing required property (body shortened to match)
    let h = head.replace("property uchar fluid\n", "");
    let nb: Vec<u8> = body.chunks(46).flat_map(|r| [&r[..36], &r[37..]].concat()).collect();
    assert!(assert_read_fails(&p, &[h.as_bytes(), &nb].concat()).contains("fluid"));
    // missing / reordered / bad comments
    assert!(assert_read_fails(&p, &with(head.replace("comment froth 0.1.0\n", ""))).contains("comment"));
    assert_read_fails(&p, &with(head.replace("comment frame 7", "comment frame seven")));
    assert_read_fails(&p, &with(head.replace(HASH, "xyz")));
    // duplicate property names
    let h = head.replace("property float temp", "property float c_ink");
    assert!(assert_read_fails(&p, &with(h)).contains("duplicate"));
    // unsupported extra type
    assert_read_fails(&p, &with(head.replace("property int8 polarity", "property uchar polarity")));
    fs::remove_dir_all(d).unwrap();
}

#[test]
fn invalid_frames_refused() {
    let mut f = sample();
    f.v[1][2] = f32::NAN;
    let m = encode_particle_ply(&f).unwrap_err().to_string();
    assert!(m.contains("vertex 1") && m.contains("`vz`"), "{m}");
    let mut f = sample();
    f.extra[1].1[2] = f32::INFINITY;
    let m = encode_particle_ply(&f).unwrap_err().to_string();
    assert!(m.contains("vertex 2") && m.contains("`temp`"), "{m}");

    let d = tmpdir("invalid");
    let p = d.join("fluid.0004.ply");
    let mut f = sample();
    f.x[0][0] = f32::NAN;
    let m = write_particle_ply(&p, &f).unwrap_err().to_string();
    assert!(m.contains("fluid.0004.ply") && m.contains("vertex 0") && m.contains("`x`"), "{m}");
    assert_eq!(fs::read_dir(&d).unwrap().count(), 0);

    let bad: Vec<fn(&mut ParticleFrame)> = vec![
        |f| f.density.pop().map(drop).unwrap(),
        |f| f.extra_i8[0].1.push(1),
        |f| f.time = f64::NAN,
        |f| f.scene_hash.pop().map(drop).unwrap(),
        |f| f.version = "1 2".into(),
        |f| f.extra_comments.push("bad\nline".into()),
        |f| f.extra_comments.push("frame 9".into()),
        |f| f.extra[0].0 = "density".into(),
        |f| f.extra_i8[0].0 = "has space".into(),
    ];
    for (i, m) in bad.into_iter().enumerate() {
        let mut f = sample();
        m(&mut f);
        assert!(matches!(encode_particle_ply(&f), Err(PlyError { kind: ErrorKind::Invalid { .. }, .. })), "case {i}");
    }
    fs::remove_dir_all(d).unwrap();
}

#[test]
fn meshio_agrees_on_point_count() {
    let py = "/usr/bin/python3";
    let has = std::process::Command::new(py).args(["-c", "import meshio"]).output().is_ok_and(|o| o.status.success());
    if !has {
        println!("note: meshio not available for {py}; skipping independent-reader check");
        return;
    }
    let d = tmpdir("meshio");
    let p = d.join("fluid.0005.ply");
    write_particle_ply(&p, &sample()).unwrap();
    let out = std::process::Command::new(py)
        .args(["-c", "import meshio,sys; print(len(meshio.read(sys.argv[1]).points))"])
        .arg(&p)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "3");
    fs::remove_dir_all(d).unwrap();
}
