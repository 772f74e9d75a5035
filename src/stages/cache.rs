//! The cache's layout and its readers: where `simulate` writes each frame's
//! files, and how the stages after it read them. A stage that reads another
//! stage's files goes through here, never through that stage's module.

use super::frames::frame_path;
use super::StageError;
use crate::formats::particles::ParticleFrame;
use crate::scene::{Scene, SurfaceGroups};
use crate::surface::Input;
use std::path::{Path, PathBuf};

pub fn particles_path(out: &Path, f: u32) -> PathBuf {
    frame_path(out, "particles", "fluid", f, "ply")
}

/// The cached particle frame `f` for a later stage, with its path: an error
/// naming the file if it is missing or was made from other simulation
/// settings (`sim_hash`).
pub fn read_cached_frame(out: &Path, f: u32, sim_hash: &str) -> Result<(PathBuf, ParticleFrame), StageError> {
    let pp = particles_path(out, f);
    if !pp.exists() {
        return Err(StageError::Missing { file: pp, what: "run `froth simulate` for this frame first".into() });
    }
    let pf = crate::formats::particles::read_particle_ply(&pp)?;
    if pf.scene_hash != sim_hash {
        return Err(StageError::Stale {
            file: pp,
            what: "a different scene (its settings hash differs); run `froth simulate` again".into(),
        });
    }
    Ok((pp, pf))
}

pub fn state_path(out: &Path, f: u32) -> PathBuf {
    frame_path(out, "state", "state", f, "bin")
}

pub fn bubbles_path(out: &Path, f: u32) -> PathBuf {
    frame_path(out, "bubbles", "bubbles", f, "ply")
}

/// Mesh names of a scene, in order: its materials, then `interface` if
/// there are two or more materials and the scene wants it.
pub fn mesh_names(scene: &Scene) -> (Vec<String>, bool) {
    let materials = scene.liquid_meshes();
    let iface = scene.surface.interface && materials.len() > 1;
    (materials, iface)
}

/// What `surface` and `volume` hand to the reconstruction, from one
/// cached particle frame.
pub fn surface_input(scene: &Scene, pf: &ParticleFrame, path: &Path) -> Result<Input, StageError> {
    let (materials, _) = mesh_names(scene);
    let n = pf.len();
    let fluids: Vec<String> = scene.fluids.iter().map(|f| f.name.clone()).collect();
    let mut fractions = vec![0.0f32; n * fluids.len()];
    for (k, name) in fluids.iter().enumerate() {
        let col = pf.extra.iter().find(|(c, _)| c.strip_prefix("c_") == Some(name.as_str())).ok_or_else(|| {
            StageError::Stale { file: path.to_path_buf(), what: format!("a cache without `c_{name}`") }
        })?;
        for (i, &c) in col.1.iter().enumerate() {
            fractions[i * fluids.len() + k] = c;
        }
    }
    if let Some(i) = pf.fluid.iter().position(|&f| f as usize >= fluids.len()) {
        return Err(StageError::Stale { file: path.to_path_buf(), what: format!("particle {i} of an unknown fluid") });
    }
    let nm = materials.len();
    let mut share = vec![0.0f32; n * nm];
    for i in 0..n {
        match scene.surface.groups {
            SurfaceGroups::Polarity => {
                let pol = scene.fluids[pf.fluid[i] as usize].polarity;
                let m = materials.iter().position(|g| g == if pol > 0 { "polar" } else { "nonpolar" });
                share[i * nm + m.expect("group of a scene fluid")] = 1.0;
            }
            SurfaceGroups::Fluid => share[i * nm..(i + 1) * nm].copy_from_slice(&fractions[i * nm..(i + 1) * nm]),
        }
    }
    Ok(Input {
        x: pf.x.iter().map(|p| p.map(|c| c as f64)).collect(),
        v: pf.v.clone(),
        spacing: pf.spacing,
        materials,
        share,
        fluids,
        fractions,
        walls: walls(scene, pf.time),
    })
}

/// The solids the surface reaches (`[surface] walls`), each at its offset
/// at time `t`.
pub fn walls(scene: &Scene, t: f64) -> Vec<crate::surface::field::Wall> {
    if !scene.surface.walls {
        return Vec::new();
    }
    let (dx, support) = (scene.solver.spacing, scene.solver.support * scene.solver.spacing);
    scene
        .solids
        .iter()
        .map(|s| {
            let offset = s.motion.as_ref().map_or([0.0; 3], |m| m.at(t).0);
            (crate::sph::boundary::Shape::from_scene(s, support, dx), nalgebra::Vector3::from(offset))
        })
        .collect()
}
