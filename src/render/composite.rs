//! Compositing the POV-Ray layer renders back into one frame, and the
//! pictures that let a person check it: pure image operations, no files.
//!
//! The scene renders each frame several times
//! (docs/rendering.md#compositing): the beauty pass with everything, one
//! pass per layer (liquid, bubbles, glass) in which the other layers'
//! objects are `no_image`, and an id mask in which every object
//! is a flat emissive colour, pure red for the liquid, green for the bubbles
//! and blue for the glass, without antialiasing. A `no_image` object still
//! casts shadows and is seen in reflections, but POV-Ray also hides it from
//! rays that pass through transparent or refractive objects (rendered with
//! 3.7.0.10: an opaque `no_image` wall behind a glass sphere and behind an
//! `ior 1` filter sphere leaves both see-through to alpha 0, while a mirror
//! shows it). So each layer pass holds its own objects only, with the alpha
//! of what they let through, and [`composite`] lays them over each other in
//! depth order, the id mask deciding which is in front at each pixel.
//!
//! Images are 8-bit RGBA with straight (not premultiplied) alpha, as PNG
//! stores them and as POV-Ray's `+UA` writes them: a pixel no ray hits is
//! `(0,0,0,0)`.

use image::{GrayImage, Luma, Rgba, RgbaImage};

/// The layers the id mask knows, in the order of the mask's channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LayerId {
    /// `Id = 1`, red in the id mask.
    Liquid,
    /// `Id = 2`, green in the id mask.
    Bubbles,
    /// `Id = 3`, blue in the id mask.
    Glass,
}

impl LayerId {
    /// Every layer, in channel order (which is also the contact sheet's order).
    pub const ALL: [LayerId; 3] = [LayerId::Liquid, LayerId::Bubbles, LayerId::Glass];

    /// The layer of a `[render] layers` name, the name of its render folder.
    pub fn from_name(name: &str) -> Option<LayerId> {
        match name {
            "liquid" => Some(LayerId::Liquid),
            "bubbles" => Some(LayerId::Bubbles),
            "glass" => Some(LayerId::Glass),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            LayerId::Liquid => "liquid",
            LayerId::Bubbles => "bubbles",
            LayerId::Glass => "glass",
        }
    }

