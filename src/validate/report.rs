//! Validation report writer: `report.md`, `results.csv` and `error_vs_time.png`
//! (log-log error against wall time, one series per case). Every file is written
//! to a hidden temporary name in the report directory and then renamed into place.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Errors that are zero or negative are drawn at this value on the log axis.
pub const ERROR_FLOOR: f64 = 1e-9;
/// Wall times that are zero or negative are drawn at this value (seconds).
pub const WALL_FLOOR: f64 = 1e-6;
/// Fonts tried, in order, for the plot's text: the preview's.
pub use crate::preview::text::FONT_CANDIDATES;
const PLOT_SIZE: (u32, u32) = (1024, 768);
const SERIES_COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One validation run: a case at one resolution.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    pub case: String,
    pub resolution: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub metric: String,
    /// The plotted error (dimensionless, expected > 0).
    pub error: f64,
    /// Pass bound at this resolution, if any.
    pub tolerance: Option<f64>,
    pub passed: Option<bool>,
    pub notes: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("cannot write {}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("cannot draw {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    #[error(
        "cannot draw {}: no TTF font found (tried {tried}); install the Debian package \
         fonts-dejavu-core (`make deps` installs it)", path.display()
    )]
    NoFont { path: PathBuf, tried: String },
}

/// Writes `report.md`, `results.csv` and `error_vs_time.png` into `dir` (created if missing).
/// `extra_markdown` is appended to `report.md` as is.
pub fn write_report(dir: &Path, title: &str, rows: &[ResultRow], extra_markdown: &str) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.into(), source })?;
    let rows: Vec<ResultRow> = rows.iter().map(note_clamping).collect();

    write_atomic(&dir.join("results.csv"), csv(&rows).as_bytes())?;

    let (passed, failed) = (count(&rows, Some(true)), count(&rows, Some(false)));
    let mut md = format!("# {title}\n\n![Error against wall time](error_vs_time.png)\n\n");
    md += &markdown_table(&rows);
    md += &format!(
        "\n{} runs: {passed} passed, {failed} failed, {} without a bound.\n",
        rows.len(),
        rows.len() - passed - failed
    );
    if rows.iter().any(|r| r.notes.contains("plotted at")) {
        md += "\nZero or negative values cannot go on a log axis: they are plotted at a floor \
               (see the notes).\n";
    }
    if !extra_markdown.trim().is_empty() {
        md += &format!("\n{}\n", extra_markdown.trim_end());
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;

    let png = dir.join("error_vs_time.png");
    ensure_font().map_err(|tried| ReportError::NoFont { path: png.clone(), tried })?;
    let tmp = dir.join(".error_vs_time.tmp.png"); // the encoder picks the format by extension
    let drawn = draw_plot(&tmp, title, &rows).map_err(|e| e.to_string());
    let result = drawn.and_then(|()| std::fs::rename(&tmp, &png).map_err(|e| e.to_string()));
    result.map_err(|message| {
        let _ = std::fs::remove_file(&tmp);
        ReportError::Plot { path: png, message }
    })
}

/// The Markdown table used inside `report.md`, one line per row.
pub fn markdown_table(rows: &[ResultRow]) -> String {
    let mut s = String::from(
        "| Case | Resolution | Particles | Steps | Wall (s) | Metric | Error | Tolerance | Result | Notes |\n\
         |---|---|--:|--:|--:|---|--:|--:|:-:|---|\n",
    );
    for r in rows {
        let verdict = match r.passed {
            Some(true) => "PASS",
            Some(false) => "**FAIL**",
            None => "-",
        };
        let tol = r.tolerance.map_or("-".into(), |t| fmt_num(t, true));
        let cells = [
            md_cell(&r.case),
            md_cell(&r.resolution),
            r.particles.to_string(),
            r.steps.to_string(),
            fmt_num(r.wall_seconds, false),
            md_cell(&r.metric),
            fmt_num(r.error, true),
            tol,
            verdict.into(),
            md_cell(&r.notes),
        ];
        s += &format!("| {} |\n", cells.join(" | "));
    }
    s
}

