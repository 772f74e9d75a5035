//! `froth simulate`: scene -> `<out>/particles/fluid.<f>.ply` and
//! `<out>/state/state.<f>.bin` for every frame up to the range's end.
//!
//! The simulation is sequential in time, so it starts from the last complete
//! frame (both files present, made from this scene) at or before the range's
//! end and writes every frame after it; `--force` starts again from frame 1.
//! Files made from a different scene stop the run with an error unless
//! `--force`.

use super::cache::{bubbles_path, particles_path, state_path};
use super::frames::Progress;
use super::StageError;
use crate::bubbles::system::System;
use crate::formats::bubbles::{self as bubble_file, BubbleFrame};
use crate::formats::particles::{read_particle_header, write_particle_ply, ParticleFrame};
use crate::formats::state::{self, State};
use crate::scene::Loaded;
use crate::solver::{FrameReport, Settings, Snapshot, Solver};
use crate::sph::particles::Particles;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct SimulateOptions {
    pub out: PathBuf,
    /// Inclusive frame range; `None` means 1 to `scene.frames`.
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    /// A cache from different scene settings is replaced instead of being an
    /// error (what a Makefile wants after the scene file was edited).
    pub restart_stale: bool,
    pub strict: bool,
    /// Print progress (off in tests).
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct SimulateSummary {
    pub first_simulated: Option<u32>,
    pub last_frame: u32,
    pub frames_written: u32,
    pub steps: u64,
    pub particles: usize,
    pub removed: u64,
    pub substepped: u64,
    pub seconds: f64,
    pub warnings: Vec<String>,
    /// Where the wall time went: the liquid's phases, then the bubbles'.
    pub phases: String,
}

/// Find the last complete frame `<= last` whose files all carry `hash`.
fn resume_point(out: &Path, last: u32, hash: &str) -> Result<u32, StageError> {
    let mut done = 0;
    for f in 1..=last {
        let (pp, sp) = (particles_path(out, f), state_path(out, f));
        if !(pp.exists() && sp.exists()) {
            break;
        }
        let (frame, h, _) = read_particle_header(&pp)?;
        if h != hash {
            return Err(StageError::Stale { file: pp, what: "a different scene (its settings hash differs)".into() });
        }
        if frame != f {
            return Err(StageError::Stale { file: pp, what: format!("frame {frame}, not {f}") });
        }
        done = f;
    }
    Ok(done)
}

fn to_state(s: &Solver, b: Option<&System>, hash: &str, frame: u32) -> State {
    let snap = s.snapshot();
    let p = snap.particles;
    State {
        scene_hash: hash.to_string(),
        frame,
        time: snap.time,
        step: snap.step,
        last_dt: snap.last_dt,
        removed: snap.removed,
        x: p.x.iter().map(|v| [v.x, v.y, v.z]).collect(),
        v: p.v.iter().map(|v| [v.x, v.y, v.z]).collect(),
        id: p.id,
        fluid: p.fluid,
        nf: p.nf as u32,
        c: p.c,
        gas: p.gas,
        extra: b.map(System::encode).unwrap_or_default(),
    }
}

/// Put a state file's liquid and bubbles into a solver and bubble system
/// built for its scene (`path` names the file in errors).
pub fn restore(s: &mut Solver, b: Option<&mut System>, st: State, path: &Path) -> Result<(), StageError> {
    let stale = |what: String| StageError::Stale { file: path.to_path_buf(), what };
    let particles = Particles {
        x: st.x.into_iter().map(Vector3::from).collect(),
        v: st.v.into_iter().map(Vector3::from).collect(),
        id: st.id,
        fluid: st.fluid,
        c: st.c,
        nf: st.nf as usize,
        gas: st.gas,
    };
    let snap = Snapshot { time: st.time, step: st.step, last_dt: st.last_dt, removed: st.removed, particles };
    s.restore(snap).map_err(stale)?;
    if let Some(b) = b {
        if b.decode(&st.extra).is_none() {
            return Err(stale("a scene with other bubble settings".into()));
        }
    }
    Ok(())
}

/// `c_<fluid>` for every fluid: the particle's mass fraction of it (0 for
/// fluids of the other polarity). Without mixing, 1 for its own fluid.
fn fraction_columns(s: &Solver) -> Vec<(String, Vec<f32>)> {
    let p = s.particles();
    let nf = p.nf;
    s.fluids()
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let col = if nf > 0 {
                p.c.chunks(nf).map(|c| c[k] as f32).collect()
            } else {
                p.fluid.iter().map(|&fl| if fl as usize == k { 1.0 } else { 0.0 }).collect()
            };
            (format!("c_{}", f.name), col)
        })
        .collect()
}

