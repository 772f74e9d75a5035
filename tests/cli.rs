//! The command line as a user runs it.
use std::process::Command;

fn froth(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_froth")).args(args).output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stdout).into(), String::from_utf8_lossy(&o.stderr).into())
}

#[test]
fn check_prints_counts_limits_and_memory() {
    let (ok, out, err) = froth(&["check", "pipeline/dambreak/scene.toml", "--variant", "preview"]);
    assert!(ok, "{err}");
    assert!(out.contains("spacing = 0.01"), "{out}");
    assert!(out.contains("fluid water") && out.contains("1000"), "{out}");
    assert!(out.contains("CFL limit") && out.contains("viscous limit") && out.contains("memory estimate"), "{out}");
    assert!(out.contains("solver.spacing from variant `preview`"), "{out}");
}

#[test]
fn errors_are_one_line_and_exit_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string("pipeline/dambreak/scene.toml")
        .unwrap()
        .replace("viscosity = 1.0e-3", "viscosty = 1.0e-3");
    std::fs::write(&bad, text).unwrap();
    let (ok, _, err) = froth(&["simulate", bad.to_str().unwrap(), "--out", dir.path().to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.starts_with("error: ") && err.contains("bad.toml:") && err.contains("did you mean `viscosity`"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"));
    let (ok, _, err) = froth(&["simulate", "pipeline/dambreak/scene.toml", "--frames", "3-99"]);
    assert!(!ok && err.contains("scene.frames"), "{err}");
    let (ok, _, err) = froth(&["validate", "dambrake"]);
    assert!(!ok && err.contains("did you mean `dambreak`"), "{err}");
}

#[test]
fn simulate_writes_frames_and_logs_plain_lines_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("db");
    let (ok, _, err) = froth(&[
        "simulate",
        "pipeline/dambreak/scene.toml",
        "--variant",
        "preview",
        "--out",
        out.to_str().unwrap(),
        "--frames",
        "1-3",
        "--threads",
        "2",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("frame 3/3") && err.contains("particles 1000") && err.contains("ETA"), "{err}");
    assert!(out.join("particles/fluid.0003.ply").exists() && out.join("state/state.0003.bin").exists());
    let (ok, _, err) = froth(&[
        "simulate",
        "pipeline/dambreak/scene.toml",
        "--variant",
        "preview",
        "--out",
        out.to_str().unwrap(),
        "--frames",
        "1-3",
    ]);
    assert!(ok && err.contains("up to date"), "{err}");
}

#[test]
fn validate_writes_report_csv_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, err) = froth(&["validate", "momentum", "--quick", "--report", dir.path().to_str().unwrap()]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("momentum") && md.contains("PASS"), "{md}");
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    let png = image::open(dir.path().join("error_vs_time.png")).unwrap();
    assert!(png.width() > 500);
}

#[test]
fn surface_without_a_cache_names_the_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (ok, _, err) = froth(&["surface", "pipeline/dambreak/scene.toml", "--variant", "preview", "--out", out]);
    assert!(!ok);
    assert!(err.starts_with("error: ") && err.contains("fluid.0001.ply") && err.contains("froth simulate"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let (ok, _, err) =
        froth(&["surface", "pipeline/dambreak/scene.toml", "--set", "surface.threshold=2", "--out", out]);
    assert!(!ok && err.contains("surface.threshold"), "{err}");
}
