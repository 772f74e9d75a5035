//! Mesh frame files: OBJ through `obj-exporter` (positions and normals,
//! six decimals: keep scenes in metres) and its PLY twin through `ply-rs`
//! (binary little-endian; positions, normals, velocity and every fluid's
//! mass fraction per vertex, which OBJ has no slot for).
//!
//! PLY layout: `element vertex` with `x y z nx ny nz vx vy vz` and one
//! `c_<fluid>` per fluid (float), `element face` with `list uchar uint
//! vertex_indices`. Header comments: `froth <version>`, `frame <f>`,
//! `time <t>`, `mesh <name>`, `surface_hash <64 hex>` (scene and surface
//! settings it was made from).

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use obj_exporter::{Geometry, ObjSet, Object, Primitive, Shape, Vertex};
use ply_rs::parser::Parser;
use ply_rs::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyAccess, PropertyDef, PropertyType, ScalarType,
};
use ply_rs::writer::Writer;

use crate::geometry::Mesh;

#[derive(Debug, thiserror::Error)]
pub enum MeshFileError {
    #[error("{}: I/O error: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a valid froth mesh PLY: {reason}", .path.display())]
    Format { path: PathBuf, reason: String },
    #[error("{}: cannot write mesh: {reason}", .path.display())]
    Invalid { path: PathBuf, reason: String },
}

/// Header facts of a mesh frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshHeader {
    pub version: String,
    pub frame: u32,
    pub time: f64,
    pub name: String,
    pub surface_hash: String,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> MeshFileError + '_ {
    move |source| MeshFileError::Io { path: path.to_path_buf(), source }
}

/// OBJ text of `mesh` as object `name`: `v`, `vn`, `f v//n`.
pub fn encode_obj(name: &str, mesh: &Mesh) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    write_obj(name, mesh, &mut out)?;
    Ok(out)
}

/// Triangles handed to obj-exporter at a time.
const OBJ_CHUNK: usize = 16_384;

/// Stream the OBJ of `mesh` to `out` through obj-exporter.
///
/// obj-exporter takes a whole object as its own types, about 200 bytes a
/// triangle (three times the text it prints), which would make it the
/// largest thing `froth surface` holds. So the vertices and normals go
/// through it as one object and the faces in chunks of `OBJ_CHUNK`, each an
/// object with no vertices of its own, whose indices obj-exporter therefore
/// prints as absolute ones; the `o` line each chunk opens is dropped, so
/// the file is the one object obj-exporter would print in one call.
pub fn write_obj(name: &str, mesh: &Mesh, out: &mut impl std::io::Write) -> std::io::Result<()> {
    write_obj_after(name, mesh, 0, out)
}

/// As [`write_obj`], for an object that follows others holding `before`
/// vertices in the same file (OBJ indices count from the file's start).
pub fn write_obj_after(name: &str, mesh: &Mesh, before: usize, out: &mut impl std::io::Write) -> std::io::Result<()> {
    let v = |p: [f64; 3]| Vertex { x: p[0], y: p[1], z: p[2] };
    let object = |vertices, normals, shapes| Object {
        name: name.to_string(),
        vertices,
        tex_vertices: Vec::new(),
        normals,
        geometry: vec![Geometry { material_name: None, shapes }],
    };
    let head = object(
        mesh.pos.iter().map(|p| v(*p)).collect(),
        mesh.normal.iter().map(|n| v(n.map(|c| c as f64))).collect(),
        Vec::new(),
    );
    obj_exporter::export(&ObjSet { material_library: None, objects: vec![head] }, out)?;
    let header = format!("o {name}\n");
    for chunk in mesh.tris.chunks(OBJ_CHUNK) {
        let shapes = chunk
            .iter()
            .map(|t| {
                let c = |k: usize| (before + t[k] as usize, None, Some(before + t[k] as usize));
                Shape {
                    primitive: Primitive::Triangle(c(0), c(1), c(2)),
                    groups: Vec::new(),
                    smoothing_groups: Vec::new(),
                }
            })
            .collect();
        let mut text = Vec::with_capacity(chunk.len() * 48);
        obj_exporter::export(
            &ObjSet { material_library: None, objects: vec![object(Vec::new(), Vec::new(), shapes)] },
            &mut text,
        )?;
        let body = text.strip_prefix(header.as_bytes()).ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidData, "obj-exporter did not open the chunk with its object")
        })?;
        out.write_all(body)?;
    }
    Ok(())
}

/// Row view for the ply-rs writer: a vertex or a face of one mesh.
struct Row<'a> {
    mesh: Option<&'a Mesh>,
    i: usize,
}

