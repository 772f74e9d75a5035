//! Drawing splats and rings into a picture through a z-buffer.
//!
//! A splat is a sphere seen as a filled disc of its projected radius (at
//! least 1 px), shaded as a sphere lit from the upper left (darker at the
//! rim and on the far side) and fogged with depth, so overlapping
//! particles read in depth; its per-pixel depth is the sphere's front, so
//! neighbouring splats meet along their intersection. A ring is a bubble:
//! a 1 px anti-aliased outline of its radius (a dot when smaller than
//! 1.5 px), drawn over the splats far ones first, fainter where liquid is
//! in front of it. The solids' lines (`outline`) go between the two.
//!
//! The rows are drawn in bands of [`BAND`] rows in parallel, each band
//! taking every splat that reaches it in input order and keeping the
//! nearest (the first of equal depths), so the picture is the same at any
//! thread count. Rings are drawn in one pass.

use super::camera::{Camera, Projected};
use super::color::{over, to_u8, BACKGROUND};
use super::outline::{draw_segments, Segment};
use image::RgbImage;
use rayon::prelude::*;

/// Rows per band drawn as one task.
pub const BAND: usize = 8;

/// A particle: centre (m), radius (m), colour (0..1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Splat {
    pub pos: [f64; 3],
    pub radius: f64,
    pub color: [f32; 3],
}

/// A bubble: centre (m), radius (m), colour (0..1).
pub type Ring = Splat;

/// Direction of the light in view space (x right, y up, z to the viewer).
const LIGHT: [f64; 3] = [-0.45, 0.6, 0.66];
/// Brightness of a splat's unlit side.
const AMBIENT: f64 = 0.25;
/// How much the farthest splats are darkened against the nearest.
const FOG: f64 = 0.45;
/// Opacity of a ring in front of the liquid, and behind it.
const RING_ALPHA: (f32, f32) = (0.85, 0.35);

/// A splat on the picture.
#[derive(Debug, Clone, Copy)]
struct Disc {
    at: Projected,
    /// Radius in pixels (at least 1) and in metres.
    px: f64,
    radius: f64,
    color: [f32; 3],
}

/// Project every splat; those behind the camera or off the picture go.
fn discs(camera: &Camera, splats: &[Splat]) -> Vec<Disc> {
    let (w, h) = (camera.width as f64, camera.height as f64);
    splats
        .iter()
        .filter_map(|s| {
            let at = camera.project(s.pos)?;
            let px = (s.radius * at.scale).max(1.0);
            let inside = at.x + px >= 0.0 && at.x - px <= w && at.y + px >= 0.0 && at.y - px <= h;
            (inside && at.depth.is_finite()).then_some(Disc { at, px, radius: s.radius, color: s.color })
        })
        .collect()
}

/// The pixel rows `y0..y1` and columns `x0..x1` a disc of radius `px` at
/// `(x, y)` may cover, within `width` x `height`.
fn footprint(x: f64, y: f64, px: f64, width: usize, height: usize) -> (usize, usize, usize, usize) {
    let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n);
    let (x0, x1) = (clamp((x - px).floor(), width), clamp((x + px).ceil() + 1.0, width));
    let (y0, y1) = (clamp((y - px).floor(), height), clamp((y + px).ceil() + 1.0, height));
    (x0, x1, y0, y1)
}

/// Colour of the solids' lines, and their opacity in front of the splats
/// and behind them.
const LINES: ([u8; 3], (f32, f32)) = ([200, 205, 215], (0.55, 0.2));

/// Draw the splats through a z-buffer over the background, then the
/// solids' `lines`, then the rings.
pub fn draw(camera: &Camera, splats: &[Splat], rings: &[Ring], lines: &[Segment]) -> RgbImage {
    let (width, height) = (camera.width as usize, camera.height as usize);
    let discs = discs(camera, splats);
    let bands = height.div_ceil(BAND);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (i, d) in discs.iter().enumerate() {
        let (_, _, y0, y1) = footprint(d.at.x, d.at.y, d.px, width, height);
        if y1 > y0 {
            for list in &mut lists[y0 / BAND..=(y1 - 1) / BAND] {
                list.push(i as u32);
            }
        }
    }
    let (near, far) = discs.iter().fold((f64::MAX, f64::MIN), |(a, b), d| (a.min(d.at.depth), b.max(d.at.depth)));
    let fog = |depth: f64| 1.0 - FOG * ((depth - near) / (far - near).max(1e-9)).clamp(0.0, 1.0);
    let mut img = RgbImage::from_pixel(camera.width, camera.height, image::Rgb(BACKGROUND));
    let mut depth = vec![f64::INFINITY; width * height];
    let l = {
        let n = (LIGHT[0] * LIGHT[0] + LIGHT[1] * LIGHT[1] + LIGHT[2] * LIGHT[2]).sqrt();
        LIGHT.map(|c| c / n)
    };
    img.par_chunks_mut(3 * width * BAND).zip(depth.par_chunks_mut(width * BAND)).zip(&lists).enumerate().for_each(
        |(band, ((rgb, zb), list))| {
            let top = band * BAND;
            let rows = zb.len() / width;
            for &i in list {
                let d = &discs[i as usize];
                let (x0, x1, y0, y1) = footprint(d.at.x, d.at.y, d.px, width, height);
                for y in y0.max(top)..y1.min(top + rows) {
                    let dy = (y as f64 + 0.5 - d.at.y) / d.px;
                    for x in x0..x1 {
                        let dx = (x as f64 + 0.5 - d.at.x) / d.px;
                        let q = dx * dx + dy * dy;
                        if q > 1.0 {
                            continue;
                        }
                        let nz = (1.0 - q).sqrt();
                        let z = d.at.depth - d.radius * nz;
                        let k = (y - top) * width + x;
                        if z >= zb[k] {
                            continue;
                        }
                        zb[k] = z;
                        let lit = (dx * l[0] - dy * l[1] + nz * l[2]).max(0.0);
                        let shade = ((AMBIENT + (1.0 - AMBIENT) * lit) * (0.7 + 0.3 * nz) * fog(d.at.depth)) as f32;
                        rgb[3 * k..3 * k + 3].copy_from_slice(&to_u8(d.color.map(|c| c * shade)));
                    }
                }
            }
        },
    );
    draw_segments(camera, &mut img, &depth, lines, LINES);
    draw_rings(camera, &mut img, &depth, rings);
    img
}

