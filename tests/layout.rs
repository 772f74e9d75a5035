//! The code's layout rules, read from the sources: no file under `src/` or
//! `crates/` over 600 lines, no function over 80 lines (outside unit-test
//! modules), imports between the top-level modules of `src/` only
//! downwards through the layers of [`LAYERS`] and never both ways, and no
//! two files inside one top-level module importing each other.
//!
//! The sources are read as rustfmt leaves them. Comments and the insides
//! of string and character literals are blanked first, so only code
//! counts. A function runs from its `fn` line to the brace that closes its
//! body. An import is any path through `crate::` or `super::` (in `use`
//! declarations and inline); inside a module a path to an item a parent
//! module re-exports from a child (`pub use child::Item`) counts as a path
//! to that child. A file and a module it sits in (its parents) do not
//! count as importing each other: that is how Rust nests modules.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers of `src/`'s top-level modules, lowest first: a module may
/// import modules of its own layer or below, never above, and no two
/// modules may import each other. Every top-level module must be listed.
const LAYERS: &[(&str, u32)] = &[
    ("geometry", 0),
    ("scene", 1),
    ("sph", 2),
    ("forces", 3),
    ("mixing", 3),
    ("pressure", 4),
    ("solver", 5),
    ("bubbles", 6),
    ("surface", 7),
    ("volume", 7),
    ("formats", 7),
    ("render", 7),
    ("preview", 7),
    ("stages", 8),
    ("validate", 9),
];

const MAX_FILE_LINES: usize = 600;
const MAX_FN_LINES: usize = 80;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut dirs = vec![dir.to_path_buf()];
    while let Some(d) = dirs.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "target") {
                    dirs.push(p);
                }
            } else if p.extension().is_some_and(|e| e == "rs") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

fn relative(p: &Path) -> String {
    p.strip_prefix(root()).unwrap().display().to_string()
}

/// The source with comments and the insides of string and character
/// literals replaced by spaces (newlines kept, so lines stay where they
/// were).
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = c.clone();
    let blank = |out: &mut Vec<char>, a: usize, b: usize| {
        for ch in &mut out[a..b.min(c.len())] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
    };
    // Whether `c[i]` continues a word (the `r` of `br"..."` does not).
    let starts_word = |i: usize| {
        let word = |k: usize| c[k].is_alphanumeric() || c[k] == '_';
        i > 0 && word(i - 1) && !(c[i - 1] == 'b' && (i < 2 || !word(i - 2)))
    };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            let end = (i..c.len()).find(|&k| c[k] == '\n').unwrap_or(c.len());
            blank(&mut out, i, end);
            i = end;
        } else if c[i] == '/' && next == Some('*') {
            let (mut depth, mut k) = (1, i + 2);
            while k < c.len() && depth > 0 {
                if c[k] == '/' && c.get(k + 1) == Some(&'*') {
                    depth += 1;
                    k += 1;
                } else if c[k] == '*' && c.get(k + 1) == Some(&'/') {
                    depth -= 1;
                    k += 1;
                }
                k += 1;
            }
            blank(&mut out, i, k);
            i = k;
        } else if c[i] == 'r' && !starts_word(i) && matches!(next, Some('"' | '#')) {
            let hashes = (i + 1..c.len()).take_while(|&k| c[k] == '#').count();
            if c.get(i + 1 + hashes) != Some(&'"') {
                i += 1;
                continue;
            }
            let open = i + 2 + hashes;
            let close: String = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
            let rest: String = c[open..].iter().collect();
            let len = rest.find(&close).map_or(rest.chars().count(), |b| rest[..b].chars().count());
            blank(&mut out, open, open + len);
            i = open + len + 1 + hashes;
        } else if c[i] == '"' {
            let mut k = i + 1;
            while k < c.len() && c[k] != '"' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, i + 1, k);
            i = k + 1;
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal (a lifetime has no closing quote).
            let mut k = i + 1;
            while k < c.len() && c[k] != '\'' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, i + 1, k);
            i = k + 1;
        } else {
            i += 1;
        }
    }
    out.into_iter().collect()
}

