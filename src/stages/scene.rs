//! `froth scene`: per frame `<out>/povray/<scene>.<f:04>.pov`, from
//! `templates/scene.pov.j2` (minijinja), with `<scene>.ini` (size,
//! antialiasing, alpha), the templates' `froth.inc` (the layer macro) and
//! `materials.inc`, the solids as closed `mesh2` includes
//! (`povray/solids/<solid>.inc`, placed at each frame's offset when they
//! move) and `<scene>.mk`, the make rules that render every frame's layers.
//!
//! A frame's scene includes its surface meshes (`surface/<mesh>.<f>.inc`)
//! and, with bubbles, `instance/bubbles.<f>.inc`: a missing one is an error
//! naming it, before POV-Ray is ever run. Every file is rewritten when the
//! stage runs (they are small); the renders depend on them through the make
//! rules.

use super::frames::{frame_path, Progress};
use super::StageError;
use crate::formats::atomic::write_atomic;
use crate::formats::particles::read_particle_ply;
use crate::render::{mesh2, solids};
use crate::scene::{Loaded, Scene, Solid};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The templates, built into the binary so a render never depends on
/// where froth was installed from.
pub const SCENE_TEMPLATE: &str = include_str!("../../templates/scene.pov.j2");
pub const FROTH_INC: &str = include_str!("../../templates/froth.inc");
pub const MATERIALS_INC: &str = include_str!("../../templates/materials.inc");

/// Segments around the lathed solids (glasses, cylinders).
const SEGMENTS: usize = 96;

#[derive(Debug, Clone)]
pub struct SceneOptions {
    pub out: PathBuf,
    pub frames: Option<(u32, u32)>,
    pub quiet: bool,
}

#[derive(Debug, Clone, Default)]
pub struct SceneSummary {
    pub frames_written: u32,
    /// The layers the scenes render apart.
    pub layers: Vec<String>,
}

/// Layer ids of the templates' `Put` macro.
pub fn layer_id(layer: &str) -> u32 {
    match layer {
        "beauty" => 0,
        "liquid" => 1,
        "bubbles" => 2,
        "glass" => 3,
        _ => 9,
    }
}

/// The layers a scene renders apart: `[render] layers`, else those it has.
pub fn layers(scene: &Scene) -> Vec<String> {
    if let Some(l) = &scene.render.layers {
        return l.clone();
    }
    let mut out = vec!["liquid".to_string()];
    if scene.bubbles.is_some() {
        out.push("bubbles".into());
    }
    if !scene.solids.is_empty() || scene.render.floor {
        out.push("glass".into());
    }
    out
}

/// A POV-Ray vector from froth's frame (z negated).
fn pov(p: [f64; 3]) -> String {
    format!("<{:?}, {:?}, {:?}>", p[0], p[1], -p[2])
}

/// POV-Ray identifier `<prefix>_<name>`, as `froth surface` declares it.
pub fn ident(prefix: &str, name: &str) -> String {
    mesh2::pov_identifier(&format!("{prefix}_{name}"))
}

/// The material of a mesh, a solid or the bubbles.
fn material(scene: &Scene, key: &str, default: &str) -> String {
    let m = scene.render.materials.get(key).map(String::as_str).unwrap_or(default);
    let mut name = String::from("M");
    for part in m.split('_') {
        let mut c = part.chars();
        name.push('_');
        if let Some(f) = c.next() {
            name.push(f.to_ascii_uppercase());
            name.push_str(c.as_str());
        }
    }
    name
}

/// `appearance` (a `material { .. }` or `interior { .. }`) with the dyes'
/// media `media` in its interior, the object `hollow` (POV-Ray samples
/// media only along rays whose every interior is hollow); unchanged without
/// dyes. Each dye is added only in a frame where it has voxels.
fn with_media(appearance: &str, media: &[&str]) -> String {
    if media.is_empty() {
        return appearance.to_string();
    }
    let inner: String = media.iter().map(|m| format!(" #if ({m}_Voxels > 0) media {{ {m} }} #end")).collect();
    let body = appearance.trim_end().trim_end_matches('}').trim_end();
    if appearance.starts_with("interior") {
        format!("hollow {body}{inner} }}")
    } else {
        format!("hollow {body} interior {{{inner} }} }}")
    }
}

