//! Particle cache frame files `fluid.<frame:04>.ply`: binary little-endian
//! PLY through `formats::ply`.
//!
//! Layout: one element `vertex` with `x y z vx vy vz density pressure` (float),
//! `id` (uint), `fluid` (uchar), then the float extras, then the int8 extras.
//! Types are written with the classic names (`float`, `uint`, `uchar`) and
//! `int8`; the reader accepts either spelling (`float32`, `uint32`, ...).
//! Header comments, in order: `froth <version>`, `frame <f>`, `time <t:?>`,
//! `spacing <dx:?>`, `scene_hash <64 hex>`, then `extra_comments`.
//!
//! The reader checks the header, the layout and the body length before it
//! decodes a value, so a foreign, truncated or over-long file is an error
//! naming it, never a panic.

use std::path::Path;

use super::ply::{self, zip3, Column, Data, ElementOut, Header, PlyError, PropType, Scalar};

#[cfg(test)]
mod tests;

/// What read errors call a particle frame file.
const FILE: &str = "froth particle PLY";
/// What write errors call a particle frame.
const ITEM: &str = "frame";

/// One frame of the particle cache.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParticleFrame {
    pub version: String,
    pub frame: u32,
    pub time: f64,
    pub spacing: f64,
    pub scene_hash: String,
    /// Further "key value" comments, written after the fixed ones.
    pub extra_comments: Vec<String>,
    pub x: Vec<[f32; 3]>,
    pub v: Vec<[f32; 3]>,
    pub density: Vec<f32>,
    pub pressure: Vec<f32>,
    pub id: Vec<u32>,
    pub fluid: Vec<u8>,
    /// Further float32 vertex properties, appended after `fluid` in this order.
    pub extra: Vec<(String, Vec<f32>)>,
    /// Further int8 vertex properties, appended after the float extras.
    pub extra_i8: Vec<(String, Vec<i8>)>,
}

impl ParticleFrame {
    /// Number of particles (length of `x`).
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// File name of a frame: `fluid.0042.ply`.
pub fn frame_file_name(frame: u32) -> String {
    format!("fluid.{frame:04}.ply")
}

const FIXED_COMMENTS: [&str; 5] = ["froth", "frame", "time", "spacing", "scene_hash"];
const FIXED_PROPS: [(&str, Scalar); 10] = [
    ("x", Scalar::Float),
    ("y", Scalar::Float),
    ("z", Scalar::Float),
    ("vx", Scalar::Float),
    ("vy", Scalar::Float),
    ("vz", Scalar::Float),
    ("density", Scalar::Float),
    ("pressure", Scalar::Float),
    ("id", Scalar::UInt),
    ("fluid", Scalar::UChar),
];

fn invalid(reason: impl Into<String>) -> PlyError {
    PlyError::invalid(ITEM, reason)
}

// ---------------------------------------------------------------- writing

/// Same identifier rule as the PLY header grammar.
fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
}

fn is_hash(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

/// The header facts a frame must hold: one-token version, finite time and
/// spacing, a scene hash, "key value" extra comments with new keys.
fn validate_comments(f: &ParticleFrame) -> Result<(), PlyError> {
    if f.version.is_empty() || f.version.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(invalid(format!("version {:?} must be one token", f.version)));
    }
    if !f.time.is_finite() || !f.spacing.is_finite() {
        return Err(invalid(format!("time {:?} and spacing {:?} must be finite", f.time, f.spacing)));
    }
    if !is_hash(&f.scene_hash) {
        return Err(invalid(format!("scene_hash {:?} is not 64 hex digits", f.scene_hash)));
    }
    for c in &f.extra_comments {
        let key = c.split(' ').next().unwrap_or("");
        if key.is_empty() || c.trim() != c || c.chars().any(|ch| ch.is_control()) || FIXED_COMMENTS.contains(&key) {
            return Err(invalid(format!(
                "extra comment {c:?} must be \"key value\" with a new key, no control characters"
            )));
        }
    }
    Ok(())
}

