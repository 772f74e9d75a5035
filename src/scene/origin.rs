//! A loaded scene with where each of its values came from: the file's
//! line, the variant or the `--set` override, which every error names.

use super::schema::Scene;
use std::collections::BTreeMap;

/// Where each key of the file stands: dotted path -> 1-based line.
#[derive(Debug, Default, Clone)]
pub struct KeyLines {
    lines: BTreeMap<String, usize>,
}

impl KeyLines {
    /// The lines of the file's keys, by dotted path.
    pub fn new(lines: BTreeMap<String, usize>) -> KeyLines {
        KeyLines { lines }
    }

    /// The line of `path`, or of the deepest of its prefixes the file has.
    pub fn line(&self, path: &str) -> Option<usize> {
        // The deepest known prefix of the path.
        let mut p = path;
        loop {
            if let Some(l) = self.lines.get(p) {
                return Some(*l);
            }
            match p.rfind('.') {
                Some(i) => p = &p[..i],
                None => return None,
            }
        }
    }
}

/// A loaded scene with what is needed to report errors against its source.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub scene: Scene,
    pub file: String,
    pub key_lines: KeyLines,
    /// Paths set by the variant or `--set`, with their origin.
    pub overridden: BTreeMap<String, String>,
    /// The variants the file defines.
    pub variants: Vec<String>,
}

impl Loaded {
    /// Describe where a key's value came from: `file:line` or the override.
    pub fn origin(&self, path: &str) -> String {
        for (p, o) in self.overridden.iter().rev() {
            if path == p || path.starts_with(&format!("{p}.")) {
                return o.clone();
            }
        }
        match self.key_lines.line(path) {
            Some(l) => format!("{}:{}", self.file, l),
            None => self.file.clone(),
        }
    }
}
