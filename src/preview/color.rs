//! The preview's colours: a fixed palette of 8 fluid colours, the colour
//! map of an attribute, and the dark background.
//!
//! The fluid palette is Okabe and Ito's eight colours (distinct for
//! colour-blind eyes too), in this order, fluid `k` taking entry `k mod 8`:
//! sky blue, orange, bluish green, yellow, reddish purple, vermillion,
//! blue, light grey. The attribute map is viridis (dark purple at the
//! range's minimum, through blue and green, to yellow at its maximum),
//! sampled at 9 points and interpolated linearly. The background is a
//! dark neutral grey, against which the map's dark end still shows.

/// Background of every preview picture (8-bit sRGB).
pub const BACKGROUND: [u8; 3] = [34, 36, 42];

/// The fluid colours, fluid `k` taking `PALETTE[k % 8]`.
pub const PALETTE: [[u8; 3]; 8] = [
    [86, 180, 233],
    [230, 159, 0],
    [0, 158, 115],
    [240, 228, 66],
    [204, 121, 167],
    [213, 94, 0],
    [0, 114, 178],
    [220, 220, 220],
];

/// Viridis at 0, 1/8, ..., 1.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Fluid `k`'s colour, channels in 0..1.
pub fn fluid(k: usize) -> [f32; 3] {
    PALETTE[k % PALETTE.len()].map(|c| c as f32 / 255.0)
}

/// The colour map at `t` (clamped to 0..1; NaN reads as 0), channels in 0..1.
pub fn map(t: f64) -> [f32; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let w = (s - i as f64) as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|c| ((1.0 - w) * a[c] as f32 + w * b[c] as f32) / 255.0)
}

/// A colour in 0..1 as 8-bit channels, rounded.
pub fn to_u8(c: [f32; 3]) -> [u8; 3] {
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
}

/// `c` over `p` with opacity `a` (0..1), rounded.
pub fn over(p: &mut [u8; 3], c: [u8; 3], a: f32) {
    let a = a.clamp(0.0, 1.0);
    for (q, c) in p.iter_mut().zip(c) {
        *q = (*q as f32 * (1.0 - a) + c as f32 * a + 0.5) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_runs_from_purple_to_yellow() {
        assert_eq!(to_u8(map(0.0)), VIRIDIS[0]);
        assert_eq!(to_u8(map(1.0)), VIRIDIS[8]);
        assert_eq!(to_u8(map(2.0)), VIRIDIS[8]);
        assert_eq!(to_u8(map(f64::NAN)), VIRIDIS[0]);
        assert_eq!(to_u8(map(0.5)), VIRIDIS[4]);
        assert_eq!(to_u8(fluid(9)), PALETTE[1]);
    }
}
