//! `froth volume`: `<out>/particles/fluid.<f>.ply` -> per frame
//! `<out>/volume/<scene>.<f>.vdb`, one OpenVDB file holding the grids of
//! `crate::volume` (`density_<fluid>`, `surface_<group>`, `velocity`),
//! written by `formats::vdb`.
//!
//! A frame is up to date when its file's metadata carries this scene's and
//! these settings' `froth_volume_hash`; `--force` redoes it. The stage reads
//! only the particle cache.

use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::vdb::{self, WriteOptions};
use crate::scene::{Loaded, Scene};
use crate::volume::{self, Params};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct VolumeOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct VolumeSummary {
    pub frames_written: u32,
    pub frames_skipped: u32,
    /// Active voxels written, over all grids and frames.
    pub voxels: u64,
    pub bytes: u64,
    pub seconds: f64,
}

/// The metadata key holding the settings hash.
pub const HASH_KEY: &str = "froth_volume_hash";

/// The resolved settings of a scene.
pub fn params(scene: &Scene) -> Params {
    let v = &scene.volume;
    let su = &scene.surface;
    let (_, radius, smoothing_radius) = su.lengths(scene.solver.spacing);
    Params {
        voxel: v.voxel(su, scene.solver.spacing),
        radius,
        threshold: su.threshold,
        smoothing: su.smoothing,
        smoothing_radius,
        band: v.band,
        cutoff: v.cutoff,
        density: v.density,
        surface: v.surface,
        velocity: v.velocity,
    }
}

/// The file of frame `f`.
pub fn volume_path(out: &Path, scene: &Scene, f: u32) -> PathBuf {
    frame_path(out, "volume", &scene.scene.name, f, "vdb")
}

fn volume_hash(scene: &Scene) -> String {
    let mut h = Sha256::new();
    h.update(scene.sim_hash().as_bytes());
    h.update(format!("{:?}", (params(scene), scene.volume.half, scene.volume.zip)).as_bytes());
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The polarity groups of a scene and each particle's membership (1 or 0).
fn groups(scene: &Scene, fluid: &[u8]) -> Vec<(String, Vec<f32>)> {
    [(1i8, "polar"), (-1, "nonpolar")]
        .iter()
        .filter(|(p, _)| scene.fluids.iter().any(|f| f.polarity == *p))
        .map(|(p, name)| {
            let member = fluid.iter().map(|&f| (scene.fluids[f as usize].polarity == *p) as u8 as f32).collect();
            (name.to_string(), member)
        })
        .collect()
}

fn up_to_date(path: &Path, hash: &str) -> bool {
    vdb::read_file_metadata(path).is_ok_and(|m| m.iter().any(|(k, v)| k == HASH_KEY && v == hash))
}

pub fn volume(loaded: &Loaded, opts: &VolumeOptions) -> Result<VolumeSummary, StageError> {
    let scene = &loaded.scene;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let out = &opts.out;
    let dir = out.join("volume");
    std::fs::create_dir_all(&dir).map_err(|source| StageError::Io { path: dir.clone(), source })?;
    let t0 = Instant::now();
    let hash = volume_hash(scene);
    let sim_hash = scene.sim_hash();
    let p = params(scene);
    let wo = WriteOptions { zip: scene.volume.zip, half: scene.volume.half };
    let mut summary = VolumeSummary::default();
    let mut progress = Progress::new("volume", first, last);
    for f in first..=last {
        let path = volume_path(out, scene, f);
        if !opts.force && up_to_date(&path, &hash) {
            summary.frames_skipped += 1;
            continue;
        }
        let (pp, pf) = super::cache::read_cached_frame(out, f, &sim_hash)?;
        let input = super::cache::surface_input(scene, &pf, &pp)?;
        let groups = groups(scene, &pf.fluid);
        let time = pf.time;
        drop(pf);
        let grids = volume::grids(&input, &groups, &p);
        drop(input);
        let meta = [(HASH_KEY, hash.as_str()), ("froth_frame", &f.to_string()), ("froth_time", &format!("{time:?}"))];
        vdb::write_file_with(&path, &grids, &wo, &meta)
            .map_err(|source| StageError::Io { path: path.clone(), source })?;
        let voxels: u64 = grids.iter().map(|g| g.active_voxels()).sum();
        summary.voxels += voxels;
        summary.bytes += std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        summary.frames_written += 1;
        if !opts.quiet {
            let each: Vec<String> = grids.iter().map(|g| format!("{} {}", g.name(), g.active_voxels())).collect();
            progress.frame_done(f, &format!("voxels: {}", each.join(", ")));
        }
    }
    progress.finish();
    summary.seconds = t0.elapsed().as_secs_f64();
    Ok(summary)
}
