//! Loading a scene: TOML text -> file table -> variant -> `--set` overrides
//! -> typed `Scene` -> checks. Every error names the file, the line (where
//! the value came from the file), the key path and, for a typo, the nearest
//! valid key.
//!
//! Array tables (`[[fluid]]`, `[[solid]]`) are addressed by their `name` in
//! paths: `fluid.water.viscosity`.

use super::origin::{KeyLines, Loaded};
use super::schema::Scene;
use super::suggest::nearest;
use super::SceneError;
use std::collections::BTreeMap;
use std::path::Path;

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

fn collect_lines(text: &str, doc: &toml_edit::ImDocument<&str>) -> KeyLines {
    fn walk(text: &str, prefix: &str, table: &dyn toml_edit::TableLike, out: &mut BTreeMap<String, usize>) {
        for (k, item) in table.iter() {
            let path = if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
            let span = table.key(k).and_then(|key| key.span()).or_else(|| item.span());
            if let Some(s) = span {
                out.entry(path.clone()).or_insert(line_of(text, s.start));
            }
            match item {
                toml_edit::Item::Table(t) => walk(text, &path, t, out),
                toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => walk(text, &path, t, out),
                toml_edit::Item::ArrayOfTables(arr) => {
                    for (i, t) in arr.iter().enumerate() {
                        let name =
                            t.get("name").and_then(|n| n.as_str()).map(str::to_string).unwrap_or_else(|| i.to_string());
                        let p = format!("{path}.{name}");
                        if let Some(s) = t.span() {
                            out.entry(p.clone()).or_insert(line_of(text, s.start));
                        }
                        walk(text, &p, t, out);
                    }
                }
                _ => {}
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(text, "", doc.as_table(), &mut out);
    KeyLines::new(out)
}

/// Turn serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown
/// variant") into a message with a suggestion.
fn explain(message: &str) -> String {
    let ticks: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    let first_line = message.lines().next().unwrap_or(message).trim().to_string();
    if (message.starts_with("unknown field") || message.starts_with("unknown variant")) && !ticks.is_empty() {
        let what = if message.starts_with("unknown field") { "key" } else { "value" };
        let valid = &ticks[1..];
        let mut m = format!("unknown {what} `{}`", ticks[0]);
        match nearest(ticks[0], valid) {
            Some(n) => m.push_str(&format!("; did you mean `{n}`?")),
            None if !valid.is_empty() => m.push_str(&format!("; valid: {}", valid.join(", "))),
            None => {}
        }
        m
    } else {
        first_line
    }
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// Set `value` at a dotted `path`, descending into arrays of tables by
/// element name (or index). Returns an error message if the path is unusable.
fn set_path(table: &mut toml::Table, path: &[&str], value: toml::Value) -> Result<(), String> {
    let (head, rest) = path.split_first().ok_or("empty key path")?;
    if rest.is_empty() {
        table.insert(head.to_string(), value);
        return Ok(());
    }
    let entry = table.entry(head.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(t) => set_path(t, rest, value),
        toml::Value::Array(arr) => {
            let (sel, rest2) = rest.split_first().ok_or("missing element name")?;
            let names: Vec<String> =
                arr.iter().filter_map(|v| v.get("name").and_then(|n| n.as_str()).map(str::to_string)).collect();
            let idx = arr
                .iter()
                .position(|v| v.get("name").and_then(|n| n.as_str()) == Some(sel))
                .or_else(|| sel.parse::<usize>().ok().filter(|&i| i < arr.len()));
            let Some(i) = idx else {
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                let hint = nearest(sel, &refs).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
                return Err(format!("no `{head}` named `{sel}`{hint} (have: {})", names.join(", ")));
            };
            if rest2.is_empty() {
                arr[i] = value;
                return Ok(());
            }
            match &mut arr[i] {
                toml::Value::Table(t) => set_path(t, rest2, value),
                _ => Err(format!("`{head}.{sel}` is not a table")),
            }
        }
        _ => Err(format!("`{head}` is a value, not a table")),
    }
}

/// Merge an override table (from a variant) into `base`, flattening it to
/// dotted paths so arrays of tables are addressed by name.
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(inner) => flatten(&p, inner, out),
            _ => out.push((p, v.clone())),
        }
    }
}

/// Load a scene file, apply `variant` then each `--set key.path=value`.
pub fn load(path: &Path, variant: Option<&str>, sets: &[String]) -> Result<Loaded, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read { file: file.clone(), source: e })?;
    load_str(&file, &text, variant, sets)
}

