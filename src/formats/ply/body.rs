//! The binary little-endian body: rows encoded from one getter per
//! property ([`ElementOut`]), and decoded into one column per property
//! ([`ElementData`]) once the header's counts are checked against the
//! body's length.

use super::header::{ElementDef, Header, PropType, PropertyDef, Scalar};

/// Where a property's values come from when writing: a getter by row.
pub enum Values<'a> {
    Char(Box<dyn Fn(usize) -> i8 + 'a>),
    UChar(Box<dyn Fn(usize) -> u8 + 'a>),
    UInt(Box<dyn Fn(usize) -> u32 + 'a>),
    Float(Box<dyn Fn(usize) -> f32 + 'a>),
    /// A `list uchar uint` property: each row's list (at most 255 long).
    ListUInt(Box<dyn Fn(usize) -> &'a [u32] + 'a>),
}

impl Values<'_> {
    fn ty(&self) -> PropType {
        match self {
            Values::Char(_) => PropType::Scalar(Scalar::Char),
            Values::UChar(_) => PropType::Scalar(Scalar::UChar),
            Values::UInt(_) => PropType::Scalar(Scalar::UInt),
            Values::Float(_) => PropType::Scalar(Scalar::Float),
            Values::ListUInt(_) => PropType::List { count: Scalar::UChar, item: Scalar::UInt },
        }
    }
}

/// A property to write: its name and values.
pub struct Column<'a> {
    pub name: String,
    pub values: Values<'a>,
}

impl<'a> Column<'a> {
    pub fn float(name: impl Into<String>, get: impl Fn(usize) -> f32 + 'a) -> Column<'a> {
        Column { name: name.into(), values: Values::Float(Box::new(get)) }
    }
    pub fn uint(name: impl Into<String>, get: impl Fn(usize) -> u32 + 'a) -> Column<'a> {
        Column { name: name.into(), values: Values::UInt(Box::new(get)) }
    }
    pub fn uchar(name: impl Into<String>, get: impl Fn(usize) -> u8 + 'a) -> Column<'a> {
        Column { name: name.into(), values: Values::UChar(Box::new(get)) }
    }
    pub fn int8(name: impl Into<String>, get: impl Fn(usize) -> i8 + 'a) -> Column<'a> {
        Column { name: name.into(), values: Values::Char(Box::new(get)) }
    }
    pub fn list_uint(name: impl Into<String>, get: impl Fn(usize) -> &'a [u32] + 'a) -> Column<'a> {
        Column { name: name.into(), values: Values::ListUInt(Box::new(get)) }
    }
}

/// An element to write: its name, row count and properties in order. The
/// getters are called for rows `0..count` only.
pub struct ElementOut<'a> {
    pub name: &'static str,
    pub count: usize,
    pub columns: Vec<Column<'a>>,
}

/// Where a writer meets a NaN or infinite value.
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    pub element: String,
    pub index: usize,
    pub property: String,
    pub value: f32,
}

impl ElementOut<'_> {
    /// The first NaN or infinite value of a float property, property by
    /// property in order, row by row within each.
    pub fn first_non_finite(&self) -> Option<NonFinite> {
        self.columns.iter().find_map(|c| {
            let Values::Float(get) = &c.values else { return None };
            let index = (0..self.count).find(|&i| !get(i).is_finite())?;
            Some(NonFinite { element: self.name.to_string(), index, property: c.name.clone(), value: get(index) })
        })
    }

    fn def(&self) -> ElementDef {
        let props = self.columns.iter().map(|c| PropertyDef { name: c.name.clone(), ty: c.values.ty() }).collect();
        ElementDef { name: self.name.to_string(), count: self.count, props }
    }

    fn write_row(&self, i: usize, out: &mut Vec<u8>) -> Result<(), String> {
        for c in &self.columns {
            match &c.values {
                Values::Char(get) => out.extend_from_slice(&get(i).to_le_bytes()),
                Values::UChar(get) => out.push(get(i)),
                Values::UInt(get) => out.extend_from_slice(&get(i).to_le_bytes()),
                Values::Float(get) => out.extend_from_slice(&get(i).to_le_bytes()),
                Values::ListUInt(get) => {
                    let list = get(i);
                    let len = u8::try_from(list.len()).map_err(|_| {
                        format!("{} {i}: list `{}` has {} values, more than 255", self.name, c.name, list.len())
                    })?;
                    out.push(len);
                    for v in list {
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                }
            }
        }
        Ok(())
    }
}

/// A name the header can hold: not empty, no white space or line break.
fn check_name(what: &str, name: &str) -> Result<(), String> {
    if name.is_empty() || name.contains([' ', '\t', '\n', '\r']) {
        return Err(format!("{what} name {name:?} is empty or holds white space or a line break"));
    }
    Ok(())
}

fn check_layout(comments: &[String], elements: &[ElementOut]) -> Result<(), String> {
    if let Some(c) = comments.iter().find(|c| c.contains(['\n', '\r'])) {
        return Err(format!("comment {c:?} holds a line break"));
    }
    for (k, e) in elements.iter().enumerate() {
        check_name("element", e.name)?;
        if elements[..k].iter().any(|o| o.name == e.name) {
            return Err(format!("duplicate element `{}`", e.name));
        }
        for (j, c) in e.columns.iter().enumerate() {
            check_name("property", &c.name)?;
            if e.columns[..j].iter().any(|o| o.name == c.name) {
                return Err(format!("duplicate property `{}` of element `{}`", c.name, e.name));
            }
        }
    }
    Ok(())
}

/// A PLY file: the header (`comments`, then `elements`) and each element's
/// rows in order. An error says what the header cannot hold (a line break
/// in a comment, white space in a name, a name twice) or which list is too
/// long for its `uchar` length.
pub fn encode(comments: &[String], elements: &[ElementOut]) -> Result<Vec<u8>, String> {
    check_layout(comments, elements)?;
    let header = Header { comments: comments.to_vec(), elements: elements.iter().map(ElementOut::def).collect() };
    let text = header.to_text();
    let body: usize = header.elements.iter().map(|e| e.count.saturating_mul(e.min_row_size().0)).sum();
    let mut out = Vec::with_capacity(text.len().saturating_add(body));
    out.extend_from_slice(text.as_bytes());
    for e in elements {
        for i in 0..e.count {
            e.write_row(i, &mut out)?;
        }
    }
    Ok(out)
}

/// One property's values of every row, as read.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    Char(Vec<i8>),
    UChar(Vec<u8>),
    Short(Vec<i16>),
    UShort(Vec<u16>),
    Int(Vec<i32>),
    UInt(Vec<u32>),
    Float(Vec<f32>),
    Double(Vec<f64>),
}

fn le<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0; N];
    a.copy_from_slice(b);
    a
}

