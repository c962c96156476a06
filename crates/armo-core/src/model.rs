use thiserror::Error;

use crate::{Mesh, MeshError, Skeleton, SkeletonError, Skin, SkinError};

/// A skeleton with the skin weights that bind a mesh to it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rig {
    pub skeleton: Skeleton,
    pub skin: Skin,
}

/// What armo reads and writes: a mesh, rigged or not.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Model {
    pub mesh: Mesh,
    pub rig: Option<Rig>,
}

#[derive(Debug, Error, PartialEq)]
pub enum ModelError {
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    #[error("skeleton: {0}")]
    Skeleton(#[from] SkeletonError),
    #[error("skin: {0}")]
    Skin(#[from] SkinError),
}

/// A model with what a data set knows of it: the one type for a labelled model, whether it
/// comes from a manifest, a Parquet shard or the generator.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledModel {
    pub id: String,
    /// One of the eight categories' names (`armo_synth::Category::as_str`), or "other".
    pub category: String,
    /// Where it came from ("armo-synth fish", a source repository, a file).
    pub source: String,
    pub model: Model,
}

impl Model {
    pub fn unrigged(mesh: Mesh) -> Self {
        Self { mesh, rig: None }
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        self.mesh.validate()?;
        if let Some(rig) = &self.rig {
            rig.skeleton.validate()?;
            rig.skin.validate(self.mesh.vertex_count(), rig.skeleton.len())?;
        }
        Ok(())
    }

    pub fn skeleton(&self) -> Option<&Skeleton> {
        self.rig.as_ref().map(|r| &r.skeleton)
    }
}
