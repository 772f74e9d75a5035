//! docs/scene-reference.md against the schema itself: every key the scene
//! file accepts has a row and every row names a key that exists; the
//! documented defaults, required keys and allowed words are the code's; the
//! error messages the page shows are the ones the loader gives.
//!
//! The key list comes from the serde structs, not from a list kept by hand:
//! a table is probed with a key no struct has, and serde's refusal ("unknown
//! field `x`, expected one of ...", the list the loader's "did you mean"
//! reads) names every key the table accepts. Each key is then probed again
//! to tell a table, an array of tables, a free map, a word (an enum, whose
//! refusal lists its words) and a plain value apart.
//!
//! The page's convention, which `rows` parses: every markdown table whose
//! header's first cell is `key` is a key table, with the columns key, type,
//! default, allowed, meaning; each of its rows starts with the full dotted
//! key in backticks, array tables without an element name
//! (`fluid.box.min`), free maps with `NAME` (`render.materials.NAME`). The
//! default cell is a TOML literal in backticks, `required`, or starts with
//! `absent`. A row sits under the `## [section]` heading of its top table.

use froth::scene::{load_str, Scene};
use std::collections::{BTreeMap, BTreeSet};
use toml::{Table, Value};

const PROBE: &str = "zzzz_probe_key";

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Table,
    ArrayOfTables,
    Map,
    Word(Vec<String>),
    Value,
}

/// `{field = v}` inside the tables (`false`) and arrays of tables (`true`)
/// of `path`, with a valid `[scene]` so only the probe can be refused.
fn probe(path: &[(String, bool)], field: &str, v: Value) -> Result<Scene, String> {
    let mut cur = Value::Table(Table::from_iter([(field.to_string(), v)]));
    for (name, array) in path.iter().rev() {
        let inner = if *array { Value::Array(vec![cur]) } else { cur };
        cur = Value::Table(Table::from_iter([(name.clone(), inner)]));
    }
    let Value::Table(mut top) = cur else { unreachable!() };
    let scene = Table::from_iter([("name".to_string(), Value::from("p")), ("frames".to_string(), Value::from(1))]);
    top.entry("scene").or_insert(Value::Table(scene));
    Value::Table(top).try_into::<Scene>().map_err(|e| e.message().to_string())
}

/// The words in backticks after the first: serde's list of expected names.
fn expected(message: &str) -> Vec<String> {
    message.split('`').skip(1).step_by(2).skip(1).map(str::to_string).collect()
}

fn probe_table() -> Value {
    Value::Table(Table::from_iter([(PROBE.to_string(), Value::from(0))]))
}

/// The keys the table at `path` accepts.
fn fields(path: &[(String, bool)]) -> Vec<String> {
    let e = probe(path, PROBE, Value::from(0)).expect_err("the probe key is refused");
    assert!(e.starts_with(&format!("unknown field `{PROBE}`")), "{path:?}: {e}");
    expected(&e)
}

fn classify(path: &[(String, bool)], field: &str) -> Kind {
    let unknown = format!("unknown field `{PROBE}`");
    let refusal = |v: Value| probe(path, field, v).err().unwrap_or_default();
    if refusal(probe_table()).starts_with(&unknown) {
        return Kind::Table;
    }
    if refusal(Value::Array(vec![probe_table()])).starts_with(&unknown) {
        return Kind::ArrayOfTables;
    }
    let word = refusal(Value::from(PROBE));
    if word.starts_with(&format!("unknown variant `{PROBE}`")) {
        return Kind::Word(expected(&word));
    }
    let map = probe(path, field, Value::Table(Table::from_iter([(PROBE.to_string(), Value::from(PROBE))])));
    match map {
        Ok(_) => Kind::Map,
        Err(e) if e.starts_with("missing field") => Kind::Map,
        Err(_) => Kind::Value,
    }
}

fn walk(path: &mut Vec<(String, bool)>, out: &mut BTreeMap<String, Kind>) {
    for f in fields(path) {
        let key: Vec<&str> = path.iter().map(|(p, _)| p.as_str()).chain([f.as_str()]).collect();
        let key = key.join(".");
        let kind = classify(path, &f);
        match kind {
            Kind::Table | Kind::ArrayOfTables => {
                path.push((f.clone(), kind == Kind::ArrayOfTables));
                walk(path, out);
                path.pop();
            }
            Kind::Map => {
                out.insert(format!("{key}.NAME"), Kind::Value);
            }
            _ => {}
        }
        out.insert(key, kind);
    }
}

