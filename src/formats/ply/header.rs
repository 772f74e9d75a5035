//! The PLY header: its typed layout (elements, their row counts and
//! properties), parsed strictly from a file's first lines and written as
//! text.

/// A scalar type of the PLY spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    Char,
    UChar,
    Short,
    UShort,
    Int,
    UInt,
    Float,
    Double,
}

impl Scalar {
    /// The type a header names, in either spelling (`uchar` or `uint8`).
    pub fn parse(t: &str) -> Option<Scalar> {
        use Scalar::*;
        Some(match t {
            "char" | "int8" => Char,
            "uchar" | "uint8" => UChar,
            "short" | "int16" => Short,
            "ushort" | "uint16" => UShort,
            "int" | "int32" => Int,
            "uint" | "uint32" => UInt,
            "float" | "float32" => Float,
            "double" | "float64" => Double,
            _ => return None,
        })
    }

    /// The name froth writes: the classic one, and `int8` for `Char`.
    pub fn name(self) -> &'static str {
        use Scalar::*;
        match self {
            Char => "int8",
            UChar => "uchar",
            Short => "short",
            UShort => "ushort",
            Int => "int",
            UInt => "uint",
            Float => "float",
            Double => "double",
        }
    }

    /// Bytes of one value.
    pub fn size(self) -> usize {
        use Scalar::*;
        match self {
            Char | UChar => 1,
            Short | UShort => 2,
            Int | UInt | Float => 4,
            Double => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::Float | Scalar::Double)
    }
}

/// The type of a property: one value a row, or a list with its length first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PropType {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