/// What a liquid mesh (POV-Ray identifier `id`) wears: a `mixture`'s own
/// per-vertex textures and its dominant fluid's interior (both in its
/// include), a template material `[render.materials]` names, or the look of
/// its one fluid (`looks.inc`); the interface mesh, water.
fn mesh_appearance(scene: &Scene, mesh: &str, id: &str) -> String {
    match scene.mesh_material(mesh) {
        Some(m) if m == crate::scene::MIXTURE => format!("interior {{ {id}_Interior }}"),
        Some(_) => format!("material {{ {} }}", material(scene, mesh, "water")),
        None => match scene.mesh_fluids(mesh).first() {
            Some(&k) => format!("material {{ M_Fluid_{} }}", mesh2::pov_identifier(&scene.fluids[k].name)),
            None => format!("material {{ {} }}", material(scene, mesh, "water")),
        },
    }
}

/// Axis-aligned box of points.
fn bounds(points: impl Iterator<Item = [f64; 3]>) -> Option<([f64; 3], [f64; 3])> {
    points.fold(None, |b, p| {
        let (lo, hi) = b.unwrap_or((p, p));
        Some(([0, 1, 2].map(|a| lo[a].min(p[a])), [0, 1, 2].map(|a| hi[a].max(p[a]))))
    })
}

/// The camera, its target and the two lights (froth's frame): the given
/// ones, or framing `lo..hi` from the front (+z), a little above.
fn rig(scene: &Scene, lo: [f64; 3], hi: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
    let (cam, look) = crate::render::camera(&scene.render, lo, hi);
    let d = [0, 1, 2].map(|a| cam[a] - look[a]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-6);
    let key = [look[0] - 0.8 * len, look[1] + 1.5 * len, look[2] + 0.6 * len];
    let fill = [look[0] + 1.0 * len, look[1] + 0.5 * len, look[2] + 0.9 * len];
    (cam, look, key, fill)
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StageError + '_ {
    move |source| StageError::Io { path: path.to_path_buf(), source }
}

pub fn scene(loaded: &Loaded, opts: &SceneOptions) -> Result<SceneSummary, StageError> {
    let scene = &loaded.scene;
    let name = &scene.scene.name;
    let (first, last) = opts.frames.unwrap_or((1, scene.scene.frames));
    let out = &opts.out;
    let dir = out.join("povray");
    std::fs::create_dir_all(dir.join("solids")).map_err(io(&dir))?;
    let layers = layers(scene);
    let looks: Vec<_> = scene.fluids.iter().map(|f| (f.name.clone(), f.resolved_look())).collect();
    let looks_inc = crate::render::looks::declarations(&looks);
    for (file, text) in [("froth.inc", FROTH_INC), ("materials.inc", MATERIALS_INC), ("looks.inc", looks_inc.as_str())]
    {
        let p = dir.join(file);
        write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
    }
    let (solid_points, solid_objects) = write_solids(scene, &dir)?;
    let (lo, hi) = framing(scene, out, &solid_points)?;
    let shot = Shot { rig: rig(scene, lo, hi), lo, hi };
    let (meshes, _) = super::cache::mesh_names(scene);
    let mut env = minijinja::Environment::new();
    env.add_template("scene.pov.j2", SCENE_TEMPLATE).map_err(|e| template_error(&e))?;
    let template = env.get_template("scene.pov.j2").map_err(|e| template_error(&e))?;
    let mut summary = SceneSummary { layers: layers.clone(), ..Default::default() };
    let mut progress = Progress::new("scene", first, last);
    for f in first..=last {
        let time = (f - 1) as f64 / scene.scene.fps;
        let (includes, objects) = frame_objects(scene, out, &layers, &meshes, &solid_objects, f, time)?;
        let stem = format!("{name}.{f:04}");
        let text = render_frame(&template, scene, &shot, (f, time, &stem), includes, &objects)?;
        let p = dir.join(format!("{stem}.pov"));
        write_atomic(&p, text.as_bytes()).map_err(io(&p))?;
        summary.frames_written += 1;
        if !opts.quiet {
            progress.frame_done(f, &format!("{} objects", objects.len()));
        }
    }
    progress.finish();
    let ini = ini(scene);
    let p = dir.join(format!("{name}.ini"));
    write_atomic(&p, ini.as_bytes()).map_err(io(&p))?;
    let mk = make_rules(scene, &layers, first, last);
    let p = dir.join(format!("{name}.mk"));
    write_atomic(&p, mk.as_bytes()).map_err(io(&p))?;
    Ok(summary)
}

/// A solid's include: the solid, its object's identifier and the include's
/// path from `povray/`.
type SolidObject<'a> = (&'a Solid, String, String);

