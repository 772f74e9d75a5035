//! Metadata blocks (file and grid metadata, sorted by name as OpenVDB
//! writes them) and the deterministic file UUID.

use std::io::{self, Write};

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::reader::{Reader, VdbError};
use crate::tree::{AnyGrid, Grid, Leaf};
use crate::value::{put_value, Value};
use crate::writer::{Out, WriteOptions};
use crate::LEAF_SLOTS;

pub(crate) enum Meta {
    Str(String),
    Bool(bool),
    I64(i64),
    Vec3i([i32; 3]),
}

/// Entries sorted by name, as OpenVDB (a std::map) writes them.
pub(crate) fn write_metadata<W: Write>(out: &mut Out<W>, mut entries: Vec<(&str, Meta)>) -> io::Result<()> {
    entries.sort_by(|a, b| a.0.cmp(b.0));
    out.u32(entries.len() as u32)?;
    for (name, m) in entries {
        out.string(name)?;
        match m {
            Meta::Str(s) => {
                out.string("string")?;
                out.string(&s)?;
            }
            Meta::Bool(b) => {
                out.string("bool")?;
                out.u32(1)?;
                out.u8(b as u8)?;
            }
            Meta::I64(v) => {
                out.string("int64")?;
                out.u32(8)?;
                out.i64(v)?;
            }
            Meta::Vec3i(v) => {
                out.string("vec3i")?;
                out.u32(12)?;
                out.vec3i(v)?;
            }
        }
    }
    Ok(())
}

/// A deterministic version-8 UUID: SHA-256 of the options and every grid's
/// header and leaves, so equal content gives equal bytes and different
/// frames still get different UUIDs.
pub(crate) fn uuid(grids: &[AnyGrid], opts: &WriteOptions, file_meta: &[(&str, &str)]) -> String {
    pub(crate) fn grid<T: Value>(h: &mut Sha256, g: &Grid<T>, buf: &mut Vec<u8>) {
        h.update((g.name.len() as u64).to_le_bytes());
        h.update(g.name.as_bytes());
        h.update(T::TREE_TYPE.as_bytes());
        h.update(g.class.vdb_name().as_bytes());
        h.update(g.voxel_size.to_le_bytes());
        g.translation.iter().for_each(|t| h.update(t.to_le_bytes()));
        buf.clear();
        put_value(g.background, false, buf);
        h.update(&buf[..]);
        h.update((g.leaves.len() as u64).to_le_bytes());
        // Each leaf's content folded to 64 bits in parallel (FNV-1a over
        // its bytes), the digests then hashed in order: the UUID stays a
        // function of the content at a fraction of hashing every byte.
        let leaves: Vec<(&[i32; 3], &Leaf<T>)> = g.leaves.iter().map(|(o, l)| (o, &**l)).collect();
        let digests: Vec<u64> = leaves
            .par_iter()
            .map(|(o, leaf)| {
                let mut b = Vec::with_capacity(LEAF_SLOTS * 12 + 76);
                o.iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
                leaf.mask.iter().for_each(|w| b.extend_from_slice(&w.to_le_bytes()));
                leaf.values.iter().for_each(|&v| put_value(v, false, &mut b));
                b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| (h ^ x as u64).wrapping_mul(0x0100_0000_01b3))
            })
            .collect();
        buf.clear();
        digests.iter().for_each(|d| buf.extend_from_slice(&d.to_le_bytes()));
        h.update(&buf[..]);
    }
    let mut h = Sha256::new();
    h.update(b"froth vdb");
    h.update([opts.zip as u8, opts.half as u8]);
    for (k, v) in file_meta {
        for s in [k, v] {
            h.update((s.len() as u64).to_le_bytes());
            h.update(s.as_bytes());
        }
    }
    let mut buf = Vec::new();
    for g in grids {
        match g {
            AnyGrid::Float(g) => grid(&mut h, g, &mut buf),
            AnyGrid::Vec3(g) => grid(&mut h, g, &mut buf),
        }
    }
    let d = h.finalize();
    let mut b = [0u8; 16];
    b.copy_from_slice(&d[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8 (custom)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 4122 variant
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The string entries of a metadata block, and the two a grid needs.
#[derive(Default)]
pub(crate) struct GridMeta {
    pub(crate) class: Option<String>,
    pub(crate) name: Option<String>,
    pub(crate) strings: Vec<(String, String)>,
}

pub(crate) fn read_metadata(c: &mut Reader) -> Result<GridMeta, VdbError> {
    let mut m = GridMeta::default();
    let count = c.u32()?;
    for _ in 0..count {
        let key = c.string()?;
        let ty = c.string()?;
        let n = c.u32()? as usize;
        let payload = c.take(n)?;
        if ty == "string" {
            let s = String::from_utf8_lossy(payload).into_owned();
            match key.as_str() {
                "class" => m.class = Some(s.clone()),
                "name" => m.name = Some(s.clone()),
                _ => {}
            }
            m.strings.push((key, s));
        }
    }
    Ok(m)
}
