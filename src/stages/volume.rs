//! `froth volume`: `<out>/particles/fluid.<f>.ply` -> per frame
//! `<out>/volume/<scene>.<f>.vdb`, one OpenVDB file holding the grids of
//! `crate::volume` (`density_<fluid>`, `surface_<group>`, `velocity`),
//! written by `formats::vdb`; and for every fluid whose look is a dye
//! (`look.media`) `<out>/volume/<fluid>.<f>.df3`, its density as a dense
//! POV-Ray grid, with `<fluid>.<f>.inc` declaring the media that reads it
//! (`volume::media`), both written before the VDB.
//!
//! A frame is up to date when its VDB's metadata carries this scene's and
//! these settings' `froth_volume_hash` and every dye's include carries the
//! `froth_media_hash` (the volume hash and the dyes' names, absorption and
//! grid cap) beside its df3; `--force` redoes it. The stage reads only
//! the particle cache.

use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::df3;
use crate::formats::vdb::{self, AnyGrid, WriteOptions};
use crate::scene::{Loaded, Scene};
use crate::volume::media::{self, IncludeInfo};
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
    /// Bytes of the VDB files written.
    pub bytes: u64,
    /// df3 files written (one per dye and frame) and their bytes.
    pub media_files: u32,
    pub media_bytes: u64,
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

/// The `df3` and `.inc` of dye `fluid` at frame `f`.
pub fn media_paths(out: &Path, fluid: &str, f: u32) -> (PathBuf, PathBuf) {
    (frame_path(out, "volume", fluid, f, "df3"), frame_path(out, "volume", fluid, f, "inc"))
}

/// The include line that carries the media hash.
pub const MEDIA_HASH_KEY: &str = "froth_media_hash";

/// A dye: a fluid whose look has `media = true`, with its media absorption
/// coefficient (per m of pure dye).
#[derive(Debug, Clone, PartialEq)]
pub struct Dye {
    pub fluid: String,
    pub sigma: [f64; 3],
}

/// The scene's dyes, in the fluids' order.
pub fn dyes(scene: &Scene) -> Vec<Dye> {
    let dye = |f: &crate::scene::Fluid| {
        let look = f.resolved_look();
        look.media.then(|| Dye { fluid: f.name.clone(), sigma: media::sigma(look.absorption, look.distance) })
    };
    scene.fluids.iter().filter_map(dye).collect()
}

fn media_hash(volume_hash: &str, dyes: &[Dye]) -> String {
    let mut h = Sha256::new();
    h.update(volume_hash.as_bytes());
    h.update(format!("{:?}", (dyes, media::MAX_AXIS)).as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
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

/// Every dye's df3 exists and its include carries `hash`.
fn media_up_to_date(out: &Path, f: u32, dyes: &[Dye], hash: &str) -> bool {
    let line = format!("// {MEDIA_HASH_KEY} {hash}");
    dyes.iter().all(|d| {
        let (grid, inc) = media_paths(out, &d.fluid, f);
        grid.exists() && std::fs::read_to_string(inc).is_ok_and(|t| t.lines().any(|l| l == line))
    })
}

/// Frame `f`'s df3 and include of every dye, from its `density_<fluid>`
/// grid; returns the df3 files' bytes.
fn write_media(out: &Path, f: u32, time: f64, dyes: &[Dye], grids: &[AnyGrid], hash: &str) -> Result<u64, StageError> {
    let mut bytes = 0;
    for d in dyes {
        // Always there: the stage samples the densities when there are dyes.
        let name = format!("density_{}", d.fluid);
        let Some(AnyGrid::Float(g)) = grids.iter().find(|g| g.name() == name) else { continue };
        let dense = media::dense(g, media::MAX_AXIS);
        let (grid_path, inc_path) = media_paths(out, &d.fluid, f);
        df3::write_file(&grid_path, &dense.df3())?;
        bytes += std::fs::metadata(&grid_path).map(|m| m.len()).unwrap_or(0);
        let file = grid_path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let [sx, sy, sz] = dense.size;
        let header = [
            format!("froth {}: media of fluid `{}`, frame {f} (t = {time:?} s)", env!("CARGO_PKG_VERSION"), d.fluid),
            format!("{MEDIA_HASH_KEY} {hash}"),
            format!(
                "{sx} x {sy} x {sz} nodes {:?} m apart ({} voxel{} a node), {} above zero, 16-bit",
                dense.step,
                dense.stride,
                if dense.stride == 1 { "" } else { "s" },
                dense.nonzero
            ),
            format!(
                "POV-Ray's frame (froth's z negated). In a hollow liquid: interior {{ media {{ Media_{} }} }}",
                d.fluid
            ),
        ];
        let df3_ref = format!("../volume/{file}");
        let info = IncludeInfo { fluid: &d.fluid, df3: &df3_ref, header: &header, sigma: d.sigma };
        crate::formats::atomic::write_atomic(&inc_path, media::include(&dense, &info).as_bytes())
            .map_err(|source| StageError::Io { path: inc_path.clone(), source })?;
    }
    Ok(bytes)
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
    let dyes = dyes(scene);
    let mhash = media_hash(&hash, &dyes);
    // The dyes need their densities, in the VDB or not.
    let p = Params { density: scene.volume.density || !dyes.is_empty(), ..params(scene) };
    let wo = WriteOptions { zip: scene.volume.zip, half: scene.volume.half };
    let mut summary = VolumeSummary::default();
    let mut progress = Progress::new("volume", first, last);
    for f in first..=last {
        let path = volume_path(out, scene, f);
        if !opts.force && up_to_date(&path, &hash) && media_up_to_date(out, f, &dyes, &mhash) {
            summary.frames_skipped += 1;
            continue;
        }
        let (pp, pf) = super::cache::read_cached_frame(out, f, &sim_hash)?;
        let input = super::cache::surface_input(scene, &pf, &pp)?;
        let groups = groups(scene, &pf.fluid);
        let time = pf.time;
        drop(pf);
        let mut grids = volume::grids(&input, &groups, &p);
        drop(input);
        summary.media_bytes += write_media(out, f, time, &dyes, &grids, &mhash)?;
        summary.media_files += dyes.len() as u32;
        if !scene.volume.density {
            grids.retain(|g| !g.name().starts_with("density_"));
        }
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
