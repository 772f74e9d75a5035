//! The `froth` command line: parse arguments, call the library, print errors.

use clap::{Parser, Subcommand};
use froth::stages::{
    self, composite::CompositeOptions, instance::InstanceOptions, preview::PreviewOptions, scene::SceneOptions,
    simulate::SimulateOptions, surface::SurfaceOptions, volume::VolumeOptions,
};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "froth", version, about = "Render caches of mixing liquids, bubbles and foam")]
struct Cli {
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Args, Clone)]
struct SceneArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Apply the scene's `[variant.NAME]` overrides.
    #[arg(long)]
    variant: Option<String>,
    /// Override a scene value: `--set solver.spacing=0.01`, `--set fluid.water.viscosity=0.002`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

/// What every frame stage takes besides the scene.
#[derive(clap::Args, Clone)]
struct FrameArgs {
    /// Output folder, which also holds the cache the stage reads (default: out/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Frame range A-B (default: 1 to scene.frames).
    #[arg(long)]
    frames: Option<String>,
    /// Redo frames that are already up to date.
    #[arg(long)]
    force: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// Print the resolved scene, particle counts, time-step limits and memory estimate.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Run the SPH simulation and write the particle cache.
    Simulate {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
        /// Start again from frame 1 when the cache was made from other scene
        /// settings (default: that is an error).
        #[arg(long)]
        restart_stale: bool,
        /// A fixed dt above a stability limit is an error instead of being sub-stepped.
        #[arg(long)]
        strict: bool,
    },
    /// Turn the particle cache into closed meshes (OBJ and PLY per frame).
    Surface {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
    },
    /// Write OpenVDB grids per frame: fog densities, level sets, velocity.
    Volume {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
    },
    /// Write the bubbles as POV-Ray spheres (and icosphere OBJs) per frame.
    Instance {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
    },
    /// Write the POV-Ray scenes of every frame (and the make rules that render their layers).
    Scene {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
    },
    /// Composite the rendered layers by the id mask, and a contact sheet per frame.
    Composite {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
    },
    /// Draw a quick-look flipbook of the particle cache (PNG per frame, GIF, MP4) without a renderer.
    Preview {
        #[command(flatten)]
        scene: SceneArgs,
        #[command(flatten)]
        frames: FrameArgs,
        /// No line per frame, only the summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Run validation cases at several resolutions and write a report.
    Validate {
        /// Cases: dambreak, dambreak-dfsph, hydrostatic, momentum, diffusion, slabs, tension, bubbles, surfacing (default: all).
        cases: Vec<String>,
        /// Report folder.
        #[arg(long, default_value = "out/validate")]
        report: PathBuf,
        /// Only the coarsest resolutions (seconds instead of minutes).
        #[arg(long)]
        quick: bool,
        /// Also write each case's table into this Markdown file, between its
        /// `<!-- validate:CASE:begin -->` and `<!-- validate:CASE:end -->`
        /// markers (`make validate-docs` writes docs/validation.md).
        #[arg(long)]
        doc: Option<PathBuf>,
    },
}

/// What every frame stage starts from: the scene, the frame range, the
/// output folder (default `out/<scene name>`).
type FrameStage = (froth::scene::Loaded, Option<(u32, u32)>, PathBuf);

fn frame_stage(scene: &SceneArgs, args: &FrameArgs) -> anyhow::Result<FrameStage> {
    let (frames, out) = (args.frames.clone(), args.out.clone());
    let loaded = froth::scene::load(&scene.scene, scene.variant.as_deref(), &scene.sets)?;
    let last = loaded.scene.scene.frames;
    let frames = frames.map(|f| stages::frames::parse_range(&f, last)).transpose().map_err(anyhow::Error::msg)?;
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&loaded.scene.scene.name));
    Ok((loaded, frames, out))
}

fn run(cli: Cli) -> anyhow::Result<()> {
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global()?;
    }
    match cli.cmd {
        Cmd::Check { scene } => {
            let loaded = froth::scene::load(&scene.scene, scene.variant.as_deref(), &scene.sets)?;
            print!("{}", stages::check::check_report(&loaded)?);
        }
        Cmd::Simulate { scene, frames, restart_stale, strict } => simulate(&scene, &frames, restart_stale, strict)?,
        Cmd::Surface { scene, frames } => surface(&scene, &frames)?,
        Cmd::Volume { scene, frames } => volume(&scene, &frames)?,
        Cmd::Instance { scene, frames } => instance(&scene, &frames)?,
        Cmd::Scene { scene, frames } => povray_scene(&scene, &frames)?,
        Cmd::Composite { scene, frames } => composite(&scene, &frames)?,
        Cmd::Preview { scene, frames, quiet } => preview(&scene, &frames, quiet)?,
        Cmd::Validate { cases, report, quick, doc } => {
            froth::validate::run(&cases, &report, quick, doc.as_deref())?;
        }
    }
    Ok(())
}