impl PropertyAccess for Row<'_> {
    fn new() -> Self {
        Row { mesh: None, i: 0 }
    }
    fn get_float(&self, name: &String) -> Option<f32> {
        let (m, i) = (self.mesh?, self.i);
        Some(match name.as_str() {
            "x" => m.pos[i][0] as f32,
            "y" => m.pos[i][1] as f32,
            "z" => m.pos[i][2] as f32,
            "nx" => m.normal[i][0],
            "ny" => m.normal[i][1],
            "nz" => m.normal[i][2],
            "vx" => m.velocity[i][0],
            "vy" => m.velocity[i][1],
            "vz" => m.velocity[i][2],
            n => m.fractions.iter().find(|(f, _)| n.strip_prefix("c_") == Some(f.as_str()))?.1[i],
        })
    }
    fn get_list_uint(&self, name: &String) -> Option<&[u32]> {
        (name == "vertex_indices").then(|| self.mesh.map(|m| &m.tris[self.i][..]))?
    }
}

/// Binary PLY of `mesh` with its header facts.
pub fn encode_ply(h: &MeshHeader, mesh: &Mesh) -> Result<Vec<u8>, String> {
    let n = mesh.pos.len();
    if mesh.normal.len() != n || mesh.velocity.len() != n || mesh.fractions.iter().any(|(_, c)| c.len() != n) {
        return Err("vertex attribute arrays differ in length".into());
    }
    if let Some(t) = mesh.tris.iter().find(|t| t.iter().any(|&v| v as usize >= n)) {
        return Err(format!("triangle {t:?} refers past the {n} vertices"));
    }
    let mut ply = Ply::<Row>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    let c = &mut ply.header.comments;
    c.push(format!("froth {}", h.version));
    c.push(format!("frame {}", h.frame));
    c.push(format!("time {:?}", h.time));
    c.push(format!("mesh {}", h.name));
    c.push(format!("surface_hash {}", h.surface_hash));
    let mut vertex = ElementDef::new("vertex".to_string());
    let names = ["x", "y", "z", "nx", "ny", "nz", "vx", "vy", "vz"].map(String::from);
    for name in names.into_iter().chain(mesh.fractions.iter().map(|(f, _)| format!("c_{f}"))) {
        vertex.properties.add(PropertyDef::new(name, PropertyType::Scalar(ScalarType::Float)));
    }
    ply.header.elements.add(vertex);
    let mut face = ElementDef::new("face".to_string());
    face.properties
        .add(PropertyDef::new("vertex_indices".to_string(), PropertyType::List(ScalarType::UChar, ScalarType::UInt)));
    ply.header.elements.add(face);
    ply.payload.insert("vertex".to_string(), (0..n).map(|i| Row { mesh: Some(mesh), i }).collect());
    ply.payload.insert("face".to_string(), (0..mesh.tris.len()).map(|i| Row { mesh: Some(mesh), i }).collect());
    let mut out = Vec::new();
    Writer::new().write_ply(&mut out, &mut ply).map_err(|e| format!("ply-rs: {e}"))?;
    // ply-rs 0.1.3 writes a binary list's count as the element count (`as
    // u8`), not the list's length; every face here is a triangle, so each
    // 13-byte face record starts with 3.
    let end = out.windows(11).position(|w| w == b"end_header\n").ok_or("ply-rs wrote no header")? + 11;
    let faces = end + n * 4 * (9 + mesh.fractions.len());
    for rec in out[faces..].chunks_mut(13) {
        rec[0] = 3;
    }
    Ok(out)
}

/// Write `name`'s OBJ and PLY atomically (OBJ first: the PLY's header is
/// what says a frame is done).
pub fn write_mesh(obj: &Path, ply: &Path, h: &MeshHeader, mesh: &Mesh) -> Result<(), MeshFileError> {
    super::atomic::write_atomic_with(obj, |w| write_obj(&h.name, mesh, w)).map_err(io(obj))?;
    let p = encode_ply(h, mesh).map_err(|reason| MeshFileError::Invalid { path: ply.to_path_buf(), reason })?;
    super::atomic::write_atomic(ply, &p).map_err(io(ply))
}

