//! Scene files: errors name the file, line, key and the nearest valid key;
//! variants and `--set` apply in order; impossible values are refused.
use froth::scene::{load, load_str};

const BASE: &str = r#"[scene]
name = "t"
frames = 3

[solver]
spacing = 0.01

[[fluid]]
name = "water"
density = 1000.0

[[fluid.box]]
min = [0.0, 0.0, 0.0]
max = [0.1, 0.1, 0.1]

[variant.preview]
solver.spacing = 0.02
fluid.water.viscosity = 0.5
"#;

fn err(text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_str("scene.toml", text, None, &sets).unwrap_err().to_string()
}

#[test]
fn unknown_key_names_line_and_nearest_key() {
    let text = BASE.replace("spacing = 0.01", "spacng = 0.01");
    let e = err(&text, &[]);
    assert!(e.starts_with("scene.toml:6:"), "{e}");
    assert!(e.contains("`spacng`") && e.contains("did you mean `spacing`"), "{e}");
    let text = BASE.replace("density = 1000.0", "density = 1000.0\nviscosty = 0.001");
    let e = err(&text, &[]);
    assert!(e.starts_with("scene.toml:11:") && e.contains("`viscosity`"), "{e}");
}

#[test]
fn wrong_type_and_bad_enum_value() {
    let e = err(&BASE.replace("frames = 3", "frames = \"three\""), &[]);
    assert!(e.starts_with("scene.toml:3:"), "{e}");
    let e = err(&BASE.replace("spacing = 0.01", "spacing = 0.01\nkernel = \"wendlnd\""), &[]);
    assert!(e.contains("did you mean `wendland`"), "{e}");
}

#[test]
fn set_overrides_by_name_and_wins_over_variant() {
    let l = load_str("s", BASE, Some("preview"), &["fluid.water.viscosity=0.002".into()]).unwrap();
    assert_eq!(l.scene.solver.spacing, 0.02);
    assert_eq!(l.scene.fluids[0].viscosity, 0.002);
    let l = load_str("s", BASE, Some("preview"), &[]).unwrap();
    assert_eq!(l.scene.fluids[0].viscosity, 0.5);
    let l = load_str("s", BASE, None, &[]).unwrap();
    assert_eq!(l.scene.fluids[0].viscosity, 1e-3);
    assert_eq!(l.scene.solver.spacing, 0.01);
}

#[test]
fn set_errors_name_the_override() {
    let e = err(BASE, &["fluid.watr.density=3"]);
    assert!(e.starts_with("--set fluid.watr.density=3") && e.contains("did you mean `water`"), "{e}");
    let e = err(BASE, &["solver.spacng=3"]);
    assert!(e.contains("did you mean `spacing`"), "{e}");
    let e = err(BASE, &["solver.spacing=abc"]);
    assert!(e.starts_with("--set solver.spacing=abc"), "{e}");
    let e = load_str("s", BASE, Some("preveiw"), &[]).unwrap_err().to_string();
    assert!(e.contains("did you mean `preview`"), "{e}");
}

#[test]
fn impossible_values_are_refused_with_their_source() {
    let e = err(BASE, &["fluid.water.density=-3"]);
    assert!(e.contains("fluid.water.density") && e.contains("positive"), "{e}");
    let e = err(&BASE.replace("density = 1000.0", "density = -1000.0"), &[]);
    assert!(e.starts_with("scene.toml:10:") && e.contains("fluid.water.density"), "{e}");
    let e = err(BASE, &["solver.spacing=0.5"]);
    assert!(e.contains("less than the spacing"), "{e}");
    let e = err(BASE, &["fluid.water.name=\"a b\""]);
    assert!(e.contains("identifier"), "{e}");
    let e = err(BASE, &["scene.fps=0"]);
    assert!(e.contains("scene.fps"), "{e}");
    let e = err(BASE, &["fluid.water.eos=\"linear\""]);
    assert!(e.contains("stiffness"), "{e}");
    let bubbly = format!("{BASE}\n[bubbles]\ncontact_tolerance = 1e-4\n");
    assert!(load_str("scene.toml", &bubbly, None, &[]).is_ok());
    let e = err(&bubbly, &["bubbles.contact_tolerance=2.0"]);
    assert!(e.contains("bubbles.contact_tolerance") && e.contains("between 0 and 1"), "{e}");
}

