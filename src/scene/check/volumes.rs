//! The checks of the fluids and solids: their properties, volumes,
//! keys and sizes.

use super::{err, finite3, is_identifier, positive, Checked};
use crate::scene::origin::Loaded;
use crate::scene::schema::*;
use crate::scene::suggest::nearest;
use crate::scene::SceneError;

/// `[[fluid]]`: one to 255 fluids with unique identifiers, each with valid
/// properties and an initial volume or emitter.
pub(super) fn fluids(l: &Loaded) -> Checked {
    let s = &l.scene;
    if s.fluids.is_empty() {
        return Err(SceneError::Invalid { at: l.file.clone(), message: "the scene has no [[fluid]]".into() });
    }
    if s.fluids.len() > 255 {
        return Err(SceneError::Invalid { at: l.file.clone(), message: "at most 255 fluids".into() });
    }
    let mut names = std::collections::BTreeSet::new();
    for (i, f) in s.fluids.iter().enumerate() {
        let p = format!("fluid.{}", if f.name.is_empty() { i.to_string() } else { f.name.clone() });
        if !is_identifier(&f.name) {
            return Err(err(
                l,
                &format!("{p}.name"),
                format!("`{}` is not an identifier (letters, digits, _)", f.name),
            ));
        }
        if !names.insert(f.name.clone()) {
            return Err(err(l, &format!("{p}.name"), format!("a second fluid named `{}`", f.name)));
        }
        fluid_properties(l, &p, f)?;
        fluid_look(l, &p, &f.look)?;
        fluid_volumes(l, &p, f)?;
    }
    Ok(())
}

/// `[fluid.look]`: a known preset, colours in 0-1, a filter in 0-1, a
/// positive absorption distance and an index of refraction of at least 1.
fn fluid_look(l: &Loaded, p: &str, look: &Look) -> Checked {
    if let Some(name) = &look.preset {
        if look_preset(name).is_none() {
            let hint = nearest(name, LOOK_PRESETS).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            let message = format!("unknown look `{name}`{hint} (have: {})", LOOK_PRESETS.join(", "));
            return Err(err(l, &format!("{p}.look.preset"), message));
        }
    }
    for (key, c) in [("color", look.color), ("absorption", look.absorption)] {
        if let Some(c) = c.filter(|c| !c.iter().all(|v| (0.0..=1.0).contains(v))) {
            return Err(err(l, &format!("{p}.look.{key}"), format!("each of RGB must be in [0, 1], got {c:?}")));
        }
    }
    if let Some(f) = look.filter.filter(|f| !(0.0..=1.0).contains(f)) {
        return Err(err(l, &format!("{p}.look.filter"), format!("must be in [0, 1], got {f}")));
    }
    if let Some(d) = look.distance {
        positive(l, &format!("{p}.look.distance"), d)?;
    }
    if let Some(i) = look.ior.filter(|i| !(*i >= 1.0 && i.is_finite())) {
        return Err(err(l, &format!("{p}.look.ior"), format!("must be at least 1, got {i}")));
    }
    Ok(())
}

/// One fluid's density, viscosity, polarity, diffusion, tension, gas,
/// equation of state and initial velocity; `p` is its key path.
fn fluid_properties(l: &Loaded, p: &str, f: &Fluid) -> Checked {
    positive(l, &format!("{p}.density"), f.density)?;
    if !(f.viscosity >= 0.0 && f.viscosity.is_finite()) {
        return Err(err(l, &format!("{p}.viscosity"), format!("must be >= 0 Pa s, got {}", f.viscosity)));
    }
    if f.polarity != 1 && f.polarity != -1 {
        return Err(err(
            l,
            &format!("{p}.polarity"),
            format!("must be 1 (polar) or -1 (non-polar), got {}", f.polarity),
        ));
    }
    if !(f.diffusion >= 0.0 && f.diffusion.is_finite()) {
        return Err(err(l, &format!("{p}.diffusion"), format!("must be >= 0 kg/(m s), got {}", f.diffusion)));
    }
    if !(f.surface_tension >= 0.0 && f.surface_tension.is_finite()) {
        return Err(err(l, &format!("{p}.surface_tension"), format!("must be >= 0 N/m, got {}", f.surface_tension)));
    }
    if !(f.gas_fraction >= 0.0 && f.gas_fraction.is_finite()) {
        return Err(err(l, &format!("{p}.gas_fraction"), format!("must be >= 0, got {}", f.gas_fraction)));
    }
    if f.gas_fraction > 0.0 && l.scene.bubbles.is_none() {
        return Err(err(
            l,
            &format!("{p}.gas_fraction"),
            "dissolved gas needs a [bubbles] section (nucleation, growth, foam)".into(),
        ));
    }
    if let Some(c) = f.speed_of_sound {
        positive(l, &format!("{p}.speed_of_sound"), c)?;
    }
    if !(1..=15).contains(&f.gamma) {
        return Err(err(l, &format!("{p}.gamma"), format!("must be 1 to 15, got {}", f.gamma)));
    }
    match (f.eos, f.stiffness) {
        (EosKind::Linear, None) => {
            return Err(err(l, &format!("{p}.stiffness"), "the linear EOS needs `stiffness` (the paper's k)".into()))
        }
        (_, Some(k)) => positive(l, &format!("{p}.stiffness"), k)?,
        _ => {}
    }
    if !finite3(&f.velocity) {
        return Err(err(l, &format!("{p}.velocity"), "must be finite".into()));
    }
    Ok(())
}

