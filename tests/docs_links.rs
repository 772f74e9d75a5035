//! The documents' links resolve: every relative link in README.md, docs/
//! and the pipeline READMEs names a file of the repository, and every
//! `#anchor` names a heading of its target, slugged as GitHub slugs them
//! (lower case; letters, digits, spaces, `-` and `_` kept; spaces to `-`;
//! a repeated heading gets `-1`, `-2`, ...).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Markdown files a reader lands on.
fn documents() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md")];
    let mut dirs = vec![root().join("docs"), root().join("pipeline"), root().join("benches")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "md") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file's headings (outside code fences).
fn anchors(text: &str) -> HashSet<String> {
    let mut seen = HashSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let base = slug(line.trim_start_matches('#'));
        let mut s = base.clone();
        let mut n = 0;
        while seen.contains(&s) {
            n += 1;
            s = format!("{base}-{n}");
        }
        seen.insert(s);
    }
    seen
}

/// The targets of `[text](target)` links outside code, with their lines.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        if fenced {
            continue;
        }
        // Inline code spans hold no links.
        let plain: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((n + 1, after[..end].split_whitespace().next().unwrap_or("").to_string()));
            rest = &after[end..];
        }
    }
    out
}

fn check_link(doc: &Path, line: usize, target: &str) -> Option<String> {
    if target.contains("://") || target.starts_with("mailto:") {
        return None;
    }
    let (file, anchor) = target.split_once('#').unwrap_or((target, ""));
    let path = if file.is_empty() { doc.to_path_buf() } else { doc.parent().unwrap().join(file) };
    let at = format!("{}:{line}: `{target}`", doc.strip_prefix(root()).unwrap().display());
    if !path.exists() {
        return Some(format!("{at}: no file {}", path.display()));
    }
    if !path.canonicalize().unwrap().starts_with(root().canonicalize().unwrap()) {
        return Some(format!("{at}: points outside the repository"));
    }
    if !anchor.is_empty() && path.extension().is_some_and(|e| e == "md") {
        let text = std::fs::read_to_string(&path).unwrap();
        if !anchors(&text).contains(anchor) {
            return Some(format!("{at}: no heading with anchor #{anchor} in {}", path.display()));
        }
    }
    None
}

#[test]
fn slugs_follow_github() {
    assert_eq!(slug(" [solver]"), "solver");
    assert_eq!(slug(" Camera and lights"), "camera-and-lights");
    assert_eq!(slug(" `--set`"), "--set");
    let a = anchors("# A\n## Notes\n```\n## Not a heading\n```\n## Notes\n");
    assert!(a.contains("notes") && a.contains("notes-1") && !a.contains("not-a-heading"), "{a:?}");
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let mut bad = Vec::new();
    let mut count = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for (line, target) in links(&text) {
            count += 1;
            bad.extend(check_link(&doc, line, &target));
        }
    }
    // The README alone links into every document of docs/.
    assert!(count >= 10, "only {count} links found: the parser is missing them");
    assert!(bad.is_empty(), "{} broken links:\n{}", bad.len(), bad.join("\n"));
}