#[test]
fn missing_file_is_named() {
    let e = load(std::path::Path::new("/nonexistent/scene.toml"), None, &[]).unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/scene.toml:"), "{e}");
}

#[test]
fn hash_ignores_frames_but_not_physics() {
    let a = load_str("s", BASE, None, &[]).unwrap().scene;
    let b = load_str("s", BASE, None, &["scene.frames=30".into()]).unwrap().scene;
    let c = load_str("s", BASE, None, &["fluid.water.viscosity=0.002".into()]).unwrap().scene;
    assert_eq!(a.sim_hash(), b.sim_hash());
    assert_ne!(a.sim_hash(), c.sim_hash());
    assert_eq!(a.sim_hash().len(), 64);
    // Keys set to their defaults, a `[solver.dfsph]` table included, are
    // the same scene; a value off the default is not.
    let d = load_str(
        "s",
        BASE,
        None,
        &["solver.dfsph.density_error=0.001".into(), "solver.dfsph.chebyshev=false".into(), "solver.cfl=0.4".into()],
    )
    .unwrap()
    .scene;
    let e = load_str("s", BASE, None, &["solver.dfsph.density_error=0.002".into()]).unwrap().scene;
    let f = load_str("s", BASE, None, &["solver.dfsph.chebyshev=true".into()]).unwrap().scene;
    assert_eq!(a.sim_hash(), d.sim_hash());
    assert_ne!(a.sim_hash(), e.sim_hash());
    assert_ne!(a.sim_hash(), f.sim_hash());
}

#[test]
fn shipped_scenes_load() {
    for dir in std::fs::read_dir("pipeline").unwrap() {
        let p = dir.unwrap().path().join("scene.toml");
        if p.exists() {
            let l = load(&p, None, &[]).unwrap();
            assert!(!l.variants.is_empty() || !p.ends_with("dambreak/scene.toml"));
            for v in &l.variants {
                load(&p, Some(v), &[]).unwrap();
            }
        }
    }
}

#[test]
fn a_material_for_a_mesh_the_scene_does_not_make_is_an_error() {
    // `[render.materials]` keys name meshes, solids and bubble kinds; a typo
    // would be silently unused, against the rule that unknown keys are
    // errors naming the nearest valid one.
    let text = std::fs::read_to_string("pipeline/beer_ale/scene.toml").unwrap();
    let file = "pipeline/beer_ale/scene.toml";
    let e = load_str(file, &text, None, &["render.materials.polr=\"stout\"".into()]).unwrap_err().to_string();
    assert!(e.contains("render.materials.polr") && e.contains("did you mean `polar`?"), "{e}");
    for ok in ["polar", "glass", "bubbles_wet", "bubbles_dry"] {
        load_str(file, &text, None, &[format!("render.materials.{ok}=\"matte\"")]).unwrap();
    }
    // A fluid's name is a mesh name under `surface.groups = "fluid"`, and
    // stays valid under either grouping, as the group names do.
    load_str(file, &text, None, &["render.materials.ale=\"ink\"".into()]).unwrap();
    load_str(file, &text, None, &["surface.groups=\"fluid\"".into()]).unwrap();
    let e = load_str(file, &text, None, &["render.materials.nonpolar=\"oil\"".into()]).unwrap_err().to_string();
    assert!(e.contains("no mesh, solid or bubble kind named `nonpolar`"), "the ale has no non-polar fluid: {e}");
}

#[test]
fn the_bubble_defaults_are_the_scene_schemas() {
    // One definition: the bubble step's defaults are an empty `[bubbles]`
    // table's, CO2 at 1 atm and Cleary et al.'s Table 1.
    let b = froth::scene::BubbleSettings::default();
    let p = froth::bubbles::Params::default();
    assert_eq!((b.gas_density, b.collision_coefficient, b.breakage), (1.8, 0.25, 1e-6));
    assert_eq!((p.gas_density, p.restitution, p.stiffness, p.cohesion), (1.8, 0.25, 0.01, 0.01));
    assert_eq!((p.breakage, p.seed), (b.breakage, b.seed));
}