/// Whether `line` (trimmed) starts a function: `fn name` after any of
/// `pub`, `pub(...)`, `const`, `async`, `unsafe`, `extern "C"`.
fn starts_fn(line: &str) -> bool {
    let mut s = line.trim_start();
    loop {
        let before = s;
        if let Some(r) = s.strip_prefix("pub(") {
            s = r.split_once(')').map_or("", |(_, r)| r).trim_start();
        }
        for word in ["pub ", "const ", "async ", "unsafe ", "extern "] {
            if let Some(r) = s.strip_prefix(word) {
                s = r.trim_start();
            }
        }
        if let Some(r) = s.strip_prefix("\"") {
            s = r.split_once('"').map_or("", |(_, r)| r).trim_start();
        }
        if s == before {
            break;
        }
    }
    s.strip_prefix("fn ").is_some_and(|r| r.starts_with(|ch: char| ch.is_alphabetic() || ch == '_'))
}

/// The line (0-based) of the brace that closes the body of the function
/// starting on line `at`, or `None` if it has no body (a trait's
/// declaration).
fn body_end(lines: &[&str], at: usize) -> Option<usize> {
    let mut depth = 0i32;
    let mut opened = false;
    for (k, line) in lines.iter().enumerate().skip(at) {
        for ch in line.chars() {
            match ch {
                '{' | '(' | '[' => {
                    opened |= ch == '{' && depth == 0;
                    depth += 1;
                }
                '}' | ')' | ']' => {
                    depth -= 1;
                    if depth == 0 && opened {
                        return Some(k);
                    }
                }
                ';' if depth == 0 && !opened => return None,
                _ => {}
            }
        }
    }
    None
}

/// The lines (0-based, inclusive) of each `#[cfg(test)]` module.
fn test_modules(lines: &[&str]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        if line.trim() != "#[cfg(test)]" {
            continue;
        }
        let Some(m) = (k + 1..lines.len()).find(|&m| !lines[m].trim_start().starts_with("#[")) else { continue };
        let t = lines[m].trim_start();
        if (t.starts_with("mod ") || t.starts_with("pub mod ")) && t.ends_with('{') {
            if let Some(end) = body_end(lines, m) {
                spans.push((k, end));
            }
        }
    }
    spans
}

#[test]
fn no_file_is_over_600_lines() {
    let mut long = Vec::new();
    for f in rust_files(&root().join("src")).into_iter().chain(rust_files(&root().join("crates"))) {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        if n > MAX_FILE_LINES {
            long.push(format!("  {}: {n} lines", relative(&f)));
        }
    }
    assert!(long.is_empty(), "files over {MAX_FILE_LINES} lines (split them):\n{}", long.join("\n"));
}

#[test]
fn no_function_is_over_80_lines() {
    let mut long = Vec::new();
    for f in rust_files(&root().join("src")).into_iter().chain(rust_files(&root().join("crates"))) {
        if f.file_name().is_some_and(|n| n == "tests.rs" || n == "unit_tests.rs") {
            continue;
        }
        let code = code_only(&std::fs::read_to_string(&f).unwrap());
        let lines: Vec<&str> = code.lines().collect();
        let skip = test_modules(&lines);
        for (k, line) in lines.iter().enumerate() {
            if !starts_fn(line) || skip.iter().any(|&(a, b)| (a..=b).contains(&k)) {
                continue;
            }
            let Some(end) = body_end(&lines, k) else { continue };
            if end - k + 1 > MAX_FN_LINES {
                let name = line.split("fn ").nth(1).unwrap_or("").split(['(', '<']).next().unwrap_or("");
                long.push(format!("  {}:{}: fn {name}: {} lines", relative(&f), k + 1, end - k + 1));
            }
        }
    }
    assert!(long.is_empty(), "functions over {MAX_FN_LINES} lines (split them into named steps):\n{}", long.join("\n"));
}

/// A source file of `src/` and the module it is.
struct Source {
    path: String,
    /// The module path below the crate root (`["sph", "hash", "fine"]`).
    module: Vec<String>,
    code: String,
}

