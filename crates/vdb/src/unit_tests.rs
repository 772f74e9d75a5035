//! Unit tests of the crate's internals: half conversion, slot numbering,
//! the sign fill, the value-array codes and the writer's checks.

use crate::compression::ArrayReader;
use crate::fill::{fill_internal, fill_leaf, SignFill};
use crate::reader::{parse, Reader};
use crate::tree::{bit, leaf_origin, leaf_slot, node4_origin, node4_slot, node5_origin, node5_slot, slot_offset};
use crate::value::put_value;
use crate::writer::Layout;
use crate::*;
use flate2::write::ZlibEncoder;
use flate2::{Compression, Decompress};
use std::io::{self, Cursor, Seek, SeekFrom, Write};

fn bytes_of(grids: &[AnyGrid], opts: WriteOptions) -> Vec<u8> {
    let mut c = Cursor::new(Vec::new());
    write(&mut c, grids, &opts).unwrap();
    c.into_inner()
}

#[test]
fn half_round_trips_every_half_and_rounds_to_nearest_even() {
    for h in 0..=u16::MAX {
        let f = f16_to_f32(h);
        if f.is_nan() {
            assert!(f32_to_f16(f) & 0x7c00 == 0x7c00 && f32_to_f16(f) & 0x3ff != 0);
            continue;
        }
        assert_eq!(f32_to_f16(f), h, "half {h:#06x} = {f}");
    }
    // Between two adjacent finite positive halves: below, at and above
    // the midpoint (exact in f32).
    for h in 0..0x7bffu16 {
        let (a, b) = (f16_to_f32(h), f16_to_f32(h + 1));
        let mid = (a as f64 + b as f64) / 2.0;
        let m = mid as f32;
        assert_eq!(m as f64, mid);
        let even = if h & 1 == 0 { h } else { h + 1 };
        assert_eq!(f32_to_f16(m), even, "tie at {m}");
        assert_eq!(f32_to_f16(f32::from_bits(m.to_bits() - 1)), h);
        assert_eq!(f32_to_f16(f32::from_bits(m.to_bits() + 1)), h + 1);
        assert_eq!(f32_to_f16(-m), even | 0x8000);
    }
    assert_eq!(f32_to_f16(65519.0), 0x7bff);
    assert_eq!(f32_to_f16(65520.0), 0x7c00);
    assert_eq!(f32_to_f16(1e-10), 0);
    assert_eq!(f32_to_f16(f32::INFINITY), 0x7c00);
    assert_eq!(f16_to_f32(0x3c00), 1.0);
    assert_eq!(f32_to_f16(0.3), 0x34cd);
    assert_eq!(f16_to_f32(0x34cd) as f64, 0.300048828125);
}

#[test]
fn slot_indices_are_z_fastest() {
    assert_eq!(leaf_slot([1, 2, 3]), 64 + 16 + 3);
    assert_eq!(leaf_slot([-1, -1, -1]), 511);
    assert_eq!(node4_slot([8, 16, 24]), (1 << 8) | (2 << 4) | 3);
    assert_eq!(node5_slot([128, 0, -128]), (1 << 10) | 31);
    assert_eq!(slot_offset(node5_slot([128, 0, -128]), 5, 7), [128, 0, 31 * 128]);
    assert_eq!(leaf_origin([-1, 7, 8]), [-8, 0, 8]);
    assert_eq!(node5_origin([-1, 4095, i32::MAX]), [-4096, 0, i32::MAX - 4095]);
}

#[test]
fn leaf_fill_follows_openvdb_scan_lines() {
    let mut g = Grid::new("s", GridClass::LevelSet, 1.0, 3.0f32);
    // Active voxels: (0,0,5) inside, (0,1,2) outside, (1,0,0) inside.
    g.set([0, 0, 5], -1.0);
    g.set([0, 1, 2], 1.0);
    g.set([1, 0, 0], -0.5);
    let leaf = &g.leaves[&[0, 0, 0]];
    let mut out = [0.0; LEAF_SLOTS];
    fill_leaf(leaf, -3.0, 3.0, &mut out);
    // Before the first active voxel: its sign (inside).
    assert_eq!(out[leaf_slot([0, 0, 0])], -3.0);
    assert_eq!(out[leaf_slot([0, 0, 7])], -3.0);
    // Row (0,1,*) starts from the x row's carried sign (inside) until
    // (0,1,2) switches to outside.
    assert_eq!(out[leaf_slot([0, 1, 1])], -3.0);
    assert_eq!(out[leaf_slot([0, 1, 3])], 3.0);
    // Row (0,2,*) starts from the sign at (0,1,0), which is inside:
    // not the last active voxel in linear order (outside).
    assert_eq!(out[leaf_slot([0, 2, 0])], -3.0);
    // x = 1 starts inside again at its active (1,0,0).
    assert_eq!(out[leaf_slot([1, 5, 5])], -3.0);
    assert_eq!(out[leaf_slot([0, 0, 5])], -1.0);
    // A leaf of outside voxels only.
    let mut g = Grid::new("s", GridClass::LevelSet, 1.0, 3.0f32);
    g.set([9, 9, 9], 0.5);
    fill_leaf(&g.leaves[&[8, 8, 8]], -3.0, 3.0, &mut out);
    assert!(out.iter().enumerate().all(|(s, &v)| v == if s == leaf_slot([9, 9, 9]) { 0.5 } else { 3.0 }));
}

