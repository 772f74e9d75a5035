//! `froth preview`: `<out>/particles/fluid.<f>.ply` (and, where present,
//! `<out>/bubbles/bubbles.<f>.ply`) -> `<out>/preview/preview.<f:04>.png`
//! per frame, drawn without a renderer: each particle a shaded splat of
//! `[preview] splat` spacings coloured by its fluids or an attribute, each
//! bubble an outlined disc of its radius, each solid a line drawing (its
//! edges and silhouette, where it is at the frame's time), from the scene's camera or down
//! an axis (`preview::look`), with a legend or a colour bar; then the
//! run's frames as `preview.gif` and, where ffmpeg is on `PATH`,
//! `preview.mp4` (`preview::movie`).
//!
//! A frame is up to date when its picture is at least as new as its
//! particle (and bubble) file and its `froth_preview_hash` text chunk is
//! this run's (the resolved `[preview]` settings, camera and range, the
//! cache's `sim_hash` and froth's version); `--force` redoes it. The
//! animations are remade when the run writes a frame or they are missing.

mod look;
mod movie;

use super::cache::{bubbles_path, particles_path, read_cached_frame};
use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::bubbles::BubbleFrame;
use crate::formats::particles::ParticleFrame;
use crate::formats::picture::{read_png_text, write_png};
use crate::preview::{color, draw, text, Ring, Splat};
use crate::scene::{Loaded, Scene};
use look::{Coloring, Look};
pub use movie::movie_path;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

#[derive(Debug, Clone)]
pub struct PreviewOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct PreviewSummary {
    pub frames_written: u32,
    pub frames_skipped: u32,
    /// Particles and bubbles drawn, over the written frames.
    pub particles: usize,
    pub bubbles: usize,
    /// The animations written by this run.
    pub movies: Vec<PathBuf>,
    /// What was left out, for the user: no ffmpeg, no font.
    pub notes: Vec<String>,
    /// The frames' time (reading, drawing, writing), and the whole run's.
    pub frame_seconds: f64,
    pub seconds: f64,
}

/// Colour of a wet bubble's ring and of a dry (foam) one's.
const BUBBLE_COLORS: [[f32; 3]; 2] = [[0.75, 0.9, 1.0], [1.0, 1.0, 1.0]];

/// `<out>/preview/preview.<f:04>.png`
pub fn png_path(out: &Path, f: u32) -> PathBuf {
    frame_path(out, "preview", "preview", f, "png")
}

fn modified(p: &Path) -> Option<SystemTime> {
    p.metadata().and_then(|m| m.modified()).ok()
}

/// The picture of frame `f` is at least as new as every input that exists
/// and carries `hash` (see the module's doc).
fn up_to_date(out: &Path, f: u32, hash: &str) -> bool {
    let png = png_path(out, f);
    let Some(made) = modified(&png) else { return false };
    let inputs = [particles_path(out, f), bubbles_path(out, f)];
    let newer = inputs.iter().any(|p| modified(p).is_some_and(|t| t > made));
    let particles = particles_path(out, f).exists();
    let text = read_png_text(&png).unwrap_or_default();
    let has = |k: &str, v: &str| text.iter().any(|(a, b)| a == k && b == v);
    particles && !newer && has("froth_preview_hash", hash) && has("froth_frame", &f.to_string())
}

/// Frame `f`'s bubbles, where the scene has them and the file exists.
fn read_bubbles(scene: &Scene, out: &Path, f: u32, sim_hash: &str) -> Result<Option<BubbleFrame>, StageError> {
    let path = bubbles_path(out, f);
    if scene.bubbles.is_none() || !path.exists() {
        return Ok(None);
    }
    let b = crate::formats::bubbles::read(&path)?;
    if b.scene_hash != sim_hash {
        let what = "a different scene (its settings hash differs); run `froth simulate` again".into();
        return Err(StageError::Stale { file: path, what });
    }
    Ok(Some(b))
}

/// Each particle's colour: the fluids' palette colours mixed by its mass
/// fractions (its own fluid's where the cache has no `c_` columns), or
/// the attribute through the colour map.
fn colors(look: &Look, pf: &ParticleFrame) -> Vec<[f32; 3]> {
    match &look.coloring {
        Coloring::Fluid => {
            let cols: Option<Vec<&Vec<f32>>> = (look.fluids.iter())
                .map(|n| pf.extra.iter().find(|(c, _)| c.strip_prefix("c_") == Some(n)).map(|(_, v)| v))
                .collect();
            (0..pf.len())
                .map(|i| match &cols {
                    Some(cols) if !cols.is_empty() => cols.iter().enumerate().fold([0.0; 3], |acc, (k, c)| {
                        let w = c[i].clamp(0.0, 1.0);
                        let p = color::fluid(k);
                        [acc[0] + w * p[0], acc[1] + w * p[1], acc[2] + w * p[2]]
                    }),
                    _ => color::fluid(pf.fluid[i] as usize),
                })
                .collect()
        }
        Coloring::Attribute { attr, range: [lo, hi] } => {
            attr.values(pf).iter().map(|&v| color::map((v as f64 - lo) / (hi - lo))).collect()
        }
    }
}

