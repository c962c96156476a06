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
