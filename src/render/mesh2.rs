//! A triangle mesh as a POV-Ray `mesh2` include: `#declare NAME = mesh2
//! {..}` plus `#declare NAME_Triangles = N;`, so a scene template can
//! `#include` a frame's surface and place it with `object { NAME .. }`.
//!
//! froth is right-handed, POV-Ray left-handed (both y up): every position
//! and normal has its z negated here, and nowhere else. Face winding is
//! kept: POV-Ray decides inside and outside of a closed mesh from
//! `inside_vector`, not from the winding.
//!
//! Numbers are written at a fixed precision with trailing zeros trimmed:
//! positions to 1e-8 m (far below any rendered detail, and finer than the
//! f32 particle positions the surfaces come from), normals to 1e-6. The
//! text depends on the input alone, so a frame redone with any thread count
//! gives the same bytes.
//!
//! POV-Ray 3.7 has no empty mesh2 (`vertex_vectors { 0 }` stops the parser
//! with "No vertices in triangle mesh", `face_indices { 0 }` with "No
//! triangles in triangle mesh"). A mesh without triangles (a frame before
//! the liquid arrives, no interface yet) is therefore declared as a mesh2
//! of one vertex at the origin and one degenerate triangle `<0, 0, 0>`:
//! checked with `povray` 3.7.0, it parses without a warning, bounds to a
//! point, renders nothing (alpha 0 everywhere) alone, with a texture and an
//! `interior`, and inside `union`, `difference` and `intersection`; and it
//! is still a mesh2 with `inside_vector`, so whatever a template does with
//! a full mesh it can do with the empty one. (An empty `union { }` also
//! renders nothing but warns "Should have at least 2 objects in csg" on
//! every frame.) `NAME_Triangles = 0` lets a template skip it outright.

use std::fmt::Write;
use std::path::Path;

/// A mixture mesh's textures and each triangle's index into them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Palette {
    pub textures: Vec<String>,
    pub index: Vec<u32>,
}

/// Decimals of positions (m) and of normals.
const POS_DECIMALS: usize = 8;
const NORMAL_DECIMALS: usize = 6;

