//! Closed triangle meshes of solids (such as a glass) in OBJ files: read
//! through the `tobj` crate into a [`TriMesh`], and written.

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

/// Read every object of an OBJ file as one mesh (faces triangulated,
/// positions only), and check it is closed, consistently wound and finite.
pub fn read_obj(path: &Path) -> Result<TriMesh, String> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
    let (models, _) = tobj::load_obj(path, &opts).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let mut mesh = TriMesh::default();
    for m in &models {
        let base = mesh.vertices.len() as u32;
        let p = &m.mesh.positions;
        mesh.vertices.extend(p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        mesh.triangles.extend(m.mesh.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
    }
    let name = path.display();
    if mesh.triangles.is_empty() {
        return Err(format!("`{name}` holds no faces"));
    }
    if mesh.vertices.iter().flatten().any(|c| !c.is_finite()) {
        return Err(format!("`{name}` has a vertex that is not a finite number"));
    }
    let nv = mesh.vertices.len() as u32;
    if mesh.triangles.iter().flatten().any(|&i| i >= nv) {
        return Err(format!("`{name}` has a face that refers to a missing vertex"));
    }
    let open = mesh.open_edges();
    if open > 0 {
        return Err(format!(
            "`{name}` is not a closed, consistently wound surface ({open} edges not shared by exactly two faces \
             in opposite directions): a solid needs an inside"
        ));
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lathe;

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