/// `froth simulate`, then its summary on stderr.
fn simulate(scene: &SceneArgs, fa: &FrameArgs, restart_stale: bool, strict: bool) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let force = fa.force;
    let opts = SimulateOptions { out: out.clone(), frames, force, restart_stale, strict, quiet: false };
    let s = stages::simulate::simulate(&loaded, &opts)?;
    if s.frames_written > 0 {
        eprintln!(
            "simulate: wrote {} frames to {} ({} steps, {} particles, {} removed, {:.1} s)",
            s.frames_written,
            out.display(),
            s.steps,
            s.particles,
            s.removed,
            s.seconds
        );
        eprintln!("simulate: time in {}", s.phases);
    }
    Ok(())
}

/// `froth surface`, then its summary on stderr.
fn surface(scene: &SceneArgs, fa: &FrameArgs) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let force = fa.force;
    let opts = SurfaceOptions { out: out.clone(), frames, force, quiet: false };
    let s = stages::surface::surface(&loaded, &opts)?;
    eprintln!(
        "surface: wrote {} frames to {} ({} up to date, {} triangles, {} meshes not closed, {:.1} s)",
        s.frames_written,
        out.join("surface").display(),
        s.frames_skipped,
        s.triangles,
        s.open.len(),
        s.seconds
    );
    Ok(())
}

/// `froth volume`, then its summary on stderr.
fn volume(scene: &SceneArgs, fa: &FrameArgs) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let opts = VolumeOptions { out: out.clone(), frames, force: fa.force, quiet: false };
    let s = stages::volume::volume(&loaded, &opts)?;
    eprintln!(
        "volume: wrote {} frames to {} ({} up to date, {} active voxels, {:.1} MB, {:.1} s)",
        s.frames_written,
        out.join("volume").display(),
        s.frames_skipped,
        s.voxels,
        s.bytes as f64 / 1e6,
        s.seconds
    );
    Ok(())
}

/// `froth instance`, then its summary on stderr.
fn instance(scene: &SceneArgs, fa: &FrameArgs) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let opts = InstanceOptions { out: out.clone(), frames, force: fa.force, quiet: false };
    let s = stages::instance::instance(&loaded, &opts)?;
    eprintln!(
        "instance: wrote {} frames to {} ({} up to date, {} bubbles)",
        s.frames_written,
        out.join("instance").display(),
        s.frames_skipped,
        s.bubbles
    );
    Ok(())
}

/// `froth scene`, then its summary on stderr.
fn povray_scene(scene: &SceneArgs, fa: &FrameArgs) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let s = stages::scene::scene(&loaded, &SceneOptions { out: out.clone(), frames, quiet: false })?;
    let name = &loaded.scene.scene.name;
    eprintln!(
        "scene: wrote {} frames to {} (layers {}); render them with `make -C {} -f povray/{name}.mk all`",
        s.frames_written,
        out.join("povray").display(),
        s.layers.join(", "),
        out.display()
    );
    Ok(())
}

/// `froth composite`, then its summary on stderr.
fn composite(scene: &SceneArgs, fa: &FrameArgs) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let layers = stages::scene::layers(&loaded.scene);
    let layers: Vec<&str> = layers.iter().map(String::as_str).collect();
    let opts = CompositeOptions { out: out.clone(), frames, force: fa.force, quiet: false };
    let s = stages::composite::composite(&loaded, &layers, &opts)?;
    eprintln!(
        "composite: wrote {} frames to {} ({} up to date, {:.1} s)",
        s.frames_written,
        out.join("composite").display(),
        s.frames_skipped,
        s.seconds
    );
    if let Some(w) = s.worst {
        eprintln!("composite: largest difference from the beauty pass at frame {}: {:?}", w.frame, w.difference);
    }
    Ok(())
}

/// `froth preview`, then its summary on stderr.
fn preview(scene: &SceneArgs, fa: &FrameArgs, quiet: bool) -> anyhow::Result<()> {
    let (loaded, frames, out) = frame_stage(scene, fa)?;
    let opts = PreviewOptions { out: out.clone(), frames, force: fa.force, quiet };
    let s = stages::preview::preview(&loaded, &opts)?;
    let per_frame = if s.frames_written > 0 { 1e3 * s.frame_seconds / s.frames_written as f64 } else { 0.0 };
    eprintln!(
        "preview: wrote {} frames to {} ({} up to date, {} particles, {} bubbles, {:.1} s, {per_frame:.0} ms a frame)",
        s.frames_written,
        out.join("preview").display(),
        s.frames_skipped,
        s.particles,
        s.bubbles,
        s.seconds
    );
    for m in &s.movies {
        eprintln!("preview: wrote {}", m.display());
    }
    for n in &s.notes {
        eprintln!("preview: {n}");
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
