//! Validation cases with known answers, their report and plot.
//!
//! `froth validate [case...]` runs each case at several resolutions and
//! writes `report.md`, `results.csv` and `error_vs_time.png` (error against
//! wall time) into the report folder; with `--doc FILE` it also
//! writes each case's table into that document (`doc`). The cases, their
//! references and their figures are in docs/validation.md.

pub mod bubbles;
pub mod dambreak;
pub mod diffusion;
pub mod doc;
pub mod hydrostatic;
pub mod laplace;
pub mod momentum;
pub mod report;
pub mod slabs;
pub mod surfacing;

use crate::surface;
use report::ResultRow;
use std::path::Path;

pub const CASES: [&str; 9] =
    ["dambreak", "dambreak-dfsph", "hydrostatic", "momentum", "diffusion", "slabs", "tension", "bubbles", "surfacing"];

/// Runs whose bound froth does not meet yet: their rows read "fail" in the
/// report and the document, and `froth validate` names them, but they do
/// not make it exit non-zero (as `#[ignore = "known failure: ..."]` keeps
/// a test in the suite without failing it; docs/validation.md#known-failures).
pub const KNOWN_FAILURES: [&str; 1] = ["surfacing: block volume"];

// Pass bounds of the validation cases.

/// The dam break front's RMS relative error against Martin & Moyce's
/// measurements (T <= 6): 8%, the spread between digitisations of their
/// data, below which a closer fit is not a better one.
pub const DAMBREAK_RMS: f64 = 0.08;
/// The hydrostatic column's layer-mean pressure against the weight of the
/// water above, as a fraction of `rho0 g H`: 2%, the requirement.
pub const HYDRO_PRESSURE: f64 = 0.02;
/// Layer-mean density against the EOS, as a fraction of `rho0`: 0.1%, a
/// tenth of the 1% compression at the floor that a speed of sound of
/// `10 sqrt(g H)` gives, so the check resolves the compression profile.
pub const HYDRO_DENSITY: f64 = 0.001;
/// Total momentum's drift, relative: round-off of a pairwise-symmetric sum.
pub const MOMENTUM_DRIFT: f64 = 1e-12;
/// The diffusing sine's relative L2 error against the exact decay: 2%.
pub const DIFFUSION_L2: f64 = 0.02;
/// `D_eff / D` within 2% of 1, the bound of the field's own error.
pub const DIFFUSION_DEFF: f64 = 0.02;
/// `sum m C` conserved to round-off, relative.
pub const CONSERVATION: f64 = 1e-12;
/// Matter carried across a 10x or 100x jump of `D` against the exact
/// solution of two bodies in contact: 2%, the diffusion cases' bound.
pub const SLAB_FLUX: f64 = 0.02;
/// The ringing droplet's half period against Rayleigh's: 3%.
pub const RAYLEIGH_PERIOD: f64 = 0.03;
/// A bubble's terminal speed against its drag law's: 1%, the requirement.
pub const TERMINAL_SPEED: f64 = 0.01;
/// The lattice sphere's mesh volume against `N dx^3`: 0.5%, within the best
/// of splashsurf 0.14.1's figures on such spheres (+0.5 to +0.9%).
pub const SPHERE_VOLUME: f64 = 0.005;
/// Its area against the sphere of that volume: 3%, under splashsurf's best
/// (+3.6 to +5.6%).
pub const SPHERE_AREA: f64 = 0.03;
/// The jittered sphere's area excess with the smoothing over that without:
/// at most a half, the smoothing's purpose (removing the bumps' area).
pub const SMOOTHED_AREA: f64 = 0.5;
/// A lattice drop of 3 to 6 spacings' volume: 2%, under the thresholded
/// field's own curvature bias at the largest of them (3.4% at 6 spacings).
pub const DROP_VOLUME: f64 = 0.02;
/// The block's mesh volume against `N dx^3`: 1%, the requirement.
pub const BLOCK_VOLUME: f64 = 0.01;

fn mm(dx: f64) -> String {
    format!("dx={}mm", dx * 1000.0)
}