/// Every array as long as `x`, every extra property a fresh identifier.
fn validate_arrays(f: &ParticleFrame) -> Result<(), PlyError> {
    let n = f.x.len();
    let mut lens: Vec<(&str, usize)> = vec![
        ("v", f.v.len()),
        ("density", f.density.len()),
        ("pressure", f.pressure.len()),
        ("id", f.id.len()),
        ("fluid", f.fluid.len()),
    ];
    lens.extend(f.extra.iter().map(|(k, v)| (k.as_str(), v.len())));
    lens.extend(f.extra_i8.iter().map(|(k, v)| (k.as_str(), v.len())));
    if let Some((name, len)) = lens.iter().find(|(_, l)| *l != n) {
        return Err(invalid(format!("array `{name}` has length {len}, `x` has {n}")));
    }
    let mut names: Vec<&str> = FIXED_PROPS.iter().map(|(n, _)| *n).collect();
    for k in f.extra.iter().map(|(k, _)| k).chain(f.extra_i8.iter().map(|(k, _)| k)) {
        if !is_ident(k) || names.contains(&k.as_str()) {
            return Err(invalid(format!("extra property name {k:?} is not a fresh identifier")));
        }
        names.push(k);
    }
    Ok(())
}

/// The `vertex` element of a frame whose arrays are checked.
fn vertex_element(f: &ParticleFrame) -> ElementOut<'_> {
    let mut columns = Vec::with_capacity(FIXED_PROPS.len() + f.extra.len() + f.extra_i8.len());
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        columns.push(Column::float(name, move |i| f.x[i][k]));
    }
    for (k, name) in ["vx", "vy", "vz"].into_iter().enumerate() {
        columns.push(Column::float(name, move |i| f.v[i][k]));
    }
    columns.push(Column::float("density", |i| f.density[i]));
    columns.push(Column::float("pressure", |i| f.pressure[i]));
    columns.push(Column::uint("id", |i| f.id[i]));
    columns.push(Column::uchar("fluid", |i| f.fluid[i]));
    columns.extend(f.extra.iter().map(|(name, v)| Column::float(name.as_str(), |i| v[i])));
    columns.extend(f.extra_i8.iter().map(|(name, v)| Column::int8(name.as_str(), |i| v[i])));
    ElementOut { name: "vertex", count: f.len(), columns }
}

/// Encode a frame as PLY bytes (deterministic). Errors name `<memory>` as path.
pub fn encode_particle_ply(frame: &ParticleFrame) -> Result<Vec<u8>, PlyError> {
    validate_comments(frame)?;
    validate_arrays(frame)?;
    let vertex = vertex_element(frame);
    if let Some(at) = vertex.first_non_finite() {
        return Err(PlyError::non_finite(ITEM, at));
    }
    let mut comments = vec![
        format!("froth {}", frame.version),
        format!("frame {}", frame.frame),
        format!("time {:?}", frame.time),
        format!("spacing {:?}", frame.spacing),
        format!("scene_hash {}", frame.scene_hash),
    ];
    comments.extend(frame.extra_comments.iter().cloned());
    ply::encode(&comments, &[vertex]).map_err(invalid)
}

/// Write a frame atomically (temporary name in the same folder, then rename).
pub fn write_particle_ply(path: &Path, frame: &ParticleFrame) -> Result<(), PlyError> {
    let bytes = encode_particle_ply(frame).map_err(|e| e.with_path(path))?;
    super::atomic::write_atomic(path, &bytes).map_err(|source| PlyError::io(path, source))
}

// ---------------------------------------------------------------- reading

/// The header of a particle frame file and where its body starts, checked
/// to be froth's layout: one `vertex` element, the fixed properties in
/// order, then float and int8 extras.
fn read_layout(path: &Path, bytes: &[u8]) -> Result<(Header, usize), PlyError> {
    let err = |r: String| PlyError::format(path, FILE, r);
    let (header, body) = ply::parse_header(bytes).map_err(err)?;
    if let Some(e) = header.elements.iter().find(|e| e.name != "vertex") {
        return Err(err(format!("unexpected element `{}` (only one `vertex` element allowed)", e.name)));
    }
    // Element names are unique: this is the `vertex` element or none.
    let [vertex] = header.elements.as_slice() else { return Err(err("no `vertex` element".into())) };
    let props = &vertex.props;
    for (i, (want, wt)) in FIXED_PROPS.iter().enumerate() {
        match props.get(i) {
            Some(p) if p.name == *want && p.ty == PropType::Scalar(*wt) => {}
            Some(p) => {
                let t = type_name(p.ty);
                return Err(err(format!("property {i} is `{}` ({t}), expected `{want}` ({wt:?})", p.name)));
            }
            None => return Err(err(format!("missing property `{want}`"))),
        }
    }
    let extra_ok = |t: PropType| matches!(t, PropType::Scalar(Scalar::Float | Scalar::Char));
    if let Some(p) = props[FIXED_PROPS.len()..].iter().find(|p| !extra_ok(p.ty)) {
        let t = type_name(p.ty);
        return Err(err(format!("extra property `{}` has type {t}, only float and int8 supported", p.name)));
    }
    Ok((header, body))
}