fn sources() -> Vec<Source> {
    let src = root().join("src");
    let mut out = Vec::new();
    for f in rust_files(&src) {
        let rel: Vec<String> = f
            .strip_prefix(&src)
            .unwrap()
            .iter()
            .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
            .collect();
        if rel.len() == 1 && (rel[0] == "lib" || rel[0] == "main") {
            continue;
        }
        let mut module = rel;
        if module.last().is_some_and(|m| m == "mod") {
            module.pop();
        }
        out.push(Source { path: relative(&f), module, code: code_only(&std::fs::read_to_string(&f).unwrap()) });
    }
    out
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// The paths of a `{...}` group (or a single path) at the start of `s`,
/// each as its segments (`self` is the group's prefix, `*` is dropped).
fn group_paths(s: &str) -> Vec<Vec<String>> {
    let s = s.trim_start();
    if let Some(inner) = s.strip_prefix('{') {
        let mut paths = Vec::new();
        let (mut depth, mut from) = (0, 0);
        for (k, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    paths.extend(group_paths(&inner[from..k]));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    paths.extend(group_paths(&inner[from..k]));
                    from = k + 1;
                }
                _ => {}
            }
        }
        return paths;
    }
    let name: String = s.chars().take_while(|&ch| is_ident(ch)).collect();
    if name.is_empty() {
        return vec![Vec::new()];
    }
    let rest = &s[name.len()..];
    let mut tails = match rest.strip_prefix("::") {
        Some(r) => group_paths(r),
        None => vec![Vec::new()],
    };
    if name == "self" {
        return tails;
    }
    for t in &mut tails {
        t.insert(0, name.clone());
    }
    tails
}

/// Every path through `crate::` or `super::` in `src`'s code, made
/// absolute (below the crate root), with its line (1-based).
fn imports(src: &Source) -> Vec<(usize, Vec<String>)> {
    let mut found = Vec::new();
    for (k, line) in src.code.lines().enumerate() {
        for (at, _) in line.match_indices("crate::").chain(line.match_indices("super::")) {
            let before = line[..at].chars().next_back();
            if before.is_some_and(|ch| is_ident(ch) || ch == ':' || ch == '$') {
                continue;
            }
            let mut base = src.module.clone();
            let mut rest = &line[at..];
            if let Some(r) = rest.strip_prefix("crate::") {
                base.clear();
                rest = r;
            }
            while let Some(r) = rest.strip_prefix("super::") {
                base.pop();
                rest = r;
            }
            for p in group_paths(rest) {
                found.push((k + 1, base.iter().cloned().chain(p).collect()));
            }
        }
    }
    found
}

fn layer(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|&(_, l)| l)
}

#[test]
fn top_level_modules_import_only_lower_layers_and_one_way() {
    let sources = sources();
    let mut wrong = Vec::new();
    let tops: BTreeSet<&str> = sources.iter().map(|s| s.module[0].as_str()).collect();
    for t in &tops {
        if layer(t).is_none() {
            wrong.push(format!("  src/{t}: not in the layer table (LAYERS in tests/layout.rs)"));
        }
    }
    // (from, to) -> the first place it happens.
    let mut edges: BTreeMap<(String, String), String> = BTreeMap::new();
    for s in &sources {
        for (line, path) in imports(s) {
            let (from, Some(to)) = (&s.module[0], path.first()) else { continue };
            if from != to && tops.contains(to.as_str()) {
                edges.entry((from.clone(), to.clone())).or_insert(format!("{}:{line}", s.path));
            }
        }
    }
    for ((from, to), at) in &edges {
        if let (Some(a), Some(b)) = (layer(from), layer(to)) {
            if b > a {
                wrong.push(format!("  {from} (layer {a}) imports {to} (layer {b}), first at {at}"));
            }
        }
        if from < to {
            if let Some(back) = edges.get(&(to.clone(), from.clone())) {
                wrong.push(format!("  {from} and {to} import each other: {at} and {back}"));
            }
        }
    }
    assert!(wrong.is_empty(), "imports between top-level modules that break the layers:\n{}", wrong.join("\n"));
}