/// Parse the header at the start of `bytes`: its facts and where the body
/// starts.
fn parse_header(path: &Path, bytes: &[u8]) -> Result<(MeshHeader, usize), MeshFileError> {
    let bad = |reason: &str| MeshFileError::Format { path: path.to_path_buf(), reason: reason.to_string() };
    let end = bytes.windows(11).position(|w| w == b"end_header\n").ok_or_else(|| bad("no end_header"))?;
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not text"))?;
    if !text.starts_with("ply\n") {
        return Err(bad("does not start with `ply`"));
    }
    let kv: HashMap<&str, &str> =
        text.lines().filter_map(|l| l.strip_prefix("comment ")).filter_map(|c| c.split_once(' ')).collect();
    let get = |k: &str| kv.get(k).copied().ok_or_else(|| bad(&format!("no `{k}` comment")));
    let header = MeshHeader {
        version: get("froth")?.to_string(),
        frame: get("frame")?.parse().map_err(|_| bad("bad frame"))?,
        time: get("time")?.parse().map_err(|_| bad("bad time"))?,
        name: get("mesh")?.to_string(),
        surface_hash: get("surface_hash")?.to_string(),
    };
    Ok((header, end + 11))
}

/// Header comments of a mesh PLY, reading only the header (the surface
/// stage asks it of every mesh to decide whether a frame is up to date).
pub fn read_mesh_header(path: &Path) -> Result<MeshHeader, MeshFileError> {
    use std::io::BufRead;
    let file = fs::File::open(path).map_err(io(path))?;
    let mut r = std::io::BufReader::new(file);
    let mut head = Vec::new();
    // Headers are a few hundred bytes; a file without one within 64 KB is foreign.
    while !head.ends_with(b"end_header\n") && head.len() < 1 << 16 {
        if r.read_until(b'\n', &mut head).map_err(io(path))? == 0 {
            break;
        }
    }
    parse_header(path, &head).map(|h| h.0)
}

/// Read a mesh PLY back (positions, normals, velocity, fractions, faces).
pub fn read_mesh_ply(path: &Path) -> Result<(MeshHeader, Mesh), MeshFileError> {
    let bytes = fs::read(path).map_err(io(path))?;
    let (header, end) = parse_header(path, &bytes)?;
    let bad = |reason: String| MeshFileError::Format { path: path.to_path_buf(), reason };
    // froth's own layout has a fixed size; checking it first keeps ply-rs
    // away from truncated or over-counted files (it panics on some).
    let text = String::from_utf8_lossy(&bytes[..end]);
    let count = |el: &str| -> Option<usize> {
        text.lines().find_map(|l| l.strip_prefix(&format!("element {el} ")).and_then(|n| n.trim().parse().ok()))
    };
    let nprops = text.lines().filter(|l| l.starts_with("property float ")).count();
    let (nv, nf) = (count("vertex"), count("face"));
    match (nv, nf) {
        (Some(nv), Some(nf))
            if text.contains("format binary_little_endian 1.0")
                && nv.checked_mul(4 * nprops).zip(nf.checked_mul(13)).and_then(|(a, b)| a.checked_add(b))
                    == Some(bytes.len() - end) => {}
        _ => return Err(bad("truncated, or not froth's mesh layout (binary vertex floats, triangle faces)".into())),
    }
    let ply = Parser::<DefaultElement>::new().read_ply(&mut &bytes[..]).map_err(|e| bad(format!("ply-rs: {e}")))?;
    let verts = ply.payload.get("vertex").ok_or_else(|| bad("no vertex element".into()))?;
    let faces = ply.payload.get("face").ok_or_else(|| bad("no face element".into()))?;
    let f = |e: &DefaultElement, k: &str| match e.get(k) {
        Some(Property::Float(v)) => Ok(*v),
        _ => Err(bad(format!("vertex property `{k}` missing or not float"))),
    };
    let mut mesh = Mesh::default();
    let fluids: Vec<String> = ply.header.elements["vertex"]
        .properties
        .keys()
        .filter_map(|k| k.strip_prefix("c_").map(String::from))
        .collect();
    mesh.fractions = fluids.iter().map(|n| (n.clone(), Vec::with_capacity(verts.len()))).collect();
    for e in verts {
        mesh.pos.push([f(e, "x")? as f64, f(e, "y")? as f64, f(e, "z")? as f64]);
        mesh.normal.push([f(e, "nx")?, f(e, "ny")?, f(e, "nz")?]);
        mesh.velocity.push([f(e, "vx")?, f(e, "vy")?, f(e, "vz")?]);
        for (n, c) in mesh.fractions.iter_mut() {
            c.push(f(e, &format!("c_{n}"))?);
        }
    }
    for e in faces {
        match e.get("vertex_indices") {
            Some(Property::ListUInt(l)) if l.len() == 3 && l.iter().all(|&v| (v as usize) < verts.len()) => {
                mesh.tris.push([l[0], l[1], l[2]])
            }
            _ => return Err(bad("a face is not a triangle of valid vertex indices".into())),
        }
    }
    Ok((header, mesh))
}