/// Frame `f`'s picture: splats, rings, the legend or colour bar, the caption.
fn picture(scene: &Scene, look: &Look, pf: &ParticleFrame, bubbles: Option<&BubbleFrame>, f: u32) -> image::RgbImage {
    let radius = look.splat * pf.spacing;
    let splats: Vec<Splat> =
        pf.x.iter().zip(colors(look, pf)).map(|(p, color)| Splat { pos: p.map(|c| c as f64), radius, color }).collect();
    let rings: Vec<Ring> = bubbles.map_or(Vec::new(), |b| {
        let on = b.x.iter().zip(&b.radius).zip(&b.dry);
        on.map(|((p, &r), &dry)| Ring {
            pos: p.map(|c| c as f64),
            radius: r as f64,
            color: BUBBLE_COLORS[dry as usize],
        })
        .collect()
    });
    let lines: Vec<_> = (look.outlines.iter().zip(&scene.solids))
        .flat_map(|(o, s)| o.segments(&look.camera, s.motion.as_ref().map_or([0.0; 3], |m| m.at(pf.time).0)))
        .collect();
    let mut img = draw(&look.camera, &splats, &rings, &lines);
    let font = text::font().ok();
    match &look.coloring {
        Coloring::Fluid => {
            let mut entries: Vec<(String, [u8; 3])> =
                look.fluids.iter().enumerate().map(|(k, n)| (n.clone(), color::PALETTE[k % 8])).collect();
            if scene.bubbles.is_some() {
                entries.push(("bubbles".into(), color::to_u8(BUBBLE_COLORS[0])));
            }
            text::legend(&mut img, font, &entries);
        }
        Coloring::Attribute { attr, range: [lo, hi] } => {
            let labels = (text::number(*lo), text::number(*hi));
            let map = |t: f64| color::to_u8(color::map(t));
            text::color_bar(&mut img, font, map, &attr.title(), (&labels.0, &labels.1));
        }
    }
    let mut line = format!("{}  frame {f}  t = {:.3} s  {} particles", scene.scene.name, pf.time, pf.len());
    if let Some(b) = bubbles {
        line.push_str(&format!("  {} bubbles", b.x.len()));
    }
    text::caption(&mut img, font, &line);
    img
}

/// The run's look: frame 1 is read only when the settings need it.
fn run_look(scene: &Scene, out: &Path, sim_hash: &str) -> Result<Look, StageError> {
    if !look::needs_first_frame(scene) {
        return Ok(look::resolve(scene, None, sim_hash));
    }
    if !particles_path(out, 1).exists() {
        return Err(look::missing_first(out));
    }
    let (_, first) = read_cached_frame(out, 1, sim_hash)?;
    Ok(look::resolve(scene, Some(&first), sim_hash))
}

pub fn preview(loaded: &Loaded, opts: &PreviewOptions) -> Result<PreviewSummary, StageError> {
    let scene = &loaded.scene;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let out = &opts.out;
    let dir = out.join("preview");
    std::fs::create_dir_all(&dir).map_err(|source| StageError::Io { path: dir.clone(), source })?;
    let t0 = Instant::now();
    let sim_hash = scene.sim_hash();
    let look = run_look(scene, out, &sim_hash)?;
    let mut summary = PreviewSummary::default();
    if let Err(tried) = text::font() {
        summary.notes.push(format!("no TTF font found (tried {tried}): labels left out; install fonts-dejavu-core"));
    }
    let mut progress = Progress::new("preview", first, last);
    for f in first..=last {
        if !opts.force && up_to_date(out, f, &look.hash) {
            summary.frames_skipped += 1;
            continue;
        }
        let (_, pf) = read_cached_frame(out, f, &sim_hash)?;
        let bubbles = read_bubbles(scene, out, f, &sim_hash)?;
        let img = picture(scene, &look, &pf, bubbles.as_ref(), f);
        let png = png_path(out, f);
        let chunks = [
            ("froth", env!("CARGO_PKG_VERSION").to_string()),
            ("froth_frame", f.to_string()),
            ("froth_time", format!("{:?}", pf.time)),
            ("froth_preview_hash", look.hash.clone()),
        ];
        write_png(&png, &img, &chunks).map_err(|source| StageError::Io { path: png.clone(), source })?;
        let nb = bubbles.as_ref().map_or(0, |b| b.x.len());
        summary.frames_written += 1;
        summary.particles += pf.len();
        summary.bubbles += nb;
        if !opts.quiet {
            progress.frame_done(f, &format!("particles {} bubbles {nb}", pf.len()));
        }
    }
    progress.finish();
    summary.frame_seconds = t0.elapsed().as_secs_f64();
    movies(scene, out, (first, last), summary.frames_written > 0, &mut summary)?;
    summary.seconds = t0.elapsed().as_secs_f64();
    Ok(summary)
}

/// The GIF and MP4 the settings ask for, when a frame was written or they
/// are missing.
fn movies(scene: &Scene, out: &Path, range: (u32, u32), wrote: bool, s: &mut PreviewSummary) -> Result<(), StageError> {
    let p = &scene.preview;
    let fps = scene.scene.fps;
    if p.gif && (wrote || !movie_path(out, "gif").exists()) {
        s.movies.push(movie::gif(out, range, (p.width, p.height), fps)?);
    }
    if p.mp4 && (wrote || !movie_path(out, "mp4").exists()) {
        match movie::mp4(out, range, fps)? {
            Some(path) => s.movies.push(path),
            None => s.notes.push("ffmpeg is not on PATH: no preview.mp4".into()),
        }
    }
    Ok(())
}
