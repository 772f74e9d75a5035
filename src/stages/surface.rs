//! `froth surface`: `<out>/particles/fluid.<f>.ply` -> per frame
//! `<out>/surface/<mesh>.<f>.obj` and `.ply`, one closed mesh per polarity
//! group (`polar`, `nonpolar`) or per fluid, and `interface.<f>.obj|ply`
//! where two liquids meet; and each mesh as a POV-Ray include,
//! `<mesh>.<f>.inc`, declaring `Surface_<mesh>` (see [`pov_name`]).
//!
//! A frame is up to date when every mesh PLY of it carries this scene's and
//! these settings' `surface_hash` and its OBJ and include exist; `--force`
//! redoes it. The stage reads only the particle cache.

use super::cache::{mesh_names, read_cached_frame, surface_input};
use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::mesh::{read_mesh_header, write_mesh, MeshHeader};
use crate::render::looks;
use crate::render::mesh2::{drawable_triangles, mesh2, mesh2_textured, write_include};
use crate::scene::{Loaded, Scene};
use crate::surface::{self, MeshReport, Params};
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone)]
pub struct SurfaceOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct SurfaceSummary {
    pub frames_written: u32,
    pub frames_skipped: u32,
    pub triangles: usize,
    /// Meshes that are not closed and manifold: (frame, mesh, report).
    pub open: Vec<(u32, String, MeshReport)>,
    pub seconds: f64,
}

/// The resolved reconstruction settings of a scene.
pub fn params(scene: &Scene) -> Params {
    let s = &scene.surface;
    let (cube, radius, smoothing_radius) = s.lengths(scene.solver.spacing);
    Params { cube, radius, threshold: s.threshold, smoothing: s.smoothing, smoothing_radius }
}

