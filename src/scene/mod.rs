//! Scene description: the TOML schema, loading with variants and `--set`
//! overrides, checks with file/line/key errors, and the settings hash that
//! ties every cache file to the scene it was made from.

mod check;
mod load;
mod origin;
mod schema;
mod shared;
mod suggest;

pub use load::{load, load_str};
pub use origin::Loaded;
pub use schema::*;
pub use shared::{DEFAULT_FOAM_LIQUID, LAYERS, MATERIALS, MIXTURE, SOLVER_SKIN};
pub use suggest::nearest;

use sha2::{Digest, Sha256};

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: cannot read the scene: {source}")]
    Read { file: String, source: std::io::Error },
    #[error("{at}: {message}")]
    Invalid { at: String, message: String },
}

impl Scene {
    /// Hash of every setting the simulation depends on (not `scene.frames`
    /// or `scene.name`, so extending a shot keeps its cache). Hex SHA-256.
    pub fn sim_hash(&self) -> String {
        #[derive(serde::Serialize)]
        struct Key<'a> {
            fps: f64,
            gravity: [f64; 3],
            solver: &'a Solver,
            fluid: &'a [Fluid],
            solid: &'a [Solid],
            #[serde(skip_serializing_if = "Option::is_none")]
            bubbles: &'a Option<BubbleSettings>,
        }
        // A fluid's look renders; it does not simulate.
        let fluids: Vec<Fluid> = self.fluids.iter().map(|f| Fluid { look: Look::default(), ..f.clone() }).collect();
        let key = Key {
            fps: self.scene.fps,
            gravity: self.scene.gravity,
            solver: &self.solver,
            fluid: &fluids,
            solid: &self.solids,
            bubbles: &self.bubbles,
        };
        let text = toml::to_string(&key).expect("scene settings serialize to TOML");
        let digest = Sha256::digest(text.as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Time of frame `f`: `(f - 1) / fps`.
    pub fn frame_time(&self, f: u32) -> f64 {
        (f as f64 - 1.0) / self.scene.fps
    }

    /// The liquid meshes `froth surface` makes, in order: `polar` and
    /// `nonpolar` for the polarity groups the fluids have, or one per fluid
    /// with `surface.groups = "fluid"`.
    pub fn liquid_meshes(&self) -> Vec<String> {
        match self.surface.groups {
            SurfaceGroups::Polarity => [(1i8, "polar"), (-1, "nonpolar")]
                .iter()
                .filter(|(p, _)| self.fluids.iter().any(|f| f.polarity == *p))
                .map(|(_, n)| n.to_string())
                .collect(),
            SurfaceGroups::Fluid => self.fluids.iter().map(|f| f.name.clone()).collect(),
        }
    }

    /// The fluids (indices in scene order) whose mass fractions a liquid
    /// mesh's vertices carry: its polarity group, or with `surface.groups =
    /// "fluid"` the fluid and those it mixes with; a group's fluids mix when
    /// it holds two of them and one diffuses (as the solver's mixing runs).
    pub fn mesh_fluids(&self, mesh: &str) -> Vec<usize> {
        let group =
            |pol: i8| -> Vec<usize> { (0..self.fluids.len()).filter(|&k| self.fluids[k].polarity == pol).collect() };
        let mixes = |g: &[usize]| g.len() >= 2 && g.iter().any(|&k| self.fluids[k].diffusion > 0.0);
        match (self.surface.groups, mesh) {
            (SurfaceGroups::Polarity, "polar") => group(1),
            (SurfaceGroups::Polarity, "nonpolar") => group(-1),
            (SurfaceGroups::Fluid, name) => match self.fluids.iter().position(|f| f.name == name) {
                Some(k) => {
                    let g = group(self.fluids[k].polarity);
                    if mixes(&g) {
                        g
                    } else {
                        vec![k]
                    }
                }
                None => Vec::new(),
            },
            _ => Vec::new(),
        }
    }

    /// The material of liquid mesh `mesh`: the one `[render.materials]`
    /// gives it, else `mixture` when it carries two or more fluids,
    /// else `None` (the look of its one fluid, [`Scene::mesh_fluids`]).
    pub fn mesh_material(&self, mesh: &str) -> Option<String> {
        if let Some(m) = self.render.materials.get(mesh) {
            return Some(m.clone());
        }
        (self.mesh_fluids(mesh).len() >= 2).then(|| MIXTURE.to_string())
    }

    /// The resolved scene as TOML, as `froth check` prints it.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}