    /// The channel of the id mask that marks this layer (the `Id` of the
    /// `Put` macro minus one).
    pub fn channel(self) -> usize {
        self as usize
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompositeError {
    /// Layers of one frame come from one camera; a different size means a
    /// render from another setting or a truncated run, which no resampling
    /// would make right.
    #[error("{what} is {got_w}x{got_h} pixels, but {reference} is {want_w}x{want_h}; render all layers of a frame at one size")]
    Size { what: String, got_w: u32, got_h: u32, reference: String, want_w: u32, want_h: u32 },
    #[error("nothing to put on the contact sheet")]
    NoTiles,
}

fn same_size(what: &str, img: &RgbaImage, reference: &str, r: &RgbaImage) -> Result<(), CompositeError> {
    if img.dimensions() == r.dimensions() {
        return Ok(());
    }
    Err(CompositeError::Size {
        what: what.to_string(),
        got_w: img.width(),
        got_h: img.height(),
        reference: reference.to_string(),
        want_w: r.width(),
        want_h: r.height(),
    })
}

/// The layer an id-mask pixel marks: a channel above 127 where the mask has
/// alpha; when several channels are, the strongest (the lower layer on a
/// tie, so the answer never depends on iteration order). The threshold
/// rather than an exact match keeps the mask usable after a colour-managed
/// viewer or a lossy round trip has nudged the pure colours.
pub fn id_at(px: Rgba<u8>) -> Option<LayerId> {
    let [r, g, b, a] = px.0;
    if a == 0 {
        return None;
    }
    let mut best: Option<(LayerId, u8)> = None;
    for (id, v) in LayerId::ALL.into_iter().zip([r, g, b]) {
        if v > 127 && best.is_none_or(|(_, bv)| v > bv) {
            best = Some((id, v));
        }
    }
    best.map(|(id, _)| id)
}

/// Holdout matte of one layer: 255 where the id mask says the layer is in
/// front, 0 elsewhere. Binary because the id mask has one ray per pixel.
pub fn holdout_matte(id: &RgbaImage, layer: LayerId) -> GrayImage {
    GrayImage::from_fn(id.width(), id.height(), |x, y| {
        Luma([if id_at(*id.get_pixel(x, y)) == Some(layer) { 255 } else { 0 }])
    })
}

/// Front-to-back order of the layers where the id mask does not say
/// otherwise: the glass holds the liquid, which holds the bubbles.
pub const DEPTH: [LayerId; 3] = [LayerId::Glass, LayerId::Liquid, LayerId::Bubbles];

/// The layers laid over each other per pixel ("over", in premultiplied
/// alpha), front to back: first the layer the id mask says is in front
/// (its holdout matte), then the others in [`DEPTH`] order. Each layer pass
/// shows only its own objects (POV-Ray hides `no_image` objects from rays
/// through transparent ones too), with the alpha of what its transparent
/// objects let through, so a liquid seen through a glass wall comes from
/// the liquid layer under the glass layer's partly transparent pixel, and a
/// dry bubble above the rim in front of the glass comes out on top. A pixel
/// no layer covers is transparent: the composite is made of the layers
/// only, never patched from the beauty pass it is checked against. What it
/// cannot have is refraction between layers (the liquid behind the glass
/// is not bent by it) or an opaque object of a front layer behind a back
/// one (a floor in the glass layer covers the liquid): the stage measures
/// the composite against the beauty pass for that reason.
pub fn composite(id: &RgbaImage, layers: &[(LayerId, &RgbaImage)]) -> Result<RgbaImage, CompositeError> {
    for (l, img) in layers {
        same_size(&format!("the {} layer", l.name()), img, "the id mask", id)?;
    }
    let ordered = |front: Option<LayerId>| -> Vec<&RgbaImage> {
        let mut out = Vec::new();
        if let Some(f) = front {
            out.extend(layers.iter().filter(|(l, _)| *l == f).map(|(_, i)| *i));
        }
        for d in DEPTH {
            if Some(d) != front {
                out.extend(layers.iter().filter(|(l, _)| *l == d).map(|(_, i)| *i));
            }
        }
        out
    };
    let orders: Vec<Vec<&RgbaImage>> =
        [None, Some(LayerId::Liquid), Some(LayerId::Bubbles), Some(LayerId::Glass)].into_iter().map(ordered).collect();
    Ok(RgbaImage::from_fn(id.width(), id.height(), |x, y| {
        let order = match id_at(*id.get_pixel(x, y)) {
            None => &orders[0],
            Some(LayerId::Liquid) => &orders[1],
            Some(LayerId::Bubbles) => &orders[2],
            Some(LayerId::Glass) => &orders[3],
        };
        let (mut alpha, mut premul) = (0f32, [0f32; 3]);
        for img in order {
            let p = img.get_pixel(x, y).0;
            let a = (1.0 - alpha) * p[3] as f32 / 255.0;
            alpha += a;
            for c in 0..3 {
                premul[c] += a * p[c] as f32;
            }
            if alpha >= 1.0 {
                break;
            }
        }
        if alpha <= 0.0 {
            return Rgba([0, 0, 0, 0]);
        }
        let alpha = alpha.min(1.0);
        let c = premul.map(|v| (v / alpha).round().clamp(0.0, 255.0) as u8);
        Rgba([c[0], c[1], c[2], (alpha * 255.0).round() as u8])
    }))
}

/// How far two RGBA images are apart, in 8-bit levels (0-255) over all four
/// straight channels. Straight rather than premultiplied so that a wrong
/// alpha and a wrong colour count alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    /// Mean absolute channel difference.
    pub mean: f64,
    /// Largest absolute channel difference.
    pub max: u8,
    /// Fraction of pixels with a channel differing by more than `threshold`.
    pub above: f64,
    pub threshold: u8,
}

/// Compare `a` with `b` (the reference, named in a size error).
pub fn difference(a: &RgbaImage, b: &RgbaImage, threshold: u8) -> Result<Difference, CompositeError> {
    same_size("the composite", a, "the beauty pass", b)?;
    let (mut sum, mut max, mut above) = (0u64, 0u8, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let mut worst = 0u8;
        for c in 0..4 {
            let d = p.0[c].abs_diff(q.0[c]);
            sum += d as u64;
            worst = worst.max(d);
        }
        max = max.max(worst);
        above += (worst > threshold) as u64;
    }
    let n = (a.width() as u64 * a.height() as u64).max(1);
    Ok(Difference { mean: sum as f64 / (4 * n) as f64, max, above: above as f64 / n as f64, threshold })
}

/// Gap between contact-sheet tiles, in pixels.
pub const SHEET_GAP: u32 = 3;
/// Side of the checkerboard squares behind each tile, in pixels.
pub const SHEET_CHECKER: u32 = 8;
const CHECKER: [u8; 2] = [102, 153];
const GAP_GREY: u8 = 40;

/// A contact sheet: `tiles` left to right in the order given, each laid
/// over a grey checkerboard so that transparent and half-transparent pixels
/// show as such, separated by `SHEET_GAP` pixels of dark grey. The stage
/// passes beauty, liquid, bubbles, glass (those rendered), id mask,
/// composite. Opaque, so any viewer shows it the same way.
pub fn contact_sheet(tiles: &[&RgbaImage]) -> Result<RgbaImage, CompositeError> {
    let first = tiles.first().ok_or(CompositeError::NoTiles)?;
    for (i, t) in tiles.iter().enumerate() {
        same_size(&format!("contact sheet tile {}", i + 1), t, "tile 1", first)?;
    }
    let (w, h) = first.dimensions();
    let n = tiles.len() as u32;
    let mut sheet = RgbaImage::from_pixel(
        n * w + (n + 1) * SHEET_GAP,
        h + 2 * SHEET_GAP,
        Rgba([GAP_GREY, GAP_GREY, GAP_GREY, 255]),
    );
    for (i, t) in tiles.iter().enumerate() {
        let x0 = SHEET_GAP + i as u32 * (w + SHEET_GAP);
        for (x, y, p) in t.enumerate_pixels() {
            let bg = CHECKER[((x / SHEET_CHECKER + y / SHEET_CHECKER) % 2) as usize] as u32;
            let a = p.0[3] as u32;
            let over = |c: u8| ((c as u32 * a + bg * (255 - a) + 127) / 255) as u8;
            sheet.put_pixel(x0 + x, SHEET_GAP + y, Rgba([over(p.0[0]), over(p.0[1]), over(p.0[2]), 255]));
        }
    }
    Ok(sheet)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: Rgba<u8> = Rgba([255, 0, 0, 255]);
    const GREEN: Rgba<u8> = Rgba([0, 255, 0, 255]);
    const BLUE: Rgba<u8> = Rgba([0, 0, 255, 255]);
    const NONE: Rgba<u8> = Rgba([0, 0, 0, 0]);

    fn inside(x: u32, y: u32, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> bool {
        x >= x0 && x < x1 && y >= y0 && y < y1
    }

    /// A liquid (red id) square partly in front of a glass (blue id) square,
    /// on an empty background, 32x24.
    const LIQ: (u32, u32, u32, u32) = (4, 4, 16, 16);
    const GLS: (u32, u32, u32, u32) = (10, 8, 28, 20);

    fn id_mask() -> RgbaImage {
        RgbaImage::from_fn(32, 24, |x, y| {
            if inside(x, y, LIQ) {
                RED
            } else if inside(x, y, GLS) {
                BLUE
            } else {
                NONE
            }
        })
    }

    /// Each layer's render: its own square with a colour that varies per
    /// pixel (to catch any shift), the other object's square hidden, as
    /// `no_image` does.
    fn layer(sq: (u32, u32, u32, u32), alpha: u8) -> RgbaImage {
        RgbaImage::from_fn(32, 24, |x, y| {
            if inside(x, y, sq) {
                Rgba([(x * 7) as u8, (y * 9) as u8, 100, alpha])
            } else {
                NONE
            }
        })
    }

    #[test]
    fn ids_from_the_mask() {
        assert_eq!(id_at(RED), Some(LayerId::Liquid));
        assert_eq!(id_at(GREEN), Some(LayerId::Bubbles));
        assert_eq!(id_at(BLUE), Some(LayerId::Glass));
        assert_eq!(id_at(NONE), None);
        // Colour without alpha is no hit; dim channels are no id.
        assert_eq!(id_at(Rgba([255, 0, 0, 0])), None);
        assert_eq!(id_at(Rgba([127, 100, 0, 255])), None);
        // Several: the strongest, ties to the lower layer.
        assert_eq!(id_at(Rgba([200, 0, 250, 255])), Some(LayerId::Glass));
        assert_eq!(id_at(Rgba([250, 250, 0, 255])), Some(LayerId::Liquid));
        for l in LayerId::ALL {
            assert_eq!(LayerId::from_name(l.name()), Some(l));
        }
        assert_eq!(LayerId::from_name("beauty"), None);
    }

    #[test]
    fn mattes_are_binary_and_exclusive() {
        let id = id_mask();
        let m: Vec<GrayImage> = LayerId::ALL.iter().map(|&l| holdout_matte(&id, l)).collect();
        for (x, y, p) in id.enumerate_pixels() {
            let v: Vec<u8> = m.iter().map(|m| m.get_pixel(x, y).0[0]).collect();
            assert!(v.iter().all(|&v| v == 0 || v == 255));
            assert!(v.iter().map(|&v| v as u32).sum::<u32>() <= 255);
            assert_eq!(v[0] == 255, inside(x, y, LIQ), "{x},{y}");
            assert_eq!(v[2] == 255, !inside(x, y, LIQ) && inside(x, y, GLS), "{x},{y}");
            assert_eq!(v.iter().any(|&v| v > 0), p.0[3] > 0);
        }
        assert!(m[1].pixels().all(|p| p.0[0] == 0));
    }

    #[test]
    fn front_layer_per_pixel() {
        let id = id_mask();
        // The glass is half transparent: its alpha must come through as is.
        let (liq, gls) = (layer(LIQ, 255), layer(GLS, 130));
        let c = composite(&id, &[(LayerId::Liquid, &liq), (LayerId::Glass, &gls)]).unwrap();
        for (x, y, p) in c.enumerate_pixels() {
            let want = if inside(x, y, LIQ) {
                *liq.get_pixel(x, y)
            } else if inside(x, y, GLS) {
                *gls.get_pixel(x, y)
            } else {
                NONE
            };
            assert_eq!(*p, want, "{x},{y}");
        }
        // The layers' order does not matter; a missing layer leaves a hole.
        let c2 = composite(&id, &[(LayerId::Glass, &gls), (LayerId::Liquid, &liq)]).unwrap();
        assert_eq!(c, c2);
        let only_glass = composite(&id, &[(LayerId::Glass, &gls)]).unwrap();
        assert_eq!(*only_glass.get_pixel(5, 5), NONE);
        assert_eq!(*only_glass.get_pixel(20, 10), *gls.get_pixel(20, 10));
        // Against a beauty pass equal to the expected picture: no difference.
        let d = difference(&c, &c, 32).unwrap();
        assert_eq!((d.mean, d.max, d.above), (0.0, 0, 0.0));
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let id = id_mask();
        let small = RgbaImage::new(16, 24);
        let e = composite(&id, &[(LayerId::Bubbles, &small)]).unwrap_err();
        assert!(e.to_string().contains("bubbles layer is 16x24"), "{e}");
        assert!(e.to_string().contains("32x24"), "{e}");
        assert!(difference(&id, &small, 0).is_err());
        assert!(contact_sheet(&[&id, &small]).is_err());
        assert_eq!(contact_sheet(&[]), Err(CompositeError::NoTiles));
    }

    #[test]
    fn difference_counts() {
        let a = RgbaImage::from_pixel(10, 10, Rgba([10, 20, 30, 255]));
        let mut b = a.clone();
        b.put_pixel(0, 0, Rgba([110, 20, 30, 255]));
        b.put_pixel(1, 0, Rgba([10, 20, 30, 235]));
        let d = difference(&a, &b, 32).unwrap();
        assert_eq!(d.max, 100);
        assert!((d.mean - 120.0 / 400.0).abs() < 1e-12);
        assert!((d.above - 0.01).abs() < 1e-12);
    }

    #[test]
    fn sheet_layout() {
        let id = id_mask();
        let opaque = RgbaImage::from_pixel(32, 24, Rgba([200, 10, 10, 255]));
        let s = contact_sheet(&[&opaque, &id]).unwrap();
        assert_eq!(s.dimensions(), (2 * 32 + 3 * SHEET_GAP, 24 + 2 * SHEET_GAP));
        assert!(s.pixels().all(|p| p.0[3] == 255));
        let gap = Rgba([GAP_GREY, GAP_GREY, GAP_GREY, 255]);
        assert_eq!(*s.get_pixel(0, 0), gap);
        assert_eq!(*s.get_pixel(SHEET_GAP + 32, 10), gap);
        assert_eq!(*s.get_pixel(SHEET_GAP, SHEET_GAP), Rgba([200, 10, 10, 255]));
        // The id tile: its empty corner shows the checkerboard, both shades.
        let x0 = 2 * SHEET_GAP + 32;
        let c0 = *s.get_pixel(x0, SHEET_GAP);
        let c1 = *s.get_pixel(x0 + SHEET_CHECKER, SHEET_GAP);
        assert_eq!(c0.0[0], CHECKER[0]);
        assert_eq!(c1.0[0], CHECKER[1]);
        assert_eq!(*s.get_pixel(x0 + 5, SHEET_GAP + 5), RED);
    }
}
