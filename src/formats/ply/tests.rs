//! The PLY header and body code: exact header text, round trips of every
//! type, lists, and the errors of damaged headers and bodies.

use super::*;

fn two_elements<'a>(pos: &'a [f32], tris: &'a [[u32; 3]], tag: &'a [i8]) -> Vec<ElementOut<'a>> {
    let vertex = ElementOut {
        name: "vertex",
        count: pos.len(),
        columns: vec![
            Column::float("x", |i| pos[i]),
            Column::uint("id", |i| i as u32 * 3),
            Column::uchar("kind", |i| i as u8),
            Column::int8("tag", |i| tag[i]),
        ],
    };
    let face = ElementOut {
        name: "face",
        count: tris.len(),
        columns: vec![Column::list_uint("vertex_indices", |i| &tris[i][..])],
    };
    vec![vertex, face]
}

#[test]
fn header_text_and_body_bytes() {
    let (pos, tris, tag) = ([1.5f32, -2.0], [[0u32, 1, 0]], [-3i8, 4]);
    let b = encode(&["frame 3".into()], &two_elements(&pos, &tris, &tag)).unwrap();
    let head = "ply\nformat binary_little_endian 1.0\ncomment frame 3\nelement vertex 2\nproperty float x\n\
                property uint id\nproperty uchar kind\nproperty int8 tag\nelement face 1\n\
                property list uchar uint vertex_indices\nend_header\n";
    assert_eq!(&b[..head.len()], head.as_bytes());
    let mut body = Vec::new();
    for i in 0..2 {
        body.extend_from_slice(&pos[i].to_le_bytes());
        body.extend_from_slice(&(i as u32 * 3).to_le_bytes());
        body.extend_from_slice(&[i as u8, tag[i] as u8]);
    }
    body.push(3);
    for v in tris[0] {
        body.extend_from_slice(&v.to_le_bytes());
    }
    assert_eq!(&b[head.len()..], &body[..]);
}

#[test]
fn round_trip() {
    let (pos, tris, tag) = ([1.5f32, -2.0, 7.0], [[0u32, 1, 2], [2, 1, 0]], [-3i8, 4, 127]);
    let b = encode(&["a b c".into(), "".into()], &two_elements(&pos, &tris, &tag)).unwrap();
    let (h, at) = parse_header(&b).unwrap();
    assert_eq!(h.comments, ["a b c", ""]);
    assert_eq!(h.comment("a"), Some("b c"));
    let mut els = decode(&h, &b[at..]).unwrap();
    assert_eq!(els.len(), 2);
    assert_eq!(els[0].take_floats("x").unwrap(), pos);
    assert_eq!(els[0].take("id").unwrap().values, Data::UInt(vec![0, 3, 6]));
    assert_eq!(els[0].take("kind").unwrap().values, Data::UChar(vec![0, 1, 2]));
    assert_eq!(els[0].take("tag").unwrap().values, Data::Char(tag.to_vec()));
    let list = els[1].take("vertex_indices").unwrap();
    assert_eq!(list.values, Data::UInt(vec![0, 1, 2, 2, 1, 0]));
    assert_eq!(list.lens, Some(vec![3, 3]));
    assert!(els[1].take_floats("vertex_indices").is_err());
}

#[test]
fn either_type_spelling_reads() {
    let text = "ply\nformat binary_little_endian 1.0\nobj_info made by hand\nelement v 1\nproperty float32 a\n\
                property uint8 b\nproperty float64 c\nproperty list int32 int16 d\nend_header\n";
    let (h, at) = parse_header(text.as_bytes()).unwrap();
    assert_eq!(at, text.len());
    let tys: Vec<PropType> = h.elements[0].props.iter().map(|p| p.ty).collect();
    use Scalar::*;
    assert_eq!(
        tys,
        [
            PropType::Scalar(Float),
            PropType::Scalar(UChar),
            PropType::Scalar(Double),
            PropType::List { count: Int, item: Short }
        ]
    );
    let mut body = vec![0u8; 4 + 1 + 8];
    body.extend_from_slice(&2i32.to_le_bytes());
    body.extend_from_slice(&[1, 0, 0xff, 0xff]);
    let mut e = decode(&h, &body).unwrap();
    assert_eq!(e[0].take("d").unwrap().values, Data::Short(vec![1, -1]));
}

