//! What the preview writes over the picture: a colour bar with its title
//! and min and max labels, a legend of fluid colours, a caption, in the
//! first TTF font of [`FONT_CANDIDATES`] (ab_glyph). Without a font the
//! bar and swatches are drawn and the text is left out.

use ab_glyph::{point, Font as _, FontVec, PxScale, ScaleFont};
use image::RgbImage;
use std::sync::OnceLock;

/// Fonts tried, in order, for text in pictures (the preview's labels and
/// the validation plot's); `make deps` installs the first.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// A loaded font.
pub struct Font(FontVec);

/// The first font of [`FONT_CANDIDATES`] that reads and parses, loaded
/// once per process; else the paths tried.
pub fn font() -> Result<&'static Font, String> {
    static FONT: OnceLock<Result<Font, String>> = OnceLock::new();
    FONT.get_or_init(|| {
        FONT_CANDIDATES
            .iter()
            .find_map(|p| FontVec::try_from_vec(std::fs::read(p).ok()?).ok().map(Font))
            .ok_or_else(|| FONT_CANDIDATES.join(", "))
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// Text colour of every label.
const INK: [u8; 3] = [230, 230, 230];

/// Label height in pixels for a picture `height` tall.
pub fn text_size(height: u32) -> f32 {
    (height as f32 / 26.0).clamp(9.0, 28.0)
}

/// Blend `c` over the pixel `(x, y)` with opacity `a`, if it is inside.
fn blend(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3], a: f32) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 || a <= 0.0 {
        return;
    }
    super::color::over(&mut img.get_pixel_mut(x as u32, y as u32).0, c, a);
}

/// Width of `s` in pixels at size `px`.
pub fn width(font: &Font, px: f32, s: &str) -> f32 {
    let f = font.0.as_scaled(PxScale::from(px));
    let mut last = None;
    s.chars().fold(0.0, |w, ch| {
        let id = f.glyph_id(ch);
        let kern = last.map_or(0.0, |l| f.kern(l, id));
        last = Some(id);
        w + kern + f.h_advance(id)
    })
}

/// Draw `s` with its left end at `x` and its baseline at `y`.
pub fn draw_text(img: &mut RgbImage, font: &Font, px: f32, (x, y): (f32, f32), s: &str) {
    let f = font.0.as_scaled(PxScale::from(px));
    let mut caret = x;
    let mut last = None;
    for ch in s.chars() {
        let id = f.glyph_id(ch);
        caret += last.map_or(0.0, |l| f.kern(l, id));
        last = Some(id);
        let glyph = id.with_scale_and_position(px, point(caret, y));
        caret += f.h_advance(id);
        if let Some(o) = font.0.outline_glyph(glyph) {
            let b = o.px_bounds();
            o.draw(|gx, gy, c| blend(img, b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64, INK, c));
        }
    }
}

/// Fill the rectangle `x0..x1` by `y0..y1` with `c`.
fn fill(img: &mut RgbImage, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: [u8; 3]) {
    for y in y0..y1 {
        for x in x0..x1 {
            blend(img, x, y, c, 1.0);
        }
    }
}

/// A vertical colour bar at the right edge, `map(t)` from the bottom
/// (t = 0) to the top (t = 1), `title` above it and `labels` (min, max)
/// beside its ends.
pub fn color_bar(
    img: &mut RgbImage,
    font: Option<&Font>,
    map: impl Fn(f64) -> [u8; 3],
    title: &str,
    (min, max): (&str, &str),
) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let px = text_size(img.height());
    let margin = (px as i64).max(2);
    let bar_w = (w / 60).max(4);
    let (top, bottom) = (h / 5, h - h / 5);
    let x1 = w - margin;
    let x0 = x1 - bar_w;
    for y in top..bottom {
        let t = (bottom - 1 - y) as f64 / ((bottom - top - 1).max(1)) as f64;
        fill(img, (x0, y), (x1, y + 1), map(t));
    }
    let Some(font) = font else { return };
    let gap = 0.4 * px;
    draw_text(img, font, px, (x1 as f32 - width(font, px, title), top as f32 - gap), title);
    draw_text(img, font, px, (x0 as f32 - gap - width(font, px, max), top as f32 + 0.8 * px), max);
    draw_text(img, font, px, (x0 as f32 - gap - width(font, px, min), bottom as f32), min);
}

/// A legend at the top left: a swatch and a name per entry.
pub fn legend(img: &mut RgbImage, font: Option<&Font>, entries: &[(String, [u8; 3])]) {
    let px = text_size(img.height());
    let margin = px as i64;
    let step = (1.5 * px) as i64;
    let side = (0.8 * px) as i64;
    for (k, (name, c)) in entries.iter().enumerate() {
        let y = margin + k as i64 * step;
        fill(img, (margin, y), (margin + side, y + side), *c);
        if let Some(font) = font {
            draw_text(img, font, px, ((margin + side) as f32 + 0.5 * px, (y + side) as f32), name);
        }
    }
}

/// A line of text at the bottom left.
pub fn caption(img: &mut RgbImage, font: Option<&Font>, text: &str) {
    let Some(font) = font else { return };
    let px = text_size(img.height());
    let y = img.height() as f32 - 0.8 * px;
    draw_text(img, font, px, (px, y), text);
}

/// A number for a label: 3 significant digits, in exponent form below
/// 0.01 and from 10,000 up.
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_three_significant_digits() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(1.2345), "1.23");
        assert_eq!(number(998.0), "998");
        assert_eq!(number(0.05), "0.0500");
        assert_eq!(number(-12.5), "-12.5");
        assert_eq!(number(123456.0), "1.23e5");
        assert_eq!(number(0.001), "1.00e-3");
    }

    #[test]
    fn labels_draw_with_a_font() {
        let mut img = RgbImage::new(200, 100);
        let f = font().ok();
        color_bar(&mut img, f, |t| [(255.0 * t) as u8; 3], "speed (m/s)", ("0", "1.00"));
        legend(&mut img, f, &[("water".into(), [255, 0, 0])]);
        assert!(img.pixels().any(|p| p.0 == [255, 0, 0]));
        if f.is_some() {
            assert!(img.pixels().any(|p| p.0[0] > 100 && p.0[0] == p.0[1] && p.0[1] == p.0[2]));
        }
    }
}
