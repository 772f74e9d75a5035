//! `froth instance`: `<out>/bubbles/bubbles.<f>.ply` -> per frame
//! `<out>/instance/bubbles.<f>.inc`, the bubbles as POV-Ray spheres in
//! POV-Ray's left-handed frame (z negated, docs/rendering.md#handedness),
//! wet and dry foam as separate declared objects (`Bubbles_Wet`, `Bubbles_Dry`, with
//! `Bubbles_Wet_Count` and `Bubbles_Dry_Count`; an object is declared only
//! when it has a bubble, as POV-Ray has no empty object), and with
//! `[instance] obj = true` `bubbles.<f>.obj`: icospheres, objects
//! `bubbles_wet` and `bubbles_dry`, through obj-exporter.
//!
//! A frame whose include is newer than its bubble frame is up to date.

use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::bubbles::{read, BubbleFrame};
use crate::formats::mesh::write_obj_after;
use crate::scene::Loaded;
use crate::surface::Mesh;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct InstanceOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub force: bool,
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct InstanceSummary {
    pub frames_written: u32,
    pub frames_skipped: u32,
    pub bubbles: usize,
}

/// POV-Ray include text of a frame.
pub fn povray_include(f: &BubbleFrame) -> String {
    let mut s = format!(
        "// froth {} frame {} time {:?}: bubbles as spheres, POV-Ray coordinates (z negated)\n",
        env!("CARGO_PKG_VERSION"),
        f.frame,
        f.time
    );
    for (name, dry) in [("Wet", false), ("Dry", true)] {
        let idx: Vec<usize> = (0..f.x.len()).filter(|&i| f.dry[i] == dry).collect();
        let _ = writeln!(s, "#declare Bubbles_{name}_Count = {};", idx.len());
        if idx.is_empty() {
            continue;
        }
        let sphere = |i: usize| {
            let p = f.x[i];
            format!("sphere {{ <{:?}, {:?}, {:?}>, {:?} }}", p[0], p[1], -p[2], f.radius[i])
        };
        if idx.len() == 1 {
            let _ = writeln!(s, "#declare Bubbles_{name} = {};", sphere(idx[0]));
        } else {
            let _ = writeln!(s, "#declare Bubbles_{name} = union {{");
            for i in idx {
                let _ = writeln!(s, "  {}", sphere(i));
            }
            s.push_str("}\n");
        }
    }
    s
}

/// A unit icosphere with `levels` subdivisions.
pub fn icosphere(levels: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .to_vec();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.map(|c| c / l)
    };
    v = v.into_iter().map(unit).collect();
    for _ in 0..levels {
        let mut mid = std::collections::BTreeMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        for t in &f {
            let mut m = [0u32; 3];
            for e in 0..3 {
                let (a, b) = (t[e].min(t[(e + 1) % 3]), t[e].max(t[(e + 1) % 3]));
                m[e] = *mid.entry((a, b)).or_insert_with(|| {
                    let (p, q) = (v[a as usize], v[b as usize]);
                    v.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                    (v.len() - 1) as u32
                });
            }
            next.extend([[t[0], m[0], m[2]], [t[1], m[1], m[0]], [t[2], m[2], m[1]], [m[0], m[1], m[2]]]);
        }
        f = next;
    }
    (v, f)
}

fn spheres(f: &BubbleFrame, dry: bool, unit: &(Vec<[f64; 3]>, Vec<[u32; 3]>)) -> Mesh {
    let mut m = Mesh::default();
    for i in (0..f.x.len()).filter(|&i| f.dry[i] == dry) {
        let base = m.pos.len() as u32;
        let (c, r) = (f.x[i].map(|x| x as f64), f.radius[i] as f64);
        for p in &unit.0 {
            m.pos.push([c[0] + r * p[0], c[1] + r * p[1], c[2] + r * p[2]]);
            m.normal.push(p.map(|x| x as f32));
        }
        m.tris.extend(unit.1.iter().map(|t| t.map(|k| k + base)));
    }
    m
}

fn write(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), StageError> {
    crate::formats::atomic::write_atomic_with(path, fill)
        .map_err(|source| StageError::Io { path: path.to_path_buf(), source })
}

fn newer(a: &Path, than: &Path) -> bool {
    let m = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((m(a), m(than)), (Some(x), Some(y)) if x >= y)
}

pub fn instance(loaded: &Loaded, opts: &InstanceOptions) -> Result<InstanceSummary, StageError> {
    let scene = &loaded.scene;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let dir = opts.out.join("instance");
    std::fs::create_dir_all(&dir).map_err(|source| StageError::Io { path: dir.clone(), source })?;
    let unit = icosphere(scene.instance.subdivision.min(5));
    let mut summary = InstanceSummary::default();
    let mut progress = Progress::new("instance", first, last);
    for f in first..=last {
        let src = super::cache::bubbles_path(&opts.out, f);
        let inc = frame_path(&opts.out, "instance", "bubbles", f, "inc");
        let obj = frame_path(&opts.out, "instance", "bubbles", f, "obj");
        if !src.exists() {
            let what = if scene.bubbles.is_none() {
                "the scene has no [bubbles] section".to_string()
            } else {
                "run `froth simulate` for this frame first".to_string()
            };
            return Err(StageError::Missing { file: src, what });
        }
        let fresh = newer(&inc, &src) && (!scene.instance.obj || newer(&obj, &src));
        if fresh && !opts.force {
            summary.frames_skipped += 1;
            continue;
        }
        let bf = read(&src)?;
        if bf.scene_hash != scene.sim_hash() {
            return Err(StageError::Stale { file: src, what: "a different scene; run `froth simulate` again".into() });
        }
        if scene.instance.obj {
            let (wet, dry) = (spheres(&bf, false, &unit), spheres(&bf, true, &unit));
            write(&obj, |w| {
                write_obj_after("bubbles_wet", &wet, 0, w)?;
                write_obj_after("bubbles_dry", &dry, wet.pos.len(), w)
            })?;
        }
        let text = povray_include(&bf);
        write(&inc, |w| std::io::Write::write_all(w, text.as_bytes()))?;
        summary.frames_written += 1;
        summary.bubbles += bf.x.len();
        if !opts.quiet {
            progress.frame_done(f, &format!("bubbles {}", bf.x.len()));
        }
    }
    progress.finish();
    Ok(summary)
}
