//! Closed triangle meshes of solids (such as a glass) written as OBJ files,
//! positions and faces, which `geometry::obj` reads back.

use std::path::Path;

use crate::geometry::TriMesh;

/// Write a mesh as OBJ text (positions and faces), atomically.
pub fn write_obj(mesh: &TriMesh, path: &Path) -> std::io::Result<()> {
    use std::fmt::Write;
    let mut s = String::new();
    for v in &mesh.vertices {
        let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    super::atomic::write_atomic(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lathe;
    use crate::geometry::obj::read_obj;

    #[test]
    fn a_lathed_cup_is_closed_and_round_trips() {
        let cup = [[0.0, -0.01], [0.05, -0.01], [0.05, 0.1], [0.04, 0.1], [0.04, 0.0], [0.0, 0.0]];
        let m = lathe(&cup, 48);
        assert_eq!(m.open_edges(), 0);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cup.obj");
        write_obj(&m, &p).unwrap();
        let back = read_obj(&p).unwrap();
        // tobj numbers the vertices its own way: compare the geometry.
        assert_eq!(back.triangles.len(), m.triangles.len());
        assert_eq!(back.open_edges(), 0);
        let corners = |m: &TriMesh| {
            let mut c: Vec<[i64; 3]> = m
                .triangles
                .iter()
                .flatten()
                .map(|&i| m.vertices[i as usize].map(|v| (v * 1e9).round() as i64))
                .collect();
            c.sort_unstable();
            c
        };
        assert_eq!(corners(&back), corners(&m));
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let e = read_obj(&p).unwrap_err();
        assert!(e.contains("not a closed") && e.contains("cup.obj"), "{e}");
    }
}
