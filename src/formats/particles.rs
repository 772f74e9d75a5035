//! Particle cache frame files `fluid.<frame:04>.ply`: binary little-endian PLY
//! written and read with `ply-rs` 0.1.3 through `PropertyAccess` on our own
//! row types.
//!
//! Layout: one element `vertex` with `x y z vx vy vz density pressure` (float),
//! `id` (uint), `fluid` (uchar), then the float extras, then the int8 extras.
//! ply-rs writes the classic type names (`float`, `uint`, `uchar`, `char`);
//! the reader accepts either spelling (`float32`, `uint32`, ...).
//! Header comments, in order: `froth <version>`, `frame <f>`, `time <t:?>`,
//! `spacing <dx:?>`, `scene_hash <64 hex>`, then `extra_comments`.
//!
//! The reader checks the header and the body length itself before ply-rs sees
//! the bytes, because ply-rs 0.1.3 panics on an over-long count
//! (`element vertex 99999999999999999999999`), merges duplicate property names
//! silently and ignores trailing bytes.

use std::fs;
use std::path::{Path, PathBuf};

use ply_rs::parser::Parser;
use ply_rs::ply::{
    Addable, ElementDef, Encoding, Ply, Property, PropertyAccess, PropertyDef, PropertyType, ScalarType,
};
use ply_rs::writer::Writer;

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

/// Error of reading or writing a particle frame file. Display names the file.
#[derive(Debug, thiserror::Error)]
pub enum PlyError {
    #[error("{}: I/O error: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not a (valid) froth particle PLY: foreign, corrupt or truncated file.
    #[error("{}: not a valid froth particle PLY: {reason}", .path.display())]
    Format { path: PathBuf, reason: String },
    /// The frame handed to the writer cannot be written.
    #[error("{}: cannot write frame: {reason}", .path.display())]
    Invalid { path: PathBuf, reason: String },
    #[error("{}: cannot write frame: vertex {index} property `{property}` is not finite ({value})", .path.display())]
    NonFinite { path: PathBuf, index: usize, property: String, value: f32 },
}

impl PlyError {
    fn with_path(mut self, p: &Path) -> Self {
        match &mut self {
            PlyError::Io { path, .. }
            | PlyError::Format { path, .. }
            | PlyError::Invalid { path, .. }
            | PlyError::NonFinite { path, .. } => *path = p.to_path_buf(),
        }
        self
    }
}

/// File name of a frame: `fluid.0042.ply`.
pub fn frame_file_name(frame: u32) -> String {
    format!("fluid.{frame:04}.ply")
}

const FIXED_COMMENTS: [&str; 5] = ["froth", "frame", "time", "spacing", "scene_hash"];
const FIXED_PROPS: [(&str, ScalarType); 10] = [
    ("x", ScalarType::Float),
    ("y", ScalarType::Float),
    ("z", ScalarType::Float),
    ("vx", ScalarType::Float),
    ("vy", ScalarType::Float),
    ("vz", ScalarType::Float),
    ("density", ScalarType::Float),
    ("pressure", ScalarType::Float),
    ("id", ScalarType::UInt),
    ("fluid", ScalarType::UChar),
];

fn memory() -> PathBuf {
    PathBuf::from("<memory>")
}

fn invalid(reason: impl Into<String>) -> PlyError {
    PlyError::Invalid { path: memory(), reason: reason.into() }
}

fn format_err(path: &Path, reason: impl Into<String>) -> PlyError {
    PlyError::Format { path: path.to_path_buf(), reason: reason.into() }
}

// ---------------------------------------------------------------- writing

/// Row view used by the ply-rs writer: borrows the frame, no copying.
struct RowRef<'a> {
    frame: Option<&'a ParticleFrame>,
    i: usize,
}

