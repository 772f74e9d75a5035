//! Impossible values: each check names the key and where its value came from.
//!
//! One function per scene section, run in a fixed order, so that of a
//! scene's several problems the same one is always reported.

use super::origin::Loaded;
use super::schema::*;
use super::shared::{LAYERS, MATERIALS, SOLVER_SKIN};
use super::suggest::nearest;
use super::SceneError;

/// A check's outcome: the first problem found, if any.
type Checked = Result<(), SceneError>;

fn err(l: &Loaded, path: &str, message: String) -> SceneError {
    SceneError::Invalid { at: l.origin(path), message: format!("{path}: {message}") }
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn positive(l: &Loaded, path: &str, v: f64) -> Checked {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(l, path, format!("must be a positive number, got {v}")))
    }
}

fn nonneg(l: &Loaded, path: &str, v: f64) -> Checked {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(err(l, path, format!("must be >= 0, got {v}")))
    }
}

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

/// Check every section of a loaded scene; the first problem is the error.
pub fn check(l: &Loaded) -> Checked {
    scene_section(l)?;
    solver(l)?;
    interface(l)?;
    solid_motions(l)?;
    bubbles(l)?;
    surface(l)?;
    volume_voxel(l)?;
    render(l)?;
    render_materials(l)?;
    volume_field(l)?;
    solver_domain(l)?;
    fluids(l)?;
    miscibility(l)?;
    solids(l)
}

/// `[scene]`: a usable name, frame rate, frame count and gravity.
fn scene_section(l: &Loaded) -> Checked {
    let s = &l.scene.scene;
    if s.name.is_empty() || s.name.contains(['/', '\\']) {
        return Err(err(l, "scene.name", format!("`{}` is not usable as a folder name", s.name)));
    }
    positive(l, "scene.fps", s.fps)?;
    if s.frames < 1 {
        return Err(err(l, "scene.frames", "must be at least 1 (frame 1 is the initial state)".into()));
    }
    if !finite3(&s.gravity) {
        return Err(err(l, "scene.gravity", "must be finite".into()));
    }
    Ok(())
}

/// `[solver]`: spacing, support, time step, viscosity, method and kernel,
/// `[solver.dfsph]`.
fn solver(l: &Loaded) -> Checked {
    let sv = &l.scene.solver;
    positive(l, "solver.spacing", sv.spacing)?;
    if !(1.2..=5.0).contains(&sv.support) {
        return Err(err(l, "solver.support", format!("{} spacings is outside the usable range 1.2 to 5", sv.support)));
    }
    if let Some(dt) = sv.dt {
        positive(l, "solver.dt", dt)?;
    }
    if !(sv.cfl > 0.0 && sv.cfl <= 1.0) {
        return Err(err(l, "solver.cfl", format!("must be in (0, 1], got {}", sv.cfl)));
    }
    if !(sv.artificial_viscosity >= 0.0 && sv.artificial_viscosity.is_finite()) {
        return Err(err(l, "solver.artificial_viscosity", "must be >= 0".into()));
    }
    if let Some(v) = sv.expected_speed {
        positive(l, "solver.expected_speed", v)?;
    }
    if sv.method == Method::Dfsph && sv.kernel == KernelKind::Paper {
        return Err(err(
            l,
            "solver.method",
            "dfsph needs a kernel whose gradient is its density kernel's: solver.kernel = \"cubic\" or \"wendland\""
                .into(),
        ));
    }
    if let Some(d) = &sv.dfsph {
        for (key, v) in
            [("solver.dfsph.density_error", d.density_error), ("solver.dfsph.divergence_error", d.divergence_error)]
        {
            if !(v > 0.0 && v < 0.1) {
                return Err(err(l, key, format!("must be a fraction in (0, 0.1), got {v}")));
            }
        }
        if d.max_iterations < 1 {
            return Err(err(l, "solver.dfsph.max_iterations", "must be at least 1".into()));
        }
    }
    Ok(())
}

/// `[interface]`: the tension between the polarity groups.
fn interface(l: &Loaded) -> Checked {
    let t = l.scene.interface.tension;
    if !(t >= 0.0 && t.is_finite()) {
        return Err(err(l, "interface.tension", format!("must be >= 0 N/m, got {t}")));
    }
    Ok(())
}

/// `[solid.NAME.motion]`: keyframes in time order, a positive sine period.
fn solid_motions(l: &Loaded) -> Checked {
    for sd in &l.scene.solids {
        if let Some(m) = &sd.motion {
            let key = format!("solid.{}.motion", sd.name);
            if m.path.iter().flatten().any(|c| !c.is_finite()) || m.path.windows(2).any(|w| w[1][0] <= w[0][0]) {
                return Err(err(l, &format!("{key}.path"), "keyframe times must increase and values be finite".into()));
            }
            if let Some(sn) = &m.sine {
                positive(l, &format!("{key}.sine.period"), sn.period)?;
            }
        }
    }
    Ok(())
}