/// The solids, at rest: one closed mesh2 each, written to
/// `povray/solids/`. Returns their vertices (for the framing) and their
/// includes.
fn write_solids<'a>(scene: &'a Scene, dir: &Path) -> Result<(Vec<[f64; 3]>, Vec<SolidObject<'a>>), StageError> {
    let mut solid_points = Vec::new();
    let mut solid_objects = Vec::new();
    for s in &scene.solids {
        let m = solids::solid_mesh_in(scene, s, SEGMENTS);
        let id = ident("Solid", &s.name);
        let p = dir.join("solids").join(format!("{}.inc", s.name));
        mesh2::write_mesh2(&p, &id, &m.vertices, None, &m.triangles).map_err(io(&p))?;
        solid_points.extend(m.vertices.iter().copied());
        solid_objects.push((s, id, format!("solids/{}.inc", s.name)));
    }
    Ok((solid_points, solid_objects))
}

/// The box the camera frames: frame 1's liquid and the solids (the liquid
/// may be missing when the camera and its target are given).
fn framing(scene: &Scene, out: &Path, solid_points: &[[f64; 3]]) -> Result<([f64; 3], [f64; 3]), StageError> {
    let first_cache = super::cache::particles_path(out, 1);
    let liquid: Vec<[f64; 3]> = match read_particle_ply(&first_cache) {
        Ok(pf) => pf.x.iter().map(|p| p.map(|c| c as f64)).collect(),
        Err(_) if scene.render.camera.is_some() && scene.render.look_at.is_some() => Vec::new(),
        Err(e) => return Err(e.into()),
    };
    Ok(bounds(liquid.iter().copied().chain(solid_points.iter().copied())).unwrap_or(([-0.5; 3], [0.5; 3])))
}

/// What every frame's scene is shot with: the camera, its target and the
/// two lights ([`rig`]), and the framed box.
struct Shot {
    rig: ([f64; 3], [f64; 3], [f64; 3], [f64; 3]),
    lo: [f64; 3],
    hi: [f64; 3],
}

/// Frame `f`'s includes and objects, layer by layer (liquid, bubbles,
/// glass); a missing surface or bubble include is an error naming it.
fn frame_objects(
    scene: &Scene,
    out: &Path,
    layers: &[String],
    meshes: &[String],
    solid_objects: &[SolidObject],
    f: u32,
    time: f64,
) -> Result<(Vec<String>, Vec<minijinja::Value>), StageError> {
    let mut includes = Vec::new();
    let mut objects = Vec::new();
    let include = |kind: &str, name: &str, run: &str| -> Result<String, StageError> {
        let inc = frame_path(out, kind, name, f, "inc");
        if !inc.exists() {
            return Err(StageError::Missing { file: inc, what: format!("run `froth {run}` for this frame first") });
        }
        Ok(format!("../{kind}/{}", inc.file_name().and_then(|n| n.to_str()).unwrap_or_default()))
    };
    if layers.iter().any(|l| l == "liquid") {
        // The dyes `froth volume` wrote media for this frame.
        let mut dyes = Vec::new();
        for (k, fl) in scene.fluids.iter().enumerate() {
            let inc = frame_path(out, "volume", &fl.name, f, "inc");
            if fl.resolved_look().media && inc.exists() {
                includes.push(format!("../volume/{}", inc.file_name().and_then(|n| n.to_str()).unwrap_or_default()));
                dyes.push((k, ident("Media", &fl.name)));
            }
        }
        for m in meshes {
            includes.push(include("surface", m, "surface")?);
            let id = ident("Surface", m);
            let carried = scene.mesh_fluids(m);
            let media: Vec<&str> = dyes.iter().filter(|(k, _)| carried.contains(k)).map(|(_, d)| d.as_str()).collect();
            objects.push(minijinja::context! {
                object => id.clone(), count => format!("{id}_Triangles"),
                appearance => with_media(&mesh_appearance(scene, m, &id), &media), id => 1, translate => None::<String>,
            });
        }
    }
    if scene.bubbles.is_some() && layers.iter().any(|l| l == "bubbles") {
        includes.push(include("instance", "bubbles", "instance")?);
        for (obj, key, default) in
            [("Bubbles_Wet", "bubbles_wet", "bubble_wet"), ("Bubbles_Dry", "bubbles_dry", "bubble_dry")]
        {
            objects.push(minijinja::context! {
                object => obj, count => format!("{obj}_Count"),
                appearance => format!("material {{ {} }}", material(scene, key, default)), id => 2,
                translate => None::<String>,
            });
        }
    }
    if layers.iter().any(|l| l == "glass") {
        for (s, id, inc) in solid_objects {
            includes.push(inc.clone());
            let translate = s.motion.as_ref().map(|m| pov(m.at(time).0));
            objects.push(minijinja::context! {
                object => id, count => format!("{id}_Triangles"),
                appearance => format!("material {{ {} }}", material(scene, &s.name, "glass")), id => 3,
                translate => translate,
            });
        }
    }
    Ok((includes, objects))
}

