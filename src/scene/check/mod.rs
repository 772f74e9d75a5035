//! Impossible values: each check names the key and where its value came from.
//!
//! One function per scene section, run in a fixed order, so that of a
//! scene's several problems the same one is always reported.

mod outputs;
mod preview;
mod volumes;

use super::origin::Loaded;
use super::schema::*;
use super::shared::SOLVER_SKIN;
use super::SceneError;
use outputs::{render, render_materials, surface, volume_field, volume_voxel};
use preview::preview;
use volumes::{fluids, solids};

/// A check's outcome: the first problem found, if any.
pub(super) type Checked = Result<(), SceneError>;

pub(super) fn err(l: &Loaded, path: &str, message: String) -> SceneError {
    SceneError::Invalid { at: l.origin(path), message: format!("{path}: {message}") }
}

pub(super) fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

pub(super) fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

pub(super) fn positive(l: &Loaded, path: &str, v: f64) -> Checked {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(l, path, format!("must be a positive number, got {v}")))
    }
}

pub(super) fn nonneg(l: &Loaded, path: &str, v: f64) -> Checked {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(err(l, path, format!("must be >= 0, got {v}")))
    }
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
    preview(l)?;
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