impl Data {
    fn with_capacity(t: Scalar, n: usize) -> Data {
        match t {
            Scalar::Char => Data::Char(Vec::with_capacity(n)),
            Scalar::UChar => Data::UChar(Vec::with_capacity(n)),
            Scalar::Short => Data::Short(Vec::with_capacity(n)),
            Scalar::UShort => Data::UShort(Vec::with_capacity(n)),
            Scalar::Int => Data::Int(Vec::with_capacity(n)),
            Scalar::UInt => Data::UInt(Vec::with_capacity(n)),
            Scalar::Float => Data::Float(Vec::with_capacity(n)),
            Scalar::Double => Data::Double(Vec::with_capacity(n)),
        }
    }

    /// Append the value in `b`, which holds exactly one value's bytes.
    fn push(&mut self, b: &[u8]) {
        match self {
            Data::Char(v) => v.push(i8::from_le_bytes(le(b))),
            Data::UChar(v) => v.push(u8::from_le_bytes(le(b))),
            Data::Short(v) => v.push(i16::from_le_bytes(le(b))),
            Data::UShort(v) => v.push(u16::from_le_bytes(le(b))),
            Data::Int(v) => v.push(i32::from_le_bytes(le(b))),
            Data::UInt(v) => v.push(u32::from_le_bytes(le(b))),
            Data::Float(v) => v.push(f32::from_le_bytes(le(b))),
            Data::Double(v) => v.push(f64::from_le_bytes(le(b))),
        }
    }
}

/// A list's length from its bytes `b` of integer type `t` (none if negative).
fn list_len(t: Scalar, b: &[u8]) -> Option<usize> {
    match t {
        Scalar::Char => usize::try_from(i8::from_le_bytes(le(b))).ok(),
        Scalar::UChar => Some(u8::from_le_bytes(le(b)).into()),
        Scalar::Short => usize::try_from(i16::from_le_bytes(le(b))).ok(),
        Scalar::UShort => Some(u16::from_le_bytes(le(b)).into()),
        Scalar::Int => usize::try_from(i32::from_le_bytes(le(b))).ok(),
        Scalar::UInt => usize::try_from(u32::from_le_bytes(le(b))).ok(),
        Scalar::Float | Scalar::Double => None,
    }
}

/// One property of every row of an element, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct PropertyData {
    pub name: String,
    /// The values: one a row, or a list property's items one after another.
    pub values: Data,
    /// A list property's length in each row.
    pub lens: Option<Vec<usize>>,
}

/// An element as read: its name, row count and one column per property in
/// file order.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementData {
    pub name: String,
    pub count: usize,
    pub props: Vec<PropertyData>,
}

