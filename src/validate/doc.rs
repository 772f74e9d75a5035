//! The validation figures in the project's own documentation.
//!
//! `docs/validation.md` holds, for each case of `froth validate`, a pair of
//! marker comments, `<!-- validate:CASE:begin -->` and
//! `<!-- validate:CASE:end -->`. [`update`] replaces what lies between a
//! case's markers with the table of that case's latest runs, so the figures
//! in the document come from a command and are never kept by hand.
//! `froth validate --doc PATH` writes its tables into `PATH` after its
//! report (`make validate-docs` does this with `--quick`).

use super::report::ResultRow;
use std::path::Path;

/// The opening marker of `case`'s table.
pub fn begin_marker(case: &str) -> String {
    format!("<!-- validate:{case}:begin -->")
}

/// The closing marker of `case`'s table.
pub fn end_marker(case: &str) -> String {
    format!("<!-- validate:{case}:end -->")
}

/// The table of one case's runs as it appears in the document: the columns
/// a reader needs to judge a figure (its size, cost, error and bound).
pub fn table(rows: &[ResultRow]) -> String {
    let mut s = String::from(
        "| run | resolution | particles | steps | wall (s) | metric | error | bound | result | notes |\n\
         |---|---|--:|--:|--:|---|--:|--:|:-:|---|\n",
    );
    for r in rows {
        let verdict = match r.passed {
            Some(true) => "pass",
            Some(false) => "**fail**",
            None => "measured",
        };
        let bound = r.tolerance.map_or("-".into(), figure);
        let cells = [
            cell(&r.case),
            cell(&r.resolution),
            r.particles.to_string(),
            r.steps.to_string(),
            format!("{:.1}", r.wall_seconds),
            cell(&r.metric),
            figure(r.error),
            bound,
            verdict.into(),
            cell(&r.notes),
        ];
        s += &format!("| {} |\n", cells.join(" | "));
    }
    s
}

/// A relative error as a percentage from 0.01% to 1000%, else in scientific
/// notation; NaN reads "NaN".
fn figure(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if (1e-4..10.0).contains(&x.abs()) {
        format!("{:.2}%", x * 100.0)
    } else {
        format!("{x:.2e}")
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\r', '\n'], " ")
}

/// `text` with the lines between `case`'s markers replaced by `body`.
/// A missing, repeated or out-of-order marker is an error naming it.
pub fn splice(text: &str, case: &str, body: &str) -> Result<String, String> {
    let (begin, end) = (begin_marker(case), end_marker(case));
    let find = |m: &str| -> Result<usize, String> {
        let mut hits = text.match_indices(m).map(|(i, _)| i);
        let first = hits.next().ok_or_else(|| format!("no `{m}`"))?;
        match hits.next() {
            Some(_) => Err(format!("`{m}` appears more than once")),
            None => Ok(first),
        }
    };
    let (b, e) = (find(&begin)?, find(&end)?);
    if e < b {
        return Err(format!("`{end}` comes before `{begin}`"));
    }
    let head = &text[..b + begin.len()];
    let tail = &text[e..];
    Ok(format!("{head}\n{}\n{tail}", body.trim_end()))
}

/// Write each case's table between its markers in the document at `path`
/// (`cases` in the order run: the command-line case name and its rows).
/// The document is rewritten atomically, and only if every case's markers
/// are found.
pub fn update(path: &Path, cases: &[(String, Vec<ResultRow>)]) -> anyhow::Result<()> {
    let mut text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    for (case, rows) in cases {
        text = splice(&text, case, &table(rows)).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    crate::formats::atomic::write_atomic(path, text.as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(error: f64, passed: Option<bool>) -> ResultRow {
        ResultRow {
            case: "dambreak".into(),
            resolution: "dx=10mm".into(),
            particles: 1000,
            steps: 2273,
            wall_seconds: 2.44,
            metric: "front | RMS".into(),
            error,
            tolerance: passed.map(|_| 0.08),
            passed,
            notes: "a\nb".into(),
        }
    }

    #[test]
    fn table_shows_percentages_bounds_and_verdicts() {
        let t = table(&[row(0.058, Some(true)), row(9e-15, Some(false)), row(2.11, None), row(12.0, None)]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 6);
        assert_eq!(lines[2], "| dambreak | dx=10mm | 1000 | 2273 | 2.4 | front \\| RMS | 5.80% | 8.00% | pass | a b |");
        assert!(lines[3].contains("| 9.00e-15 |") && lines[3].contains("**fail**"));
        assert!(lines[4].contains("| 211.00% | - | measured |"));
        assert!(lines[5].contains("| 1.20e1 |"));
    }

    #[test]
    fn splice_replaces_only_between_the_case_markers() {
        let doc = "# V\n<!-- validate:a:begin -->\nold\nolder\n<!-- validate:a:end -->\nkeep\n\
                   <!-- validate:b:begin -->\nx\n<!-- validate:b:end -->\n";
        let out = splice(doc, "a", "new\n").unwrap();
        assert_eq!(
            out,
            "# V\n<!-- validate:a:begin -->\nnew\n<!-- validate:a:end -->\nkeep\n\
             <!-- validate:b:begin -->\nx\n<!-- validate:b:end -->\n"
        );
        assert_eq!(splice(&out, "a", "new").unwrap(), out, "splicing the same body again changes nothing");
    }

    #[test]
    fn splice_names_a_missing_repeated_or_reversed_marker() {
        assert!(splice("text", "a", "x").unwrap_err().contains("<!-- validate:a:begin -->"));
        let twice = "<!-- validate:a:begin --><!-- validate:a:begin --><!-- validate:a:end -->";
        assert!(splice(twice, "a", "x").unwrap_err().contains("more than once"));
        let reversed = "<!-- validate:a:end --> <!-- validate:a:begin -->";
        assert!(splice(reversed, "a", "x").unwrap_err().contains("comes before"));
    }

    #[test]
    fn update_writes_every_case_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("validation.md");
        let doc = "<!-- validate:a:begin -->\n<!-- validate:a:end -->\n";
        std::fs::write(&path, doc).unwrap();
        let cases = vec![("a".to_string(), vec![row(0.05, Some(true))]), ("b".to_string(), vec![])];
        let err = update(&path, &cases).unwrap_err().to_string();
        assert!(err.contains("validate:b:begin") && err.contains("validation.md"), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), doc, "a failed update leaves the document as it was");
        update(&path, &cases[..1]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("| 5.00% | 8.00% | pass |"), "{text}");
    }
}
