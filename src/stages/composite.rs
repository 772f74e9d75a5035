//! `froth composite`: the POV-Ray renders of a frame's layers
//! (`<out>/render/<layer>/<scene>.<f>.png` for `beauty`, the scene's layers
//! and `id`) -> `<out>/composite/<scene>.<f>.png`, the layers put back
//! together through holdout mattes from the id mask
//! (`render::composite`), and `<scene>.<f>.sheet.png`, a contact sheet of
//! beauty, liquid, bubbles, glass (those rendered), id mask and composite,
//! left to right, on a checkerboard.
//!
//! The composite is compared with the beauty pass as it is made: the two
//! agree up to antialiased edges and wherever a transparent object of one
//! layer is in front of another layer's objects (POV-Ray hides `no_image`
//! objects from transmitted rays too, see `render::composite`), so the
//! numbers tell how far the layers can be trusted for a shot, and a large
//! jump points at a layer rendered from another scene state or with other
//! settings. The summary reports the worst frame.
//!
//! A frame whose two outputs are newer than all its inputs is up to date.

use super::frames::{frame_path, Progress};
use super::StageError;
use crate::render::composite::{composite as put_together, contact_sheet, difference, Difference, LayerId};
use crate::scene::{Loaded, SceneError};
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Channel difference (8-bit levels) above which a composite pixel counts
/// as differing from the beauty pass in `Difference::above`.
pub const DIFFERENCE_THRESHOLD: u8 = 32;

#[derive(Debug, Clone)]
pub struct CompositeOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    pub quiet: bool,
}

/// The composite of one frame against its beauty pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameDifference {
    pub frame: u32,
    pub difference: Difference,
}

#[derive(Debug, Clone, Default)]
pub struct CompositeSummary {
    pub frames_written: u32,
    pub frames_skipped: u32,
    pub seconds: f64,
    /// The written frame whose composite is furthest from its beauty pass
    /// (largest mean absolute difference); `None` when every frame was up
    /// to date, as skipped frames are not read.
    pub worst: Option<FrameDifference>,
}

/// `<out>/composite/<scene>.<f:04>.png`
pub fn composite_path(out: &Path, scene: &str, frame: u32) -> PathBuf {
    frame_path(out, "composite", scene, frame, "png")
}

/// `<out>/composite/<scene>.<f:04>.sheet.png`
pub fn sheet_path(out: &Path, scene: &str, frame: u32) -> PathBuf {
    frame_path(out, "composite", scene, frame, "sheet.png")
}

/// `<out>/render/<layer>/<scene>.<f:04>.png`, as the scene stage's renders
/// are named.
pub fn render_path(out: &Path, layer: &str, scene: &str, frame: u32) -> PathBuf {
    frame_path(out, &format!("render/{layer}"), scene, frame, "png")
}

fn invalid(path: &Path, message: String) -> StageError {
    StageError::Io { path: path.to_path_buf(), source: std::io::Error::new(std::io::ErrorKind::InvalidData, message) }
}

fn read_png(path: &Path) -> Result<RgbaImage, StageError> {
    let bytes = std::fs::read(path).map_err(|source| StageError::Io { path: path.to_path_buf(), source })?;
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| invalid(path, format!("cannot decode the PNG ({e}); render the frame again")))?;
    // 16-bit renders (`+FN16`) are composited at 8 bits, as written.
    Ok(img.into_rgba8())
}

fn write_png(path: &Path, img: &RgbaImage) -> Result<(), StageError> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| invalid(path, format!("cannot encode the PNG: {e}")))?;
    crate::formats::atomic::write_atomic(path, &bytes)
        .map_err(|source| StageError::Io { path: path.to_path_buf(), source })
}