fn f32v(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// The particle file of the solver's current state.
fn particle_frame(solver: &mut Solver, with_gas: bool, frame: u32, hash: &str) -> ParticleFrame {
    let mut extra = fraction_columns(solver);
    let (density, pressure) = {
        let (r, p) = solver.density_and_pressure();
        (r.iter().map(|&r| r as f32).collect(), p.iter().map(|&p| p as f32).collect())
    };
    let (time, step, removed, spacing) = (solver.time(), solver.steps(), solver.removed(), solver.spacing());
    let p = solver.particles();
    if with_gas {
        extra.push(("gas".to_string(), p.gas.iter().map(|&g| g as f32).collect()));
    }
    ParticleFrame {
        version: env!("CARGO_PKG_VERSION").to_string(),
        frame,
        time,
        spacing,
        scene_hash: hash.to_string(),
        extra_comments: vec![format!("step {step}"), format!("removed {removed}")],
        x: p.x.iter().map(f32v).collect(),
        v: p.v.iter().map(f32v).collect(),
        density,
        pressure,
        id: p.id.clone(),
        fluid: p.fluid.clone(),
        extra,
        extra_i8: vec![(
            "polarity".to_string(),
            p.fluid.iter().map(|&f| solver.fluids()[f as usize].polarity).collect(),
        )],
    }
}

fn write_frame(
    solver: &mut Solver,
    bubbles: Option<&System>,
    out: &Path,
    frame: u32,
    hash: &str,
) -> Result<(), StageError> {
    let pf = particle_frame(solver, bubbles.is_some(), frame, hash);
    // The state goes first: a frame counts as done only when its PLY exists.
    state::write(&state_path(out, frame), &to_state(solver, bubbles, hash, frame))?;
    if let Some(b) = bubbles {
        let r = b.radii();
        let bb = &b.bubbles;
        let bf = BubbleFrame {
            frame,
            time: solver.time(),
            scene_hash: hash.to_string(),
            ledger: b.ledger(solver),
            x: bb.x.iter().map(f32v).collect(),
            radius: r.iter().map(|&r| r as f32).collect(),
            v: bb.v.iter().map(f32v).collect(),
            dry: bb.dry.clone(),
            id: bb.id.clone(),
            age: bb.age.iter().map(|&a| a as f32).collect(),
        };
        let p = bubbles_path(out, frame);
        bubble_file::write(&p, &bf).map_err(|source| StageError::Io { path: p, source })?;
    }
    write_particle_ply(&particles_path(out, frame), &pf)?;
    Ok(())
}

/// The last complete frame to continue from (0: start again), with
/// `--force` and a stale cache as the options say.
fn start_point(out: &Path, last: u32, hash: &str, opts: &SimulateOptions) -> Result<u32, StageError> {
    if opts.force {
        return Ok(0);
    }
    match resume_point(out, last, hash) {
        Err(StageError::Stale { file, what }) if opts.restart_stale => {
            if !opts.quiet {
                eprintln!("simulate: {} was made from {what}; starting again from frame 1", file.display());
            }
            Ok(0)
        }
        other => other,
    }
}

/// What a frame warns of: sub-stepped fixed steps, capped or fallen-back
/// solves, removed particles, as `(kind, text)`.
fn frame_warnings(f: u32, rep: &FrameReport) -> Vec<(&'static str, String)> {
    let mut w = Vec::new();
    if rep.substepped > 0 {
        w.push((
            "warning",
            format!(
                "frame {f}: solver.dt exceeded the {} stability limit in {} steps; those were sub-stepped",
                rep.limit_name, rep.substepped
            ),
        ));
    }
    let solves = rep.solves.unwrap_or_default();
    if solves.capped > 0 {
        w.push((
            "warning",
            format!(
                "frame {f}: {} DFSPH solves stopped at solver.dfsph.max_iterations above their tolerance",
                solves.capped
            ),
        ));
    }
    if solves.fallbacks > 0 {
        w.push((
            "warning",
            format!(
                "frame {f}: {} solver.dfsph.chebyshev density solves diverged and finished as plain Jacobi",
                solves.fallbacks
            ),
        ));
    }
    if rep.removed > 0 {
        w.push(("note", format!("frame {f}: {} particles left solver.bounds and were removed", rep.removed)));
    }
    w
}

/// The progress line of a finished frame.
fn frame_line(solver: &Solver, rep: &FrameReport, bubbles: Option<&System>, contacts0: Option<(u64, u64)>) -> String {
    let iterations = match rep.solves {
        Some(c) => format!(" iterations {}+{}", c.density, c.divergence),
        None => String::new(),
    };
    let bubble_part = match (bubbles, contacts0) {
        (Some(b), Some((rows0, it0))) => {
            let (rows, it) = b.implicit_contacts();
            let per = |x: u64| x as f64 / rep.steps.max(1) as f64;
            format!(
                " bubbles {} (implicit contacts {:.0} a step, {:.1} iterations)",
                b.bubbles.len(),
                per(rows - rows0),
                per(it - it0)
            )
        }
        _ => String::new(),
    };
    format!(
        "t={:.4}s steps {} dt {:.2e}-{:.2e} ({}) particles {}{iterations}{bubble_part}",
        solver.time(),
        rep.steps,
        rep.min_dt,
        rep.max_dt,
        rep.limits_summary(),
        solver.particles().len(),
    )
}

/// Where the run's wall time went: the liquid's phases, then the bubbles'.
fn phases(solver: &Solver, bubbles: Option<&System>) -> String {
    let st = solver.stats();
    let ph = &st.timing;
    let sec = |d: std::time::Duration| d.as_secs_f64();
    let mut s = format!(
        "lists {:.1} s ({} built whole, {} in part), density {:.1} s, forces {:.1} s, tension {:.1} s, pressure \
         solve {:.1} s, bubbles {:.1} s",
        sec(ph.lists),
        st.rebuilds,
        st.partial_rebuilds,
        sec(ph.density + ph.boundary_pressure),
        sec(ph.forces),
        sec(ph.tension),
        sec(ph.pressure_solve),
        sec(bubbles.map_or(Default::default(), |b| b.timing.total()))
    );
    if let Some(b) = bubbles {
        let bt = &b.timing;
        s += &format!(
            " (nucleation {:.1} s, liquid lattice {:.1} s, growth {:.1} s, motion {:.1} s)",
            sec(bt.nucleation),
            sec(bt.grid),
            sec(bt.growth),
            sec(bt.motion)
        );
    }
    s
}

/// Advance the liquid (and the bubbles, step by step) to frame `f`.
fn advance_frame(
    solver: &mut Solver,
    bubbles: &mut Option<System>,
    t_end: f64,
    f: u32,
    progress: &mut Progress,
    quiet: bool,
) -> Result<FrameReport, crate::solver::SimError> {
    solver.begin_frame();
    let rep = solver.advance_to(t_end, f, |s| {
        if let Some(b) = bubbles.as_mut() {
            let dt = s.last_dt();
            b.follow(s, dt);
        }
        if !quiet {
            progress.tick(|| {
                format!(
                    "t={:.4}s step {} dt {:.2e} particles {}",
                    s.time(),
                    s.steps(),
                    s.last_dt(),
                    s.particles().len()
                )
            });
        }
    })?;
    if let Some(b) = bubbles.as_mut() {
        b.catch_up(solver);
    }
    Ok(rep)
}

pub fn simulate(loaded: &Loaded, opts: &SimulateOptions) -> Result<SimulateSummary, StageError> {
    let scene = &loaded.scene;
    let hash = scene.sim_hash();
    let (_, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let out = &opts.out;
    for kind in ["particles", "state", "bubbles"] {
        let d = out.join(kind);
        std::fs::create_dir_all(&d).map_err(|source| StageError::Io { path: d.clone(), source })?;
    }
    let t0 = Instant::now();
    let mut summary = SimulateSummary { last_frame: last, ..Default::default() };
    let done = start_point(out, last, &hash, opts)?;
    let mut solver = Solver::new(&Settings::of(scene, opts.strict)).map_err(|e| StageError::sim(&loaded.file, e))?;
    let mut bubbles = System::new(scene, &solver);
    if done == last {
        summary.particles = solver.particles().len();
        if !opts.quiet {
            eprintln!("simulate: frames 1-{last} are up to date in {} (--force redoes them)", out.display());
        }
        return Ok(summary);
    }
    if done >= 1 {
        let sp = state_path(out, done);
        let st = state::read(&sp)?;
        if st.scene_hash != hash || st.frame != done {
            return Err(StageError::Stale { file: sp, what: "a different scene or frame".into() });
        }
        restore(&mut solver, bubbles.as_mut(), st, &sp)?;
    } else {
        write_frame(&mut solver, bubbles.as_ref(), out, 1, &hash)?;
        summary.frames_written += 1;
    }
    let first = done.max(1) + 1;
    summary.first_simulated = Some(first);
    let mut progress = Progress::new("simulate", first, last.max(first));
    for f in first..=last {
        let contacts0 = bubbles.as_ref().map(|b| b.implicit_contacts());
        let rep = advance_frame(&mut solver, &mut bubbles, scene.frame_time(f), f, &mut progress, opts.quiet)
            .map_err(|e| StageError::sim(&loaded.file, e))?;
        for (kind, w) in frame_warnings(f, &rep) {
            if !opts.quiet {
                progress.println(&format!("{kind}: {w}"));
            }
            summary.warnings.push(w);
        }
        summary.substepped += rep.substepped;
        write_frame(&mut solver, bubbles.as_ref(), out, f, &hash)?;
        summary.frames_written += 1;
        summary.steps += rep.steps;
        if !opts.quiet {
            progress.frame_done(f, &frame_line(&solver, &rep, bubbles.as_ref(), contacts0));
        }
    }
    progress.finish();
    summary.particles = solver.particles().len();
    summary.removed = solver.removed();
    summary.seconds = t0.elapsed().as_secs_f64();
    summary.phases = phases(&solver, bubbles.as_ref());
    Ok(summary)
}