#[test]
fn internal_fill_carries_child_signs() {
    // Node of side 2 (8 slots) for readability: child at slot 1 ends
    // inside, child at slot 5 ends outside.
    let (neg, first, last) = fill_internal(1, &[(1, true, true), (5, false, false)]);
    let inside: Vec<bool> = (0..8).map(|s| bit(&neg, s)).collect();
    // Slot 0 takes the first child's first value; the y row (1, 1, *)
    // after the outside child at slot 5 restarts from the sign carried
    // at the x row's start (inside), as OpenVDB's scan does.
    assert_eq!(inside, [true, false, true, true, true, false, true, true]);
    assert!(first && last);
    let (neg, first, last) = fill_internal(4, &[(4095, false, true)]);
    assert!(!first && last && (0..4095).all(|s| !bit(&neg, s)));
}

#[test]
fn value_arrays_with_active_mask_codes_decode() {
    // Hand-built arrays of 512 slots, active mask = first two slots.
    let mut mask = [0u64; 8];
    mask[0] = 0b11;
    let mut sel = [0u64; 8];
    sel[1] = 1; // slot 64 selected
    let bg = 2.0f32;
    for (zip, half) in [(false, false), (true, false), (false, true), (true, true)] {
        for code in 0..=6u8 {
            let mut b = vec![code];
            if matches!(code, 2 | 4 | 5) {
                b.extend_from_slice(&7.0f32.to_le_bytes());
            }
            if code == 5 {
                b.extend_from_slice(&9.0f32.to_le_bytes());
            }
            if matches!(code, 3..=5) {
                sel.iter().for_each(|w| b.extend_from_slice(&w.to_le_bytes()));
            }
            let n = if code == 6 { 512 } else { 2 };
            let mut raw = Vec::new();
            (0..n).for_each(|i| put_value(if i < 2 { [0.5f32, -0.25][i] } else { 5.0 }, half, &mut raw));
            if zip {
                let mut e = ZlibEncoder::new(Vec::new(), Compression::default());
                e.write_all(&raw).unwrap();
                let z = e.finish().unwrap();
                b.extend_from_slice(&(z.len() as i64).to_le_bytes());
                b.extend_from_slice(&z);
            } else {
                b.extend_from_slice(&raw);
            }
            b.push(0xEE); // a sentinel after the array
            let flags = FLAG_ACTIVE_MASK | if zip { FLAG_ZIP } else { 0 };
            let mut r = ArrayReader {
                grid: "t",
                flags,
                half,
                background: bg,
                inflate: Decompress::new(true),
                inflated: Vec::new(),
            };
            let mut c = Reader { b: &b, pos: 0 };
            let mut out = Vec::new();
            r.read(&mut c, 512, &mask, Some(&mut out)).unwrap();
            assert_eq!(c.u8().unwrap(), 0xEE, "code {code} zip {zip} half {half}");
            assert_eq!(&out[..2], &[0.5, -0.25]);
            let (at64, at65) = (out[64], out[65]);
            let expect = match code {
                0 => (2.0, 2.0),
                1 => (-2.0, -2.0),
                2 => (7.0, 7.0),
                3 => (2.0, -2.0),
                4 => (2.0, 7.0),
                5 => (9.0, 7.0),
                _ => (5.0, 5.0),
            };
            assert_eq!((at64, at65), expect, "code {code}");
        }
    }
    // Half + ACTIVE_MASK + zip with no active value: nothing at all.
    let mut r = ArrayReader {
        grid: "t",
        flags: FLAG_ACTIVE_MASK | FLAG_ZIP,
        half: true,
        background: bg,
        inflate: Decompress::new(true),
        inflated: Vec::new(),
    };
    let b = [0u8, 0xEE];
    let mut c = Reader { b: &b, pos: 0 };
    let mut out = Vec::new();
    r.read(&mut c, 512, &[0; 8], Some(&mut out)).unwrap();
    assert_eq!(c.u8().unwrap(), 0xEE);
    assert!(out.iter().all(|&v| v == 2.0));
}