/// `sci`: three-decimal scientific notation, else two decimals; NaN shows as "NaN".
fn fmt_num(x: f64, sci: bool) -> String {
    match (x.is_nan(), sci) {
        (true, _) => "NaN".into(),
        (false, true) => format!("{x:.3e}"),
        (false, false) => format!("{x:.2}"),
    }
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\r', '\n'], " ")
}

fn count(rows: &[ResultRow], v: Option<bool>) -> usize {
    rows.iter().filter(|r| r.passed == v).count()
}

/// Adds a note to rows whose error or wall time must be raised to a floor for the log plot.
fn note_clamping(r: &ResultRow) -> ResultRow {
    let mut r = r.clone();
    for (name, v, floor) in [("error", r.error, ERROR_FLOOR), ("wall time", r.wall_seconds, WALL_FLOOR)] {
        if v <= 0.0 {
            let note = format!("{name} {v} <= 0: plotted at {floor:e}");
            r.notes = if r.notes.is_empty() { note } else { format!("{}; {note}", r.notes) };
        }
    }
    r
}

fn csv(rows: &[ResultRow]) -> String {
    let mut s = String::from("case,resolution,particles,steps,wall_seconds,metric,error,tolerance,passed,notes\n");
    for r in rows {
        let fields = [
            csv_field(&r.case),
            csv_field(&r.resolution),
            r.particles.to_string(),
            r.steps.to_string(),
            r.wall_seconds.to_string(),
            csv_field(&r.metric),
            r.error.to_string(),
            r.tolerance.map_or(String::new(), |t| t.to_string()),
            r.passed.map_or(String::new(), |p| p.to_string()),
            csv_field(&r.notes),
        ];
        s += &fields.join(",");
        s.push('\n');
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    crate::formats::atomic::write_atomic(path, bytes).map_err(|source| ReportError::Io { path: path.into(), source })
}

/// Registers the first readable font of [`FONT_CANDIDATES`] as "sans-serif", once per process.
/// On failure returns the list of paths tried.
fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    let paths: Vec<&Path> = FONT_CANDIDATES.iter().map(Path::new).collect();
    FONT.get_or_init(|| register_first_font(&paths)).clone().map(|_| ())
}

fn register_first_font(paths: &[&Path]) -> Result<PathBuf, String> {
    for p in paths {
        let Ok(bytes) = std::fs::read(p) else {
            continue;
        };
        // plotters keeps fonts for the life of the process; leaking one font file is intended.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
            return Ok(p.to_path_buf());
        }
    }
    Err(paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))
}

/// Plot points per case, in order of first appearance; NaN and infinite values are skipped.
fn series(rows: &[ResultRow]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let idx = match out.iter().position(|(c, _)| *c == r.case) {
            Some(i) => i,
            None => {
                out.push((r.case.clone(), Vec::new()));
                out.len() - 1
            }
        };
        if r.error.is_finite() && r.wall_seconds.is_finite() {
            out[idx].1.push((r.wall_seconds.max(WALL_FLOOR), r.error.max(ERROR_FLOOR)));
        }
    }
    for (_, pts) in &mut out {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// A log-axis range covering `values` with some margin; a default when there are none.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 1e-3..1.0;
    }
    (lo / 2.0)..(hi * 2.0)
}