fn modified(p: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The layers to composite, from `[render] layers` names: `beauty` and `id`
/// are always read and so dropped here, duplicates once, in channel order
/// so the contact sheet's order does not depend on how the scene lists them.
fn layer_ids(loaded: &Loaded, layers: &[&str]) -> Result<Vec<LayerId>, StageError> {
    let mut ids = Vec::new();
    for &name in layers {
        if name == "beauty" || name == "id" {
            continue;
        }
        let id = LayerId::from_name(name).ok_or_else(|| {
            StageError::Scene(SceneError::Invalid {
                at: format!("{}: render.layers", loaded.file),
                message: format!("`{name}` is not a layer; the layers are `liquid`, `bubbles` and `glass`"),
            })
        })?;
        if !ids.contains(&id) {
            ids.push(id);
        }
    }
    ids.sort();
    Ok(ids)
}

/// Composite frames of `loaded`'s scene from the renders of `beauty`, `id`
/// and `layers` (the layer names besides those two, e.g. `["liquid",
/// "bubbles", "glass"]`; a scene without bubbles has no `bubbles` renders).
pub fn composite(loaded: &Loaded, layers: &[&str], opts: &CompositeOptions) -> Result<CompositeSummary, StageError> {
    let start = Instant::now();
    let scene = &loaded.scene;
    let name = scene.scene.name.as_str();
    let ids = layer_ids(loaded, layers)?;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    if first < 1 || last < first {
        // `parse_range` rules this out for --frames; a library caller may not.
        return Err(StageError::Scene(SceneError::Invalid {
            at: loaded.file.clone(),
            message: format!("frames {first}-{last}: expected A-B with 1 <= A <= B"),
        }));
    }
    let dir = opts.out.join("composite");
    std::fs::create_dir_all(&dir).map_err(|source| StageError::Io { path: dir.clone(), source })?;
    let mut summary = CompositeSummary::default();
    let mut progress = Progress::new("composite", first, last);
    for f in first..=last {
        let files = FrameFiles::new(&opts.out, name, &ids, f)?;
        if files.up_to_date() && !opts.force {
            summary.frames_skipped += 1;
            continue;
        }
        let diff = composite_frame(&files, &ids)?;
        summary.frames_written += 1;
        if summary.worst.is_none_or(|w| diff.mean > w.difference.mean) {
            summary.worst = Some(FrameDifference { frame: f, difference: diff });
        }
        if !opts.quiet {
            progress.frame_done(
                f,
                &format!(
                    "vs beauty: mean {:.2} max {} levels, {:.2}% px > {}",
                    diff.mean,
                    diff.max,
                    100.0 * diff.above,
                    diff.threshold
                ),
            );
        }
    }
    progress.finish();
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// One frame's renders (beauty, the layers in `ids` order, id mask) and
/// its two outputs.
struct FrameFiles {
    beauty: PathBuf,
    id: PathBuf,
    layers: Vec<PathBuf>,
    out: PathBuf,
    sheet: PathBuf,
}

impl FrameFiles {
    /// Frame `f`'s files; a missing render is an error naming it.
    fn new(out: &Path, name: &str, ids: &[LayerId], f: u32) -> Result<FrameFiles, StageError> {
        let files = FrameFiles {
            beauty: render_path(out, "beauty", name, f),
            id: render_path(out, "id", name, f),
            layers: ids.iter().map(|l| render_path(out, l.name(), name, f)).collect(),
            out: composite_path(out, name, f),
            sheet: sheet_path(out, name, f),
        };
        if let Some(missing) = files.inputs().find(|p| !p.exists()) {
            return Err(StageError::Missing {
                file: missing.to_path_buf(),
                what: "render it with povray first (see pipeline/Makefile)".into(),
            });
        }
        Ok(files)
    }

    /// The renders, beauty first and the id mask last.
    fn inputs(&self) -> impl Iterator<Item = &PathBuf> {
        [&self.beauty].into_iter().chain(&self.layers).chain([&self.id])
    }

    /// Whether both outputs are newer than every render.
    fn up_to_date(&self) -> bool {
        let newest_input = self.inputs().filter_map(|p| modified(p)).max();
        [&self.out, &self.sheet].iter().all(|o| match (modified(o), newest_input) {
            (Some(o), Some(i)) => o >= i,
            _ => false,
        })
    }
}

/// Read a frame's renders, check their sizes against the beauty pass, and
/// write its composite and contact sheet; returns the composite's
/// difference from the beauty pass.
fn composite_frame(files: &FrameFiles, ids: &[LayerId]) -> Result<Difference, StageError> {
    let FrameFiles { beauty, id, layers: layer_files, out, sheet } = files;
    let beauty_img = read_png(beauty)?;
    let id_img = read_png(id)?;
    let mut layer_imgs = Vec::with_capacity(ids.len());
    for p in layer_files {
        layer_imgs.push(read_png(p)?);
    }
    // Name the file whose size is off, against the beauty pass.
    for (p, img) in layer_files.iter().chain([id]).zip(layer_imgs.iter().chain([&id_img])) {
        if img.dimensions() != beauty_img.dimensions() {
            let (w, h) = img.dimensions();
            let (bw, bh) = beauty_img.dimensions();
            return Err(invalid(
                p,
                format!("{w}x{h} pixels, but {} is {bw}x{bh}; render all layers at one size", beauty.display()),
            ));
        }
    }
    let pairs: Vec<(LayerId, &RgbaImage)> = ids.iter().copied().zip(layer_imgs.iter()).collect();
    // Sizes were checked above, so these cannot fail; map anyway rather
    // than unwrap, naming the frame's id mask.
    let comp = put_together(&id_img, &pairs).map_err(|e| invalid(id, e.to_string()))?;
    let diff = difference(&comp, &beauty_img, DIFFERENCE_THRESHOLD).map_err(|e| invalid(beauty, e.to_string()))?;
    let mut tiles: Vec<&RgbaImage> = vec![&beauty_img];
    tiles.extend(layer_imgs.iter());
    tiles.extend([&id_img, &comp]);
    let sheet_img = contact_sheet(&tiles).map_err(|e| invalid(sheet, e.to_string()))?;
    write_png(out, &comp)?;
    write_png(sheet, &sheet_img)?;
    Ok(diff)
}
