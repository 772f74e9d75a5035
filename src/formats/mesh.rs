//! Mesh frame files: OBJ through `obj-exporter` (positions and normals,
//! six decimals: keep scenes in metres) and its PLY twin through
//! `formats::ply` (binary little-endian; positions, normals, velocity and
//! every fluid's mass fraction per vertex, which OBJ has no slot for).
//!
//! PLY layout: `element vertex` with `x y z nx ny nz vx vy vz` and one
//! `c_<fluid>` per fluid (float), `element face` with `list uchar uint
//! vertex_indices`. Header comments: `froth <version>`, `frame <f>`,
//! `time <t>`, `mesh <name>`, `surface_hash <64 hex>` (scene and surface
//! settings it was made from).

use std::fs;
use std::path::Path;

use obj_exporter::{Geometry, ObjSet, Object, Primitive, Shape, Vertex};

use super::ply::{self, zip3, Column, Data, ElementData, ElementOut, Header, PlyError, PropType, Scalar};
use crate::geometry::Mesh;

/// What read errors call a mesh PLY.
const FILE: &str = "froth mesh PLY";
/// What write errors call a mesh.
const ITEM: &str = "mesh";

/// Header facts of a mesh frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshHeader {
    pub version: String,
    pub frame: u32,
    pub time: f64,
    pub name: String,
    pub surface_hash: String,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PlyError + '_ {
    move |source| PlyError::io(path, source)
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

/// The vertex and face elements of a mesh whose arrays are checked.
fn elements(mesh: &Mesh) -> [ElementOut<'_>; 2] {
    let m = mesh;
    let mut columns = Vec::with_capacity(9 + m.fractions.len());
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        columns.push(Column::float(name, move |i| m.pos[i][k] as f32));
    }
    for (k, name) in ["nx", "ny", "nz"].into_iter().enumerate() {
        columns.push(Column::float(name, move |i| m.normal[i][k]));
    }
    for (k, name) in ["vx", "vy", "vz"].into_iter().enumerate() {
        columns.push(Column::float(name, move |i| m.velocity[i][k]));
    }
    columns.extend(m.fractions.iter().map(|(f, c)| Column::float(format!("c_{f}"), |i| c[i])));
    let vertex = ElementOut { name: "vertex", count: m.pos.len(), columns };
    let indices = Column::list_uint("vertex_indices", |i| &m.tris[i][..]);
    [vertex, ElementOut { name: "face", count: m.tris.len(), columns: vec![indices] }]
}

/// Binary PLY of `mesh` with its header facts. Errors name `<memory>` as
/// path.
pub fn encode_ply(h: &MeshHeader, mesh: &Mesh) -> Result<Vec<u8>, PlyError> {
    let n = mesh.pos.len();
    if mesh.normal.len() != n || mesh.velocity.len() != n || mesh.fractions.iter().any(|(_, c)| c.len() != n) {
        return Err(PlyError::invalid(ITEM, "vertex attribute arrays differ in length"));
    }
    if let Some(t) = mesh.tris.iter().find(|t| t.iter().any(|&v| v as usize >= n)) {
        return Err(PlyError::invalid(ITEM, format!("triangle {t:?} refers past the {n} vertices")));
    }
    let comments = [
        format!("froth {}", h.version),
        format!("frame {}", h.frame),
        format!("time {:?}", h.time),
        format!("mesh {}", h.name),
        format!("surface_hash {}", h.surface_hash),
    ];
    ply::encode(&comments, &elements(mesh)).map_err(|r| PlyError::invalid(ITEM, r))
}

/// Write `name`'s OBJ and PLY atomically (OBJ first: the PLY's header is
/// what says a frame is done).
pub fn write_mesh(obj: &Path, ply: &Path, h: &MeshHeader, mesh: &Mesh) -> Result<(), PlyError> {
    super::atomic::write_atomic_with(obj, |w| write_obj(&h.name, mesh, w)).map_err(io(obj))?;
    let p = encode_ply(h, mesh).map_err(|e| e.with_path(ply))?;
    super::atomic::write_atomic(ply, &p).map_err(io(ply))
}

/// Parse the header at the start of `bytes`: the layout, its facts and
/// where the body starts.
fn parse_header(path: &Path, bytes: &[u8]) -> Result<(Header, MeshHeader, usize), PlyError> {
    let bad = |reason: String| PlyError::format(path, FILE, reason);
    let (header, body) = ply::parse_header(bytes).map_err(bad)?;
    let get = |k: &str| header.comment(k).ok_or_else(|| bad(format!("no `{k}` comment")));
    let facts = MeshHeader {
        version: get("froth")?.to_string(),
        frame: parse_value(path, "frame", get("frame")?)?,
        time: parse_value(path, "time", get("time")?)?,
        name: get("mesh")?.to_string(),
        surface_hash: get("surface_hash")?.to_string(),
    };
    Ok((header, facts, body))
}