impl PropertyAccess for RowRef<'_> {
    fn new() -> Self {
        RowRef { frame: None, i: 0 }
    }
    fn get_float(&self, name: &String) -> Option<f32> {
        let (f, i) = (self.frame?, self.i);
        Some(match name.as_str() {
            "x" => f.x[i][0],
            "y" => f.x[i][1],
            "z" => f.x[i][2],
            "vx" => f.v[i][0],
            "vy" => f.v[i][1],
            "vz" => f.v[i][2],
            "density" => f.density[i],
            "pressure" => f.pressure[i],
            _ => f.extra.iter().find(|(n, _)| n == name)?.1[i],
        })
    }
    fn get_uint(&self, name: &String) -> Option<u32> {
        (name == "id").then(|| self.frame.map(|f| f.id[self.i]))?
    }
    fn get_uchar(&self, name: &String) -> Option<u8> {
        (name == "fluid").then(|| self.frame.map(|f| f.fluid[self.i]))?
    }
    fn get_char(&self, name: &String) -> Option<i8> {
        let f = self.frame?;
        Some(f.extra_i8.iter().find(|(n, _)| n == name)?.1[self.i])
    }
}

/// Same identifier rule as the ply-rs header grammar.
fn is_ident(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
}

fn is_hash(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

fn validate(f: &ParticleFrame) -> Result<(), PlyError> {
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
    for (arr, names) in [(&f.x, ["x", "y", "z"]), (&f.v, ["vx", "vy", "vz"])] {
        for (c, name) in names.into_iter().enumerate() {
            if let Some(i) = arr.iter().position(|p| !p[c].is_finite()) {
                return Err(non_finite(i, name, arr[i][c]));
            }
        }
    }
    let plain = [("density", &f.density), ("pressure", &f.pressure)];
    for (name, vals) in plain.into_iter().chain(f.extra.iter().map(|(k, v)| (k.as_str(), v))) {
        if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
            return Err(non_finite(i, name, vals[i]));
        }
    }
    Ok(())
}

fn non_finite(index: usize, property: &str, value: f32) -> PlyError {
    PlyError::NonFinite { path: memory(), index, property: property.to_string(), value }
}

/// Encode a frame as PLY bytes (deterministic). Errors name `<memory>` as path.
pub fn encode_particle_ply(frame: &ParticleFrame) -> Result<Vec<u8>, PlyError> {
    validate(frame)?;
    let mut ply = Ply::<RowRef>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    let h = &mut ply.header.comments;
    h.push(format!("froth {}", frame.version));
    h.push(format!("frame {}", frame.frame));
    h.push(format!("time {:?}", frame.time));
    h.push(format!("spacing {:?}", frame.spacing));
    h.push(format!("scene_hash {}", frame.scene_hash));
    h.extend(frame.extra_comments.iter().cloned());

    let mut el = ElementDef::new("vertex".to_string());
    let props = FIXED_PROPS
        .iter()
        .map(|(n, t)| (n.to_string(), t.clone()))
        .chain(frame.extra.iter().map(|(n, _)| (n.clone(), ScalarType::Float)))
        .chain(frame.extra_i8.iter().map(|(n, _)| (n.clone(), ScalarType::Char)));
    for (name, t) in props {
        el.properties.add(PropertyDef::new(name, PropertyType::Scalar(t)));
    }
    ply.header.elements.add(el);
    let rows = (0..frame.len()).map(|i| RowRef { frame: Some(frame), i }).collect();
    ply.payload.insert("vertex".to_string(), rows);

    let mut out = Vec::new();
    Writer::new().write_ply(&mut out, &mut ply).map_err(|e| invalid(format!("ply-rs: {e}")))?;
    // ply-rs names int8 `char`, which meshio does not read; `int8` is the
    // same type in the PLY spec and has the same length, so the body and
    // every offset stay as they are.
    if let Some(end) = out.windows(11).position(|w| w == b"end_header\n") {
        let pat = b"property char ";
        let mut k = 0;
        while k + pat.len() <= end {
            if &out[k..k + pat.len()] == pat {
                out[k + 9..k + 13].copy_from_slice(b"int8");
                k += pat.len();
            } else {
                k += 1;
            }
        }
    }
    Ok(out)
}