impl ElementData {
    /// Take the property named `name` out.
    pub fn take(&mut self, name: &str) -> Option<PropertyData> {
        let k = self.props.iter().position(|p| p.name == name)?;
        Some(self.props.remove(k))
    }

    /// Take the float property named `name` out; an error if it is missing
    /// or of another type.
    pub fn take_floats(&mut self, name: &str) -> Result<Vec<f32>, String> {
        match self.take(name).map(|p| p.values) {
            Some(Data::Float(v)) => Ok(v),
            _ => Err(format!("{} property `{name}` missing or not float", self.name)),
        }
    }
}

/// Three columns as one column of triples.
pub fn zip3(a: Vec<f32>, b: Vec<f32>, c: Vec<f32>) -> Vec<[f32; 3]> {
    a.into_iter().zip(b).zip(c).map(|((a, b), c)| [a, b, c]).collect()
}

/// `3 `vertex` rows and 1 `face` rows`: what a header declares.
fn rows_declared(header: &Header) -> String {
    let rows: Vec<String> = header.elements.iter().map(|e| format!("{} `{}` rows", e.count, e.name)).collect();
    if rows.is_empty() {
        "no rows".into()
    } else {
        rows.join(" and ")
    }
}

/// Check the header's row counts against a body of `body` bytes: exactly,
/// for rows of fixed size, at least, with lists. This is all a header's
/// reader needs to trust its counts without reading the body.
pub fn check_body_len(header: &Header, body: usize) -> Result<(), String> {
    let (mut want, mut fixed) = (0usize, true);
    for e in &header.elements {
        let (row, exact) = e.min_row_size();
        fixed &= exact;
        want = e
            .count
            .checked_mul(row)
            .and_then(|b| want.checked_add(b))
            .ok_or_else(|| format!("{} count {} is impossibly large", e.name, e.count))?;
    }
    let at_least = if fixed { "" } else { "at least " };
    if want > body {
        let rows = rows_declared(header);
        return Err(format!("truncated body: header declares {rows} = {at_least}{want} bytes, file has {body}"));
    }
    if fixed && want < body {
        return Err(format!("{} trailing bytes after {}", body - want, rows_declared(header)));
    }
    Ok(())
}

/// Bytes of a body, taken from the front.
struct Cursor<'a> {
    body: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let b = self.body.get(self.pos..end)?;
        self.pos = end;
        Some(b)
    }
}

fn decode_element(e: &ElementDef, cur: &mut Cursor) -> Result<ElementData, String> {
    // `check_body_len` holds every row at one byte or more, so `count`
    // rows fit in the body.
    let count = if e.props.is_empty() { 0 } else { e.count };
    let mut props: Vec<PropertyData> = e
        .props
        .iter()
        .map(|p| match p.ty {
            PropType::Scalar(t) => {
                PropertyData { name: p.name.clone(), values: Data::with_capacity(t, count), lens: None }
            }
            PropType::List { item, .. } => {
                PropertyData { name: p.name.clone(), values: Data::with_capacity(item, 0), lens: Some(Vec::new()) }
            }
        })
        .collect();
    let short =
        |row: usize| format!("truncated body: `{}` row {row} of {} ends past the end of the file", e.name, e.count);
    for row in 0..count {
        for (p, d) in e.props.iter().zip(props.iter_mut()) {
            match p.ty {
                PropType::Scalar(t) => d.values.push(cur.take(t.size()).ok_or_else(|| short(row))?),
                PropType::List { count: ct, item } => {
                    let n = list_len(ct, cur.take(ct.size()).ok_or_else(|| short(row))?)
                        .ok_or_else(|| format!("{} {row}: list `{}` has a negative length", e.name, p.name))?;
                    let items = n.checked_mul(item.size()).and_then(|b| cur.take(b)).ok_or_else(|| short(row))?;
                    for b in items.chunks_exact(item.size()) {
                        d.values.push(b);
                    }
                    d.lens.get_or_insert_with(Vec::new).push(n);
                }
            }
        }
    }
    Ok(ElementData { name: e.name.clone(), count: e.count, props })
}

/// Decode the body after `header`: every element, one column per property.
/// The body must hold exactly the rows the header declares.
pub fn decode(header: &Header, body: &[u8]) -> Result<Vec<ElementData>, String> {
    check_body_len(header, body.len())?;
    let mut cur = Cursor { body, pos: 0 };
    let elements = header.elements.iter().map(|e| decode_element(e, &mut cur)).collect::<Result<Vec<_>, _>>()?;
    if cur.pos != body.len() {
        return Err(format!("{} trailing bytes after {}", body.len() - cur.pos, rows_declared(header)));
    }
    Ok(elements)
}