fn parse_value<T: std::str::FromStr>(path: &Path, key: &str, v: &str) -> Result<T, PlyError> {
    v.parse().map_err(|_| PlyError::format(path, FILE, format!("bad `{key}` value {v:?}")))
}

/// Header comments of a mesh PLY, reading only the header (the surface
/// stage asks it of every mesh to decide whether a frame is up to date).
pub fn read_mesh_header(path: &Path) -> Result<MeshHeader, PlyError> {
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
    parse_header(path, &head).map(|h| h.1)
}

/// The triangles of the `face` element, each of vertex indices below `nv`.
fn triangles(path: &Path, face: &mut ElementData, nv: usize) -> Result<Vec<[u32; 3]>, PlyError> {
    let Some(ply::PropertyData { values: Data::UInt(items), lens: Some(lens), .. }) = face.take("vertex_indices")
    else {
        return Err(PlyError::format(path, FILE, "face property `vertex_indices` missing or not a list of uint"));
    };
    let mut tris = Vec::with_capacity(lens.len());
    let mut at = 0;
    for (i, n) in lens.into_iter().enumerate() {
        match items.get(at..at + n).unwrap_or_default() {
            &[a, b, c] if [a, b, c].iter().all(|&v| (v as usize) < nv) => tris.push([a, b, c]),
            l => {
                let why = format!("vertex_indices {l:?} is not a triangle of the {nv} vertices");
                return Err(PlyError::row(path, FILE, "face", i, why));
            }
        }
        at += n;
    }
    Ok(tris)
}

/// froth's mesh layout: a `vertex` element of float properties `x y z nx
/// ny nz vx vy vz` and `c_<fluid>`, a `face` element with `vertex_indices`
/// (a list of uint).
fn check_layout(header: &Header) -> Result<(), String> {
    let (Some(vertex), Some(face)) = (header.element("vertex"), header.element("face")) else {
        return Err("no `vertex` and `face` elements".into());
    };
    let float = PropType::Scalar(Scalar::Float);
    for name in ["x", "y", "z", "nx", "ny", "nz", "vx", "vy", "vz"] {
        if vertex.prop(name).is_none_or(|p| p.ty != float) {
            return Err(format!("vertex property `{name}` missing or not float"));
        }
    }
    if let Some(p) = vertex.props.iter().find(|p| p.ty != float) {
        return Err(format!("vertex property `{}` is not float", p.name));
    }
    match face.prop("vertex_indices").map(|p| p.ty) {
        Some(PropType::List { item: Scalar::UInt, .. }) => Ok(()),
        _ => Err("face property `vertex_indices` missing or not a list of uint".into()),
    }
}

/// Read a mesh PLY back (positions, normals, velocity, fractions, faces).
pub fn read_mesh_ply(path: &Path) -> Result<(MeshHeader, Mesh), PlyError> {
    let bytes = ply::read_file(path)?;
    let (header, facts, body) = parse_header(path, &bytes)?;
    let bad = |reason: String| PlyError::format(path, FILE, reason);
    check_layout(&header).map_err(bad)?;
    let mut elements = ply::decode(&header, &bytes[body..]).map_err(bad)?;
    drop(bytes);
    let mut element = |name: &str| {
        let k = elements.iter().position(|e| e.name == name).ok_or_else(|| bad(format!("no {name} element")))?;
        Ok::<_, PlyError>(elements.swap_remove(k))
    };
    let (mut vertex, mut face) = (element("vertex")?, element("face")?);
    let fluids: Vec<String> = vertex.props.iter().filter_map(|p| p.name.strip_prefix("c_").map(String::from)).collect();
    let mut f = |k: &str| vertex.take_floats(k).map_err(bad);
    let pos = zip3(f("x")?, f("y")?, f("z")?).into_iter().map(|p| p.map(|c| c as f64)).collect();
    let normal = zip3(f("nx")?, f("ny")?, f("nz")?);
    let velocity = zip3(f("vx")?, f("vy")?, f("vz")?);
    let fractions =
        fluids.into_iter().map(|n| Ok((n.clone(), f(&format!("c_{n}"))?))).collect::<Result<_, PlyError>>()?;
    let tris = triangles(path, &mut face, vertex.count)?;
    Ok((facts, Mesh { pos, normal, velocity, fractions, tris }))
}