/// The dam break with the scene's WCSPH (`case` "dambreak") or with DFSPH
/// ("dambreak-dfsph"), so the report sets speed against error for both.
pub fn dambreak_rows(spacings: &[f64], case: &str) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    let extra: Vec<String> = if case == "dambreak-dfsph" { vec!["solver.method=dfsph".into()] } else { vec![] };
    for &dx in spacings {
        let r = dambreak::run(dx, &extra)?;
        eprintln!("validate {case} {}: RMS {:.2}% in {:.1} s", mm(dx), r.rms * 100.0, r.wall_seconds);
        let notes = r
            .points
            .iter()
            .map(|(t, z, ze)| format!("T={t:.2}:{:+.1}%", (z - ze) / ze * 100.0))
            .collect::<Vec<_>>()
            .join(" ");
        rows.push(ResultRow {
            case: case.into(),
            resolution: mm(dx),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "front RMS rel. error (T<=6)".into(),
            error: r.rms,
            tolerance: Some(DAMBREAK_RMS),
            passed: Some(r.rms <= DAMBREAK_RMS),
            notes,
        });
    }
    Ok(rows)
}

pub fn hydrostatic_rows(spacings: &[f64]) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    for &dx in spacings {
        let r = hydrostatic::run(dx, 0.2, 0.1, 2.0, &[])?;
        eprintln!(
            "validate hydrostatic {}: pressure {:.2}%, density {:.3}% in {:.1} s",
            mm(dx),
            r.pressure_error * 100.0,
            r.density_error * 100.0,
            r.wall_seconds
        );
        let ok = r.pressure_error <= HYDRO_PRESSURE && r.density_error <= HYDRO_DENSITY && r.ke_late < r.ke_mid;
        rows.push(ResultRow {
            case: "hydrostatic".into(),
            resolution: mm(dx),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "pressure profile error / rho0 g H".into(),
            error: r.pressure_error,
            tolerance: Some(HYDRO_PRESSURE),
            passed: Some(ok),
            notes: format!(
                "density {:.3}% of rho0 (bound 0.1%); particle RMS {:.2}%; KE end/peak {:.3}; KE last/previous quarter {:.3}",
                r.density_error * 100.0,
                r.particle_rms * 100.0,
                r.ke_ratio,
                r.ke_late / r.ke_mid.max(1e-300)
            ),
        });
    }
    Ok(rows)
}

pub fn momentum_rows(spacings: &[f64]) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    for &dx in spacings {
        let r = momentum::run(dx, 0.1)?;
        eprintln!("validate momentum {}: drift {:.2e} in {:.1} s", mm(dx), r.drift, r.wall_seconds);
        rows.push(ResultRow {
            case: "momentum".into(),
            resolution: mm(dx),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "max |P - P0| / |P0|".into(),
            error: r.drift,
            tolerance: Some(MOMENTUM_DRIFT),
            passed: Some(r.drift <= MOMENTUM_DRIFT),
            notes: String::new(),
        });
    }
    Ok(rows)
}

pub fn diffusion_rows(spacings: &[f64]) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    for &dx in spacings {
        let r = diffusion::run(dx, "cubic")?;
        let g = diffusion::run_gaussian(dx)?;
        eprintln!(
            "validate diffusion {}: sine L2 {:.2}%, D_eff/D {:.4}; Gaussian D_eff/D {:.4} in {:.1} s",
            mm(dx),
            r.l2_error * 100.0,
            r.d_eff_ratio,
            g.d_eff_ratio,
            r.wall_seconds + g.wall_seconds
        );
        let ok = r.l2_error <= DIFFUSION_L2
            && (r.d_eff_ratio - 1.0).abs() <= DIFFUSION_DEFF
            && (g.d_eff_ratio - 1.0).abs() <= DIFFUSION_DEFF
            && r.conservation <= CONSERVATION
            && r.c_min >= 0.0
            && r.c_max <= 1.0;
        rows.push(ResultRow {
            case: "diffusion".into(),
            resolution: mm(dx),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "periodic sine: relative L2 error at amplitude 1/e".into(),
            error: r.l2_error,
            tolerance: Some(DIFFUSION_L2),
            passed: Some(ok),
            notes: format!(
                "sine D_eff/D {:.4}; Gaussian D_eff/D {:.4}, L2 {:.2}%; sum m C drift {:.1e}; C in [{:.3}, {:.3}]",
                r.d_eff_ratio,
                g.d_eff_ratio,
                g.l2_error * 100.0,
                r.conservation,
                r.c_min,
                r.c_max
            ),
        });
    }
    Ok(rows)
}

