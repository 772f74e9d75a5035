//! Bubble cache frames `bubbles.<frame:04>.ply`: binary little-endian PLY
//! through `formats::ply`, element `vertex` with `x y z radius vx vy vz`
//! (float), `state` (uchar: 0 wet, 1 dry foam), `id` (uint), `age` (float,
//! s). Header comments: `froth <version>`, `frame <f>`, `time <t>`,
//! `scene_hash <64 hex>`, `gas <dissolved> <sites> <bubbles> <burst>` (m^3 of
//! free gas, the balance the tests check).

use std::path::Path;

use super::ply::{self, zip3, Column, Data, ElementOut, Header, PlyError, PropType, PropertyDef, Scalar};

/// What read errors call a bubble frame file.
const FILE: &str = "froth bubble PLY";
/// What write errors call a bubble frame.
const ITEM: &str = "bubble frame";

/// One frame of bubbles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BubbleFrame {
    pub frame: u32,
    pub time: f64,
    pub scene_hash: String,
    pub ledger: [f64; 4],
    pub x: Vec<[f32; 3]>,
    pub radius: Vec<f32>,
    pub v: Vec<[f32; 3]>,
    pub dry: Vec<bool>,
    pub id: Vec<u32>,
    pub age: Vec<f32>,
}

/// The `vertex` properties, in file order.
const PROPS: [(&str, Scalar); 10] = [
    ("x", Scalar::Float),
    ("y", Scalar::Float),
    ("z", Scalar::Float),
    ("radius", Scalar::Float),
    ("vx", Scalar::Float),
    ("vy", Scalar::Float),
    ("vz", Scalar::Float),
    ("state", Scalar::UChar),
    ("id", Scalar::UInt),
    ("age", Scalar::Float),
];

/// The `vertex` element of a frame whose arrays are checked.
fn vertex_element(f: &BubbleFrame) -> ElementOut<'_> {
    let columns = vec![
        Column::float("x", |i| f.x[i][0]),
        Column::float("y", |i| f.x[i][1]),
        Column::float("z", |i| f.x[i][2]),
        Column::float("radius", |i| f.radius[i]),
        Column::float("vx", |i| f.v[i][0]),
        Column::float("vy", |i| f.v[i][1]),
        Column::float("vz", |i| f.v[i][2]),
        Column::uchar("state", |i| f.dry[i] as u8),
        Column::uint("id", |i| f.id[i]),
        Column::float("age", |i| f.age[i]),
    ];
    ElementOut { name: "vertex", count: f.x.len(), columns }
}

/// Encode a frame (deterministic bytes). Errors name `<memory>` as path.
pub fn encode(f: &BubbleFrame) -> Result<Vec<u8>, PlyError> {
    let n = f.x.len();
    if [f.radius.len(), f.v.len(), f.dry.len(), f.id.len(), f.age.len()].iter().any(|&l| l != n) {
        return Err(PlyError::invalid(ITEM, "bubble arrays differ in length"));
    }
    let vertex = vertex_element(f);
    if let Some(at) = vertex.first_non_finite() {
        return Err(PlyError::non_finite(ITEM, at));
    }
    let comments = [
        format!("froth {}", env!("CARGO_PKG_VERSION")),
        format!("frame {}", f.frame),
        format!("time {:?}", f.time),
        format!("scene_hash {}", f.scene_hash),
        format!("gas {:?} {:?} {:?} {:?}", f.ledger[0], f.ledger[1], f.ledger[2], f.ledger[3]),
    ];
    ply::encode(&comments, &[vertex]).map_err(|r| PlyError::invalid(ITEM, r))
}

/// Write a frame atomically. The error is an I/O error (the caller names
/// the file): the write's own, or one of kind `InvalidData` saying what in
/// the frame cannot be written.
pub fn write(path: &Path, f: &BubbleFrame) -> std::io::Result<()> {
    let bytes = encode(f).map_err(PlyError::into_io)?;
    super::atomic::write_atomic(path, &bytes)
}

/// The header of a bubble frame file and where its body starts, checked to
/// be froth's layout: one `vertex` element with `PROPS`.
fn read_layout(path: &Path, bytes: &[u8]) -> Result<(Header, usize), PlyError> {
    let bad = |why: String| PlyError::format(path, FILE, why);
    let (header, body) = ply::parse_header(bytes).map_err(bad)?;
    let want: Vec<PropertyDef> =
        PROPS.iter().map(|(n, t)| PropertyDef { name: n.to_string(), ty: PropType::Scalar(*t) }).collect();
    match header.elements.as_slice() {
        [e] if e.name == "vertex" && e.props == want => Ok((header, body)),
        _ => Err(bad("not froth's layout (one `vertex` element of x y z radius vx vy vz state id age)".into())),
    }
}

/// The header's frame, time, scene hash and gas ledger.
fn read_comments(path: &Path, header: &Header) -> Result<(u32, f64, String, [f64; 4]), PlyError> {
    let bad = |why: &str| PlyError::format(path, FILE, why);
    let frame = header.comment("frame").and_then(|v| v.parse().ok()).ok_or_else(|| bad("no frame"))?;
    let time = header.comment("time").and_then(|v| v.parse().ok()).ok_or_else(|| bad("no time"))?;
    let scene_hash = header.comment("scene_hash").ok_or_else(|| bad("no scene_hash"))?.to_string();
    let g: Vec<f64> = header.comment("gas").unwrap_or_default().split(' ').filter_map(|v| v.parse().ok()).collect();
    let ledger = <[f64; 4]>::try_from(g).map_err(|_| bad("no gas ledger"))?;
    Ok((frame, time, scene_hash, ledger))
}

/// Read a bubble frame; a truncated or foreign file is an error naming it.
pub fn read(path: &Path) -> Result<BubbleFrame, PlyError> {
    let bytes = ply::read_file(path)?;
    let bad = |r: String| PlyError::format(path, FILE, r);
    let (header, body) = read_layout(path, &bytes)?;
    let mut elements = ply::decode(&header, &bytes[body..]).map_err(bad)?;
    let (frame, time, scene_hash, ledger) = read_comments(path, &header)?;
    let vertex = &mut elements[0];
    let mut f = |k: &str| vertex.take_floats(k).map_err(bad);
    let x = zip3(f("x")?, f("y")?, f("z")?);
    let radius = f("radius")?;
    let v = zip3(f("vx")?, f("vy")?, f("vz")?);
    let age = f("age")?;
    let (Some(Data::UChar(state)), Some(Data::UInt(id))) =
        (vertex.take("state").map(|p| p.values), vertex.take("id").map(|p| p.values))
    else {
        return Err(bad("vertex property `state` or `id` missing".into()));
    };
    let dry = state.into_iter().map(|s| s != 0).collect();
    Ok(BubbleFrame { frame, time, scene_hash, ledger, x, radius, v, dry, id, age })
}