/// A property type as errors show it: `Float`, `List(UChar, UInt)`.
fn type_name(t: PropType) -> String {
    match t {
        PropType::Scalar(s) => format!("{s:?}"),
        PropType::List { count, item } => format!("List({count:?}, {item:?})"),
    }
}

fn comment_value<'a>(path: &Path, comments: &'a [String], i: usize) -> Result<&'a str, PlyError> {
    let key = FIXED_COMMENTS[i];
    match comments.get(i).and_then(|c| c.split_once(' ')) {
        Some((k, v)) if k == key => Ok(v),
        _ => Err(PlyError::format(path, FILE, format!("comment {} must be `{key} <value>`", i + 1))),
    }
}

fn parse_value<T: std::str::FromStr>(path: &Path, key: &str, v: &str) -> Result<T, PlyError> {
    v.parse().map_err(|_| PlyError::format(path, FILE, format!("bad `{key}` value {v:?}")))
}

/// What a stage needs to decide whether a frame file can be skipped: its
/// frame, scene hash and particle count, from a full structural check of the
/// file (header and body length) without decoding the body.
pub fn read_particle_header(path: &Path) -> Result<(u32, String, usize), PlyError> {
    let bytes = ply::read_file(path)?;
    let (header, body) = read_layout(path, &bytes)?;
    ply::check_body_len(&header, bytes.len() - body).map_err(|r| PlyError::format(path, FILE, r))?;
    let frame = parse_value(path, "frame", comment_value(path, &header.comments, 1)?)?;
    let hash = comment_value(path, &header.comments, 4)?.to_string();
    Ok((frame, hash, header.elements[0].count))
}

/// The fixed comments' values: version, frame, time, spacing, scene hash.
fn read_comments(path: &Path, c: &[String]) -> Result<(String, u32, f64, f64, String), PlyError> {
    let version = comment_value(path, c, 0)?.to_string();
    let frame = parse_value(path, "frame", comment_value(path, c, 1)?)?;
    let time: f64 = parse_value(path, "time", comment_value(path, c, 2)?)?;
    let spacing: f64 = parse_value(path, "spacing", comment_value(path, c, 3)?)?;
    let scene_hash = comment_value(path, c, 4)?.to_string();
    if version.is_empty() || !time.is_finite() || !spacing.is_finite() || !is_hash(&scene_hash) {
        return Err(PlyError::format(path, FILE, "bad froth/time/spacing/scene_hash comment value"));
    }
    Ok((version, frame, time, spacing, scene_hash))
}

/// Read a frame file. Never panics; every problem is a `PlyError` naming `path`.
pub fn read_particle_ply(path: &Path) -> Result<ParticleFrame, PlyError> {
    let bytes = ply::read_file(path)?;
    let err = |r: String| PlyError::format(path, FILE, r);
    let (header, body) = read_layout(path, &bytes)?;
    let mut elements = ply::decode(&header, &bytes[body..]).map_err(err)?;
    drop(bytes);
    let (version, frame, time, spacing, scene_hash) = read_comments(path, &header.comments)?;
    let vertex = elements.remove(0);
    let mut cols = vertex.props.into_iter();
    // The layout is checked: these are the fixed properties, then the extras.
    let mut next = || cols.next().map(|p| (p.name, p.values));
    let mut float = || match next() {
        Some((_, Data::Float(v))) => Ok(v),
        _ => Err(err("a fixed float property is missing".into())),
    };
    let x = zip3(float()?, float()?, float()?);
    let v = zip3(float()?, float()?, float()?);
    let (density, pressure) = (float()?, float()?);
    let (Some((_, Data::UInt(id))), Some((_, Data::UChar(fluid)))) = (next(), next()) else {
        return Err(err("property `id` or `fluid` is missing".into()));
    };
    let (mut extra, mut extra_i8) = (Vec::new(), Vec::new());
    for (name, values) in std::iter::from_fn(next) {
        match values {
            Data::Float(v) => extra.push((name, v)),
            Data::Char(v) => extra_i8.push((name, v)),
            _ => return Err(err(format!("extra property `{name}` is neither float nor int8"))),
        }
    }
    let extra_comments = header.comments[FIXED_COMMENTS.len()..].to_vec();
    Ok(ParticleFrame {
        version,
        frame,
        time,
        spacing,
        scene_hash,
        extra_comments,
        x,
        v,
        density,
        pressure,
        id,
        fluid,
        extra,
        extra_i8,
    })
}
