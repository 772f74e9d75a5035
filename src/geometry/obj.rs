//! Closed triangle meshes of solids (such as a glass) read from OBJ files
//! through the `tobj` crate into a [`TriMesh`]: every object as one mesh,
//! faces triangulated, positions only, checked closed, consistently wound
//! and finite.

use std::path::Path;

use super::TriMesh;

/// Read every object of an OBJ file as one mesh (faces triangulated,
/// positions only), and check it is closed, consistently wound and finite.
/// Errors name the file.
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

    #[test]
    fn an_open_or_empty_obj_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("tri.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let e = read_obj(&p).unwrap_err();
        assert!(e.contains("not a closed") && e.contains("tri.obj"), "{e}");
        std::fs::write(&p, "v 0 0 0\n").unwrap();
        let e = read_obj(&p).unwrap_err();
        assert!(e.contains("no faces") && e.contains("tri.obj"), "{e}");
    }

    #[test]
    fn a_tetrahedron_reads_closed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("tet.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n").unwrap();
        let m = read_obj(&p).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len(), m.open_edges()), (4, 4, 0));
    }
}