fn surface_hash(scene: &Scene) -> String {
    let p = params(scene);
    let mut h = Sha256::new();
    h.update(scene.sim_hash().as_bytes());
    h.update(format!("{:?}", (p, scene.surface.groups, scene.surface.interface)).as_bytes());
    if scene.surface.walls {
        h.update(b"walls");
    }
    // A mixture mesh's include holds its fluids' looks.
    for n in scene.liquid_meshes() {
        if scene.mesh_material(&n).as_deref() == Some(crate::scene::MIXTURE) {
            let looks: Vec<_> = scene.mesh_fluids(&n).iter().map(|&k| scene.fluids[k].resolved_look()).collect();
            h.update(format!("{n}: {looks:?}").as_bytes());
        }
    }
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Each mesh's closure and manifold report (none for the interface, which
/// is open where it meets the air).
fn check_meshes(meshes: &[(&str, &surface::Mesh)], min_area: f64) -> Vec<MeshReport> {
    meshes
        .par_iter()
        .map(|(n, m)| if *n == "interface" { MeshReport::default() } else { surface::check(&m.pos, &m.tris, min_area) })
        .collect()
}

/// For a `mixture` mesh (its index `m` in the input's materials), the
/// fluid with the most liquid in it: the largest sum over the particles of
/// their share of the mesh times their fraction of the fluid (a particle's
/// volume is about `spacing^3` whatever its fluid, so this is by volume).
fn dominant(scene: &Scene, inp: &surface::Input, m: usize, mesh: &str) -> Option<usize> {
    if scene.mesh_material(mesh).as_deref() != Some(crate::scene::MIXTURE) {
        return None;
    }
    let (nm, nf) = (inp.materials.len(), inp.fluids.len());
    let fluids = scene.mesh_fluids(mesh);
    if fluids.is_empty() || m >= nm {
        return None;
    }
    let mut sums = vec![0.0f64; fluids.len()];
    for i in 0..inp.x.len() {
        let share = inp.share[i * nm + m] as f64;
        if share > 0.0 {
            for (s, &k) in sums.iter_mut().zip(&fluids) {
                *s += share * inp.fractions[i * nf + k] as f64;
            }
        }
    }
    let best = (0..fluids.len()).fold(None, |b: Option<usize>, k| match b {
        Some(j) if sums[j] >= sums[k] => Some(j),
        _ => Some(k),
    });
    best.map(|k| fluids[k])
}

/// The include of mesh `name`: its `mesh2`, and for a `mixture` mesh a
/// texture per vertex blended by its fractions from the fluids' looks and
/// `<Id>_Interior`, the interior of the mesh's dominant fluid `dominant`.
fn include_text(scene: &Scene, name: &str, m: &surface::Mesh, dominant: Option<usize>) -> String {
    let id = pov_name(name);
    let Some(dom) = dominant else {
        return mesh2(&id, &m.pos, Some(&m.normal), &m.tris);
    };
    let fluids = scene.mesh_fluids(name);
    let looks: Vec<_> = fluids.iter().map(|&k| scene.fluids[k].resolved_look()).collect();
    let empty = vec![0.0f32; m.pos.len()];
    let cols: Vec<&[f32]> = fluids
        .iter()
        .map(|&k| {
            let fname = &scene.fluids[k].name;
            m.fractions.iter().find(|(n, _)| n == fname).map_or(&empty[..], |(_, c)| &c[..])
        })
        .collect();
    let palette = looks::palette(&cols, &looks, &drawable_triangles(&m.pos, &m.tris));
    let mut text = mesh2_textured(&id, &m.pos, Some(&m.normal), &m.tris, Some(&palette));
    let dominant_look = scene.fluids[dom].resolved_look();
    text.push_str(&format!(
        "// The interior of the mesh's dominant fluid, `{}`.\n#declare {id}_Interior = {}\n",
        scene.fluids[dom].name,
        looks::interior(&dominant_look)
    ));
    text
}

fn paths(out: &Path, name: &str, f: u32) -> (PathBuf, PathBuf) {
    (frame_path(out, "surface", name, f, "obj"), frame_path(out, "surface", name, f, "ply"))
}

/// `<out>/surface/<mesh>.<f:04>.inc`, the mesh as a POV-Ray `mesh2`.
pub fn inc_path(out: &Path, name: &str, f: u32) -> PathBuf {
    frame_path(out, "surface", name, f, "inc")
}

/// The POV-Ray identifier a mesh's include declares: `Surface_polar`,
/// `Surface_nonpolar`, `Surface_interface`, or `Surface_<fluid>`
/// (characters outside `[A-Za-z0-9_]` become `_`). Capitalised, so no
/// POV-Ray keyword (all lower case) can clash with it.
pub fn pov_name(mesh: &str) -> String {
    crate::render::mesh2::pov_identifier(&format!("Surface_{mesh}"))
}

/// Each mesh's include and OBJ are written before its PLY, so a current PLY
/// means they are current too; one that is missing (deleted, or from a
/// froth that wrote no includes) has the frame redone.
fn up_to_date(out: &Path, names: &[String], f: u32, hash: &str) -> bool {
    names.iter().all(|n| {
        let (obj, ply) = paths(out, n, f);
        obj.exists()
            && inc_path(out, n, f).exists()
            && read_mesh_header(&ply).is_ok_and(|h| h.surface_hash == hash && h.frame == f)
    })
}

pub fn surface(loaded: &Loaded, opts: &SurfaceOptions) -> Result<SurfaceSummary, StageError> {
    let scene = &loaded.scene;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let out = &opts.out;
    let dir = out.join("surface");
    std::fs::create_dir_all(&dir).map_err(|source| StageError::Io { path: dir.clone(), source })?;
    let t0 = Instant::now();
    let (materials, iface) = mesh_names(scene);
    let mut names = materials.clone();
    if iface {
        names.push("interface".into());
    }
    let hash = surface_hash(scene);
    let sim_hash = scene.sim_hash();
    let p = params(scene);
    let mut summary = SurfaceSummary::default();
    let mut progress = Progress::new("surface", first, last);
    for f in first..=last {
        if !opts.force && up_to_date(out, &names, f, &hash) {
            summary.frames_skipped += 1;
            continue;
        }
        let (pp, pf) = read_cached_frame(out, f, &sim_hash)?;
        let (time, particles) = (pf.time, pf.len());
        let inp = surface_input(scene, &pf, &pp)?;
        drop(pf);
        let surf = surface::reconstruct(&inp, &p);
        let dominant: Vec<Option<usize>> = names.iter().enumerate().map(|(m, n)| dominant(scene, &inp, m, n)).collect();
        drop(inp);
        let mut meshes: Vec<(&str, &surface::Mesh)> = surf.meshes.iter().map(|(n, m)| (n.as_str(), m)).collect();
        if iface {
            meshes.push(("interface", &surf.interface));
        }
        let reports = check_meshes(&meshes, 1e-6 * p.cube * p.cube);
        for ((n, m), r) in meshes.iter().zip(reports) {
            if !r.is_closed_manifold() {
                let line = format!("warning: frame {f}: mesh `{n}` is not closed and manifold: {r}");
                if !opts.quiet {
                    progress.println(&line);
                }
                summary.open.push((f, n.to_string(), r));
            }
            let (obj, ply) = paths(out, n, f);
            let h = MeshHeader {
                version: env!("CARGO_PKG_VERSION").into(),
                frame: f,
                time,
                name: n.to_string(),
                surface_hash: hash.clone(),
            };
            // The include first, the PLY last: the PLY's hash then vouches
            // for both files beside it (see `up_to_date`).
            let inc = inc_path(out, n, f);
            let dom = dominant.get(names.iter().position(|x| x == n).unwrap_or(usize::MAX)).copied().flatten();
            write_include(&inc, &include_text(scene, n, m, dom))
                .map_err(|source| StageError::Io { path: inc.clone(), source })?;
            write_mesh(&obj, &ply, &h, m)?;
            summary.triangles += m.tris.len();
        }
        summary.frames_written += 1;
        if !opts.quiet {
            let tris: Vec<String> = meshes.iter().map(|(n, m)| format!("{n} {}", m.tris.len())).collect();
            progress.frame_done(f, &format!("particles {particles} triangles: {}", tris.join(", ")));
        }
    }
    progress.finish();
    summary.seconds = t0.elapsed().as_secs_f64();
    Ok(summary)
}