/// `[bubbles]`: rates, densities, stiffnesses, the foam liquid fraction,
/// the nucleation radii and the restitution.
fn bubbles(l: &Loaded) -> Checked {
    let Some(b) = &l.scene.bubbles else { return Ok(()) };
    nonneg(l, "bubbles.gas_diffusion", b.gas_diffusion)?;
    nonneg(l, "bubbles.nucleation_density", b.nucleation_density)?;
    if let Some(d) = b.nucleation_depth {
        positive(l, "bubbles.nucleation_depth", d)?;
    }
    if let Some(d) = b.max_step {
        positive(l, "bubbles.max_step", d)?;
    }
    if let Some(t) = b.contact_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(err(l, "bubbles.contact_tolerance", format!("must be between 0 and 1, got {t}")));
        }
    }
    positive(l, "bubbles.gas_diffusivity", b.gas_diffusivity)?;
    nonneg(l, "bubbles.cohesion_stiffness", b.cohesion_stiffness)?;
    nonneg(l, "bubbles.breakage", b.breakage)?;
    nonneg(l, "bubbles.coalescence", b.coalescence)?;
    nonneg(l, "bubbles.splitting", b.splitting)?;
    nonneg(l, "bubbles.burst_half_life", b.burst_half_life)?;
    positive(l, "bubbles.collision_stiffness", b.collision_stiffness)?;
    positive(l, "bubbles.gas_density", b.gas_density)?;
    let phi = b.foam_liquid_fraction;
    if !(0.0..=0.9).contains(&phi) {
        return Err(err(l, "bubbles.foam_liquid_fraction", format!("must be in 0 to 0.9, got {phi}")));
    }
    let [r0, r1] = b.nucleation_radius;
    if !(r0 > 0.0 && r1 >= r0 && r1.is_finite()) {
        return Err(err(
            l,
            "bubbles.nucleation_radius",
            format!("must be [min, max] with 0 < min <= max, got [{r0}, {r1}]"),
        ));
    }
    if !(b.collision_coefficient > 0.0 && b.collision_coefficient <= 1.0) {
        return Err(err(
            l,
            "bubbles.collision_coefficient",
            format!("is a restitution in (0, 1], got {}", b.collision_coefficient),
        ));
    }
    Ok(())
}

/// `[surface]`: cube, kernel radius and smoothing against the spacing, the
/// threshold, and no fluid named like the interface mesh.
fn surface(l: &Loaded) -> Checked {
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
fn volume_voxel(l: &Loaded) -> Checked {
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
fn render(l: &Loaded) -> Checked {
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
fn render_materials(l: &Loaded) -> Checked {
    let keys = material_keys(&l.scene);
    for (key, m) in &l.scene.render.materials {
        if !keys.contains(key) {
            let names: Vec<&str> = keys.iter().map(String::as_str).collect();
            let hint = nearest(key, &names).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            let message = format!("no mesh, solid or bubble kind named `{key}`{hint} (have: {})", names.join(", "));
            return Err(err(l, &format!("render.materials.{key}"), message));
        }
        if !MATERIALS.contains(&m.as_str()) {
            let hint = nearest(m, MATERIALS).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
            return Err(err(l, &format!("render.materials.{key}"), format!("unknown material `{m}`{hint}")));
        }
    }
    Ok(())
}

/// `volume.band` and `volume.cutoff`.
fn volume_field(l: &Loaded) -> Checked {
    let vo = &l.scene.volume;
    if !(1.0..=10.0).contains(&vo.band) {
        return Err(err(l, "volume.band", format!("must be 1 to 10 voxels, got {}", vo.band)));
    }
    if !(0.0..1.0).contains(&vo.cutoff) {
        return Err(err(l, "volume.cutoff", format!("must be in [0, 1), got {}", vo.cutoff)));
    }
    Ok(())
}

/// `solver.max_steps_per_frame` and the domain: periodic axes at least
/// three search radii long, bounds at least a spacing across.
fn solver_domain(l: &Loaded) -> Checked {
    let sv = &l.scene.solver;
    if sv.max_steps_per_frame == 0 {
        return Err(err(l, "solver.max_steps_per_frame", "must be at least 1".into()));
    }
    if let Some(pd) = &sv.periodic {
        for a in 0..3 {
            if pd.axes[a] {
                let len = pd.max[a] - pd.min[a];
                let need = 3.0 * sv.support * sv.spacing * (1.0 + SOLVER_SKIN);
                if !(len.is_finite() && len >= need) {
                    return Err(err(
                        l,
                        "solver.periodic",
                        format!(
                            "axis {a} is {len} m long; a periodic axis needs at least 3 search radii ({need:.4} m)"
                        ),
                    ));
                }
            }
        }
    }
    if let Some(b) = &sv.bounds {
        for a in 0..3 {
            if !(b.min[a].is_finite() && b.max[a].is_finite() && b.max[a] - b.min[a] >= sv.spacing) {
                return Err(err(l, "solver.bounds", format!("axis {a}: max must exceed min by at least the spacing")));
            }
        }
    }
    Ok(())
}

/// `[[fluid]]`: one to 255 fluids with unique identifiers, each with valid
/// properties and an initial volume or emitter.
fn fluids(l: &Loaded) -> Checked {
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
        fluid_volumes(l, &p, f)?;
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

/// Mixed particles interpolate their EOS parameters, so the fluids that
/// can mix (one polarity, some diffusion) share the EOS kind and exponent.
fn miscibility(l: &Loaded) -> Checked {
    for pol in [1i8, -1] {
        let group: Vec<&Fluid> = l.scene.fluids.iter().filter(|f| f.polarity == pol).collect();
        if group.len() >= 2 && group.iter().any(|f| f.diffusion > 0.0) {
            for f in &group[1..] {
                if f.eos != group[0].eos || f.gamma != group[0].gamma {
                    return Err(err(
                        l,
                        &format!("fluid.{}.eos", f.name),
                        format!(
                            "miscible with `{}`, so it needs the same eos and gamma ({:?}, {})",
                            group[0].name, group[0].eos, group[0].gamma
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// `[[solid]]`: unique identifiers, the keys each shape needs and no
/// others, and valid sizes.
fn solids(l: &Loaded) -> Checked {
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
