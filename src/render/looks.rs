//! The fluids' looks (`[fluid.look]`) as POV-Ray: a texture and an interior
//! per fluid, and the palette of a mixture mesh, whose every vertex takes
//! the texture its mass fractions blend (docs/rendering.md#looks).
//!
//! One texture per triangle, not one per vertex: POV-Ray interpolates a
//! mesh's vertex textures by tracing each of the three, so a transparent,
//! refracting liquid spawns three transmitted rays at every such face, and
//! the cost grows as `3^n` with the faces a ray crosses (measured: a
//! 120x68 frame of the ink pour took over 100 s with vertex textures, 1 s
//! with one texture a face). On a surface of a few spacings' triangles the
//! colour is as smooth.
//!
//! A mixture's surface blends the looks of the fluids that are not media
//! (a dye is seen inside the liquid, not on its surface), weighted by the
//! vertex's fractions of them renormalised; a vertex of dye alone takes the
//! dye's own look. The weights are rounded to steps of `1 / q` (largest
//! remainders first, so they still sum to 1) with `q` the finest step whose
//! palette of every blend stays within [`MAX_PALETTE`] entries, and only the
//! blends a frame uses are written: a few hundred textures at most, however
//! many vertices.

use super::mesh2::{pov_identifier, Palette};
use crate::scene::ResolvedLook;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The most textures a mixture's palette may hold.
pub const MAX_PALETTE: usize = 300;

