//! The checks of the output stages' tables: `[surface]`, `[volume]`,
//! `[render]` and its materials.

use super::{err, positive, Checked};
use crate::scene::origin::Loaded;
use crate::scene::schema::*;
use crate::scene::shared::{LAYERS, MATERIALS, MIXTURE};
use crate::scene::suggest::nearest;

/// The names `[render.materials]` may set: the liquid meshes of either
/// grouping (`polar` and `nonpolar` for the polarity groups the fluids
/// have, and each fluid's name, as with `surface.groups = "fluid"`, so a
/// `--set` of the grouping keeps the file's materials valid), the solids,
/// and the two bubble kinds. Any other key would be silently unused.
fn material_keys(scene: &Scene) -> Vec<String> {
    let groups = [(1i8, "polar"), (-1, "nonpolar")]
        .into_iter()
        .filter(|(p, _)| scene.fluids.iter().any(|f| f.polarity == *p))
        .map(|(_, n)| n.to_string());
    let fluids = scene.fluids.iter().map(|f| f.name.clone());
    let solids = scene.solids.iter().map(|s| s.name.clone());
    groups.chain(fluids).chain(solids).chain(["bubbles_wet".into(), "bubbles_dry".into()]).collect()
}

/// `[surface]`: cube, kernel radius and smoothing against the spacing, the
/// threshold, and no fluid named like the interface mesh.
pub(super) fn surface(l: &Loaded) -> Checked {
    let (s, su) = (&l.scene, &l.scene.surface);
    if let Some(c) = su.cube {
        positive(l, "surface.cube", c)?;
    }
    if let Some(r) = su.radius {
        positive(l, "surface.radius", r)?;
    }
    if let Some(r) = su.smoothing_radius {
        positive(l, "surface.smoothing_radius", r)?;
    }
    let (cube, radius, _) = su.lengths(s.solver.spacing);
    if radius < 2.0 * cube {
        return Err(err(
            l,
            if su.radius.is_some() { "surface.radius" } else { "surface.cube" },
            format!("the kernel radius {radius} m must be at least two cubes ({cube} m each)"),
        ));
    }
    if radius > 10.0 * s.solver.spacing {
        return Err(err(
            l,
            "surface.radius",
            format!("{radius} m is more than 10 particle spacings: every surface detail would be lost"),
        ));
    }
    if !(su.threshold > 0.0 && su.threshold < 1.0) {
        return Err(err(l, "surface.threshold", format!("must be in (0, 1), got {}", su.threshold)));
    }
    if su.smoothing > 20 {
        return Err(err(l, "surface.smoothing", format!("{} passes is more than 20", su.smoothing)));
    }
    if su.groups == SurfaceGroups::Fluid {
        if let Some(i) = s.fluids.iter().position(|f| f.name == "interface") {
            return Err(err(
                l,
                &format!("fluid.{}.name", s.fluids[i].name),
                "`interface` is the name of the interface mesh; with surface.groups = \"fluid\" give the fluid another name"
                    .into(),
            ));
        }
    }
    Ok(())
}

/// `volume.voxel_size`: not finer than the particles hold detail, not
/// coarser than half the field's kernel radius.
pub(super) fn volume_voxel(l: &Loaded) -> Checked {
    let spacing = l.scene.solver.spacing;
    let Some(v) = l.scene.volume.voxel_size else { return Ok(()) };
    let (_, radius, _) = l.scene.surface.lengths(spacing);
    positive(l, "volume.voxel_size", v)?;
    if v < 0.1 * spacing {
        return Err(err(
            l,
            "volume.voxel_size",
            format!("{v} m is below a tenth of the particle spacing: the fields hold no detail that fine"),
        ));
    }
    if radius < 2.0 * v {
        return Err(err(
            l,
            "volume.voxel_size",
            format!("{v} m is more than half the field's kernel radius {radius} m (surface.radius)"),
        ));
    }
    Ok(())
}

/// `[render]`: image size, field of view, antialiasing and the layers.
pub(super) fn render(l: &Loaded) -> Checked {
    let r = &l.scene.render;
    if !(1..=8192).contains(&r.width) || !(1..=8192).contains(&r.height) {
        return Err(err(
            l,
            "render.width",
            format!("image size {}x{} must be 1 to 8192 pixels a side", r.width, r.height),
        ));
    }
    if !(r.angle > 0.0 && r.angle < 180.0) {
        return Err(err(l, "render.angle", format!("must be in (0, 180) degrees, got {}", r.angle)));
    }
    if !(0.0..=3.0).contains(&r.antialias) {
        return Err(err(l, "render.antialias", format!("must be 0 (off) to 3, got {}", r.antialias)));
    }
    for layer in r.layers.iter().flatten() {
        if !LAYERS.contains(&layer.as_str()) {
            let hint = nearest(layer, LAYERS).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            return Err(err(l, "render.layers", format!("unknown layer `{layer}` (liquid, bubbles, glass){hint}")));
        }
    }
    Ok(())
}

/// `[render.materials]`: a mesh, solid or bubble kind given a template
/// material.
pub(super) fn render_materials(l: &Loaded) -> Checked {
    let keys = material_keys(&l.scene);
    for (key, m) in &l.scene.render.materials {
        if !keys.contains(key) {
            let names: Vec<&str> = keys.iter().map(String::as_str).collect();
            let hint = nearest(key, &names).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            let message = format!("no mesh, solid or bubble kind named `{key}`{hint} (have: {})", names.join(", "));
            return Err(err(l, &format!("render.materials.{key}"), message));
        }
        if m == MIXTURE && !l.scene.liquid_meshes().contains(key) {
            let message = format!("`mixture` colours a liquid mesh by its fractions; `{key}` is not one");
            return Err(err(l, &format!("render.materials.{key}"), message));
        }
        if !(MATERIALS.contains(&m.as_str()) || m == MIXTURE) {
            let hint = nearest(m, MATERIALS).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            return Err(err(l, &format!("render.materials.{key}"), format!("unknown material `{m}`{hint}")));
        }
    }
    Ok(())
}

/// `volume.band` and `volume.cutoff`.
pub(super) fn volume_field(l: &Loaded) -> Checked {
    let vo = &l.scene.volume;
    if !(1.0..=10.0).contains(&vo.band) {
        return Err(err(l, "volume.band", format!("must be 1 to 10 voxels, got {}", vo.band)));
    }
    if !(0.0..1.0).contains(&vo.cutoff) {
        return Err(err(l, "volume.cutoff", format!("must be in [0, 1), got {}", vo.cutoff)));
    }
    Ok(())
}
