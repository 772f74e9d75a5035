//! The stages: each turns a scene plus options into files, sharing one frame
//! loop (`frames.rs`). A stage reads the cache, never another stage's types.

pub mod cache;
pub mod check;
pub mod composite;
pub mod frames;
pub mod instance;
pub mod preview;
pub mod scene;
pub mod simulate;
pub mod surface;
pub mod volume;

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum StageError {
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("{file}: {source}")]
    Sim { file: String, source: crate::solver::SimError },
    #[error(transparent)]
    Ply(#[from] crate::formats::ply::PlyError),
    #[error(transparent)]
    State(#[from] crate::formats::state::StateError),
    #[error(transparent)]
    Df3(#[from] crate::formats::df3::Df3Error),
    #[error("{}: missing; {what}", .file.display())]
    Missing { file: PathBuf, what: String },
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{file}: made from {what}; run with --force to replace the cache")]
    Stale { file: PathBuf, what: String },
}

impl StageError {
    pub fn sim(file: &str, source: crate::solver::SimError) -> StageError {
        StageError::Sim { file: file.to_string(), source }
    }
}