/// A number as POV-Ray text: 4 decimals, trailing zeros trimmed.
fn num(v: f64) -> String {
    let s = format!("{:.4}", if v.is_finite() { v } else { 0.0 });
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

fn rgb(c: [f64; 3]) -> String {
    format!("<{}, {}, {}>", num(c[0]), num(c[1]), num(c[2]))
}

/// A surface texture of colour `color` and filter `filter` with the
/// liquids' finish (`F_Liquid`, templates/materials.inc).
pub fn texture(color: [f64; 3], filter: f64) -> String {
    let c = rgb(color);
    format!("texture {{ pigment {{ rgbf <{}, {}> }} finish {{ F_Liquid }} }}", &c[1..c.len() - 1], num(filter))
}

/// A look's interior: its index of refraction and its absorption, the
/// colour white light has after `distance` (POV-Ray's `fade_color`, with
/// `fade_power 1001`, the exponential of Beer-Lambert).
pub fn interior(l: &ResolvedLook) -> String {
    format!(
        "interior {{ ior {} fade_distance {} fade_power 1001 fade_color {} }}",
        num(l.ior),
        num(l.distance),
        rgb(l.absorption)
    )
}

/// `T_Fluid_<name>`, `I_Fluid_<name>` and `M_Fluid_<name>` for every
/// fluid, the include `froth scene` writes as `looks.inc`.
pub fn declarations(fluids: &[(String, ResolvedLook)]) -> String {
    let mut s = String::from("// froth: the fluids' looks ([fluid.look]), from the scene file.\n");
    for (name, l) in fluids {
        let id = pov_identifier(name);
        let _ = writeln!(s, "#declare T_Fluid_{id} = {}", texture(l.color, l.filter));
        let _ = writeln!(s, "#declare I_Fluid_{id} = {}", interior(l));
        let _ = writeln!(
            s,
            "#declare M_Fluid_{id} = material {{ texture {{ T_Fluid_{id} }} interior {{ I_Fluid_{id} }} }}"
        );
    }
    s
}

/// The finest weight step `q` for `n` fluids whose palette of every blend,
/// `C(q + n - 1, n - 1)` entries, stays within [`MAX_PALETTE`].
pub fn step_count(n: usize) -> u32 {
    let blends = |q: u64| -> u64 {
        let k = (n.max(1) - 1) as u64;
        (1..=k).fold(1u64, |acc, i| acc.saturating_mul(q + i) / i)
    };
    (1..=64u64).rev().find(|&q| blends(q) <= MAX_PALETTE as u64).unwrap_or(1) as u32
}

/// Weights `w` (non-negative) rounded to multiples of `1 / q` summing to 1:
/// the floors, then the largest remainders (ties to the lower index).
pub fn quantise(w: &[f64], q: u32) -> Vec<u32> {
    let total: f64 = w.iter().sum();
    if total.is_nan() || total <= 0.0 {
        let mut v = vec![0; w.len()];
        if let Some(first) = v.first_mut() {
            *first = q;
        }
        return v;
    }
    let scaled: Vec<f64> = w.iter().map(|x| x / total * q as f64).collect();
    let mut out: Vec<u32> = scaled.iter().map(|x| x.floor() as u32).collect();
    let mut left = q.saturating_sub(out.iter().sum());
    let mut order: Vec<usize> = (0..w.len()).collect();
    order.sort_by(|&a, &b| (scaled[b] - scaled[b].floor()).total_cmp(&(scaled[a] - scaled[a].floor())).then(a.cmp(&b)));
    for &k in order.iter().cycle().take(w.len() * 2) {
        if left == 0 {
            break;
        }
        out[k] += 1;
        left -= 1;
    }
    out
}

/// The palette of a mesh whose vertices carry `fractions[k][v]` of the
/// fluids of `looks` (the same order): a texture per triangle of `tris`,
/// blending the mean of its three vertices' fractions.
pub fn palette(fractions: &[&[f32]], looks: &[ResolvedLook], tris: &[[u32; 3]]) -> Palette {
    let n = tris.len();
    let nv = fractions.first().map_or(0, |f| f.len());
    let at = |k: usize, t: &[u32; 3]| -> f32 {
        t.iter().map(|&v| fractions[k].get(v as usize).copied().unwrap_or(0.0)).sum::<f32>() / 3.0
    };
    let q = step_count(looks.len());
    let surface: Vec<bool> = looks.iter().map(|l| !l.media).collect();
    let mut keys: BTreeMap<Vec<u32>, u32> = BTreeMap::new();
    let mut per_face = Vec::with_capacity(n);
    for t in tris.iter().filter(|t| t.iter().all(|&v| (v as usize) < nv)) {
        let raw: Vec<f64> = (0..fractions.len()).map(|k| at(k, t).max(0.0) as f64).collect();
        let seen: f64 = raw.iter().zip(&surface).filter(|(_, s)| **s).map(|(w, _)| w).sum();
        let w: Vec<f64> =
            if seen > 0.0 { raw.iter().zip(&surface).map(|(w, s)| if *s { *w } else { 0.0 }).collect() } else { raw };
        let key = quantise(&w, q);
        keys.entry(key.clone()).or_insert(0);
        per_face.push(key);
    }
    for (i, v) in keys.values_mut().enumerate() {
        *v = i as u32;
    }
    let textures = keys
        .keys()
        .map(|key| {
            let (mut c, mut f) = ([0.0; 3], 0.0);
            for (k, &u) in key.iter().enumerate() {
                let w = u as f64 / q as f64;
                for (ca, la) in c.iter_mut().zip(looks[k].color) {
                    *ca += w * la;
                }
                f += w * looks[k].filter;
            }
            texture(c, f)
        })
        .collect();
    let index = per_face.iter().map(|k| keys[k]).collect();
    Palette { textures, index }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::look_preset;

    #[test]
    fn weights_round_to_the_step_and_sum_to_it() {
        assert_eq!(quantise(&[0.5, 0.5], 4), vec![2, 2]);
        assert_eq!(quantise(&[0.34, 0.33, 0.33], 10), vec![4, 3, 3]);
        assert_eq!(quantise(&[0.0, 0.0], 8), vec![8, 0]);
        for w in [[0.1, 0.2, 0.7], [0.999, 0.001, 0.0], [1.0 / 3.0; 3]] {
            assert_eq!(quantise(&w, 17).iter().sum::<u32>(), 17);
        }
        // Palettes stay within the bound: 2 fluids 64 steps (65 blends),
        // 3 fluids 23 (300), 4 fluids 10 (286).
        assert_eq!((step_count(1), step_count(2), step_count(3), step_count(4)), (64, 64, 23, 10));
    }

    #[test]
    fn a_mixture_blends_the_surface_looks_and_leaves_the_dye_inside() {
        let (water, ink, oil) =
            (look_preset("water").unwrap(), look_preset("ink").unwrap(), look_preset("oil").unwrap());
        // Faces of water and oil half and half, then all oil: two textures.
        let (a, b) = ([0.5f32, 0.5, 0.5, 0.0], [0.5f32, 0.5, 0.5, 1.0]);
        let tris = [[0, 1, 2], [3, 3, 3], [0, 1, 2]];
        let p = palette(&[&a, &b], &[water, oil], &tris);
        assert_eq!(p.index, vec![1, 0, 1]);
        assert_eq!(p.textures.len(), 2);
        assert!(p.textures[0].contains("rgbf <1, 0.95, 0.7, 0.92>"), "{}", p.textures[0]);
        // Ink is media: a vertex of water and ink looks like water; one of
        // ink alone takes ink's own look.
        let (w, i) = ([1.0f32, 0.4, 0.0], [0.0f32, 0.6, 1.0]);
        let p = palette(&[&w, &i], &[water, ink], &[[0, 0, 0], [1, 1, 1], [2, 2, 2]]);
        assert_eq!(p.index[0], p.index[1]);
        assert_ne!(p.index[0], p.index[2]);
        assert!(p.textures[p.index[2] as usize].contains("rgbf <0.55, 0.65, 1, 0.9>"));
        let d = declarations(&[("red ink".into(), ink)]);
        assert!(d.contains(
            "#declare M_Fluid_red_ink = material { texture { T_Fluid_red_ink } interior { I_Fluid_red_ink } }"
        ));
        assert!(interior(&water).contains("fade_color <0.8, 0.92, 1>"));
    }
}