/// Every key of the schema, dotted, with its kind.
fn schema_keys() -> BTreeMap<String, Kind> {
    let mut out = BTreeMap::new();
    walk(&mut Vec::new(), &mut out);
    out
}

/// A row of a key table of the page.
#[derive(Debug)]
struct Row {
    line: usize,
    key: String,
    cells: Vec<String>,
    section: String,
}

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-reference.md");

fn doc() -> String {
    std::fs::read_to_string(DOC).unwrap_or_else(|e| panic!("{DOC}: {e}"))
}

fn cells(line: &str) -> Vec<String> {
    let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
    inner.split('|').map(|c| c.trim().to_string()).collect()
}

/// The text of a cell that is one span in backticks, and nothing else.
fn literal(cell: &str) -> Option<&str> {
    let inner = cell.strip_prefix('`')?.strip_suffix('`')?;
    (!inner.contains('`')).then_some(inner)
}

/// The columns of a key table; `rows` and the tests read them by place.
const COLUMNS: [&str; 5] = ["key", "type", "default", "allowed", "meaning"];

/// The rows of every key table, or the lines that break the convention.
fn rows(text: &str) -> (Vec<Row>, Vec<String>) {
    let (mut rows, mut bad) = (Vec::new(), Vec::new());
    let (mut section, mut fence) = (String::new(), false);
    let mut header: Option<Vec<String>> = None;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if line.trim_start().starts_with("```") {
            fence = !fence;
        }
        if fence {
            continue;
        }
        if let Some(h) = line.strip_prefix("## ") {
            section = h.trim().to_string();
        }
        if !line.trim_start().starts_with('|') {
            header = None;
            continue;
        }
        let c = cells(line);
        let Some(h) = &header else {
            if c[0] == "key" && c != COLUMNS {
                bad.push(format!("line {n}: a key table's columns are {COLUMNS:?}, not {c:?}"));
            }
            header = Some(c);
            continue;
        };
        if h[0] != "key" || c.iter().all(|x| x.chars().all(|ch| ch == '-' || ch == ':')) {
            continue;
        }
        if c.len() != h.len() {
            bad.push(format!("line {n}: {} cells under a header of {}", c.len(), h.len()));
            continue;
        }
        let key = literal(&c[0]).filter(|k| k.split('.').all(|s| !s.is_empty() && !s.contains(' ')));
        match key {
            Some(k) => rows.push(Row { line: n, key: k.to_string(), cells: c.clone(), section: section.clone() }),
            None => bad.push(format!("line {n}: the first cell `{}` is not a dotted key in backticks", c[0])),
        }
    }
    (rows, bad)
}

#[test]
fn the_reference_documents_every_key_and_only_keys() {
    let schema = schema_keys();
    let text = doc();
    let (rows, mut bad) = rows(&text);
    let mut seen = BTreeSet::new();
    for r in &rows {
        if !seen.insert(r.key.as_str()) {
            bad.push(format!("line {}: `{}` has a second row", r.line, r.key));
        }
        if !schema.contains_key(&r.key) {
            bad.push(format!("line {}: `{}` is not a key of the schema", r.line, r.key));
        }
        let top = r.key.split('.').next().unwrap_or_default();
        let heading = r.section.trim_matches(|c| c == '[' || c == ']');
        if heading.split('.').next() != Some(top) {
            bad.push(format!("line {}: `{}` stands under `## {}`, not `## [{top}]`", r.line, r.key, r.section));
        }
    }
    for (k, kind) in &schema {
        let container = matches!(kind, Kind::Table | Kind::ArrayOfTables | Kind::Map);
        if !container && !seen.contains(k.as_str()) {
            bad.push(format!("`{k}` ({kind:?}) has no row in docs/scene-reference.md"));
        }
    }
    for top in schema.keys().filter(|k| !k.contains('.')) {
        let kind = &schema[top];
        let heading = match kind {
            Kind::ArrayOfTables => format!("## [[{top}]]"),
            Kind::Map => format!("## [{top}.NAME]"),
            _ => format!("## [{top}]"),
        };
        if !text.lines().any(|l| l.trim() == heading) {
            bad.push(format!("no heading `{heading}`"));
        }
    }
    assert!(bad.is_empty(), "docs/scene-reference.md against the schema:\n{}", bad.join("\n"));
}

