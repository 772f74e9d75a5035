//! Outside programs the tests check froth's files with (POV-Ray, OpenVDB's
//! `vdb_print`, a Python with `pyopenvdb` or `meshio`), found in one place.
//!
//! Programs are found through `PATH`, never at a fixed path. The Python is
//! `FROTH_PYTHON`, by default `/usr/bin/python3` (Debian's Python modules
//! load only in Debian's interpreter). With `FROTH_REQUIRE_TOOLS=1` (as
//! `make test` and CI set it) a missing program or module fails the test
//! with a message that names it; otherwise the test prints
//! `skipped: <program> not found` and goes on with every check that does not
//! need it. A test never returns early as passed.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Whether a missing tool is a failure (`FROTH_REQUIRE_TOOLS=1`).
pub fn required() -> bool {
    std::env::var("FROTH_REQUIRE_TOOLS").map(|v| v == "1").unwrap_or(false)
}

/// `name` found on `PATH`, if it is there and executable.
pub fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|dir| dir.join(name)).find(|p| is_executable(p))
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.metadata().map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0).unwrap_or(false)
}

/// Report a missing tool: a panic naming it under `FROTH_REQUIRE_TOOLS=1`,
/// otherwise the line `skipped: <what> not found (<hint>)` on stderr.
pub fn missing(what: &str, hint: &str) {
    assert!(!required(), "{what} not found ({hint}); FROTH_REQUIRE_TOOLS=1 requires it");
    eprintln!("skipped: {what} not found ({hint})");
}

/// The program `name` on `PATH`, or `None` after reporting it missing.
pub fn program(name: &str, hint: &str) -> Option<PathBuf> {
    let found = on_path(name);
    if found.is_none() {
        missing(name, hint);
    }
    found
}

/// The Python the tests use: `FROTH_PYTHON`, default `/usr/bin/python3`.
pub fn python_path() -> PathBuf {
    std::env::var_os("FROTH_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/usr/bin/python3"))
}

/// The Python, if it runs and can `import` every one of `modules`; `None`
/// after reporting what is missing.
pub fn python_with(modules: &[&str], hint: &str) -> Option<PathBuf> {
    let py = python_path();
    let imports = modules.iter().map(|m| format!("import {m}")).collect::<Vec<_>>().join("; ");
    let ok = Command::new(&py).args(["-c", &imports]).output().map(|o| o.status.success()).unwrap_or(false);
    if ok {
        Some(py)
    } else {
        missing(&format!("{} with {}", py.display(), modules.join(", ")), hint);
        None
    }
}

/// POV-Ray on `PATH`.
pub fn povray() -> Option<PathBuf> {
    program("povray", "make deps installs Debian's povray")
}

/// The largest of `values`; fails on any NaN or infinity, which a plain
/// `fold(.., f64::max)` would drop.
pub fn finite_max(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().enumerate().fold(f64::NEG_INFINITY, |m, (i, v)| {
        assert!(v.is_finite(), "value {i} is not finite: {v}");
        m.max(v)
    })
}

/// The smallest of `values`; fails on any NaN or infinity.
pub fn finite_min(values: impl IntoIterator<Item = f64>) -> f64 {
    -finite_max(values.into_iter().map(|v| -v))
}