/// `name` as a POV-Ray identifier: every character outside `[A-Za-z0-9_]`
/// becomes `_`, and a leading digit (or nothing) gets a `_` in front.
/// POV-Ray's keywords are all lower case, so a capitalised name such as
/// `Surface_polar` never collides with one.
pub fn pov_identifier(name: &str) -> String {
    let mut s: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.chars().next().is_none_or(|c| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// `v` with `decimals` decimals, trailing zeros trimmed, `-0` as `0`, and
/// a non-finite value as `0` (callers drop the faces that use one).
fn push_num(s: &mut String, v: f64, decimals: usize) {
    let start = s.len();
    let _ = write!(s, "{:.*}", decimals, if v.is_finite() { v } else { 0.0 });
    if s[start..].contains('.') {
        let trimmed = s.trim_end_matches('0').trim_end_matches('.').len();
        s.truncate(trimmed);
    }
    if &s[start..] == "-0" {
        s.truncate(start);
        s.push('0');
    }
}

/// `<x, y, -z>`: converted to POV-Ray's left-handed frame.
fn push_vec(s: &mut String, v: [f64; 3], decimals: usize) {
    s.push('<');
    push_num(s, v[0], decimals);
    s.push(',');
    push_num(s, v[1], decimals);
    s.push(',');
    push_num(s, -v[2], decimals);
    s.push('>');
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The unit vector along `v`, if it has a usable length.
fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l.is_finite() && l > 1e-12).then(|| v.map(|c| c / l))
}

/// Vertex normals for POV-Ray: the given ones where they are finite and
/// not zero; elsewhere the area-weighted normal of the vertex's faces (the
/// face normal of a lone face), or +y for a vertex no face with an area
/// uses (POV-Ray shades a zero normal as NaN, so none may be written).
fn vertex_normals(pos: &[[f64; 3]], normals: &[[f32; 3]], tris: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let given: Vec<Option<[f64; 3]>> = normals.iter().map(|n| unit(n.map(f64::from))).collect();
    let mut faces: Vec<[f64; 3]> = Vec::new();
    if given.iter().any(Option::is_none) {
        faces = vec![[0.0; 3]; pos.len()];
        for t in tris {
            let [a, b, c] = t.map(|i| pos[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            for &i in t {
                let f = &mut faces[i as usize];
                *f = [f[0] + n[0], f[1] + n[1], f[2] + n[2]];
            }
        }
    }
    given.iter().enumerate().map(|(i, g)| g.or_else(|| unit(faces[i])).unwrap_or([0.0, 1.0, 0.0])).collect()
}

/// `#declare NAME = mesh2 { vertex_vectors {..} normal_vectors {..}
/// face_indices {..} inside_vector <0, 0, 1> }` text, after a header
/// comment naming the mesh and froth's version and `#declare
/// NAME_Triangles = N;`.
///
/// `name` is made a POV-Ray identifier by [`pov_identifier`]. Positions
/// are in m. Normals (one per vertex, else ignored) give smooth shading;
/// a zero or non-finite one is replaced as described at
/// `vertex_normals`. Triangles that refer to a missing vertex or to one
/// with a non-finite coordinate are left out (and not counted); all
/// vertices are written so the indices stay those of `pos`. Without
/// triangles the declared object is the degenerate mesh2 of the module
/// documentation, which renders nothing.
pub fn mesh2(name: &str, pos: &[[f64; 3]], normals: Option<&[[f32; 3]]>, tris: &[[u32; 3]]) -> String {
    mesh2_textured(name, pos, normals, tris, None)
}

/// The triangles [`mesh2`] writes: those whose three vertices exist and
/// have finite coordinates, in order.
pub fn drawable_triangles(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let finite: Vec<bool> = pos.iter().map(|p| p.iter().all(|c| c.is_finite())).collect();
    tris.iter().filter(|t| t.iter().all(|&i| finite.get(i as usize).copied().unwrap_or(false))).copied().collect()
}

/// [`mesh2`] with a texture per triangle from `palette` (a mixture): a
/// `texture_list` and a texture index per face (`palette.index[k]` for the
/// `k`-th of the triangles written; triangles left out are not counted).
pub fn mesh2_textured(
    name: &str,
    pos: &[[f64; 3]],
    normals: Option<&[[f32; 3]]>,
    tris: &[[u32; 3]],
    palette: Option<&Palette>,
) -> String {
    let palette = palette.filter(|p| !p.textures.is_empty());
    let name = pov_identifier(name);
    let tris = drawable_triangles(pos, tris);
    let mut s = String::with_capacity(64 + 40 * pos.len() + 30 * tris.len());
    let nv = if tris.is_empty() { 0 } else { pos.len() };
    let _ = writeln!(
        s,
        "// froth {}: mesh2 `{name}`, {nv} vertices, {} triangles (z negated: POV-Ray is left-handed)",
        env!("CARGO_PKG_VERSION"),
        tris.len()
    );
    let _ = writeln!(s, "#declare {name}_Triangles = {};", tris.len());
    if tris.is_empty() {
        let _ =
            writeln!(s, "// No triangles: POV-Ray has no empty mesh2; this one is a single point and renders nothing.");
        let _ = writeln!(
            s,
            "#declare {name} = mesh2 {{ vertex_vectors {{ 1, <0,0,0> }} face_indices {{ 1, <0,0,0> }} inside_vector <0, 0, 1> }}"
        );
        return s;
    }
    let _ = writeln!(s, "#declare {name} = mesh2 {{");
    let _ = write!(s, "  vertex_vectors {{\n    {}", pos.len());
    for p in pos {
        s.push_str(",\n    ");
        push_vec(&mut s, *p, POS_DECIMALS);
    }
    s.push_str("\n  }\n");
    if let Some(n) = normals.filter(|n| n.len() == pos.len()) {
        let _ = write!(s, "  normal_vectors {{\n    {}", n.len());
        for v in vertex_normals(pos, n, &tris) {
            s.push_str(",\n    ");
            push_vec(&mut s, v, NORMAL_DECIMALS);
        }
        s.push_str("\n  }\n");
    }
    if let Some(p) = palette {
        let _ = write!(s, "  texture_list {{\n    {}", p.textures.len());
        for t in &p.textures {
            s.push_str(",\n    ");
            s.push_str(t);
        }
        s.push_str("\n  }\n");
    }
    let _ = write!(s, "  face_indices {{\n    {}", tris.len());
    for (k, t) in tris.iter().enumerate() {
        let _ = write!(s, ",\n    <{},{},{}>", t[0], t[1], t[2]);
        if let Some(p) = palette {
            let _ = write!(s, ", {}", p.index.get(k).copied().unwrap_or(0));
        }
    }
    s.push_str("\n  }\n  inside_vector <0, 0, 1>\n}\n");
    s
}

/// Write [`mesh2`]'s text to `path` atomically (a killed run never leaves
/// half an include that would stop the render's parser).
pub fn write_mesh2(
    path: &Path,
    name: &str,
    pos: &[[f64; 3]],
    normals: Option<&[[f32; 3]]>,
    tris: &[[u32; 3]],
) -> std::io::Result<()> {
    crate::formats::atomic::write_atomic(path, mesh2(name, pos, normals, tris).as_bytes())
}

/// Write `text` (a [`mesh2_textured`] and what a template needs beside it)
/// to `path` atomically.
pub fn write_include(path: &Path, text: &str) -> std::io::Result<()> {
    crate::formats::atomic::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers of the block `key { .. }`: its count and its vectors.
    fn block(text: &str, key: &str) -> Option<(usize, Vec<[f64; 3]>)> {
        let start = text.find(&format!("{key} {{"))? + key.len() + 2;
        let body = &text[start..start + text[start..].find('}')?];
        let (count, rest) = body.split_once(',').unwrap_or((body, ""));
        let vecs = rest
            .split('>')
            .filter_map(|v| v.trim().trim_start_matches(',').trim().strip_prefix('<'))
            .map(|v| {
                let c: Vec<f64> = v.split(',').map(|x| x.trim().parse().unwrap()).collect();
                [c[0], c[1], c[2]]
            })
            .collect();
        Some((count.trim().parse().ok()?, vecs))
    }

    fn tetra() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let pos = vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.012345678, -0.0000000049, 0.1]];
        (pos, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    }

    #[test]
    fn positions_and_normals_round_trip_with_z_negated() {
        let (pos, tris) = tetra();
        let normals = [[0.0, 0.0, -1.0], [0.6, 0.0, 0.8], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0f32]];
        let text = mesh2("Surface_polar", &pos, Some(&normals), &tris);
        assert!(text.starts_with(&format!("// froth {}: mesh2 `Surface_polar`", env!("CARGO_PKG_VERSION"))));
        assert!(text.contains("#declare Surface_polar_Triangles = 4;\n"));
        assert!(text.contains("#declare Surface_polar = mesh2 {") && text.contains("inside_vector <0, 0, 1>"));
        let (n, v) = block(&text, "vertex_vectors").unwrap();
        assert_eq!((n, v.len()), (4, 4));
        for (p, q) in pos.iter().zip(&v) {
            assert!((p[0] - q[0]).abs() <= 5e-9 && (p[1] - q[1]).abs() <= 5e-9, "{p:?} {q:?}");
            assert!((p[2] + q[2]).abs() <= 5e-9, "z negated: {p:?} {q:?}");
        }
        assert_eq!(v[3], [0.01234568, 0.0, -0.1], "8 decimals, -0 written as 0");
        let (n, nv) = block(&text, "normal_vectors").unwrap();
        assert_eq!((n, nv[0], nv[1], nv[2]), (4, [0.0, 0.0, 1.0], [0.6, 0.0, -0.8], [0.0, 1.0, 0.0]));
        // The zero normal of vertex 3 became its faces' area-weighted
        // normal, a unit vector pointing away from the tetrahedron.
        let m = nv[3];
        assert!((m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - 1.0).abs() < 1e-5 && m[1] < 0.3 && -m[2] > 0.3, "{m:?}");
        let (n, f) = block(&text, "face_indices").unwrap();
        assert_eq!(n, 4);
        assert_eq!(f[1], [0.0, 1.0, 3.0], "winding kept");
        // Same input, same bytes; compact text.
        assert_eq!(text, mesh2("Surface_polar", &pos, Some(&normals), &tris));
        assert!(text.contains("\n    <0.1,0,0>,\n"), "{text}");
    }

    #[test]
    fn bad_input_is_left_out_and_no_triangles_gives_an_object_that_renders_nothing() {
        let (mut pos, mut tris) = tetra();
        pos.push([f64::NAN, 0.0, 0.0]);
        tris.push([0, 1, 4]);
        tris.push([0, 1, 99]);
        let text = mesh2("surface 1", &pos, Some(&[[0.0, 1.0, 0.0]]), &tris);
        assert!(text.contains("#declare surface_1_Triangles = 4;"));
        assert_eq!(block(&text, "face_indices").unwrap().0, 4);
        assert!(!text.contains("normal_vectors"), "normals of the wrong count are ignored");
        assert!(!text.contains("NaN") && !text.contains("nan"));
        for text in [mesh2("9a-b", &[], None, &[]), mesh2("9a-b", &pos, None, &[[0, 1, 4]])] {
            assert!(text.contains("#declare _9a_b_Triangles = 0;"), "{text}");
            assert!(text.contains(
                "#declare _9a_b = mesh2 { vertex_vectors { 1, <0,0,0> } face_indices { 1, <0,0,0> } inside_vector"
            ));
        }
        assert_eq!(pov_identifier("Surface_oil"), "Surface_oil");
        assert_eq!(pov_identifier(""), "_");
    }

    #[test]
    fn writes_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.0001.inc");
        let (pos, tris) = tetra();
        write_mesh2(&p, "M", &pos, None, &tris).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), mesh2("M", &pos, None, &tris));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
        assert!(write_mesh2(&dir.path().join("no/such/dir/m.inc"), "M", &pos, None, &tris).is_err());
    }
}