/// The smallest scene holding every table and array of tables once, with
/// only the keys the schema requires.
const BASE: &str = r#"
[scene]
name = "base"
frames = 1
[solver.bounds]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
[solver.periodic]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
axes = [false, false, false]
[solver.dfsph]
[interface]
[bubbles]
[instance]
[surface]
[volume]
[render.materials]
[preview]
[variant]
[[fluid]]
name = "water"
density = 1000.0
[fluid.look]
[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]
[[fluid.sphere]]
center = [0.0, 0.0, 0.0]
radius = 0.1
[[fluid.cylinder]]
center = [0.0, 0.0, 0.0]
radius = 0.1
height = 0.1
[[fluid.emitter]]
position = [0.0, 0.0, 0.0]
direction = [0.0, -1.0, 0.0]
radius = 0.01
speed = 1.0
[[solid]]
name = "wall"
[solid.motion.sine]
amplitude = [0.0, 0.0, 0.0]
period = 1.0
"#;

/// The table or value at dotted `key` in `t`, taking the first element of
/// an array of tables; `None` where the path leaves `t`.
fn at<'a>(t: &'a mut Table, key: &str) -> Option<(&'a mut Table, String)> {
    let (parents, leaf) = key.rsplit_once('.').map_or((None, key), |(p, l)| (Some(p), l));
    let mut cur = t;
    for seg in parents.into_iter().flat_map(|p| p.split('.')) {
        cur = match cur.get_mut(seg)? {
            Value::Table(inner) => inner,
            Value::Array(a) => a.first_mut()?.as_table_mut()?,
            _ => return None,
        };
    }
    Some((cur, leaf.to_string()))
}

fn typed(t: &Table) -> Result<Scene, String> {
    Value::Table(t.clone()).try_into::<Scene>().map_err(|e| e.message().to_string())
}

#[test]
fn documented_defaults_and_required_keys_are_the_schemas() {
    let base: Table = toml::from_str(BASE).unwrap();
    let scene = typed(&base).unwrap_or_else(|e| panic!("the base scene: {e}"));
    let (rows, _) = rows(&doc());
    let schema = schema_keys();
    let mut bad = Vec::new();
    let mut checked = 0;
    for r in rows.iter().filter(|r| schema.contains_key(&r.key)) {
        let default = r.cells[2].as_str();
        let mut t = base.clone();
        let Some((table, leaf)) = at(&mut t, &r.key) else {
            bad.push(format!("line {}: the base scene has no table for `{}`", r.line, r.key));
            continue;
        };
        if default == "required" {
            let had = table.remove(&leaf).is_some();
            let e = typed(&t).err().unwrap_or_default();
            if !had || !e.starts_with(&format!("missing field `{leaf}`")) {
                bad.push(format!("line {}: `{}` is documented as required, but without it: {e:?}", r.line, r.key));
            }
        } else if let Some(lit) = literal(default) {
            let v = match toml::from_str::<Table>(&format!("v = {lit}")) {
                Ok(mut v) => v.remove("v").unwrap(),
                Err(e) => {
                    bad.push(format!("line {}: default `{lit}` of `{}` is not TOML: {e}", r.line, r.key));
                    continue;
                }
            };
            table.insert(leaf, v);
            match typed(&t) {
                Ok(s) if s == scene => checked += 1,
                Ok(_) => bad.push(format!("line {}: `{} = {lit}` is not the default", r.line, r.key)),
                Err(e) => bad.push(format!("line {}: `{} = {lit}` is refused: {e}", r.line, r.key)),
            }
        } else if !default.starts_with("absent") {
            bad.push(format!(
                "line {}: default of `{}` is `{default}`, not a literal, required or absent",
                r.line, r.key
            ));
        }
    }
    assert!(bad.is_empty(), "docs/scene-reference.md defaults:\n{}", bad.join("\n"));
    eprintln!("{checked} documented defaults match the schema's");
}