/// For each module with child files: item name -> the child module it
/// re-exports it from (`use child::Item`, `pub use child::{A, B}`,
/// `pub use child::*` with the child's `pub` items).
fn reexports(sources: &[Source]) -> BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>> {
    let by_module: BTreeMap<&[String], &Source> = sources.iter().map(|s| (s.module.as_slice(), s)).collect();
    let mut out: BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>> = BTreeMap::new();
    for s in sources {
        for line in s.code.lines() {
            let t = line.trim_start();
            let Some(rest) = t.strip_prefix("pub use ").or_else(|| t.strip_prefix("use ")) else { continue };
            for p in group_paths(rest.trim_start_matches("self::")) {
                let child: Vec<String> = s.module.iter().cloned().chain(p.first().cloned()).collect();
                let Some(c) = by_module.get(child.as_slice()) else { continue };
                let names = if rest.contains('*') && p.len() == 1 { pub_items(&c.code) } else { vec![] };
                let map = out.entry(s.module.clone()).or_default();
                for name in names.into_iter().chain(p.last().filter(|_| p.len() > 1).cloned()) {
                    map.insert(name, child.clone());
                }
            }
        }
    }
    out
}

/// The names of the `pub` items at the top of a file's code.
fn pub_items(code: &str) -> Vec<String> {
    code.lines()
        .filter_map(|l| l.strip_prefix("pub "))
        .filter_map(|l| {
            let l = l.trim_start_matches("const fn ").trim_start_matches("unsafe fn ");
            let (kind, rest) = l.split_once(' ')?;
            ["struct", "enum", "fn", "type", "const", "static", "trait", "mod"]
                .contains(&kind)
                .then(|| rest.chars().take_while(|&ch| is_ident(ch)).collect())
        })
        .collect()
}

/// The file module `path` lands in: the longest prefix that is a file,
/// followed into the child a re-export names.
fn target(
    path: &[String],
    files: &BTreeSet<&[String]>,
    re: &BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>>,
) -> Vec<String> {
    let n = (1..=path.len()).rev().find(|&n| files.contains(&&path[..n])).unwrap_or(0);
    let mut m = path[..n].to_vec();
    if let Some(child) = path.get(n).and_then(|name| re.get(&m).and_then(|r| r.get(name))) {
        m = child.clone();
    }
    m
}

#[test]
fn no_two_files_of_a_module_import_each_other() {
    let sources = sources();
    let files: BTreeSet<&[String]> = sources.iter().map(|s| s.module.as_slice()).collect();
    let re = reexports(&sources);
    let mut edges: BTreeMap<(Vec<String>, Vec<String>), String> = BTreeMap::new();
    for s in &sources {
        for (line, path) in imports(s) {
            if path.first() != s.module.first() {
                continue;
            }
            let to = target(&path, &files, &re);
            if !to.starts_with(&s.module) && !s.module.starts_with(&to) {
                edges.entry((s.module.clone(), to)).or_insert(format!("{}:{line}", s.path));
            }
        }
    }
    let mut wrong = Vec::new();
    for ((from, to), at) in &edges {
        if from < to {
            if let Some(back) = edges.get(&(to.clone(), from.clone())) {
                wrong.push(format!("  {} and {} import each other: {at} and {back}", from.join("::"), to.join("::")));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "files of one module that import each other (move what both need below them):\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_reader_sees_code_only() {
    let src =
        "let a = \"crate::x // no\"; // crate::y\nlet b = r#\"super::z\"#; /* crate::w */ let c = '\"';\nfn f<'a>() {}";
    let code = code_only(src);
    assert!(!code.contains("crate::") && !code.contains("super::"), "{code}");
    assert_eq!(code.lines().count(), 3);
    assert!(code.contains("fn f<'a>() {}") && code.contains("let c = ' ';"), "{code}");
    assert_eq!(group_paths("{a::{self, B}, c::*, d}"), [vec!["a"], vec!["a", "B"], vec!["c"], vec!["d"]]);
    assert!(starts_fn("    pub(crate) const fn x() {") && starts_fn("fn y(") && !starts_fn("    f: fn(usize),"));
    let lines = ["fn long() {", "    let a = [", "    ];", "}", "fn decl();"];
    assert_eq!((body_end(&lines, 0), body_end(&lines, 4)), (Some(3), None));
}
