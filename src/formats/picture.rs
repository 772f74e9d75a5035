//! Preview pictures: 8-bit RGB PNGs carrying `tEXt` chunks (froth's
//! version, the frame, its time, the settings hash), read back for those
//! chunks; and an animated GIF of such pictures, each frame with its own
//! 256-colour palette (NeuQuant), looping. Both are written through
//! `formats::atomic`.

use super::atomic::write_atomic_with;
use image::RgbImage;
use rayon::prelude::*;
use std::io;
use std::path::Path;

/// Write `img` to `path` as an 8-bit RGB PNG with one `tEXt` chunk per
/// `(keyword, text)` (Latin-1 keywords of 1 to 79 characters).
pub fn write_png(path: &Path, img: &RgbImage, text: &[(&str, String)]) -> io::Result<()> {
    write_atomic_with(path, |w| {
        let mut enc = png::Encoder::new(w, img.width(), img.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        for (k, v) in text {
            enc.add_text_chunk(k.to_string(), v.clone()).map_err(io::Error::other)?;
        }
        let mut writer = enc.write_header().map_err(io::Error::other)?;
        writer.write_image_data(img.as_raw()).map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    })
}

/// The `tEXt` chunks of the PNG at `path` that come before its pixels (as
/// [`write_png`] writes them), without decoding the pixels.
pub fn read_png_text(path: &Path) -> io::Result<Vec<(String, String)>> {
    let file = std::io::BufReader::new(std::fs::File::open(path)?);
    let reader = png::Decoder::new(file).read_info().map_err(io::Error::other)?;
    Ok(reader.info().uncompressed_latin1_text.iter().map(|t| (t.keyword.clone(), t.text.clone())).collect())
}

/// Frames quantised at once, in parallel, before they are written in order.
const GIF_BATCH: usize = 8;
/// NeuQuant's sampling (1 best and slowest, 30 fastest).
const GIF_SPEED: i32 = 10;

/// Write `count` pictures of `width` x `height`, `frame(i)` for `i` in
/// `0..count`, as a looping GIF with `delay` hundredths of a second per
/// frame. The bytes do not depend on the thread count.
pub fn write_gif(
    path: &Path,
    (width, height): (u32, u32),
    count: usize,
    delay: u16,
    frame: impl Fn(usize) -> io::Result<RgbImage> + Sync,
) -> io::Result<()> {
    let (w, h) = (u16::try_from(width), u16::try_from(height));
    let (Ok(w), Ok(h)) = (w, h) else {
        return Err(io::Error::other(format!("{width}x{height} is larger than a GIF can be (65535 a side)")));
    };
    write_atomic_with(path, |out| {
        let mut enc = gif::Encoder::new(out, w, h, &[]).map_err(io::Error::other)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(io::Error::other)?;
        for start in (0..count).step_by(GIF_BATCH) {
            let frames: Vec<gif::Frame> = (start..(start + GIF_BATCH).min(count))
                .into_par_iter()
                .map(|i| {
                    let img = frame(i)?;
                    if img.dimensions() != (width, height) {
                        let (a, b) = img.dimensions();
                        return Err(io::Error::other(format!("frame {i} is {a}x{b}, not {width}x{height}")));
                    }
                    let mut f = gif::Frame::from_rgb_speed(w, h, img.as_raw(), GIF_SPEED);
                    f.delay = delay;
                    Ok(f)
                })
                .collect::<io::Result<_>>()?;
            for f in &frames {
                enc.write_frame(f).map_err(io::Error::other)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_text_and_gif_frames_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let img = RgbImage::from_fn(20, 10, |x, y| image::Rgb([(x * 12) as u8, (y * 25) as u8, 7]));
        let png = dir.path().join("a.png");
        write_png(&png, &img, &[("froth_frame", "3".into()), ("froth", "0.1.0".into())]).unwrap();
        assert_eq!(image::open(&png).unwrap().into_rgb8(), img);
        let text = read_png_text(&png).unwrap();
        assert_eq!(text, [("froth_frame".to_string(), "3".to_string()), ("froth".into(), "0.1.0".into())]);
        let gif = dir.path().join("a.gif");
        write_gif(&gif, (20, 10), 11, 4, |_| Ok(img.clone())).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut d = opts.read_info(std::fs::File::open(&gif).unwrap()).unwrap();
        let mut n = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert_eq!((f.width, f.height, f.delay), (20, 10, 4));
            n += 1;
        }
        assert_eq!(n, 11);
        assert!(write_gif(&gif, (20, 11), 1, 4, |_| Ok(img.clone())).is_err());
    }
}