/// Write a frame atomically (temporary name in the same folder, then rename).
pub fn write_particle_ply(path: &Path, frame: &ParticleFrame) -> Result<(), PlyError> {
    let bytes = encode_particle_ply(frame).map_err(|e| e.with_path(path))?;
    super::atomic::write_atomic(path, &bytes).map_err(|source| PlyError::Io { path: path.to_path_buf(), source })
}

// ---------------------------------------------------------------- reading

/// Columns the parser fills. ply-rs builds one `E` per vertex and keeps them
/// all; with a zero-sized `Row` that appends to these (per thread) instead,
/// the parsed payload costs nothing and a read holds the file and the
/// columns only.
#[derive(Default)]
struct Cols {
    x: Vec<[f32; 3]>,
    v: Vec<[f32; 3]>,
    density: Vec<f32>,
    pressure: Vec<f32>,
    id: Vec<u32>,
    fluid: Vec<u8>,
    ef: Vec<Vec<f32>>,
    ei: Vec<Vec<i8>>,
    /// Extras seen in the current row.
    nf: usize,
    ni: usize,
}

thread_local! {
    static COLS: std::cell::RefCell<Cols> = std::cell::RefCell::new(Cols::default());
}

struct Row;

impl PropertyAccess for Row {
    fn new() -> Self {
        Row
    }
    fn set_property(&mut self, name: String, p: Property) {
        COLS.with(|c| {
            let c = &mut *c.borrow_mut();
            let last = |v: &mut Vec<[f32; 3]>, k: usize, a: f32| {
                if let Some(r) = v.last_mut() {
                    r[k] = a
                }
            };
            match (name.as_str(), p) {
                // `x` opens a row (the header pass checked the layout).
                ("x", Property::Float(a)) => {
                    c.x.push([a, 0.0, 0.0]);
                    c.nf = 0;
                    c.ni = 0;
                }
                ("y", Property::Float(a)) => last(&mut c.x, 1, a),
                ("z", Property::Float(a)) => last(&mut c.x, 2, a),
                ("vx", Property::Float(a)) => c.v.push([a, 0.0, 0.0]),
                ("vy", Property::Float(a)) => last(&mut c.v, 1, a),
                ("vz", Property::Float(a)) => last(&mut c.v, 2, a),
                ("density", Property::Float(a)) => c.density.push(a),
                ("pressure", Property::Float(a)) => c.pressure.push(a),
                ("id", Property::UInt(a)) => c.id.push(a),
                ("fluid", Property::UChar(a)) => c.fluid.push(a),
                (_, Property::Float(a)) => {
                    if let Some(col) = c.ef.get_mut(c.nf) {
                        col.push(a);
                    }
                    c.nf += 1;
                }
                (_, Property::Char(a)) => {
                    if let Some(col) = c.ei.get_mut(c.ni) {
                        col.push(a);
                    }
                    c.ni += 1;
                }
                _ => {} // schema was checked before parsing
            }
        })
    }
}

/// What our own header pass found.
struct HeaderInfo {
    count: usize,
    props: Vec<(String, ScalarType)>,
}

fn scalar(t: &str) -> Option<(ScalarType, usize)> {
    use ScalarType::*;
    Some(match t {
        "char" | "int8" => (Char, 1),
        "uchar" | "uint8" => (UChar, 1),
        "short" | "int16" => (Short, 2),
        "ushort" | "uint16" => (UShort, 2),
        "int" | "int32" => (Int, 4),
        "uint" | "uint32" => (UInt, 4),
        "float" | "float32" => (Float, 4),
        "double" | "float64" => (Double, 8),
        _ => return None,
    })
}