pub fn slab_rows(cells: &[usize]) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    for &n in cells {
        for ratio in [10.0, 100.0] {
            let r = slabs::run(ratio, n, slabs::Mean::Harmonic);
            eprintln!("validate slabs ratio {ratio} dx=1/{n}: carried matter {:+.2}%", r.flux_error * 100.0);
            rows.push(ResultRow {
                case: format!("slabs D2/D1={ratio}"),
                resolution: format!("dx=L/{n}"),
                particles: r.particles,
                steps: r.steps,
                wall_seconds: r.wall_seconds,
                metric: "matter carried across the jump, rel. error".into(),
                error: r.flux_error.abs(),
                tolerance: Some(SLAB_FLUX),
                passed: Some(r.flux_error.abs() <= SLAB_FLUX),
                notes: format!(
                    "profile L2 {:.2}%; interface C {:.4} (exact {:.4})",
                    r.l2_error * 100.0,
                    r.c_star,
                    r.c_star_expected
                ),
            });
        }
    }
    Ok(rows)
}

pub fn tension_rows(spacings: &[f64], quick: bool) -> anyhow::Result<Vec<ResultRow>> {
    let mut rows = Vec::new();
    for &dx in spacings {
        let r = laplace::oscillation(dx, 0.008, 0.0728, 0.6, &[])?;
        eprintln!("validate tension {}: Rayleigh period {:+.2}% in {:.1} s", mm(dx), r.error * 100.0, r.wall_seconds);
        rows.push(ResultRow {
            case: "tension: droplet l=2 period".into(),
            resolution: mm(dx),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "half period vs Rayleigh, rel. error".into(),
            error: r.error.abs(),
            tolerance: Some(RAYLEIGH_PERIOD),
            passed: Some(r.error.abs() <= RAYLEIGH_PERIOD),
            notes: format!("R = {:.2} mm, sigma 0.0728 N/m, pairwise model", r.radius * 1000.0),
        });
    }
    // Laplace's jump: measured and reported, not yet met
    // (docs/validation.md#known-failures).
    let cases: &[(&str, bool, f64)] =
        if quick { &[("droplet", false, 0.008)] } else { &[("droplet", false, 0.008), ("inclusion", true, 0.006)] };
    for &(name, inclusion, radius) in cases {
        let r = laplace::run(0.001, radius, 0.0728, laplace::Start::Sphere, inclusion, 0.15, &[])?;
        eprintln!("validate tension {name}: Laplace {:+.1}%", r.error * 100.0);
        rows.push(ResultRow {
            case: format!("tension: Laplace {name}"),
            resolution: mm(0.001),
            particles: r.particles,
            steps: r.steps,
            wall_seconds: r.wall_seconds,
            metric: "pressure jump vs 2 sigma / R, rel. error".into(),
            error: r.error.abs(),
            tolerance: None,
            passed: None,
            notes: format!(
                "measured {:.1} Pa, 2 sigma/R {:.1} Pa, bulk cohesive pressure subtracted {:.1} Pa",
                r.measured, r.expected, r.offset
            ),
        });
    }
    Ok(rows)
}

fn radius_label(r: f64) -> String {
    if r < 1e-4 {
        format!("{} um", r * 1e6)
    } else {
        format!("{} mm", r * 1e3)
    }
}

/// One bubble's terminal rise at each radius of `bubbles::RADII`, at each
/// step of `steps`.
pub fn bubble_rows(steps: &[f64]) -> Vec<ResultRow> {
    let mut rows = Vec::new();
    for &dt in steps {
        for (radius, law) in bubbles::RADII {
            let r = bubbles::terminal(radius, law, dt);
            let regime = (r.reynolds < 1.0) == (law == bubbles::Law::Stokes);
            let ok = r.error.abs() <= TERMINAL_SPEED && regime;
            eprintln!("validate bubbles r={} dt={dt:e}: terminal speed {:+.2e}", radius_label(radius), r.error);
            rows.push(ResultRow {
                case: format!("bubbles: r = {} ({})", radius_label(radius), law.name()),
                resolution: format!("dt={dt:e}s"),
                particles: 1,
                steps: r.steps,
                wall_seconds: r.wall_seconds,
                metric: "terminal speed vs the drag law's, rel. error".into(),
                error: r.error.abs(),
                tolerance: Some(TERMINAL_SPEED),
                passed: Some(ok),
                notes: format!(
                    "{:.6} mm/s against {:.6} mm/s ({:+.1e}); Re {:.2}{}",
                    r.speed * 1e3,
                    r.expected * 1e3,
                    r.error,
                    r.reynolds,
                    if regime { "" } else { ", outside the law's regime" }
                ),
            });
        }
    }
    rows
}