impl PropType {
    /// The fewest bytes a row's value takes (a list's length alone).
    pub fn min_size(self) -> usize {
        match self {
            PropType::Scalar(s) => s.size(),
            PropType::List { count, .. } => count.size(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PropertyDef {
    pub name: String,
    pub ty: PropType,
}

/// An element: its name, row count and properties in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDef {
    pub name: String,
    pub count: usize,
    pub props: Vec<PropertyDef>,
}

impl ElementDef {
    /// The fewest bytes a row takes, and whether every row takes that many
    /// (no lists).
    pub fn min_row_size(&self) -> (usize, bool) {
        let size = self.props.iter().map(|p| p.ty.min_size()).sum();
        (size, self.props.iter().all(|p| matches!(p.ty, PropType::Scalar(_))))
    }

    /// The property named `name`.
    pub fn prop(&self, name: &str) -> Option<&PropertyDef> {
        self.props.iter().find(|p| p.name == name)
    }
}

/// A binary little-endian PLY header: comments and elements in file order
/// (`obj_info` lines are read past).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    pub comments: Vec<String>,
    pub elements: Vec<ElementDef>,
}

impl Header {
    /// The value of the first comment `key value`.
    pub fn comment(&self, key: &str) -> Option<&str> {
        self.comments.iter().find_map(|c| c.split_once(' ').filter(|(k, _)| *k == key).map(|(_, v)| v))
    }

    /// The element named `name`.
    pub fn element(&self, name: &str) -> Option<&ElementDef> {
        self.elements.iter().find(|e| e.name == name)
    }

    /// The header as text, `ply` to `end_header`, each line ending in `\n`.
    pub fn to_text(&self) -> String {
        let mut s = String::from("ply\nformat binary_little_endian 1.0\n");
        for c in &self.comments {
            s.push_str(&format!("comment {c}\n"));
        }
        for e in &self.elements {
            s.push_str(&format!("element {} {}\n", e.name, e.count));
            for p in &e.props {
                let ty = match p.ty {
                    PropType::Scalar(t) => t.name().to_string(),
                    PropType::List { count, item } => format!("list {} {}", count.name(), item.name()),
                };
                s.push_str(&format!("property {ty} {}\n", p.name));
            }
        }
        s.push_str("end_header\n");
        s
    }
}

/// The text after `key` and the spaces or tabs that follow it, for a line
/// that is `key` alone or `key`, white space and text.
fn keyword_text<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let rest = line.strip_prefix(key)?;
    let text = rest.trim_start_matches([' ', '\t']);
    (rest.is_empty() || text.len() < rest.len()).then_some(text)
}

/// What one header line adds.
enum Line {
    End,
    Skip,
    Comment(String),
    Format,
    Element(ElementDef),
    Property(PropertyDef),
}

/// One header line (number `no`, from 1) of a header with `open` elements.
fn parse_line(line: &str, no: usize, open: bool) -> Result<Line, String> {
    let tok: Vec<&str> = line.split_ascii_whitespace().collect();
    let unsupported = |name: &str, t: &str| format!("property `{name}` has unsupported type `{t}`");
    let scalar = |name: &str, t: &str| Scalar::parse(t).ok_or_else(|| unsupported(name, t));
    Ok(match tok.as_slice() {
        ["end_header"] => Line::End,
        ["obj_info", ..] => Line::Skip,
        ["comment", ..] => Line::Comment(keyword_text(line.trim_start(), "comment").unwrap_or_default().to_string()),
        ["format", enc, ver] => {
            if *enc != "binary_little_endian" || *ver != "1.0" {
                return Err(format!("format `{enc} {ver}`, expected `binary_little_endian 1.0`"));
            }
            Line::Format
        }
        ["element", name, n] => {
            let count = n.parse().map_err(|_| format!("bad {name} count `{n}`"))?;
            Line::Element(ElementDef { name: name.to_string(), count, props: Vec::new() })
        }
        ["property", "list", c, t, name] if open => {
            let (count, item) = (scalar(name, c)?, scalar(name, t)?);
            if !count.is_integer() {
                return Err(unsupported(name, &format!("list {c} {t}")));
            }
            Line::Property(PropertyDef { name: name.to_string(), ty: PropType::List { count, item } })
        }
        ["property", t, name] if open => {
            Line::Property(PropertyDef { name: name.to_string(), ty: PropType::Scalar(scalar(name, t)?) })
        }
        _ => return Err(format!("unexpected header line {no}: {line:?}")),
    })
}

/// Parse the header at the start of `bytes`: the layout and where the body
/// starts. Strict: every line is one the PLY spec defines, the format is
/// binary little-endian 1.0, names are unique, every type is known; an
/// error says what is wrong (the caller names the file).
pub fn parse_header(bytes: &[u8]) -> Result<(Header, usize), String> {
    if !bytes.starts_with(b"ply\n") {
        return Err("missing `ply` magic line".into());
    }
    let mut header = Header::default();
    let (mut pos, mut no, mut format_ok) = (4, 1, false);
    loop {
        let Some(nl) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err("header has no `end_header` line (truncated?)".into());
        };
        let raw = &bytes[pos..pos + nl];
        pos += nl + 1;
        no += 1;
        let line = std::str::from_utf8(raw).map_err(|_| format!("header line {no} is not UTF-8 text"))?;
        let line = line.strip_suffix('\r').unwrap_or(line);
        match parse_line(line, no, !header.elements.is_empty())? {
            Line::End => break,
            Line::Skip => {}
            Line::Comment(c) => header.comments.push(c),
            Line::Format => format_ok = true,
            Line::Element(e) => {
                if header.element(&e.name).is_some() {
                    return Err(format!("duplicate element `{}`", e.name));
                }
                header.elements.push(e);
            }
            Line::Property(p) => {
                let Some(e) = header.elements.last_mut() else {
                    return Err(format!("header line {no}: a property before any element"));
                };
                if e.prop(&p.name).is_some() {
                    return Err(format!("duplicate property `{}`", p.name));
                }
                e.props.push(p);
            }
        }
    }
    if !format_ok {
        return Err("no `format` line".into());
    }
    Ok((header, pos))
}