/// A sphere level set: the file's inactive leaf values are exactly ±bg,
/// −bg inside (read back through the raw parse, which keeps them), and
/// the node4 tiles of the interior are inside.
#[test]
fn level_set_inactive_values_are_signed_background() {
    for half in [false, true] {
        let (r, bg) = (20.0f32, 0.3f32);
        let dx = 0.1f32;
        let mut g = Grid::new("surface", GridClass::LevelSet, dx as f64, bg);
        for i in -24..24 {
            for j in -24..24 {
                for k in -24..24 {
                    let d = ((i * i + j * j + k * k) as f32).sqrt() - r;
                    if d.abs() < 3.0 {
                        g.set([i, j, k], d * dx);
                    }
                }
            }
        }
        let bytes = bytes_of(&[g.clone().into()], WriteOptions { zip: true, half });
        let back = parse(&bytes, true).unwrap();
        let AnyGrid::Float(b) = &back[0] else { panic!() };
        let bg_file = b.background();
        assert_eq!(bg_file as f64, if half { 0.300048828125 } else { 0.3f32 as f64 });
        for (o, leaf) in b.leaves() {
            for s in 0..LEAF_SLOTS {
                let off = slot_offset(s, 3, 0);
                let p = [o[0] + off[0], o[1] + off[1], o[2] + off[2]];
                if leaf.is_active(s) {
                    continue;
                }
                let d = ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) as f32).sqrt() - r;
                let want = if d < 0.0 { -bg_file } else { bg_file };
                assert_eq!(leaf.values()[s], want, "{p:?}");
            }
        }
        let layout = Layout::new(&g);
        let fill = SignFill::new(&layout, -bg, bg);
        for (p, inside) in [([0, 0, 0], true), ([-8, -8, -8], true), ([64, 64, 64], false), ([-72, 0, 0], false)] {
            let i4 = layout.node4s.iter().position(|n| n.origin == node4_origin(p)).unwrap();
            assert_eq!(bit(&fill.node4_neg[i4], node4_slot(p)), inside, "{p:?}");
        }
        // Normal read: same active voxels as written.
        let AnyGrid::Float(n) = &read(&bytes).unwrap()[0] else { panic!() };
        assert_eq!(n.active_voxels(), g.active_voxels());
        assert_eq!(n.bbox(), g.bbox());
    }
}

#[test]
fn root_tiles_fill_gaps_between_inside_node5s() {
    // Three inside-ending/starting node5s along z with gaps: the filled
    // root tiles are the 4096-voxel steps between them.
    let mut g = Grid::new("ls", GridClass::LevelSet, 1.0, 3.0f32);
    for z in [0, 3 * 4096, 4 * 4096] {
        g.set([0, 0, z], -1.0);
    }
    let layout = Layout::new(&g);
    let fill = SignFill::new(&layout, -3.0, 3.0);
    let mut tiles = Vec::new();
    assert_eq!(fill.root_tiles(&layout, |o| tiles.push(o)), 2);
    assert_eq!(tiles, [[0, 0, 4096], [0, 0, 8192]]);
    let bytes = bytes_of(&[g.clone().into()], WriteOptions::default());
    assert_eq!(read(&bytes).unwrap(), vec![AnyGrid::Float(g)]);
}

#[test]
fn invalid_grids_are_refused_before_writing() {
    let fog = |bg: f32| Grid::new("d", GridClass::FogVolume, 0.1, bg);
    let cases: Vec<(AnyGrid, bool)> = vec![
        (fog(1.0).into(), false),
        (Grid::new("s", GridClass::LevelSet, 0.1, 0.0f32).into(), false),
        (Grid::new("s", GridClass::LevelSet, 0.1, [0.3f32; 3]).into(), false),
        (Grid::new("d", GridClass::FogVolume, 0.0, 0.0f32).into(), false),
        (Grid::new("d", GridClass::FogVolume, f64::NAN, 0.0f32).into(), false),
        (Grid::new("", GridClass::FogVolume, 0.1, 0.0f32).into(), false),
        (Grid::new("d\u{e9}", GridClass::FogVolume, 0.1, 0.0f32).into(), false),
        (fog(0.0).with_translation([f64::INFINITY, 0.0, 0.0]).into(), false),
        // Not representable in half.
        (Grid::new("v", GridClass::Unknown, 0.1, [1e6f32, 0.0, 0.0]).into(), true),
        (Grid::new("s", GridClass::LevelSet, 0.1, 1e-9f32).into(), true),
    ];
    for (i, (g, half)) in cases.into_iter().enumerate() {
        let mut c = Cursor::new(Vec::new());
        let e = write(&mut c, &[g], &WriteOptions { zip: true, half }).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "case {i}: {e}");
        assert!(c.into_inner().is_empty());
    }
    let two = [fog(0.0).into(), Grid::new("d", GridClass::Unknown, 0.1, [0.0f32; 3]).into()];
    assert!(write(&mut Cursor::new(Vec::new()), &two, &WriteOptions::default()).is_err());
}

#[test]
fn offsets_are_relative_to_the_start_position() {
    let mut g = Grid::new("d", GridClass::FogVolume, 0.1, 0.0f32);
    g.set([1, 2, 3], 0.5);
    let grids = [AnyGrid::Float(g)];
    let plain = bytes_of(&grids, WriteOptions::default());
    let mut c = Cursor::new(b"prefix".to_vec());
    c.seek(SeekFrom::End(0)).unwrap();
    write(&mut c, &grids, &WriteOptions::default()).unwrap();
    assert_eq!(&c.into_inner()[6..], &plain[..]);
    assert_eq!(read(&plain).unwrap(), grids);
}