/// A surfacing row: `error` against `bound` (`ok` the rest of the verdict).
fn surfacing_row(
    case: &str,
    resolution: String,
    r: &surfacing::SurfacingResult,
    metric: &str,
    (error, bound, ok): (f64, f64, bool),
    notes: String,
) -> ResultRow {
    let closed = if r.smoothed.closed { "closed manifold" } else { "NOT a closed manifold" };
    ResultRow {
        case: format!("surfacing: {case}"),
        resolution,
        particles: r.particles,
        steps: 0,
        wall_seconds: r.wall_seconds,
        metric: metric.into(),
        error,
        tolerance: Some(bound),
        passed: Some(ok && error <= bound && r.smoothed.closed),
        notes: format!("{notes}; {closed}"),
    }
}

fn pct(x: f64) -> String {
    format!("{:+.2}%", 100.0 * x)
}

fn raw(r: &surfacing::SurfacingResult) -> String {
    format!("no smoothing: volume {}, area {}", pct(r.raw.volume), pct(r.raw.area))
}

/// The lattice sphere of `radius` spacings: its volume and area rows.
fn sphere_rows(p: &surface::Params, radius: f64) -> Vec<ResultRow> {
    let mut rows = Vec::new();
    let r = surfacing::run(&surfacing::sphere(radius), p);
    let res = format!("R={radius}dx");
    eprintln!("validate surfacing sphere {res}: volume {}, area {}", pct(r.smoothed.volume), pct(r.smoothed.area));
    let (v, a) = (r.smoothed.volume, r.smoothed.area);
    let peer = "splashsurf 0.14.1: +0.5 to +0.9%";
    rows.push(surfacing_row(
        "lattice sphere volume",
        res.clone(),
        &r,
        "mesh volume vs N dx^3, rel. error",
        (v.abs(), SPHERE_VOLUME, true),
        format!("{} ({}); {peer}", pct(v), raw(&r)),
    ));
    let peer = "splashsurf 0.14.1: +3.6 to +5.6%";
    rows.push(surfacing_row(
        "lattice sphere area",
        res,
        &r,
        "mesh area vs the sphere of N dx^3, rel. error",
        (a.abs(), SPHERE_AREA, true),
        format!("{} ({}); {peer}", pct(a), raw(&r)),
    ));
    rows
}

/// `froth surface` at the defaults on the lattice sphere of `radii`
/// spacings (volume and area), the jittered sphere, the drops and the block.
pub fn surfacing_rows(radii: &[f64]) -> anyhow::Result<Vec<ResultRow>> {
    let p = surfacing::defaults()?;
    let mut rows: Vec<ResultRow> = radii.iter().flat_map(|&radius| sphere_rows(&p, radius)).collect();
    let r = surfacing::run(&surfacing::jittered_sphere(14.0, 11), &p);
    let (v, a, a0) = (r.smoothed.volume, r.smoothed.area, r.raw.area);
    eprintln!("validate surfacing jittered sphere: volume {}, area {} (raw {})", pct(v), pct(a), pct(a0));
    let res = "R=14dx, +-0.2dx".to_string();
    rows.push(surfacing_row(
        "jittered sphere volume",
        res.clone(),
        &r,
        "mesh volume vs N dx^3, rel. error",
        (v.abs(), SPHERE_VOLUME, v.abs() < r.raw.volume.abs()),
        format!("{} ({}); closer than without smoothing", pct(v), raw(&r)),
    ));
    rows.push(surfacing_row(
        "jittered sphere area",
        res,
        &r,
        "area excess, smoothed / unsmoothed",
        (a / a0, SMOOTHED_AREA, a0 > 0.0),
        format!("area {} against {} unsmoothed", pct(a), pct(a0)),
    ));
    for radius in [3.0, 4.0, 6.0] {
        let r = surfacing::run(&surfacing::sphere(radius), &p);
        let v = r.smoothed.volume;
        eprintln!("validate surfacing drop R={radius}dx: volume {}", pct(v));
        rows.push(surfacing_row(
            "lattice drop volume",
            format!("R={radius}dx"),
            &r,
            "mesh volume vs N dx^3, rel. error",
            (v.abs(), DROP_VOLUME, true),
            format!("{} (no smoothing: {}, the curvature bias the smoothing corrects)", pct(v), pct(r.raw.volume)),
        ));
    }
    let r = surfacing::run(&surfacing::block([20, 6, 12]), &p);
    let v = r.smoothed.volume;
    eprintln!("validate surfacing block: volume {}", pct(v));
    rows.push(surfacing_row(
        "block volume",
        "20x6x12".into(),
        &r,
        "mesh volume vs N dx^3, rel. error",
        (v.abs(), BLOCK_VOLUME, true),
        format!(
            "{} (no smoothing: {}); known failure: edges and corners round over the kernel and smoothing radii",
            pct(v),
            pct(r.raw.volume)
        ),
    ));
    Ok(rows)
}