/// Frame `f`'s scene file (at `time`, named `stem`), from the template.
fn render_frame(
    template: &minijinja::Template,
    scene: &Scene,
    shot: &Shot,
    (f, time, stem): (u32, f64, &str),
    includes: Vec<String>,
    objects: &[minijinja::Value],
) -> Result<String, StageError> {
    let (cam, look, key, fill) = shot.rig;
    let (lo, hi) = (shot.lo, shot.hi);
    let floor_y = scene.render.floor.then(|| format!("{:?}", lo[1]));
    template
        .render(minijinja::context! {
            version => env!("CARGO_PKG_VERSION"), scene => &scene.scene.name, frame => f, time => format!("{time:?}"),
            file => format!("{stem}.pov"), stem => stem,
            camera => pov(cam), look_at => pov(look), key => pov(key), fill => pov(fill),
            width => scene.render.width, height => scene.render.height, angle => scene.render.angle,
            includes => includes, objects => objects, floor => floor_y,
            checker => format!("{:?}", (hi[0] - lo[0]).max(hi[2] - lo[2]).max(1e-3) / 8.0),
        })
        .map_err(|e| template_error(&e))
}

fn template_error(e: &minijinja::Error) -> StageError {
    StageError::Io { path: PathBuf::from("templates/scene.pov.j2"), source: std::io::Error::other(e.to_string()) }
}

/// POV-Ray settings of every render of the scene.
pub fn ini(scene: &Scene) -> String {
    let r = &scene.render;
    let mut s = format!(
        "; froth {}: POV-Ray settings of `{}` (run in <out>/povray)\nWidth={}\nHeight={}\nOutput_Alpha=on\nOutput_File_Type=N\nDisplay=off\nLibrary_Path=.\n",
        env!("CARGO_PKG_VERSION"),
        scene.scene.name,
        r.width,
        r.height
    );
    if r.antialias > 0.0 {
        let _ = write!(s, "Antialias=on\nAntialias_Threshold={}\n", r.antialias);
    } else {
        s.push_str("Antialias=off\n");
    }
    s
}

/// Make rules, run in `<out>` (`make -C <out> -f povray/<scene>.mk`): one
/// PNG per frame and layer, `render/<layer>/<scene>.<f>.png`, each from its
/// frame's scene file and includes; the id mask without antialiasing.
pub fn make_rules(scene: &Scene, layers: &[String], first: u32, last: u32) -> String {
    let name = &scene.scene.name;
    let mut all = vec!["beauty".to_string()];
    all.extend(layers.iter().cloned());
    all.push("id".into());
    let (meshes, _) = super::cache::mesh_names(scene);
    let mut s = format!(
        "# froth {}: renders of `{name}`, frames {first}-{last}; written by `froth scene`.\n# make -C <out> -f povray/{name}.mk [-j N]\nPOVRAY ?= povray\n.PHONY: all\n",
        env!("CARGO_PKG_VERSION")
    );
    let mut targets = Vec::new();
    let mut rules = String::new();
    for f in first..=last {
        let stem = format!("{name}.{f:04}");
        let mut deps = vec![format!("povray/{stem}.pov")];
        deps.extend(scene.solids.iter().map(|s| format!("povray/solids/{}.inc", s.name)));
        if layers.iter().any(|l| l == "liquid") {
            deps.extend(meshes.iter().map(|m| format!("surface/{m}.{f:04}.inc")));
        }
        if scene.bubbles.is_some() && layers.iter().any(|l| l == "bubbles") {
            deps.push(format!("instance/bubbles.{f:04}.inc"));
        }
        for layer in &all {
            let target = format!("render/{layer}/{stem}.png");
            let aa = if layer == "id" { " -A" } else { "" };
            let _ = writeln!(
                rules,
                "{target}: {}\n\t@mkdir -p render/{layer}\n\tcd povray && $(POVRAY) {name}.ini +I{stem}.pov +O../{target}.tmp.png Declare=Layer={}{aa} -GA && mv ../{target}.tmp.png ../{target}",
                deps.join(" "),
                layer_id(layer)
            );
            targets.push(target);
        }
    }
    // `all` first: the default goal.
    let _ = writeln!(s, "all: {}", targets.join(" "));
    s.push_str(&rules);
    s
}
