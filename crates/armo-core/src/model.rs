use thiserror::Error;

use crate::{Mesh, MeshError, Skeleton, SkeletonError, Skin, SkinError};

/// A skeleton with the skin weights that bind a mesh to it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rig {
    pub skeleton: Skeleton,
    pub skin: Skin,
    /// Clips that move this skeleton (kept from the file, written again by formats that can).
    pub animations: Vec<crate::Animation>,
}

impl Rig {
    /// A rig without animations.
    pub fn new(skeleton: Skeleton, skin: Skin) -> Self {
        Self { skeleton, skin, animations: Vec::new() }
    }

    /// `rest` (the mesh's vertices at rest) moved by the skin to every frame of `clip`.
    pub fn clip_vertices(&self, rest: &[crate::Vec3], clip: &crate::Animation) -> Vec<Vec<crate::Vec3>> {
        clip.poses.iter().map(|pose| crate::lbs::deform(rest, &self.skin, pose)).collect()
    }

    /// The clip named `name`, or a message that lists the clips the rig has.
    pub fn animation(&self, name: &str) -> Result<&crate::Animation, String> {
        self.animations.iter().find(|a| a.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.animations.iter().map(|a| a.name.as_str()).collect();
            format!("no animation named {name:?} (it has {names:?})")
        })
    }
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
    #[error(
        "animation {0:?} does not fit the skeleton (one finite transform per joint and frame, increasing times)"
    )]
    Animation(String),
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
            if let Some(clip) = rig.animations.iter().find(|a| !a.fits(rig.skeleton.len())) {
                return Err(ModelError::Animation(clip.name.clone()));
            }
        }
        Ok(())
    }

    pub fn skeleton(&self) -> Option<&Skeleton> {
        self.rig.as_ref().map(|r| &r.skeleton)
    }
}