/// Load a scene from text; `file` names it in errors.
pub fn load_str(file: &str, text: &str, variant: Option<&str>, sets: &[String]) -> Result<Loaded, SceneError> {
    let file = file.to_string();
    let text = text.to_string();
    let at = |offset: Option<usize>| offset.map(|o| format!("{file}:{}", line_of(&text, o))).unwrap_or(file.clone());

    let doc = toml_edit::ImDocument::parse(text.as_str()).map_err(|e| SceneError::Invalid {
        at: at(e.span().map(|s| s.start)),
        message: format!("TOML syntax: {}", e.message().trim()),
    })?;
    let key_lines = collect_lines(&text, &doc);

    // Typed pass over the file alone, so errors carry the file's spans.
    let file_scene: Scene = toml::from_str(&text)
        .map_err(|e| SceneError::Invalid { at: at(e.span().map(|s| s.start)), message: explain(e.message()) })?;
    let mut table: toml::Table = toml::from_str(&text)
        .map_err(|e| SceneError::Invalid { at: file.clone(), message: e.message().to_string() })?;
    table.remove("variant");

    let mut overrides: Vec<(String, toml::Value, String)> = Vec::new();
    if let Some(name) = variant {
        let Some(toml::Value::Table(v)) = file_scene.variant.get(name) else {
            let names: Vec<&str> = file_scene.variant.keys().map(String::as_str).collect();
            let hint = nearest(name, &names).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            return Err(SceneError::Invalid {
                at: file.clone(),
                message: format!(
                    "no variant `{name}`{hint} (the file has: {})",
                    if names.is_empty() { "none".to_string() } else { names.join(", ") }
                ),
            });
        };
        let mut flat = Vec::new();
        flatten("", v, &mut flat);
        let line = key_lines.line(&format!("variant.{name}")).map(|l| format!(":{l}")).unwrap_or_default();
        for (p, val) in flat {
            overrides.push((p, val, format!("variant `{name}` ({file}{line})")));
        }
    }
    for s in sets {
        let Some((k, v)) = s.split_once('=') else {
            return Err(SceneError::Invalid { at: format!("--set {s}"), message: "expected key.path=value".into() });
        };
        overrides.push((k.trim().to_string(), parse_value(v.trim()), format!("--set {s}")));
    }

    let mut overridden = BTreeMap::new();
    let variants: Vec<String> = file_scene.variant.keys().cloned().collect();
    let mut scene = file_scene;
    for (p, val, origin) in overrides {
        let parts: Vec<&str> = p.split('.').collect();
        set_path(&mut table, &parts, val).map_err(|m| SceneError::Invalid { at: origin.clone(), message: m })?;
        scene = toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| SceneError::Invalid {
            at: origin.clone(),
            message: format!("{}: {}", p, explain(e.message())),
        })?;
        overridden.insert(p, origin);
    }
    scene.variant = toml::Table::new();
    let mut loaded = Loaded { scene, file, key_lines, overridden, variants };
    super::check::check(&loaded)?;
    read_meshes(&mut loaded)?;
    Ok(loaded)
}

/// Read the OBJ file of every `mesh` solid (relative to the scene file),
/// scaled and moved as the solid says, with its content's hash.
fn read_meshes(l: &mut Loaded) -> Result<(), SceneError> {
    use sha2::Digest;
    let dir = Path::new(&l.file).parent().map(Path::to_path_buf).unwrap_or_default();
    for k in 0..l.scene.solids.len() {
        let so = &l.scene.solids[k];
        let Some(name) = so.file.clone().filter(|_| so.shape == super::ShapeKind::Mesh) else { continue };
        let key = format!("solid.{}.file", so.name);
        let fail = |m: String| SceneError::Invalid { at: l.origin(&key), message: format!("{key}: {m}") };
        let path = dir.join(&name);
        let bytes = std::fs::read(&path).map_err(|e| fail(format!("cannot read `{}`: {e}", path.display())))?;
        let mesh = crate::geometry::obj::read_obj(&path).map_err(fail)?;
        let mesh = mesh.transformed(so.scale.unwrap_or(1.0), so.translate.unwrap_or_default());
        let sha: String = sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        let so = &mut l.scene.solids[k];
        so.mesh = Some(std::sync::Arc::new(mesh));
        so.mesh_sha256 = Some(sha);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_value_types() {
        assert_eq!(parse_value("0.5"), toml::Value::Float(0.5));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("wendland"), toml::Value::String("wendland".into()));
        assert_eq!(parse_value("\"a b\""), toml::Value::String("a b".into()));
    }
}