#[test]
fn damaged_headers_and_bodies_are_errors() {
    let (pos, tris, tag) = ([1.5f32, -2.0], [[0u32, 1, 0]], [-3i8, 4]);
    let b = encode(&[], &two_elements(&pos, &tris, &tag)).unwrap();
    let (h, at) = parse_header(&b).unwrap();
    for cut in 0..at {
        assert!(parse_header(&b[..cut]).is_err(), "{cut}");
    }
    for cut in at..b.len() {
        let e = decode(&h, &b[at..cut]).unwrap_err();
        assert!(e.contains("truncated"), "{cut}: {e}");
    }
    let e = decode(&h, &[&b[at..], &[0u8][..]].concat()).unwrap_err();
    assert!(e.contains("1 trailing bytes"), "{e}");
    let text = |s: &str| parse_header(s.as_bytes()).unwrap_err();
    assert!(text("ply\nformat ascii 1.0\nend_header\n").contains("format"));
    assert!(text("ply\nend_header\n").contains("no `format`"));
    assert!(text("ply\nformat binary_little_endian 1.0\nproperty float x\nend_header\n").contains("line 3"));
    let dup = "ply\nformat binary_little_endian 1.0\nelement v 1\nproperty float x\nproperty uchar x\nend_header\n";
    assert!(text(dup).contains("duplicate property `x`"));
    assert!(text("ply\nformat binary_little_endian 1.0\nelement v 1\nelement v 2\nend_header\n").contains("duplicate"));
    let big = "ply\nformat binary_little_endian 1.0\nelement v 99999999999999999999999\nend_header\n";
    assert!(text(big).contains("bad v count"));
    let huge = "ply\nformat binary_little_endian 1.0\nelement v 9999999999999999999\nproperty double x\nend_header\n";
    let (h, _) = parse_header(huge.as_bytes()).unwrap();
    assert!(decode(&h, &[]).unwrap_err().contains("v count 9999999999999999999 is impossibly large"));
    let float_len = "ply\nformat binary_little_endian 1.0\nelement v 1\nproperty list float uint x\nend_header\n";
    assert!(text(float_len).contains("unsupported type"));
    let neg = "ply\nformat binary_little_endian 1.0\nelement v 1\nproperty list char uint x\nend_header\n";
    let (h, _) = parse_header(neg.as_bytes()).unwrap();
    assert!(decode(&h, &[0xff]).unwrap_err().contains("negative"));
}

#[test]
fn what_a_header_cannot_hold_is_refused() {
    let v = [0.0f32];
    let el = |name: &'static str, prop: &str| {
        vec![ElementOut { name, count: 1, columns: vec![Column::float(prop.to_string(), |i| v[i])] }]
    };
    assert!(encode(&["two\nlines".into()], &el("vertex", "x")).unwrap_err().contains("line break"));
    assert!(encode(&[], &el("vertex", "a b")).unwrap_err().contains("white space"));
    assert!(encode(&[], &el("", "x")).unwrap_err().contains("element name"));
    let mut two = el("vertex", "x");
    two[0].columns.push(Column::float("x", |i| v[i]));
    assert!(encode(&[], &two).unwrap_err().contains("duplicate property"));
    let long = vec![0u32; 256];
    let face = ElementOut { name: "face", count: 1, columns: vec![Column::list_uint("l", |_| &long[..])] };
    assert!(encode(&[], &[face]).unwrap_err().contains("more than 255"));
    let nan = [1.0f32, f32::NAN];
    let e = ElementOut { name: "vertex", count: 2, columns: vec![Column::float("r", |i| nan[i])] };
    let at = e.first_non_finite().unwrap();
    assert_eq!((at.element.as_str(), at.index, at.property.as_str()), ("vertex", 1, "r"));
    let msg = PlyError::non_finite("frame", at).with_path(std::path::Path::new("a/b.ply")).to_string();
    assert_eq!(msg, "a/b.ply: cannot write frame: vertex 1 property `r` is not finite (NaN)");
}