/// The rings over the picture, far ones first (ties in input order).
fn draw_rings(camera: &Camera, img: &mut RgbImage, depth: &[f64], rings: &[Ring]) {
    let (width, height) = (camera.width as usize, camera.height as usize);
    let mut on: Vec<(Projected, &Ring)> = rings.iter().filter_map(|r| Some((camera.project(r.pos)?, r))).collect();
    on.sort_by(|a, b| b.0.depth.total_cmp(&a.0.depth));
    for (at, r) in on {
        let px = (r.radius * at.scale).max(1.0);
        let (x0, x1, y0, y1) = footprint(at.x, at.y, px, width, height);
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f64 + 0.5 - at.x, y as f64 + 0.5 - at.y);
                let dist = (dx * dx + dy * dy).sqrt();
                let cover =
                    if px < 1.5 { (px + 0.5 - dist).clamp(0.0, 1.0) } else { (1.0 - (dist - px).abs()).max(0.0) };
                if cover <= 0.0 {
                    continue;
                }
                let front = at.depth - r.radius <= depth[y * width + x];
                let alpha = cover as f32 * if front { RING_ALPHA.0 } else { RING_ALPHA.1 };
                over(&mut img.get_pixel_mut(x as u32, y as u32).0, to_u8(r.color), alpha);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera::look([0.0, 0.0, 1.0], [0.0; 3], 60.0, 64, 40)
    }

    #[test]
    fn a_nearer_splat_hides_a_farther_one_in_any_order() {
        let red = Splat { pos: [0.0, 0.0, 0.0], radius: 0.1, color: [1.0, 0.0, 0.0] };
        let blue = Splat { pos: [0.0, 0.0, -0.5], radius: 0.1, color: [0.0, 0.0, 1.0] };
        let a = draw(&camera(), &[red, blue], &[], &[]);
        let b = draw(&camera(), &[blue, red], &[], &[]);
        assert_eq!(a, b);
        let centre = a.get_pixel(32, 20).0;
        assert!(centre[0] > 100 && centre[2] == 0, "{centre:?}");
        assert_eq!(a.get_pixel(0, 0).0, BACKGROUND);
    }

    #[test]
    fn tiny_splats_cover_a_pixel_and_rings_show() {
        let dot = Splat { pos: [0.0, 0.0, 0.0], radius: 1e-6, color: [1.0, 1.0, 1.0] };
        let img = draw(&camera(), &[dot], &[], &[]);
        assert!(img.pixels().filter(|p| p.0 != BACKGROUND).count() >= 1);
        let ring = Ring { pos: [0.0, 0.0, 0.0], radius: 0.2, color: [1.0, 1.0, 1.0] };
        let img = draw(&camera(), &[], &[ring], &[]);
        assert_eq!(img.get_pixel(32, 20).0, BACKGROUND, "a ring is hollow");
        assert!(img.pixels().filter(|p| p.0 != BACKGROUND).count() > 20);
    }

    #[test]
    fn the_same_picture_at_any_thread_count() {
        let splats: Vec<Splat> = (0..500)
            .map(|i| {
                let t = i as f64 * 0.37;
                Splat {
                    pos: [t.sin() * 0.3, (t * 1.3).cos() * 0.2, (t * 0.7).sin() * 0.2],
                    radius: 0.02,
                    color: [0.5, 0.7, 0.9],
                }
            })
            .collect();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| draw(&camera(), &splats, &splats, &[]));
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap()
            .install(|| draw(&camera(), &splats, &splats, &[]));
        assert_eq!(one, four);
    }
}