/// Check header structure and body length before ply-rs sees the bytes.
fn precheck(path: &Path, bytes: &[u8]) -> Result<HeaderInfo, PlyError> {
    let err = |r: String| format_err(path, r);
    if !bytes.starts_with(b"ply\n") {
        return Err(err("missing `ply` magic line".into()));
    }
    let mut pos = 0;
    let mut line_no = 0;
    let mut format_ok = false;
    let mut element: Option<usize> = None;
    let mut props: Vec<(String, ScalarType)> = Vec::new();
    let mut row = 0usize;
    loop {
        let Some(nl) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(err("header has no `end_header` line (truncated?)".into()));
        };
        let raw = &bytes[pos..pos + nl];
        pos += nl + 1;
        line_no += 1;
        let line = std::str::from_utf8(raw).map_err(|_| err(format!("header line {line_no} is not UTF-8 text")))?;
        let tok: Vec<&str> = line.split_ascii_whitespace().collect();
        match tok.as_slice() {
            ["ply"] if line_no == 1 => {}
            ["end_header"] => break,
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", enc, ver] => {
                if *enc != "binary_little_endian" || *ver != "1.0" {
                    return Err(err(format!("format `{enc} {ver}`, expected `binary_little_endian 1.0`")));
                }
                format_ok = true;
            }
            ["element", name, n] => {
                if *name != "vertex" || element.is_some() {
                    return Err(err(format!("unexpected element `{name}` (only one `vertex` element allowed)")));
                }
                element = Some(n.parse().map_err(|_| err(format!("bad vertex count `{n}`")))?);
            }
            ["property", t, name] if element.is_some() => {
                let (st, size) =
                    scalar(t).ok_or_else(|| err(format!("property `{name}` has unsupported type `{t}`")))?;
                if props.iter().any(|(p, _)| p == name) {
                    return Err(err(format!("duplicate property `{name}`")));
                }
                props.push((name.to_string(), st));
                row += size;
            }
            _ => return Err(err(format!("unexpected header line {line_no}: {line:?}"))),
        }
    }
    if !format_ok {
        return Err(err("no `format` line".into()));
    }
    let count = element.ok_or_else(|| err("no `vertex` element".into()))?;
    for (i, (want, wt)) in FIXED_PROPS.iter().enumerate() {
        match props.get(i) {
            Some((n, t)) if n == want && t == wt => {}
            Some((n, t)) => {
                return Err(err(format!("property {i} is `{n}` ({t:?}), expected `{want}` ({wt:?})")));
            }
            None => return Err(err(format!("missing property `{want}`"))),
        }
    }
    if let Some((n, t)) =
        props[FIXED_PROPS.len()..].iter().find(|(_, t)| !matches!(t, ScalarType::Float | ScalarType::Char))
    {
        return Err(err(format!("extra property `{n}` has type {t:?}, only float and int8 supported")));
    }
    let body = bytes.len() - pos;
    match count.checked_mul(row) {
        Some(want) if want == body => Ok(HeaderInfo { count, props }),
        Some(want) if want > body => {
            Err(err(format!("truncated body: header declares {count} vertices = {want} bytes, file has {body}")))
        }
        Some(want) => Err(err(format!("{} trailing bytes after {count} vertices", body - want))),
        None => Err(err(format!("vertex count {count} is impossibly large"))),
    }
}

fn comment_value<'a>(path: &Path, comments: &'a [String], i: usize) -> Result<&'a str, PlyError> {
    let key = FIXED_COMMENTS[i];
    match comments.get(i).and_then(|c| c.split_once(' ')) {
        Some((k, v)) if k == key => Ok(v),
        _ => Err(format_err(path, format!("comment {} must be `{key} <value>`", i + 1))),
    }
}

fn parse_value<T: std::str::FromStr>(path: &Path, key: &str, v: &str) -> Result<T, PlyError> {
    v.parse().map_err(|_| format_err(path, format!("bad `{key}` value {v:?}")))
}

/// What a stage needs to decide whether a frame file can be skipped: its
/// frame, scene hash and particle count, from a full structural check of the
/// file (header and body length) without decoding the body.
pub fn read_particle_header(path: &Path) -> Result<(u32, String, usize), PlyError> {
    let bytes = fs::read(path).map_err(|source| PlyError::Io { path: path.to_path_buf(), source })?;
    let info = precheck(path, &bytes)?;
    let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap_or(0);
    let header = String::from_utf8_lossy(&bytes[..end]);
    let comments: Vec<String> = header.lines().filter_map(|l| l.strip_prefix("comment ")).map(str::to_string).collect();
    let frame = parse_value(path, "frame", comment_value(path, &comments, 1)?)?;
    let hash = comment_value(path, &comments, 4)?.to_string();
    Ok((frame, hash, info.count))
}