/// Run `cases` (all when empty) and write the report into `dir`, and each
/// case's table into the document `doc` if given.
pub fn run(cases: &[String], dir: &Path, quick: bool, doc: Option<&Path>) -> anyhow::Result<Vec<ResultRow>> {
    let cases: Vec<String> =
        if cases.is_empty() { CASES.iter().map(|c| c.to_string()).collect() } else { cases.to_vec() };
    let mut by_case = Vec::new();
    for c in &cases {
        let r = match c.as_str() {
            "dambreak" | "dambreak-dfsph" => {
                dambreak_rows(if quick { &[0.01, 0.0075] } else { &[0.01, 0.0075, 0.005, 0.0035] }, c)?
            }
            "hydrostatic" => hydrostatic_rows(if quick { &[0.01] } else { &[0.01, 0.0075, 0.005] })?,
            "momentum" => momentum_rows(if quick { &[0.01] } else { &[0.01, 0.005] })?,
            "diffusion" => diffusion_rows(if quick { &[0.01] } else { &[0.01, 0.00625, 0.005] })?,
            "slabs" => slab_rows(if quick { &[400] } else { &[200, 400, 800] })?,
            "tension" => tension_rows(if quick { &[0.001] } else { &[0.0015, 0.001, 0.00075] }, quick)?,
            "bubbles" => bubble_rows(if quick { &[1e-4] } else { &[1e-2, 1e-3, 1e-4] }),
            "surfacing" => surfacing_rows(if quick { &[20.0] } else { &[10.0, 20.0, 30.0] })?,
            other => {
                let hint =
                    crate::scene::nearest(other, &CASES).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
                anyhow::bail!("unknown validation case `{other}`{hint} (cases: {})", CASES.join(", "));
            }
        };
        by_case.push((c.clone(), r));
    }
    let rows: Vec<ResultRow> = by_case.iter().flat_map(|(_, r)| r.iter().cloned()).collect();
    let extra = format!(
        "Cases: {}. Machine: {} threads. Dam break: Martin & Moyce (1952) a = 2.25 in series, front = 99.9th percentile of x below y = a/2; signed errors per point in the notes.\n",
        cases.join(", "),
        rayon::current_num_threads()
    );
    report::write_report(dir, "froth validate: error against wall time", &rows, &extra)?;
    let failing = |r: &&ResultRow| r.passed == Some(false);
    let name = |r: &ResultRow| format!("{} {}", r.case, r.resolution);
    let known = |r: &&ResultRow| KNOWN_FAILURES.contains(&r.case.as_str());
    let failed: Vec<String> = rows.iter().filter(failing).filter(|r| !known(r)).map(name).collect();
    for r in rows.iter().filter(failing).filter(known) {
        eprintln!(
            "validate: known failure {}: {:.2}% against {:.2}%",
            name(r),
            r.error * 100.0,
            r.tolerance.unwrap_or(0.0) * 100.0
        );
    }
    eprintln!("validate: report in {}", dir.display());
    if let Some(path) = doc {
        doc::update(path, &by_case)?;
        eprintln!("validate: tables written into {}", path.display());
    }
    if !failed.is_empty() {
        anyhow::bail!("validation failed: {}", failed.join(", "));
    }
    Ok(rows)
}
