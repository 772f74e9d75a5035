//! Bubble cache frames `bubbles.<frame:04>.ply`: binary little-endian PLY
//! through ply-rs, element `vertex` with `x y z radius vx vy vz` (float),
//! `state` (uchar: 0 wet, 1 dry foam), `id` (uint), `age` (float, s).
//! Header comments: `froth <version>`, `frame <f>`, `time <t>`,
//! `scene_hash <64 hex>`, `gas <dissolved> <sites> <bubbles> <burst>` (m^3 of
//! free gas, the balance the tests check).

use std::path::Path;

use ply_rs::ply::{Addable, ElementDef, Encoding, Ply, PropertyAccess, PropertyDef, PropertyType, ScalarType};
use ply_rs::writer::Writer;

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

struct Row<'a> {
    f: Option<&'a BubbleFrame>,
    i: usize,
}

impl PropertyAccess for Row<'_> {
    fn new() -> Self {
        Row { f: None, i: 0 }
    }
    fn get_float(&self, name: &String) -> Option<f32> {
        let (f, i) = (self.f?, self.i);
        Some(match name.as_str() {
            "x" => f.x[i][0],
            "y" => f.x[i][1],
            "z" => f.x[i][2],
            "radius" => f.radius[i],
            "vx" => f.v[i][0],
            "vy" => f.v[i][1],
            "vz" => f.v[i][2],
            "age" => f.age[i],
            _ => return None,
        })
    }
    fn get_uchar(&self, name: &String) -> Option<u8> {
        (name == "state").then(|| self.f.map(|f| f.dry[self.i] as u8))?
    }
    fn get_uint(&self, name: &String) -> Option<u32> {
        (name == "id").then(|| self.f.map(|f| f.id[self.i]))?
    }
}

/// Encode a frame (deterministic bytes).
pub fn encode(f: &BubbleFrame) -> Result<Vec<u8>, String> {
    let n = f.x.len();
    if [f.radius.len(), f.v.len(), f.dry.len(), f.id.len(), f.age.len()].iter().any(|&l| l != n) {
        return Err("bubble arrays differ in length".into());
    }
    if f.x.iter().chain(&f.v).flatten().chain(&f.radius).chain(&f.age).any(|c| !c.is_finite()) {
        return Err("a bubble value is not finite".into());
    }
    let mut ply = Ply::<Row>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    let c = &mut ply.header.comments;
    c.push(format!("froth {}", env!("CARGO_PKG_VERSION")));
    c.push(format!("frame {}", f.frame));
    c.push(format!("time {:?}", f.time));
    c.push(format!("scene_hash {}", f.scene_hash));
    c.push(format!("gas {:?} {:?} {:?} {:?}", f.ledger[0], f.ledger[1], f.ledger[2], f.ledger[3]));
    let mut el = ElementDef::new("vertex".to_string());
    for (name, t) in [
        ("x", ScalarType::Float),
        ("y", ScalarType::Float),
        ("z", ScalarType::Float),
        ("radius", ScalarType::Float),
        ("vx", ScalarType::Float),
        ("vy", ScalarType::Float),
        ("vz", ScalarType::Float),
        ("state", ScalarType::UChar),
        ("id", ScalarType::UInt),
        ("age", ScalarType::Float),
    ] {
        el.properties.add(PropertyDef::new(name.to_string(), PropertyType::Scalar(t)));
    }
    ply.header.elements.add(el);
    ply.payload.insert("vertex".to_string(), (0..n).map(|i| Row { f: Some(f), i }).collect());
    let mut out = Vec::new();
    Writer::new().write_ply(&mut out, &mut ply).map_err(|e| format!("ply-rs: {e}"))?;
    Ok(out)
}

/// Write a frame atomically.
pub fn write(path: &Path, f: &BubbleFrame) -> std::io::Result<()> {
    let bytes = encode(f).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    super::atomic::write_atomic(path, &bytes)
}

/// Owned row for the reader (fixed layout, no allocation per bubble).
#[derive(Default)]
struct ReadRow {
    x: [f32; 3],
    r: f32,
    v: [f32; 3],
    state: u8,
    id: u32,
    age: f32,
}

impl PropertyAccess for ReadRow {
    fn new() -> Self {
        ReadRow::default()
    }
    fn set_property(&mut self, name: String, p: ply_rs::ply::Property) {
        use ply_rs::ply::Property::*;
        match (name.as_str(), p) {
            ("x", Float(a)) => self.x[0] = a,
            ("y", Float(a)) => self.x[1] = a,
            ("z", Float(a)) => self.x[2] = a,
            ("radius", Float(a)) => self.r = a,
            ("vx", Float(a)) => self.v[0] = a,
            ("vy", Float(a)) => self.v[1] = a,
            ("vz", Float(a)) => self.v[2] = a,
            ("state", UChar(a)) => self.state = a,
            ("id", UInt(a)) => self.id = a,
            ("age", Float(a)) => self.age = a,
            _ => {}
        }
    }
}

/// The header froth writes, up to the vertex count.
const PROPS: &str = "property float x\nproperty float y\nproperty float z\nproperty float radius\n\
property float vx\nproperty float vy\nproperty float vz\nproperty uchar state\nproperty uint id\n\
property float age\nend_header\n";

/// Read a bubble frame; a truncated or foreign file is an error naming it.
pub fn read(path: &Path) -> Result<BubbleFrame, String> {
    let name = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
    let bad = |why: &str| format!("{name}: not a froth bubble PLY: {why}");
    let end = bytes.windows(11).position(|w| w == b"end_header\n").ok_or_else(|| bad("no end_header"))? + 11;
    let head = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not text"))?;
    let count: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .and_then(|n| n.parse().ok())
        .ok_or_else(|| bad("no vertex count"))?;
    if !head.starts_with("ply\nformat binary_little_endian 1.0\n") || !head.ends_with(PROPS) {
        return Err(bad("not froth's layout"));
    }
    if count.checked_mul(37) != Some(bytes.len() - end) {
        return Err(bad(&format!("truncated: {count} bubbles need {} bytes", count.saturating_mul(37))));
    }
    let comment = |k: &str| head.lines().find_map(|l| l.strip_prefix(&format!("comment {k} "))).map(str::to_string);
    let frame = comment("frame").and_then(|v| v.parse().ok()).ok_or_else(|| bad("no frame"))?;
    let time = comment("time").and_then(|v| v.parse().ok()).ok_or_else(|| bad("no time"))?;
    let scene_hash = comment("scene_hash").ok_or_else(|| bad("no scene_hash"))?;
    let g: Vec<f64> = comment("gas").unwrap_or_default().split(' ').filter_map(|v| v.parse().ok()).collect();
    let ledger = <[f64; 4]>::try_from(g).map_err(|_| bad("no gas ledger"))?;
    let ply =
        ply_rs::parser::Parser::<ReadRow>::new().read_ply(&mut &bytes[..]).map_err(|e| bad(&format!("ply-rs: {e}")))?;
    let rows = ply.payload.get("vertex").map(Vec::as_slice).unwrap_or(&[]);
    if rows.len() != count {
        return Err(bad("ply-rs read fewer bubbles than the header holds"));
    }
    Ok(BubbleFrame {
        frame,
        time,
        scene_hash,
        ledger,
        x: rows.iter().map(|r| r.x).collect(),
        radius: rows.iter().map(|r| r.r).collect(),
        v: rows.iter().map(|r| r.v).collect(),
        dry: rows.iter().map(|r| r.state != 0).collect(),
        id: rows.iter().map(|r| r.id).collect(),
        age: rows.iter().map(|r| r.age).collect(),
    })
}