/// Axis tick label: plain decimals between 0.01 and 10^4, else like "1e-5".
fn tick(v: f64) -> String {
    if (0.01..1e4).contains(&v) {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

fn draw_plot(path: &Path, title: &str, rows: &[ResultRow]) -> Result<(), Box<dyn std::error::Error>> {
    let data = series(rows);
    let pts = || data.iter().flat_map(|(_, p)| p.iter().copied());
    let (xr, yr) = (log_range(pts().map(|p| p.0)), log_range(pts().map(|p| p.1)));

    let root = BitMapBackend::new(path, PLOT_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.log_scale(), yr.log_scale())?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("error")
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .label_style(("sans-serif", 16))
        .draw()?;

    for (i, (case, p)) in data.iter().enumerate().filter(|(_, (_, p))| !p.is_empty()) {
        let color = SERIES_COLORS[i % SERIES_COLORS.len()];
        chart
            .draw_series(LineSeries::new(p.iter().copied(), color.stroke_width(2)))?
            .label(case.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        chart.draw_series(p.iter().map(|&xy| Circle::new(xy, 5, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: &str, res: &str, wall: f64, error: f64, notes: &str) -> ResultRow {
        ResultRow {
            case: case.into(),
            resolution: res.into(),
            particles: 1000,
            steps: 500,
            wall_seconds: wall,
            metric: "front RMS rel. error".into(),
            error,
            tolerance: Some(0.05),
            passed: Some(error < 0.05),
            notes: notes.into(),
        }
    }

    fn sample() -> Vec<ResultRow> {
        vec![
            row("dambreak", "dx=10mm", 1.5, 0.08, "T=0.83:+4.1%, T=1.2:-2%"),
            row("dambreak", "dx=5mm", 12.0, 0.03, "say \"hi\""),
            row("dambreak", "dx=2.5mm", 95.0, 0.011, ""),
            row("poiseuille", "dx=1mm", 3.0, 0.002, ""),
            row("couette", "dx=1mm", 2.0, f64::NAN, "diverged"),
            row("couette", "dx=0.5mm", 8.0, 0.0, ""),
        ]
    }

    #[test]
    fn writes_three_files_with_valid_contents() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("report");
        write_report(&out, "Validation", &sample(), "## Extra\nhello").unwrap();

        let names: Vec<String> =
            std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert_eq!(names.len(), 3, "no temporary files left: {names:?}");

        let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "case,resolution,particles,steps,wall_seconds,metric,error,tolerance,passed,notes");
        assert_eq!(lines.len(), 1 + sample().len());
        assert_eq!(
            lines[1],
            "dambreak,dx=10mm,1000,500,1.5,front RMS rel. error,0.08,0.05,false,\"T=0.83:+4.1%, T=1.2:-2%\""
        );
        assert!(lines[2].ends_with(",0.03,0.05,true,\"say \"\"hi\"\"\""));
        assert!(lines[5].contains(",NaN,"));
        assert!(lines[6].ends_with("error 0 <= 0: plotted at 1e-9"));

        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.starts_with("# Validation\n"));
        assert!(md.contains("error_vs_time.png") && md.contains("| NaN |") && md.contains("## Extra\nhello"));
        assert!(md.contains("6 runs: 4 passed, 2 failed, 0 without a bound."));

        let img = image::open(out.join("error_vs_time.png")).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), PLOT_SIZE);
        let first = *img.get_pixel(0, 0);
        assert!(img.pixels().any(|p| *p != first), "plot is a uniform colour");
    }

    #[test]
    fn empty_and_single_point_reports_render() {
        let dir = tempfile::tempdir().unwrap();
        write_report(dir.path(), "Empty", &[], "").unwrap();
        write_report(dir.path(), "One", &[row("a", "dx=1", 0.0, -1.0, "")], "").unwrap();
        let img = image::open(dir.path().join("error_vs_time.png")).unwrap();
        assert_eq!((img.width(), img.height()), PLOT_SIZE);
    }

    #[test]
    fn csv_and_markdown_escaping() {
        assert_eq!((tick(100.0), tick(0.05), tick(2e-5)), ("100".into(), "0.05".into(), "2e-5".into()));
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("x\"y"), "\"x\"\"y\"");
        assert_eq!(csv_field("l1\nl2"), "\"l1\nl2\"");
        let t = markdown_table(&[row("a|b", "dx=1", 1.0, 0.5, "line1\nline2")]);
        assert_eq!(t.lines().count(), 3);
        assert!(t.contains("a\\|b") && t.contains("line1 line2") && t.contains("**FAIL**"));
    }

    #[test]
    fn missing_font_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let junk = dir.path().join("junk.ttf");
        std::fs::write(&junk, b"not a font").unwrap();
        let tried = register_first_font(&[Path::new("/nonexistent/font.ttf"), &junk]).unwrap_err();
        assert!(tried.contains("/nonexistent/font.ttf") && tried.contains("junk.ttf"));
        let e = ReportError::NoFont { path: "r/error_vs_time.png".into(), tried };
        assert!(e.to_string().contains("fonts-dejavu-core") && e.to_string().contains("error_vs_time.png"));
    }
}
