//! The run's pictures as animations: `preview/preview.gif` (every frame of
//! the run, looping, each shown for 1/fps rounded to hundredths of a
//! second) and, where ffmpeg is on `PATH`, `preview/preview.mp4` (H.264 in
//! yuv420p at the scene's frame rate, an odd width or height padded by a
//! pixel). Both are written under a temporary name and renamed into place.

use super::super::StageError;
use crate::formats::picture::write_gif;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `<out>/preview/preview.<ext>`
pub fn movie_path(out: &Path, ext: &str) -> PathBuf {
    out.join("preview").join(format!("preview.{ext}"))
}

/// The GIF of frames `first..=last`, read back from their pictures.
pub fn gif(
    out: &Path,
    (first, last): (u32, u32),
    (width, height): (u32, u32),
    fps: f64,
) -> Result<PathBuf, StageError> {
    let path = movie_path(out, "gif");
    let delay = (100.0 / fps).round().clamp(1.0, u16::MAX as f64) as u16;
    let count = (last - first + 1) as usize;
    let frame = |i: usize| {
        let png = super::png_path(out, first + i as u32);
        image::open(&png)
            .map(|img| img.into_rgb8())
            .map_err(|e| std::io::Error::other(format!("{}: {e}", png.display())))
    };
    write_gif(&path, (width, height), count, delay, frame)
        .map_err(|source| StageError::Io { path: path.clone(), source })?;
    Ok(path)
}

/// The MP4 of frames `first..=last` by ffmpeg; `None` if ffmpeg is not on
/// `PATH`.
pub fn mp4(out: &Path, (first, last): (u32, u32), fps: f64) -> Result<Option<PathBuf>, StageError> {
    let path = movie_path(out, "mp4");
    let dir = out.join("preview");
    let tmp = format!(".preview.mp4.tmp-{}", std::process::id());
    let run = Command::new("ffmpeg")
        .current_dir(&dir)
        .args(["-y", "-loglevel", "error", "-framerate", &format!("{fps}")])
        .args(["-start_number", &first.to_string(), "-i", "preview.%04d.png"])
        .args(["-frames:v", &(last - first + 1).to_string(), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .args(["-pix_fmt", "yuv420p", "-f", "mp4", &tmp])
        .output();
    let fail = |source: std::io::Error| {
        let _ = std::fs::remove_file(dir.join(&tmp));
        StageError::Io { path: path.clone(), source }
    };
    match run {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(fail(e)),
        Ok(o) if !o.status.success() => {
            let msg = format!("ffmpeg failed: {}", String::from_utf8_lossy(&o.stderr).trim());
            Err(fail(std::io::Error::other(msg)))
        }
        Ok(_) => {
            std::fs::rename(dir.join(&tmp), &path).map_err(fail)?;
            Ok(Some(path))
        }
    }
}