/// One fluid's cylinders, emitters, boxes and spheres, of which it needs
/// at least one, each at least a particle spacing across.
fn fluid_volumes(l: &Loaded, p: &str, f: &Fluid) -> Checked {
    let spacing = l.scene.solver.spacing;
    for (k, c) in f.cylinders.iter().enumerate() {
        if !(c.radius.is_finite() && 2.0 * c.radius >= spacing && c.height >= spacing && finite3(&c.center)) {
            return Err(err(
                l,
                &format!("{p}.cylinder"),
                format!("cylinder {} must be at least one spacing across and high", k + 1),
            ));
        }
    }
    for (k, e) in f.emitters.iter().enumerate() {
        let ep = format!("{p}.emitter");
        let d = nalgebra::Vector3::from(e.direction).norm();
        if !(finite3(&e.position) && d.is_finite() && d > 0.0) {
            return Err(err(l, &ep, format!("emitter {}: position and a non-zero direction are required", k + 1)));
        }
        if !(e.radius.is_finite() && e.radius > 0.0 && e.speed.is_finite() && e.speed > 0.0) {
            return Err(err(l, &ep, format!("emitter {}: radius and speed must be positive", k + 1)));
        }
        if !(e.start.is_finite() && e.start >= 0.0 && e.stop.is_none_or(|t| t.is_finite() && t > e.start)) {
            return Err(err(l, &ep, format!("emitter {}: needs 0 <= start < stop", k + 1)));
        }
    }
    if f.boxes.is_empty() && f.spheres.is_empty() && f.cylinders.is_empty() && f.emitters.is_empty() {
        return Err(err(
            l,
            p,
            "has no initial volume or emitter ([[fluid.box]], [[fluid.sphere]], [[fluid.cylinder]], [[fluid.emitter]])"
                .into(),
        ));
    }
    for (k, b) in f.boxes.iter().enumerate() {
        for a in 0..3 {
            let ext = b.max[a] - b.min[a];
            if !(ext.is_finite() && ext >= spacing) {
                return Err(err(
                    l,
                    &format!("{p}.box"),
                    format!("box {} axis {a} is {ext} m across, less than the spacing {} m", k + 1, spacing),
                ));
            }
        }
    }
    for (k, sp) in f.spheres.iter().enumerate() {
        if !(sp.radius.is_finite() && 2.0 * sp.radius >= spacing && finite3(&sp.center)) {
            return Err(err(
                l,
                &format!("{p}.sphere"),
                format!("sphere {} radius {} m is smaller than half the spacing", k + 1, sp.radius),
            ));
        }
    }
    Ok(())
}

/// `[[solid]]`: unique identifiers, the keys each shape needs and no
/// others, and valid sizes.
pub(super) fn solids(l: &Loaded) -> Checked {
    let mut snames = std::collections::BTreeSet::new();
    for (i, so) in l.scene.solids.iter().enumerate() {
        let p = format!("solid.{}", if so.name.is_empty() { i.to_string() } else { so.name.clone() });
        if !is_identifier(&so.name) || !snames.insert(so.name.clone()) {
            return Err(err(l, &format!("{p}.name"), format!("`{}` must be a unique identifier", so.name)));
        }
        solid_keys(l, &p, so)?;
        solid_sizes(l, &p, so)?;
    }
    Ok(())
}

/// The keys a solid's shape needs are set and those it does not use are
/// not; `p` is its key path.
fn solid_keys(l: &Loaded, p: &str, so: &Solid) -> Checked {
    let (need, unused): (&[&str], &[&str]) = match so.shape {
        ShapeKind::Box => (&["min", "max"], &["center", "radius", "height", "thickness"]),
        ShapeKind::Cylinder => (&["center", "radius", "height"], &["min", "max", "thickness"]),
        ShapeKind::Glass => (&["center", "radius", "height"], &["min", "max"]),
        ShapeKind::Mesh => (&["file"], &["min", "max", "center", "radius", "height", "thickness"]),
    };
    let mesh_keys: &[&str] = if so.shape == ShapeKind::Mesh { &[] } else { &["file", "scale", "translate"] };
    let has = |k: &str| match k {
        "min" => so.min.is_some(),
        "max" => so.max.is_some(),
        "center" => so.center.is_some(),
        "radius" => so.radius.is_some(),
        "height" => so.height.is_some(),
        "file" => so.file.is_some(),
        "scale" => so.scale.is_some(),
        "translate" => so.translate.is_some(),
        _ => so.thickness.is_some(),
    };
    for k in need {
        if !has(k) {
            return Err(err(l, p, format!("a {:?} solid needs `{k}`", so.shape).to_lowercase()));
        }
    }
    for k in unused.iter().chain(mesh_keys) {
        if has(k) {
            return Err(err(
                l,
                &format!("{p}.{k}"),
                format!("`{k}` is not used by a {:?} solid", so.shape).to_lowercase(),
            ));
        }
    }
    Ok(())
}

/// A solid's scale, offset, box corners, radius, height, thickness and
/// centre are finite and, where a size, positive.
fn solid_sizes(l: &Loaded, p: &str, so: &Solid) -> Checked {
    if let Some(sc) = so.scale {
        positive(l, &format!("{p}.scale"), sc)?;
    }
    if so.translate.is_some_and(|t| !finite3(&t)) {
        return Err(err(l, &format!("{p}.translate"), "must be finite".into()));
    }
    if let (Some(min), Some(max)) = (so.min, so.max) {
        for a in 0..3 {
            if !(min[a].is_finite() && max[a].is_finite() && max[a] > min[a]) {
                return Err(err(l, p, format!("axis {a}: max must be greater than min")));
            }
        }
    }
    for (k, v) in [("radius", so.radius), ("height", so.height), ("thickness", so.thickness)] {
        if let Some(v) = v {
            positive(l, &format!("{p}.{k}"), v)?;
        }
    }
    if so.center.is_some_and(|c| !finite3(&c)) {
        return Err(err(l, &format!("{p}.center"), "must be finite".into()));
    }
    Ok(())
}