/// Read a frame file. Never panics; every problem is a `PlyError` naming `path`.
pub fn read_particle_ply(path: &Path) -> Result<ParticleFrame, PlyError> {
    let bytes = fs::read(path).map_err(|source| PlyError::Io { path: path.to_path_buf(), source })?;
    let info = precheck(path, &bytes)?;
    let extras = &info.props[FIXED_PROPS.len()..];
    let names = |t: ScalarType| extras.iter().filter(move |(_, s)| *s == t).map(|(n, _)| n.clone());
    let (fnames, inames): (Vec<String>, Vec<String>) =
        (names(ScalarType::Float).collect(), names(ScalarType::Char).collect());
    let n = info.count;
    COLS.with(|c| {
        *c.borrow_mut() = Cols {
            x: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            density: Vec::with_capacity(n),
            pressure: Vec::with_capacity(n),
            id: Vec::with_capacity(n),
            fluid: Vec::with_capacity(n),
            ef: fnames.iter().map(|_| Vec::with_capacity(n)).collect(),
            ei: inames.iter().map(|_| Vec::with_capacity(n)).collect(),
            nf: 0,
            ni: 0,
        }
    });
    let mut src: &[u8] = &bytes;
    let parsed = Parser::<Row>::new().read_ply(&mut src);
    let cols = COLS.with(|c| std::mem::take(&mut *c.borrow_mut()));
    drop(bytes);
    let ply = parsed.map_err(|e| format_err(path, format!("ply-rs: {e}")))?;
    let c = &ply.header.comments;
    let version = comment_value(path, c, 0)?.to_string();
    let frame = parse_value(path, "frame", comment_value(path, c, 1)?)?;
    let time: f64 = parse_value(path, "time", comment_value(path, c, 2)?)?;
    let spacing: f64 = parse_value(path, "spacing", comment_value(path, c, 3)?)?;
    let scene_hash = comment_value(path, c, 4)?.to_string();
    if version.is_empty() || !time.is_finite() || !spacing.is_finite() || !is_hash(&scene_hash) {
        return Err(format_err(path, "bad froth/time/spacing/scene_hash comment value"));
    }
    let lens = [cols.x.len(), cols.v.len(), cols.density.len(), cols.pressure.len(), cols.id.len(), cols.fluid.len()];
    let extra_lens = cols.ef.iter().map(Vec::len).chain(cols.ei.iter().map(Vec::len));
    if lens.iter().copied().chain(extra_lens).any(|l| l != n) {
        return Err(format_err(path, format!("ply-rs read fewer than the {n} vertices in every property")));
    }
    Ok(ParticleFrame {
        version,
        frame,
        time,
        spacing,
        scene_hash,
        extra_comments: c[FIXED_COMMENTS.len()..].to_vec(),
        x: cols.x,
        v: cols.v,
        density: cols.density,
        pressure: cols.pressure,
        id: cols.id,
        fluid: cols.fluid,
        extra: fnames.into_iter().zip(cols.ef).collect(),
        extra_i8: inames.into_iter().zip(cols.ei).collect(),
    })
}

// ---------------------------------------------------------------- tests

#[cfg(test)]
mod tests {
    use super::*;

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
        // count overflowing u64 makes ply-rs 0.1.3 panic: we must catch it first
        let s = String::from_utf8_lossy(&bytes[..hlen])
            .replace("element vertex 3", "element vertex 99999999999999999999999");
        assert!(assert_read_fails(&p, s.as_bytes()).contains("vertex count"));
        let s =
            String::from_utf8_lossy(&bytes[..hlen]).replace("element vertex 3", "element vertex 400000000000000000");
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
        // duplicate property names (ply-rs would silently merge them)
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
            assert!(matches!(encode_particle_ply(&f), Err(PlyError::Invalid { .. })), "case {i}");
        }
        fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn meshio_agrees_on_point_count() {
        let py = "/usr/bin/python3";
        let has =
            std::process::Command::new(py).args(["-c", "import meshio"]).output().is_ok_and(|o| o.status.success());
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
}