/// The words in backticks of a row's allowed cell, TOML quotes taken off.
fn words(row: &Row) -> BTreeSet<String> {
    row.cells[3].split('`').skip(1).step_by(2).map(|w| w.trim_matches('"').to_string()).collect()
}

#[test]
fn documented_words_are_the_schemas() {
    let (rows, _) = rows(&doc());
    let by_key: BTreeMap<&str, &Row> = rows.iter().map(|r| (r.key.as_str(), r)).collect();
    let mut lists: Vec<(String, Vec<String>)> = schema_keys()
        .into_iter()
        .filter_map(|(k, kind)| match kind {
            Kind::Word(w) => Some((k, w)),
            _ => None,
        })
        .collect();
    assert!(!lists.is_empty(), "the probe finds the schema's enums (solver.kernel, fluid.eos, ...)");
    // Words the checks take from lists in the code rather than from enums.
    let strs = |l: &[&str]| l.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    lists.push(("render.layers".into(), strs(froth::render::LAYERS)));
    let mut materials = vec![froth::scene::MIXTURE];
    materials.extend(froth::render::MATERIALS);
    lists.push(("render.materials.NAME".into(), strs(&materials)));
    lists.push(("fluid.look.preset".into(), strs(froth::scene::LOOK_PRESETS)));
    lists.push(("preview.color_by".into(), strs(froth::scene::PREVIEW_COLORS)));
    let mut bad = Vec::new();
    for (key, list) in &lists {
        let Some(row) = by_key.get(key.as_str()) else {
            bad.push(format!("`{key}` has no row"));
            continue;
        };
        let have = words(row);
        for w in list.iter().filter(|w| !have.contains(*w)) {
            bad.push(format!("line {}: the allowed cell of `{key}` does not name `{w}`", row.line));
        }
        for w in have.iter().filter(|w| !list.contains(w)) {
            bad.push(format!("line {}: `{key}` does not take `{w}` (it takes {list:?})", row.line));
        }
    }
    assert!(bad.is_empty(), "docs/scene-reference.md words:\n{}", bad.join("\n"));
}

/// The page's example scene: the first `toml` block under `## Errors`.
fn example_scene(text: &str) -> String {
    let errors = text.split("\n## Errors\n").nth(1).expect("a `## Errors` section");
    let block = errors.split("```toml\n").nth(1).expect("a toml block under `## Errors`");
    block.split("```").next().unwrap_or_default().to_string()
}

/// An error the page shows: (an edit of the example's text, from -> to; the
/// variant; the `--set`s).
type ErrorCase = ((&'static str, &'static str), Option<&'static str>, &'static [&'static str]);

#[test]
fn documented_errors_are_the_loaders() {
    let text = doc();
    let scene = example_scene(&text);
    let load = |t: &str, variant: Option<&str>, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        load_str("scene.toml", t, variant, &sets)
    };
    load(&scene, None, &[]).unwrap_or_else(|e| panic!("the page's example scene: {e}"));
    load(&scene, Some("preview"), &[]).unwrap_or_else(|e| panic!("the example's preview variant: {e}"));
    let cases: &[ErrorCase] = &[
        (("viscosity = ", "viscosty = "), None, &[]),
        (("kernel = \"cubic\"", "kernel = \"cubik\""), None, &[]),
        (("frames = 50", "frames = 50.5"), None, &[]),
        (("support = 2.0", "support = 8.0"), None, &[]),
        (("", ""), None, &["solver.spacng=0.01"]),
        (("", ""), None, &["fluid.watr.density=3"]),
        (("", ""), None, &["fluid.water.density=-3"]),
        (("", ""), Some("previw"), &[]),
    ];
    let mut bad = Vec::new();
    for ((from, to), variant, sets) in cases {
        let edited = scene.replacen(from, to, 1);
        assert!(from.is_empty() || edited != scene, "the example scene has no `{from}`");
        match load(&edited, *variant, sets) {
            Ok(_) => bad.push(format!("`{from}` -> `{to}`, {variant:?}, {sets:?} loads")),
            Err(e) if !text.contains(&format!("error: {e}\n")) => bad.push(format!("error: {e}")),
            Err(_) => {}
        }
    }
    assert!(
        bad.is_empty(),
        "docs/scene-reference.md does not show these errors as the loader gives them:\n{}",
        bad.join("\n")
    );
}
